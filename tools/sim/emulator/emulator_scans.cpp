// The emulator's scans: the empty lane or a --source recording, encoded for the current units and
// measuring mode, offered when the line is free (emulator_impl.hpp).
#include "emulator_impl.hpp"

#include <algorithm>
#include <cmath>

namespace avc::sim {
using hal::kNsPerMs;
using hal::kNsPerS;
using hal::monotonic_ns;

int Lms200Emulator::Impl::value_bits() const {
  const int b = lms::range_bits(config.measuring_mode());
  return b == 0 ? 13 : b;
}

std::uint16_t Lms200Emulator::Impl::encode_range(double range_mm) const {
  const int bits = value_bits();
  const std::uint32_t mask = bits >= 16 ? 0xFFFFu : ((1u << bits) - 1u);
  if (range_mm < 0) return static_cast<std::uint16_t>(mask);  // no stop signal (0x1FFF...)
  const double v = config.units() == lms::Units::Mm ? range_mm : range_mm / 10.0;
  const double r = std::floor(v + 0.5);
  const std::uint32_t too_far = mask - 8;  // 0x1FF7...: measured value > maximum (TL §10.8)
  if (r >= static_cast<double>(too_far)) return static_cast<std::uint16_t>(too_far);
  return static_cast<std::uint16_t>(r < 0 ? 0 : r);
}

std::uint16_t Lms200Emulator::Impl::convert_value(std::uint16_t raw) const {
  const lms::MeasuringMode src_mode = source->mode_known() ? source->measuring_mode() : config.measuring_mode();
  if (source->units() == config.units() && src_mode == config.measuring_mode()) return raw;
  const lms::RangeValue rv = lms::decode_range(raw, src_mode);
  const int bits = value_bits();
  const std::uint32_t mask = bits >= 16 ? 0xFFFFu : ((1u << bits) - 1u);
  using S = lms::RangeValue::Special;
  switch (rv.special) {
    case S::None: break;
    case S::NoReturn: return static_cast<std::uint16_t>(mask);
    case S::Dazzle: return static_cast<std::uint16_t>(mask - 1);
    case S::OperationOverflow: return static_cast<std::uint16_t>(mask - 2);
    case S::LowSnr: return static_cast<std::uint16_t>(mask - 4);
    case S::ReadError: return static_cast<std::uint16_t>(mask - 5);
    case S::TooFar: return static_cast<std::uint16_t>(mask - 8);
  }
  const double mm = source->units() == lms::Units::Mm ? rv.range : rv.range * 10.0;
  return encode_range(mm);
}

std::vector<std::uint8_t> Lms200Emulator::Impl::make_lane_scan(bool partial, unsigned part) {
  const double start = angle == 100 ? 40.0 : 0.0;  // 100 deg: rays 40..140 (TL Fig. 7-2)
  scan = lms::Scan{};
  scan.units = config.units();
  if (partial) {
    const double frac = static_cast<double>(part) * res / 100.0;  // 0, .25, .5, .75
    scan.partial = true;
    scan.partial_index = static_cast<std::uint8_t>(std::lround(frac / 0.25) & 3);
    scan.n_values = static_cast<std::uint16_t>(frac == 0.0 ? angle + 1u : angle);
    for (std::uint16_t i = 0; i < scan.n_values; ++i) {
      const double th = start + frac + i;
      scan.raw[i] = lane_value(th);
    }
  } else {
    scan.n_values = full_count();
    for (std::uint16_t i = 0; i < scan.n_values; ++i) {
      const double th = start + i * (res / 100.0);
      scan.raw[i] = lane_value(th);
    }
  }
  return encode_current_scan();
}

std::uint16_t Lms200Emulator::Impl::lane_value(double theta_deg) {
  double r = cfg.lane.range_mm(theta_deg);
  if (r >= 0 && cfg.lane.noise_mm > 0) r = std::max(0.0, r + cfg.lane.noise_mm * gauss(noise_rng));
  return encode_range(r);
}

std::vector<std::uint8_t> Lms200Emulator::Impl::encode_current_scan() {
  scan.has_indices = config.realtime_indices();
  scan.scan_index = scan_index;
  scan.telegram_index = static_cast<std::uint8_t>(scan_index & 0xFF);
  ++scan_index;
  scan.status = lms::kStatusOk;
  std::vector<std::uint8_t> buf(lms::kMaxFrameBytes + 2);
  const std::size_t n = lms::encode_scan(buf, scan);
  buf.resize(n);
  return buf;
}

std::vector<std::uint8_t> Lms200Emulator::Impl::make_source_scan(const lms::Scan& s) {
  scan = s;
  scan.units = config.units();
  for (std::uint16_t i = 0; i < scan.n_values; ++i) scan.raw[i] = convert_value(s.raw[i]);
  return encode_current_scan();
}

bool Lms200Emulator::Impl::line_idle(std::int64_t t) const {
  const std::int64_t byte_ns = cfg.pace_wire ? 10 * kNsPerS / static_cast<std::int64_t>(baud) : 0;
  std::int64_t end = wire_free_ns;
  for (const TxItem& it : txq) {
    end = std::max(end, it.not_before_ns) + static_cast<std::int64_t>(it.bytes.size() - it.pos) * byte_ns;
  }
  return end <= t;
}

void Lms200Emulator::Impl::offer_scan(std::vector<std::uint8_t> bytes, std::int64_t now) {
  ++st.scans_generated;
  if (!line_idle(now)) {
    ++st.scans_skipped;  // still sending the previous one: this scan is lost (TL Table 10-17)
    return;
  }
  if (cfg.faults.truncate_rate > 0 && uni(fault_rng) < cfg.faults.truncate_rate && bytes.size() > 6) {
    const auto cut = 5 + static_cast<std::size_t>(uni(fault_rng) * static_cast<double>(bytes.size() - 6));
    bytes.resize(cut);
    ++st.scans_truncated;
    TxItem it;
    it.kind = TxItem::Kind::Scan;
    it.bytes = std::move(bytes);
    it.not_before_ns = now;
    it.damaged = true;  // counted as damaged, never as sent
    txq.push_back(std::move(it));
    return;
  }
  queue(TxItem::Kind::Scan, std::move(bytes), now);
}

void Lms200Emulator::Impl::on_rotation(std::int64_t now) {
  ++rotation;
  if (!connected || stalled(now) || source) return;
  const unsigned turns = std::max(1u, 100u / res);  // 0.5 deg: 2 rotations, 0.25 deg: 4 (TL §3.4)
  if (mode == 0x24) {
    if (rotation % turns == 0) offer_scan(make_lane_scan(false, 0), now);
  } else if (mode == 0x2A) {
    offer_scan(make_lane_scan(true, static_cast<unsigned>(rotation % turns)), now);
  }
}

void Lms200Emulator::Impl::source_tick(std::int64_t now) {
  if (!source || !connected || stalled(now) || mode != 0x24) return;
  for (int guard = 0; guard < 64; ++guard) {
    if (!have_src) {
      if (!source->next(&src_scan, &src_t_rel)) return;
      have_src = true;
    }
    const std::int64_t due = stream_start_ns + src_t_rel;
    if (now < due) return;
    last_src_scan = src_scan;
    have_last_src = true;
    have_src = false;
    offer_scan(make_source_scan(src_scan), due);  // at its own time, even if this thread is late
  }
}

}  // namespace avc::sim
