#include "scan_source.hpp"

#include <cstring>

namespace avc::sim {

bool variant_for_count(std::uint16_t n, std::uint16_t* angle_deg, std::uint16_t* resolution_cdeg) {
  switch (n) {
    case 181:
      *angle_deg = 180;
      *resolution_cdeg = 100;
      return true;
    case 361:
      *angle_deg = 180;
      *resolution_cdeg = 50;
      return true;
    case 101:
      *angle_deg = 100;
      *resolution_cdeg = 100;
      return true;
    case 201:
      *angle_deg = 100;
      *resolution_cdeg = 50;
      return true;
    case 401:
      *angle_deg = 100;
      *resolution_cdeg = 25;
      return true;
    default: return false;
  }
}

std::unique_ptr<ScanSource> ScanSource::open(const std::string& dir, std::string* error, bool loop) {
  auto src = std::unique_ptr<ScanSource>(new ScanSource());
  src->path_ = dir + "/serial.avcrec";
  if (src->reader_.open(src->path_) != Status::Ok) {
    *error = std::string("--source: ") + src->reader_.last_error();
    return nullptr;
  }
  // One pass: count scans, check they share one variant, find the measuring mode.
  lms200::StreamDecoder dec(lms200::Direction::FromDevice);
  std::uint64_t scans = 0, first_t = 0, last_t = 0;
  std::uint16_t n0 = 0;
  bool mixed = false, mode_known = false, partial = false;
  lms200::Units units = lms200::Units::Mm;
  lms200::MeasuringMode mode = lms200::MeasuringMode::M8m_FieldsAB_Dazzle;
  rec::Chunk c;
  Status s;
  while ((s = src->reader_.next(&c)) == Status::Ok) {
    if (c.kind != rec::ChunkKind::DeviceToHost) continue;
    dec.push(c.payload, [&](const lms200::DecoderEvent& e) {
      if (e.kind != lms200::DecoderEventKind::Telegram) return;
      const std::uint8_t cmd = e.frame.command;
      if (cmd == static_cast<std::uint8_t>(lms200::Reply::Config) ||
          cmd == static_cast<std::uint8_t>(lms200::Reply::ConfigWritten)) {
        lms200::ConfigBlock cb;
        bool acc = false;
        const Status ds = cmd == static_cast<std::uint8_t>(lms200::Reply::Config)
                              ? lms200::decode_config_reply(e.frame, &cb)
                              : lms200::decode_config_written_reply(e.frame, &acc, &cb);
        if (ds == Status::Ok) {
          mode_known = true;
          mode = cb.measuring_mode();
        }
        return;
      }
      if (cmd != static_cast<std::uint8_t>(lms200::Reply::Values)) return;
      lms200::Scan sc;
      if (lms200::decode_scan(e.frame, &sc) != Status::Ok) return;
      if (scans == 0) {
        n0 = sc.n_values;
        units = sc.units;
        first_t = c.t_ns;
      } else if (sc.n_values != n0) {
        mixed = true;
      }
      partial = partial || sc.partial;
      last_t = c.t_ns;
      ++scans;
    });
  }
  if (s == Status::Corrupt) {
    *error = std::string("--source: ") + src->reader_.last_error();
    return nullptr;
  }
  if (scans == 0) {
    *error = "--source: " + src->path_ + " holds no B0 scan telegram";
    return nullptr;
  }
  if (mixed || partial) {
    *error = "--source: " + src->path_ +
             " mixes scan sizes or holds partial scans; only whole scans of one variant can be re-emitted";
    return nullptr;
  }
  if (!variant_for_count(n0, &src->angle_deg_, &src->resolution_cdeg_)) {
    *error = "--source: " + src->path_ + " has scans of " + std::to_string(n0) +
             " values, which is no LMS200 variant (181, 361, 101, 201 or 401)";
    return nullptr;
  }
  src->n_values_ = n0;
  src->units_ = units;
  src->mode_known_ = mode_known;
  src->mode_ = mode;
  src->scans_in_file_ = scans;
  src->first_t_ns_ = first_t;
  src->loop_ = loop;
  const std::uint64_t span = last_t - first_t;
  const std::uint64_t mean = scans > 1 ? span / (scans - 1) : 26'640'000ULL;
  src->loop_period_ns_ = static_cast<std::int64_t>(span + mean);
  if (src->reader_.rewind() != Status::Ok) {
    *error = std::string("--source: ") + src->reader_.last_error();
    return nullptr;
  }
  return src;
}

bool ScanSource::refill() {
  while (pending_.empty()) {
    rec::Chunk c;
    const Status s = reader_.next(&c);
    if (s != Status::Ok) {
      if (s == Status::Corrupt || !loop_ || reader_.rewind() != Status::Ok) return false;
      decoder_.reset();
      loop_offset_ns_ += loop_period_ns_;
      continue;
    }
    if (c.kind != rec::ChunkKind::DeviceToHost) continue;
    decoder_.push(c.payload, [&](const lms200::DecoderEvent& e) {
      if (e.kind != lms200::DecoderEventKind::Telegram ||
          e.frame.command != static_cast<std::uint8_t>(lms200::Reply::Values)) {
        return;
      }
      Item it;
      if (lms200::decode_scan(e.frame, &it.scan) != Status::Ok) return;
      it.t_ns = c.t_ns;
      pending_.push_back(it);
    });
  }
  return true;
}

bool ScanSource::next(lms200::Scan* out, std::int64_t* t_rel_ns) {
  if (!refill()) return false;
  const Item& it = pending_.front();
  *out = it.scan;
  *t_rel_ns = static_cast<std::int64_t>(it.t_ns - first_t_ns_) + loop_offset_ns_;
  pending_.pop_front();
  return true;
}

}  // namespace avc::sim
