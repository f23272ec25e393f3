// LMS200 driver, the wire side (hal/include/hal/lms200_driver.hpp; docs/serial.md): sending a
// request with the byte spacing the device needs, reading and decoding, dispatching ACK/NAK,
// replies and scans, and one command's exchange (transact). The state machine that uses these is
// lms200_driver.cpp. Section numbers refer to the SICK telegram listing 8007954 (TL).
#include <algorithm>
#include <cstring>

#include "hal/lms200_driver.hpp"

namespace avc::hal {

Status Lms200Driver::change_host_baud(std::uint32_t bps) {
  const Status s = port_.set_baud(bps);
  if (s != Status::Ok) {
    err_.set("%s", port_.last_error());
    return s;
  }
  if (tap_) tap_->on_baud(clock_.now_ns(), bps);
  decoder_.reset();  // bytes buffered at the old rate are meaningless now
  stats_.decoder = decoder_.stats();
  device_.baud = bps;
  return Status::Ok;
}

Status Lms200Driver::send(std::span<const std::uint8_t> req) {
  ++stats_.commands;
  stats_.bytes_tx += req.size();
  const std::uint32_t baud = port_.baud() ? port_.baud() : 9600;
  const std::int64_t byte_ns = 10 * kNsPerS / baud;
  const std::int64_t spacing_ns = static_cast<std::int64_t>(cfg_.byte_spacing_us) * kNsPerUs;
  const int timeout_ms = 100 + ns_to_ms_ceil(byte_ns * static_cast<std::int64_t>(req.size()));
  if (tap_) tap_->on_tx(clock_.now_ns(), req);
  Status s = Status::Ok;
  if (byte_ns >= spacing_ns) {
    s = port_.write(req, timeout_ms);
  } else {
    // Faster than one byte per 55 us on the wire: write singly with the minimum gap (TL §4.3,
    // as Player's driver does above 38400 Bd). Spin rather than sleep: a sleep can oversleep by
    // milliseconds on a loaded host, and a gap over 6 ms voids the telegram at the device.
    for (std::size_t i = 0; i < req.size() && s == Status::Ok; ++i) {
      const std::int64_t t_byte = monotonic_ns();  // real time even with an injected clock
      s = port_.write(req.subspan(i, 1), timeout_ms);
      if (i + 1 < req.size()) {
        while (monotonic_ns() - t_byte < spacing_ns) {}
      }
    }
  }
  if (s != Status::Ok) err_.set("%s", port_.last_error());
  return s;
}

void Lms200Driver::apply_batch() {
  if (batch_acknak_ == 1) {
    ++stats_.acks;
    got_ack_ = true;
  } else if (batch_acknak_ == 2) {
    ++stats_.naks;
    got_nak_ = true;
    t_nak_ns_ = t_rx_ns_;
  }
  batch_acknak_ = 0;
}

void Lms200Driver::expire_partial(std::int64_t now) {
  if (decoder_.buffered() == 0) return;
  if (now - last_rx_ns_ < static_cast<std::int64_t>(cfg_.rx_gap_timeout_ms) * kNsPerMs) return;
  t_rx_ns_ = last_rx_ns_;  // events found in the tail were received with its last byte
  // The device never pauses more than 14 ms inside a telegram (TL §4.3): this candidate was
  // cut short. finish() abandons it and rescans its tail, so an ACK or reply behind it is found.
  batch_acknak_ = 0;
  decoder_.finish([this](const lms200::DecoderEvent& e) { on_event(e); });
  apply_batch();
  stats_.decoder = decoder_.stats();
}

Status Lms200Driver::read_and_dispatch(int timeout_ms) {
  ReadResult rr;
  const Status s = port_.read(rx_buf_, timeout_ms, &rr);
  if (s == Status::Ok) {
    // No expiry before new bytes: a late read (this thread was not scheduled) is no gap on the
    // line. A truncated candidate that new bytes complete fails its CRC and is rescanned, which
    // finds the same telegrams, only later.
    last_rx_ns_ = rr.t_ns;
    t_rx_ns_ = rr.t_ns;
    stats_.bytes_rx += rr.n;
    const std::span<const std::uint8_t> bytes(rx_buf_.data(), rr.n);
    if (tap_) tap_->on_rx(rr.t_ns, bytes);
    batch_acknak_ = 0;
    decoder_.push(bytes, [this](const lms200::DecoderEvent& e) { on_event(e); });
    apply_batch();
    stats_.decoder = decoder_.stats();
    return Status::Ok;
  }
  if (s == Status::Timeout) {
    expire_partial(clock_.now_ns());
  } else {
    err_.set("%s", port_.last_error());
  }
  return s;
}

lms200::Frame Lms200Driver::reply_frame() const {
  lms200::Frame f;
  f.address = lms200::kDeviceAddress;
  f.command = want_cmd_;
  f.data = std::span<const std::uint8_t>(reply_data_.data(), reply_len_);
  f.status = reply_status_;
  f.has_status = true;
  return f;
}

void Lms200Driver::on_event(const lms200::DecoderEvent& e) {
  switch (e.kind) {
    // ACK/NAK bytes are judged per batch (one read, or one expiry): when the decoder rescans a
    // damaged or truncated telegram, data bytes 06h/15h inside it surface as ACK/NAK events
    // before the real answer, which comes later in the stream. So the last ACK/NAK of a batch
    // (before our reply, if that is in the batch too) is the one that counts; see apply_batch().
    case lms200::DecoderEventKind::Ack:
    case lms200::DecoderEventKind::Nak:
      if (wait_ == Wait::Ack && !got_reply_) {
        batch_acknak_ = e.kind == lms200::DecoderEventKind::Ack ? 1 : 2;
      }
      return;
    case lms200::DecoderEventKind::Telegram: break;
  }
  const lms200::Frame& f = e.frame;
  last_good_ns_ = t_rx_ns_;
  damage_base_ = decoder_.stats().crc_errors;
  if (wait_ != Wait::None && f.command == want_cmd_ && !got_reply_) {
    reply_len_ = std::min(f.data.size(), reply_data_.size());
    std::memcpy(reply_data_.data(), f.data.data(), reply_len_);
    reply_status_ = f.status;
    got_reply_ = true;
    return;
  }
  if (wait_ != Wait::None && f.command == static_cast<std::uint8_t>(lms200::Reply::NotAcknowledged)) {
    got_92_ = true;
    return;
  }
  if (f.command == static_cast<std::uint8_t>(lms200::Reply::Values)) {
    if (lms200::decode_scan(f, &scan_) == Status::Ok) {
      const std::uint64_t seq = stats_.scans++;
      if (sink_) {
        Lms200ScanEvent ev;
        ev.scan = &scan_;
        ev.t_rx_ns = t_rx_ns_;
        ev.seq = seq;
        ev.measuring_mode = device_.config.measuring_mode();
        sink_->on_scan(ev);
      }
    } else {
      ++stats_.bad_scans;
    }
    return;
  }
  ++stats_.unexpected_telegrams;
}

Status Lms200Driver::transact(std::span<const std::uint8_t> req, std::uint8_t reply_cmd, int reply_timeout_ms,
                              int tries) {
  // `tries` bounds the sends that time out; NAKs have their own budget (cfg_.retries): a NAK
  // proves a device is listening at this rate, so it is worth resending (after >= 30 ms).
  bool saw_ack = false;
  int timeouts = 0, naks = 0;
  got_nak_ = false;  // "resending after a NAK" applies within one command only
  for (int attempt = 0; timeouts < tries && naks <= cfg_.retries; ++attempt) {
    if (aborted()) {
      wait_ = Wait::None;
      return Status::Closed;
    }
    if (attempt > 0) ++stats_.resends;
    const bool after_nak = got_nak_;
    wait_ = Wait::Ack;
    want_cmd_ = reply_cmd;
    got_ack_ = got_nak_ = got_reply_ = got_92_ = false;
    if (after_nak) {
      const std::int64_t gap = clock_.now_ns() - t_nak_ns_;
      if (stats_.min_nak_resend_ns < 0 || gap < stats_.min_nak_resend_ns) stats_.min_nak_resend_ns = gap;
    }
    Status s = send(req);
    bool garbage = false;
    if (s == Status::Ok) s = await_answer(reply_timeout_ms, &saw_ack, &garbage);
    if (s != Status::Ok) {
      wait_ = Wait::None;
      return s;
    }
    if (got_reply_) {
      if (!got_ack_) ++stats_.replies_without_ack;
      wait_ = Wait::None;
      got_nak_ = false;
      return Status::Ok;
    }
    if (got_92_) {
      ++stats_.not_acknowledged;
      wait_ = Wait::None;
      got_nak_ = false;
      err_.set("%s: device did not understand command %02X (92h reply)", port_.name(), req.size() > 4 ? req[4] : 0);
      return Status::Unsupported;
    }
    if (got_nak_) {
      wait_ = Wait::None;
      s = wait_after_nak();
      if (s != Status::Ok) return s;
      got_nak_ = true;
      ++naks;
      continue;
    }
    ++timeouts;
    if (garbage)
      ++stats_.garbage_aborts;
    else if (wait_ == Wait::Ack)
      ++stats_.ack_timeouts;
    else
      ++stats_.reply_timeouts;
  }
  wait_ = Wait::None;
  const bool nak_last = got_nak_;
  got_nak_ = false;
  err_.set("%s: no %s for command %02X after %d sends", port_.name(),
           nak_last ? "ACK (NAK each time)" : (saw_ack ? "reply" : "ACK"), req.size() > 4 ? req[4] : 0,
           timeouts + naks);
  return Status::Timeout;
}

Status Lms200Driver::await_answer(int reply_timeout_ms, bool* saw_ack, bool* garbage) {
  std::int64_t deadline = clock_.now_ns() + static_cast<std::int64_t>(cfg_.ack_timeout_ms) * kNsPerMs;
  const std::uint64_t skipped0 = decoder_.stats().bytes_skipped;
  const std::uint64_t telegrams0 = decoder_.stats().telegrams;
  for (;;) {
    if (got_reply_ || got_92_) return Status::Ok;
    // Garbage and no valid telegram since the send: the line runs at another rate (a device
    // streaming at 500 kBd looks like noise at 9600). Its stray 06h bytes are no ACK: give up
    // on this send now rather than wait out the reply timeout.
    if (decoder_.stats().telegrams == telegrams0 &&
        decoder_.stats().bytes_skipped - skipped0 > static_cast<std::uint64_t>(cfg_.garbage_limit_bytes)) {
      *garbage = true;
      return Status::Ok;
    }
    if (wait_ == Wait::Ack && got_ack_) {
      wait_ = Wait::Reply;
      *saw_ack = true;
      deadline = clock_.now_ns() + static_cast<std::int64_t>(reply_timeout_ms) * kNsPerMs;
    }
    if (wait_ == Wait::Ack && got_nak_) return Status::Ok;
    const std::int64_t now = clock_.now_ns();
    if (now >= deadline) {
      // An ACK or reply may sit behind a telegram cut short by our request: wait until that
      // partial candidate expires (rx_gap_timeout_ms after its last byte), then look again.
      const std::int64_t expire_at = last_rx_ns_ + static_cast<std::int64_t>(cfg_.rx_gap_timeout_ms) * kNsPerMs;
      if (decoder_.buffered() == 0 || now >= deadline + 4 * (expire_at - last_rx_ns_)) return Status::Ok;
      if (now < expire_at) {
        const Status s = read_and_dispatch(std::clamp(ns_to_ms_ceil(expire_at - now), 1, 20));
        if (s == Status::Closed || s == Status::IoError) return s;
        continue;
      }
      expire_partial(now);
      if (got_ack_ || got_nak_ || got_reply_ || got_92_) continue;
      return Status::Ok;
    }
    if (aborted()) return Status::Closed;
    const Status s = read_and_dispatch(std::clamp(ns_to_ms_ceil(deadline - now), 1, 20));
    if (s == Status::Closed || s == Status::IoError) return s;
  }
}

Status Lms200Driver::wait_after_nak() {
  // TL §4.3: wait at least 30 ms after a NAK before resending. Keep reading meanwhile.
  const std::int64_t until = t_nak_ns_ + static_cast<std::int64_t>(cfg_.nak_retry_delay_ms) * kNsPerMs;
  for (std::int64_t now = clock_.now_ns(); now < until; now = clock_.now_ns()) {
    if (aborted()) return Status::Closed;
    const Status s = read_and_dispatch(std::clamp(ns_to_ms_ceil(until - now), 1, 20));
    if (s == Status::Closed || s == Status::IoError) return s;
  }
  return Status::Ok;
}

}  // namespace avc::hal
