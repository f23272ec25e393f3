// The emulator's transmit queue: the wire's pacing at 10 bits per byte, a client at another rate,
// injected bit errors and drops (emulator_impl.hpp).
#include "emulator_impl.hpp"

#include <unistd.h>

#include <algorithm>

namespace avc::sim {
using hal::kNsPerMs;
using hal::kNsPerS;
using hal::monotonic_ns;

void Lms200Emulator::Impl::clear_output(bool count_interrupt) {
  if (count_interrupt && !txq.empty() && txq.front().kind == TxItem::Kind::Scan && txq.front().pos > 0) {
    ++st.scans_interrupted;
  }
  txq.clear();
  out_pending.clear();
}

void Lms200Emulator::Impl::interrupt_output() {
  std::deque<TxItem> keep;
  for (std::size_t i = 0; i < txq.size(); ++i) {
    TxItem& it = txq[i];
    if (it.kind == TxItem::Kind::Scan) {
      if (it.pos > 0)
        ++st.scans_interrupted;
      else
        ++st.scans_skipped;
      continue;
    }
    keep.push_back(std::move(it));
  }
  txq.swap(keep);
}

void Lms200Emulator::Impl::queue(TxItem::Kind kind, std::vector<std::uint8_t> bytes, std::int64_t not_before,
                                 std::uint32_t baud_after, bool reset_after) {
  TxItem it;
  it.kind = kind;
  it.bytes = std::move(bytes);
  it.not_before_ns = not_before;
  it.switch_baud_after = baud_after;
  it.reset_after = reset_after;
  txq.push_back(std::move(it));
}

void Lms200Emulator::Impl::queue_reply(lms::Reply r, std::span<const std::uint8_t> data, std::int64_t not_before,
                                       std::uint32_t baud_after, bool reset_after) {
  std::vector<std::uint8_t> buf(lms::kMaxFrameBytes);
  const std::size_t n = lms::encode_reply(buf, r, data, lms::kStatusOk);
  buf.resize(n);
  queue(TxItem::Kind::Reply, std::move(buf), not_before, baud_after, reset_after);
}

void Lms200Emulator::Impl::transmit(std::int64_t now) {
  const std::uint32_t cbps = client_bps();
  const bool garble = cbps != baud;
  const std::int64_t byte_ns = 10 * kNsPerS / static_cast<std::int64_t>(baud);
  while (!txq.empty()) {
    TxItem& it = txq.front();
    if (now < it.not_before_ns) break;
    std::size_t n = it.bytes.size() - it.pos;
    std::int64_t line_start = std::max(wire_free_ns, it.not_before_ns);
    if (cfg.pace_wire) {
      if (line_start > now) break;
      const std::int64_t allowed = (now - line_start) / byte_ns + 1;
      n = std::min<std::size_t>(n, static_cast<std::size_t>(allowed));
    } else {
      line_start = now;
    }
    if (it.pos == 0 && n > 0 && it.kind == TxItem::Kind::Reply && ack_off_wire_ns >= 0) {
      const std::int64_t pause = line_start - ack_off_wire_ns;
      if (st.min_reply_pause_ns < 0 || pause < st.min_reply_pause_ns) st.min_reply_pause_ns = pause;
      ack_off_wire_ns = -1;
    }
    for (std::size_t i = 0; i < n; ++i) {
      std::uint8_t b = it.bytes[it.pos + i];
      if (garble) {
        // A receiver at another rate sees framing errors: random characters, at most as many
        // as its own rate allows (a 9600 Bd client hears ~1 character per 52 at 500 kBd).
        it.damaged = true;
        garble_acc += cbps == 0 ? 1.0 : std::min(1.0, static_cast<double>(cbps) / baud);
        if (garble_acc < 1.0) continue;
        garble_acc -= 1.0;
        b = static_cast<std::uint8_t>(fault_rng());
        ++st.bytes_garbled;
      }
      if (drop > 0 && uni(fault_rng) < drop) {
        ++st.bytes_dropped;
        it.damaged = true;
        continue;
      }
      if (ber > 0) {
        for (int bit = 0; bit < 8; ++bit) {
          if (uni(fault_rng) < ber) {
            b = static_cast<std::uint8_t>(b ^ (1u << bit));
            ++st.bits_flipped;
            it.damaged = true;
          }
        }
      }
      out_pending.push_back(b);
    }
    it.pos += n;
    st.bytes_out += n;
    wire_free_ns = cfg.pace_wire ? line_start + static_cast<std::int64_t>(n) * byte_ns : now;
    if (it.pos < it.bytes.size()) break;
    finish_item(it, now);
    txq.pop_front();
  }
  flush_out();
}

void Lms200Emulator::Impl::flush_out() {
  std::size_t done = 0;
  while (done < out_pending.size()) {
    const ssize_t w = ::write(master, out_pending.data() + done, out_pending.size() - done);
    if (w <= 0) break;  // EAGAIN: the client is not reading; keep the rest for later
    done += static_cast<std::size_t>(w);
  }
  out_pending.erase(out_pending.begin(), out_pending.begin() + static_cast<std::ptrdiff_t>(done));
}

void Lms200Emulator::Impl::finish_item(const TxItem& it, std::int64_t now) {
  switch (it.kind) {
    case TxItem::Kind::Ack: {
      ++st.acks_sent;
      ack_off_wire_ns = wire_free_ns;
      const std::int64_t lat = now - telegram_end_ns;
      if (lat > st.max_ack_latency_ns) st.max_ack_latency_ns = lat;
      break;
    }
    case TxItem::Kind::Nak:
      ++st.naks_sent;
      nak_on_wire_ns = now;
      break;
    case TxItem::Kind::Reply:
    case TxItem::Kind::PowerOn: ++st.replies_sent; break;
    case TxItem::Kind::Scan:
      if (it.damaged)
        ++st.scans_damaged;
      else
        ++st.scans_sent;
      break;
  }
  if (it.switch_baud_after != 0 && it.switch_baud_after != baud) {
    log("baud %u -> %u", baud, it.switch_baud_after);
    baud = it.switch_baud_after;
    ++st.baud_switches;
  }
  if (it.reset_after) {
    // 10h: the device restarts, at its power-on settings, and announces itself with 90h.
    baud = 9600;
    mode = 0x25;
    install = false;
    poweron_at = now + static_cast<std::int64_t>(cfg.reset_ms) * kNsPerMs;
  }
}

}  // namespace avc::sim
