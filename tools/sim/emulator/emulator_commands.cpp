// The emulator's host side: telegram framing, CRC and NAK, and the command handlers (TL §7;
// emulator_impl.hpp).
#include "emulator_impl.hpp"

#include <algorithm>
#include <cstdio>
#include <cstring>

namespace avc::sim {
using hal::kNsPerMs;
using hal::kNsPerS;
using hal::monotonic_ns;

void Lms200Emulator::Impl::on_host_bytes(const std::uint8_t* p, std::size_t n, std::int64_t now) {
  st.host_bytes += n;
  if (stalled(now)) return;  // a stalled (or rebooting) device hears nothing
  const std::uint32_t cbps = client_bps();
  if (cbps != baud) {
    // The client talks at another rate: on a real line these bytes are garbage.
    st.wrong_baud_bytes += n;
    rx_len = 0;
    return;
  }
  if (rx_len > 0 && static_cast<double>(idle_since_rx_ns) > cfg.host_gap_limit_ms * 1e6) {
    ++st.host_gap_timeouts;  // TL §4.3: > 6 ms between bytes voids the telegram
    rx_len = 0;
  }
  last_rx_ns = now;
  idle_since_rx_ns = 0;
  for (std::size_t i = 0; i < n; ++i) feed(p[i], now);
}

void Lms200Emulator::Impl::feed(std::uint8_t b, std::int64_t now) {
  if (rx_len == 0) {
    if (b != lms::kStx) return;
    if (nak_on_wire_ns >= 0) {
      const std::int64_t gap = now - nak_on_wire_ns;
      if (st.min_nak_to_resend_ns < 0 || gap < st.min_nak_to_resend_ns) st.min_nak_to_resend_ns = gap;
      nak_on_wire_ns = -1;
    }
  }
  rx[rx_len++] = b;
  if (rx_len < 4) return;
  const std::size_t len = static_cast<std::size_t>(rx[2]) | (static_cast<std::size_t>(rx[3]) << 8);
  if (len == 0 || len > lms::kMaxLen) {
    rescan_from(1, now);
    return;
  }
  if (rx_len < 4 + len + 2) return;
  const std::uint8_t addr = rx[1];
  const std::uint16_t crc = lms::crc16({rx.data(), 4 + len});
  const std::uint16_t got = static_cast<std::uint16_t>(rx[4 + len] | (rx[5 + len] << 8));
  const std::size_t total = rx_len;
  rx_len = 0;
  (void)total;
  if (addr != 0x00 && addr != cfg.address) {
    ++st.wrong_address;  // not for us: no answer at all (TL §4.3)
    return;
  }
  telegram_end_ns = now;
  if (crc != got) {
    ++st.bad_crc;
    send_nak(now);
    return;
  }
  handle(rx[4], {rx.data() + 5, len - 1}, now);
}

void Lms200Emulator::Impl::rescan_from(std::size_t from, std::int64_t now) {
  std::array<std::uint8_t, 8> tmp{};
  const std::size_t n = rx_len - from;
  std::copy(rx.begin() + static_cast<std::ptrdiff_t>(from), rx.begin() + static_cast<std::ptrdiff_t>(rx_len),
            tmp.begin());
  rx_len = 0;
  for (std::size_t i = 0; i < n; ++i) feed(tmp[i], now);
}

void Lms200Emulator::Impl::send_nak(std::int64_t now) {
  interrupt_output();
  queue(TxItem::Kind::Nak, {lms::kNak}, now);
}

std::int64_t Lms200Emulator::Impl::reply_time(std::int64_t now, int extra_ms) const {
  const std::int64_t ack_ns = cfg.pace_wire ? 10 * kNsPerS / static_cast<std::int64_t>(baud) : 0;
  const std::int64_t ack_start = cfg.pace_wire ? std::max(now, wire_free_ns) : now;
  return ack_start + ack_ns + static_cast<std::int64_t>(cfg.ack_gap_ms + extra_ms) * kNsPerMs;
}

void Lms200Emulator::Impl::handle(std::uint8_t cmd, std::span<const std::uint8_t> data, std::int64_t now) {
  ++st.host_telegrams;
  if (naks_pending > 0 || (cfg.faults.nak_rate > 0 && uni(fault_rng) < cfg.faults.nak_rate)) {
    if (naks_pending > 0) --naks_pending;
    ++st.naks_injected;
    log("injected NAK for command %02X", cmd);
    send_nak(now);
    return;
  }
  interrupt_output();
  queue(TxItem::Kind::Ack, {lms::kAck}, now);
  if (answer(cmd, data, now)) return;
  ++st.unknown_commands;
  log("unknown command %02X (%zu data bytes): 92h", cmd, data.size());
  queue_reply(lms::Reply::NotAcknowledged, {}, reply_time(now, 0));
}

bool Lms200Emulator::Impl::answer(std::uint8_t cmd, std::span<const std::uint8_t> data, std::int64_t now) {
  switch (cmd) {
    case 0x10:  // reset
      log("reset");
      queue_reply(lms::Reply::ResetAck, {}, reply_time(now, 0), 0, true);
      return true;
    case 0x20:  // operating mode
      if (data.empty()) return false;
      answer_mode(data, now);
      return true;
    case 0x30:  // one scan on request (30 01)
      if (data.size() != 1 || data[0] != 0x01) return false;
      answer_scan_request(now);
      return true;
    case 0x31: answer_status(now); return true;
    case 0x32:  // errors: none
      queue_reply(lms::Reply::Errors, {}, reply_time(now, 0));
      return true;
    case 0x3A: {  // type
      const std::vector<std::uint8_t> d(cfg.type_string.begin(), cfg.type_string.end());
      queue_reply(lms::Reply::Type, d, reply_time(now, 0));
      return true;
    }
    case 0x3B:  // variant
      if (data.size() != 4) return false;
      answer_variant(data, now);
      return true;
    case 0x74:  // read config
      queue_reply(lms::Reply::Config, {config.bytes.data(), config.size}, reply_time(now, 0));
      return true;
    case 0x77: answer_write_config(cmd, data, now); return true;
    default: return false;
  }
}

void Lms200Emulator::Impl::answer_mode(std::span<const std::uint8_t> data, std::int64_t now) {
  static constexpr std::uint8_t kOk[] = {0x00};
  static constexpr std::uint8_t kFail[] = {0x01};
  const std::uint8_t m = data[0];
  const std::int64_t t = reply_time(now, cfg.mode_change_ms);
  lms::Baud b{};
  if (m == 0x00 || m == 0x30) {  // installation mode / test password, + 8-byte password
    const bool pw_ok = data.size() == 9 && std::memcmp(data.data() + 1, "SICK_LMS", 8) == 0;
    if (m == 0x00 && pw_ok) {
      install = true;
      mode = 0x00;
    }
    log("mode %02X (password %s)", m, pw_ok ? "ok" : "wrong");
    queue_reply(lms::Reply::ModeChange, pw_ok ? kOk : kFail, t);
    return;
  }
  if (lms::mode_baud(m, &b)) {
    log("baud request %u", static_cast<unsigned>(b));
    queue_reply(lms::Reply::ModeChange, kOk, t, static_cast<std::uint32_t>(b));
    return;
  }
  if (m != 0x24 && m != 0x25 && m != 0x2A) {
    queue_reply(lms::Reply::ModeChange, kFail, t);  // diagnostic and other modes: not emulated
    return;
  }
  if (m == 0x2A && source) {
    std::fprintf(stderr, "emulate: refusing interlaced mode (20 2A): --source scans are whole scans\n");
    queue_reply(lms::Reply::ModeChange, kFail, t);
    return;
  }
  if (m != mode) log("mode %02X -> %02X", mode, m);
  if (m == 0x24 && mode != m && source) {
    // Re-emit the recorded scans at their offsets, starting with the next one now.
    if (!have_src && source->next(&src_scan, &src_t_rel)) have_src = true;
    // The first scan goes out once the A0 reply (10 bytes) has left the wire.
    const std::int64_t a0_ns = cfg.pace_wire ? 100 * kNsPerS / static_cast<std::int64_t>(baud) : 0;
    stream_start_ns = t + a0_ns + kNsPerMs - src_t_rel;
  }
  mode = m;
  install = false;
  queue_reply(lms::Reply::ModeChange, kOk, t);
}

void Lms200Emulator::Impl::answer_scan_request(std::int64_t now) {
  std::vector<std::uint8_t> bytes;
  if (source) {
    if (!have_last_src) {
      if (!have_src && source->next(&src_scan, &src_t_rel)) have_src = true;
      last_src_scan = src_scan;
      have_last_src = have_src;
    }
    bytes = make_source_scan(last_src_scan);
  } else {
    bytes = make_lane_scan(false, 0);
  }
  ++st.scans_generated;
  TxItem it;
  it.kind = TxItem::Kind::Scan;
  it.bytes = std::move(bytes);
  it.not_before_ns = reply_time(now, 0);
  txq.push_back(std::move(it));
}

void Lms200Emulator::Impl::answer_status(std::int64_t now) {
  lms::StatusReply s;
  s.bytes.fill(0);
  const char* ver = "V02.10 ";
  std::memcpy(s.software_version.data(), ver, 7);
  s.operating_mode = mode;
  s.device_status = 0;
  s.measuring_mode = static_cast<std::uint8_t>(config.measuring_mode());
  s.angle_deg = angle;
  s.resolution_cdeg = res;
  s.baud = baud;
  s.units = static_cast<std::uint8_t>(config.units());
  s.bytes[118] = 0;                                 // [119] permanent baud: 9600
  s.bytes[119] = cfg.address;                       // [120] address
  s.bytes[122] = 1;                                 // [123] laser on
  std::memcpy(s.bytes.data() + 123, "V01.00 ", 7);  // [124..130] boot-PROM version
  std::array<std::uint8_t, lms::kStatusDataBytes> d{};
  lms::build_status_data(s, d);
  queue_reply(lms::Reply::Status, d, reply_time(now, 0));
}

void Lms200Emulator::Impl::answer_variant(std::span<const std::uint8_t> data, std::int64_t now) {
  const std::uint16_t a = static_cast<std::uint16_t>(data[0] | (data[1] << 8));
  const std::uint16_t r = static_cast<std::uint16_t>(data[2] | (data[3] << 8));
  bool ok = (a == 100 || a == 180) && (r == 100 || r == 50 || (r == 25 && a == 100));
  if (ok && source && (a != source->angle_deg() || r != source->resolution_cdeg())) {
    std::fprintf(stderr, "emulate: refusing variant %u deg / %.2f deg: the --source scans (%s) are %u deg / %.2f deg\n",
                 a, r / 100.0, source->path().c_str(), source->angle_deg(), source->resolution_cdeg() / 100.0);
    ok = false;
  }
  if (ok) {
    angle = a;
    res = r;
  } else {
    ++st.variant_refused;
  }
  log("variant %u/%u %s", a, r, ok ? "set" : "refused");
  const std::uint8_t d[] = {static_cast<std::uint8_t>(ok ? 1 : 0), static_cast<std::uint8_t>(angle & 0xFF),
                            static_cast<std::uint8_t>(angle >> 8), static_cast<std::uint8_t>(res & 0xFF),
                            static_cast<std::uint8_t>(res >> 8)};
  queue_reply(lms::Reply::Variant, d, reply_time(now, cfg.mode_change_ms));
}

// Installation mode only (TL §7.46).
void Lms200Emulator::Impl::answer_write_config(std::uint8_t cmd, std::span<const std::uint8_t> data, std::int64_t now) {
  lms::Frame f;
  f.address = 0;
  f.command = cmd;
  f.data = data;
  lms::ConfigBlock nc;
  const bool parsed = lms::decode_write_config_request(f, &nc) == Status::Ok;
  const bool accept = parsed && install;
  if (accept) {
    config = nc;
    ++st.config_writes;
  } else {
    ++st.config_refused;
  }
  log("config write %s", accept ? "accepted" : (parsed ? "refused (not in installation mode)" : "malformed"));
  std::vector<std::uint8_t> d;
  d.push_back(accept ? 1 : 0);
  d.insert(d.end(), config.bytes.begin(), config.bytes.begin() + config.size);
  queue_reply(lms::Reply::ConfigWritten, d, reply_time(now, cfg.config_write_ms));
}

}  // namespace avc::sim
