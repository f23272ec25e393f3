#include "avc/cloud/vehicle_front_end.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "avc/cloud/companion_filter.hpp"
#include "avc/cloud/measurements.hpp"
#include "avc/cloud/static_scene.hpp"
#include "avc/cloud/trailer_detector.hpp"
#include "avc/speed/speed_profile.hpp"

namespace avc::cloud {

VehicleFrontEnd::VehicleFrontEnd(const FrontEndConfig& cfg)
    : cfg_(cfg),
      n_beams_(cfg.layout.n_beams()),
      dir_(cfg.layout.n_beams()),
      beam_dt_s_(cfg.layout.n_beams()),
      background_(cfg.background, cfg.layout.n_beams()),
      visibility_(cfg.robust),
      stationary_(cfg.stationary, cfg.layout.n_beams()),
      tc_ns_(cfg.capacity.max_scans_per_vehicle),
      ranges_(cfg.layout.n_beams()),
      fg_(cfg.layout.n_beams()),
      slots_(static_cast<std::size_t>(cfg.capacity.max_pending_vehicles) + 1u),
      slot_busy_(static_cast<std::size_t>(cfg.capacity.max_pending_vehicles) + 1u),
      pending_(cfg.capacity.max_pending_vehicles),
      pass_(cfg.capacity.max_speed_samples),
      offsets_(cfg.capacity.max_scans_per_vehicle),
      row_speed_(cfg.capacity.max_scans_per_vehicle),
      index_scratch_(cfg.capacity.max_points_per_vehicle),
      value_scratch_(cfg.capacity.max_points_per_vehicle),
      row_x_(cfg.capacity.max_scans_per_vehicle),
      row_top_(cfg.capacity.max_scans_per_vehicle),
      row_width_(cfg.capacity.max_scans_per_vehicle),
      row_mid_(cfg.capacity.max_scans_per_vehicle),
      row_ranges_(cfg.layout.n_beams()),
      beam_first_(cfg.layout.n_beams()),
      beam_last_(cfg.layout.n_beams()),
      beam_count_(cfg.layout.n_beams()),
      axle_detector_(std::size_t{cfg.capacity.max_scans_per_vehicle} * (100u / cfg.layout.resolution_cdeg)),
      weather_repair_(cfg.layout.n_beams()),
      reversal_rows_(2 * cfg.layout.n_beams()) {
  AVC_ASSERT(cfg.validate() == nullptr);
  const ScannerTransform tf = make_scanner_transform(cfg.mount);
  origin_ = {static_cast<float>(tf.origin.x), static_cast<float>(tf.origin.y), static_cast<float>(tf.origin.z)};
  const std::size_t turns = 100u / cfg.layout.resolution_cdeg;
  const double rot_s = cfg.registration.rotation_period_s;
  for (std::size_t b = 0; b < n_beams_; ++b) {
    const double th = cfg.layout.beam_deg(b);
    const LaneVec3 d = beam_direction_lane(tf, th);
    (void)dir_.push_back({static_cast<float>(d.x), static_cast<float>(d.y), static_cast<float>(d.z)});
    // Beam timing (interlaced turns, mirror sweep), relative to the scan's first beam.
    const double dt = static_cast<double>(b % turns) * rot_s + (th - cfg.layout.start_deg()) / 360.0 * rot_s;
    (void)beam_dt_s_.push_back(static_cast<float>(dt));
  }
  (void)ranges_.resize(n_beams_);
  (void)fg_.resize(n_beams_);
  (void)slots_.resize(slots_.capacity());
  (void)slot_busy_.resize(slot_busy_.capacity());
  (void)pending_.resize(pending_.capacity());
  const std::size_t rows = cfg.capacity.max_scans_per_vehicle;
  for (Slot& s : slots_) {
    s.raw.reserve_exact(rows * n_beams_);
    s.units.reserve_exact(rows);
    s.t_ns.reserve_exact(rows);
    s.background_m.reserve_exact(n_beams_);
    s.skip_ns.reserve_exact(rows);
  }
  for (auto& b : slot_busy_) b = 0;
  (void)offsets_.resize(rows);
  (void)tc_ns_.resize(rows);
  (void)row_speed_.resize(rows);
  (void)index_scratch_.resize(index_scratch_.capacity());
  (void)value_scratch_.resize(value_scratch_.capacity());
  (void)row_x_.resize(rows);
  (void)row_top_.resize(rows);
  (void)row_width_.resize(rows);
  (void)row_mid_.resize(rows);
  (void)row_ranges_.resize(n_beams_);
  (void)beam_first_.resize(n_beams_);
  (void)beam_last_.resize(n_beams_);
  (void)beam_count_.resize(n_beams_);
  (void)reversal_rows_.resize(2 * n_beams_);
}

// ---------------------------------------------------------------------------------------------
// Per scan.

Status VehicleFrontEnd::push_scan(const lms200::Scan& scan, std::int64_t t_ns, std::int64_t rx_ns) {
  ++stats_.scans;
  if (scan.partial) {
    ++stats_.scans_rejected;
    return Status::Unsupported;
  }
  if (scan.n_values != n_beams_) {
    ++stats_.scans_rejected;
    return Status::Mismatch;
  }
  if (have_t_ && t_ns < last_t_ns_) {
    ++stats_.time_regressions;
    t_ns = last_t_ns_;
  }
  last_t_ns_ = t_ns;
  have_t_ = true;

  for (std::size_t b = 0; b < n_beams_; ++b) {
    BeamValidity why = BeamValidity::Valid;
    ranges_[b] = decode_range_m(scan.raw[b], scan.units, cfg_.range, &why);
    switch (why) {
      case BeamValidity::Valid: break;
      case BeamValidity::Special: ++stats_.beams_special; break;
      case BeamValidity::TooNear: ++stats_.beams_too_near; break;
      case BeamValidity::TooFar: ++stats_.beams_too_far; break;
    }
  }

  if (state_ == SegmenterState::Learning) {
    ++stats_.scans_learning;
    if (background_.learn(ranges_.span())) state_ = SegmenterState::Idle;
    return Status::Ok;
  }

  // Foreground and clear-road verdicts for this scan.
  const float thr = cfg_.background.foreground_threshold_m;
  const float y_lo = cfg_.lane.near_edge_m - cfg_.lane.margin_m;
  const float y_hi = cfg_.lane.near_edge_m + cfg_.lane.width_m + cfg_.lane.margin_m;
  const float road_y_lo = cfg_.lane.near_edge_m;
  const float road_y_hi = cfg_.lane.near_edge_m + cfg_.lane.width_m;
  const float road_band = cfg_.road.search_band_m;
  scan_fg_ = 0;
  scan_max_z_ = 0.f;
  scan_sum_y_ = 0.0;
  scan_max_y_ = -std::numeric_limits<float>::infinity();
  scan_far_edge_.reset();
  std::uint32_t n_lane_road = 0, n_road_seen = 0;
  for (std::size_t b = 0; b < n_beams_; ++b) {
    const float r = ranges_[b];
    const float bg = background_.range_m(b);
    const PointXYZ& d = dir_[b];
    std::uint8_t fg = 0;
    if (std::isfinite(r) && r < bg - thr) {
      const float y = origin_.y + r * d.y;
      const float z = origin_.z + r * d.z;
      if (y >= y_lo && y <= y_hi && z >= cfg_.segmenter.min_point_height_m && z <= cfg_.lane.max_height_m) {
        fg = 1;
        ++scan_fg_;
        scan_max_z_ = std::max(scan_max_z_, z);
        scan_sum_y_ += y;
        scan_max_y_ = std::max(scan_max_y_, y);
        scan_far_edge_.add(b, y, z);
      }
    }
    fg_[b] = fg;
    if (std::isfinite(bg)) {
      const float by = origin_.y + bg * d.y;
      const float bz = origin_.z + bg * d.z;
      if (by >= road_y_lo && by <= road_y_hi && std::fabs(bz) < road_band) {
        ++n_lane_road;
        if (std::isfinite(r) && r >= bg - thr) ++n_road_seen;
      }
    }
  }
  std::uint32_t cleared = 0;
  if (cfg_.robust.drop_isolated && scan_fg_ > 0) {  // rain and snow (scan_robustness.hpp)
    cleared = drop_isolated_foreground(cfg_.robust, ranges_.span(), fg_.span());
    if (cleared > 0) {
      stats_.beams_isolated += cleared;
      const ForegroundSummary s = summarize_foreground(ranges_.span(), fg_.span(), dir_.span(), origin_);
      scan_fg_ = s.n;
      scan_max_z_ = s.max_z_m;
      scan_sum_y_ = s.sum_y_m;
      scan_max_y_ = s.max_y_m;
    }
  }
  const bool occupied = scan_fg_ >= cfg_.segmenter.min_foreground_beams;
  if (!occupied && state_ == SegmenterState::Idle) visibility_.update(n_road_seen, n_lane_road, cleared);
  const bool clear = !occupied && n_lane_road > 0 &&
                     static_cast<float>(n_road_seen) >=
                         visibility_.clear_fraction(cfg_.segmenter.clear_fraction) * static_cast<float>(n_lane_road);
  if (occupied) ++stats_.occupied_scans;
  scan_raw_ = scan.raw.data();
  scan_rx_ns_ = rx_ns;
  scan_units_ = scan.units;
  bool hold_absorb = false;
  skip_row_ = false;
  if (state_ == SegmenterState::Active) {  // a vehicle standing in the plane (stationary.hpp)
    stationary_.update(ranges_.span(), t_ns);
    skip_row_ = stationary_.skip();
    hold_absorb = stationary_.hold_absorb();
  }
  step(occupied, clear, t_ns);
  scan_raw_ = nullptr;
  background_.update(ranges_.span(), fg_.span(), state_ != SegmenterState::Idle, hold_absorb);
  stats_.background_adopted = background_.adopted();
  stats_.background_absorbed = background_.absorbed();
  return Status::Ok;
}

void VehicleFrontEnd::step(bool occupied, bool clear, std::int64_t t_ns) {
  const SegmenterConfig& sc = cfg_.segmenter;
  switch (state_) {
    case SegmenterState::Learning: return;
    case SegmenterState::Idle:
      if (!occupied) {
        ++gap_scans_;
        return;
      }
      open_vehicle(t_ns);
      append_row(true, t_ns);
      run_ = 1;
      state_ = SegmenterState::Candidate;
      if (run_ >= sc.start_scans) start_vehicle();
      return;
    case SegmenterState::Candidate:
      if (!occupied) {
        if (active_ >= 0) slot_busy_[static_cast<std::size_t>(active_)] = 0;
        active_ = -1;
        ++stats_.candidates_discarded;
        state_ = SegmenterState::Idle;
        return;
      }
      append_row(true, t_ns);
      if (++run_ >= sc.start_scans) start_vehicle();
      return;
    case SegmenterState::Active:
      append_row(occupied, t_ns);
      if (occupied) {
        empty_run_ = 0;
        clear_run_ = 0;
        return;
      }
      ++empty_run_;
      clear_run_ = clear ? clear_run_ + 1 : 0;
      if (clear_run_ >= sc.split_clear_scans) {
        close_vehicle(true);
      } else if (empty_run_ >= sc.end_scans) {
        close_vehicle(false);
      }
      return;
  }
}

void VehicleFrontEnd::start_vehicle() {
  state_ = SegmenterState::Active;
  ++stats_.vehicles_started;
  // Tailgating: without the clear-scan rule this vehicle would have merged with the last one.
  if (last_end_clear_ && gap_scans_ < cfg_.segmenter.end_scans) ++stats_.vehicles_split;
  last_end_clear_ = false;
}

void VehicleFrontEnd::open_vehicle(std::int64_t t_ns) {
  empty_run_ = 0;
  clear_run_ = 0;
  active_ = -1;
  for (std::size_t i = 0; i < slots_.size(); ++i) {
    if (!slot_busy_[i]) {
      active_ = static_cast<int>(i);
      break;
    }
  }
  if (active_ < 0) return;  // counted when the vehicle ends
  slot_busy_[static_cast<std::size_t>(active_)] = 1;
  Slot& s = slots_[static_cast<std::size_t>(active_)];
  s.t_ns.clear();
  s.skip_ns.clear();
  s.skipped_ns = 0;
  s.last_t_ns = t_ns;
  stationary_.start(ranges_.span(), t_ns);
  s.compressing = false;
  s.raw.clear();
  s.units.clear();
  s.last_occupied_row = 0;
  s.occupied_rows = 0;
  s.scans_truncated = 0;
  s.rows_seen = 0;
  s.rows_seen_at_last_occupied = 0;
  s.t_start_ns = t_ns;
  s.t_end_ns = t_ns;
  (void)s.background_m.resize(n_beams_);  // this vehicle's static scene (static_scene.hpp)
  for (std::size_t b = 0; b < n_beams_; ++b) s.background_m[b] = background_.range_m(b);
  s.fg_points = 0;
  s.max_height_m = 0.f;
  s.sum_y = 0.0;
  s.sum_max_y = 0.0;
  s.far_side.reset(cfg_.lane.near_edge_m - cfg_.lane.margin_m,
                   cfg_.lane.near_edge_m + cfg_.lane.width_m + cfg_.lane.margin_m);
  s.weather = cfg_.robust.drop_isolated && visibility_.weather();
}

void VehicleFrontEnd::count_occupied(Slot& s, std::int64_t t_ns) const {
  ++s.occupied_rows;
  s.t_end_ns = t_ns;
  s.fg_points += scan_fg_;
  s.max_height_m = std::max(s.max_height_m, scan_max_z_);
  s.sum_y += scan_sum_y_;
  if (scan_fg_ > 0) s.sum_max_y += scan_max_y_;
  if (scan_fg_ > 0) s.far_side.add(scan_far_edge_.max_y_m());
}

void VehicleFrontEnd::skip_stationary_row(Slot& s, std::int64_t t_ns, std::int64_t dt_ns) {
  ++stats_.scans_stationary;
  if (!s.compressing) {
    // The stop's first skipped scan: the rows stored since the reference scan stood still
    // too; their registration time stays at the reference's.
    const std::int64_t t_ref = stationary_.reference_t_ns();
    for (std::size_t r = 0; r < s.t_ns.size(); ++r) {
      if (s.t_ns[r] > t_ref) s.skip_ns[r] = s.skipped_ns + (s.t_ns[r] - t_ref);
    }
    s.skipped_ns += t_ns - t_ref - dt_ns;
    s.compressing = true;
  }
  s.skipped_ns += dt_ns;
  count_occupied(s, t_ns);
}

void VehicleFrontEnd::append_row(bool occupied, std::int64_t t_ns) {
  if (active_ < 0) return;
  Slot& s = slots_[static_cast<std::size_t>(active_)];
  const std::int64_t dt_ns = t_ns - s.last_t_ns;
  s.last_t_ns = t_ns;
  if (skip_row_ && occupied) {  // a long stop: the scan repeats the stored ones (stationary.hpp)
    skip_stationary_row(s, t_ns, dt_ns);
    return;
  }
  s.compressing = false;
  ++s.rows_seen;
  if (occupied) {
    count_occupied(s, t_ns);
    s.rows_seen_at_last_occupied = s.rows_seen;
  }
  if (s.t_ns.full()) return;  // truncated: counted at close, up to the last occupied scan
  const std::size_t row = s.t_ns.size();
  (void)s.t_ns.push_back(t_ns);
  (void)s.skip_ns.push_back(s.skipped_ns);
  (void)s.units.push_back(scan_units_);
  (void)s.raw.resize((row + 1) * n_beams_);
  std::copy(scan_raw_, scan_raw_ + n_beams_, s.raw.data() + row * n_beams_);
  if (occupied) s.last_occupied_row = static_cast<std::uint32_t>(row);
}

void VehicleFrontEnd::close_vehicle(bool by_clear) {
  state_ = SegmenterState::Idle;
  last_end_clear_ = by_clear;
  gap_scans_ = empty_run_;
  if (active_ < 0) {
    ++stats_.vehicles_dropped_busy;
    note_rejected({RejectedPass::Why::NoBuffer, 0, 0, 0, 0, 0.f});
    return;
  }
  const auto idx = static_cast<std::size_t>(active_);
  active_ = -1;
  Slot& s = slots_[idx];
  const SegmenterConfig& sc = cfg_.segmenter;
  if (s.occupied_rows < sc.min_scans || s.fg_points < sc.min_points || s.max_height_m < sc.min_height_m) {
    ++stats_.vehicles_rejected_small;
    note_rejected(
        {RejectedPass::Why::TooSmall, s.t_start_ns, s.t_end_ns, s.occupied_rows, s.fg_points, s.max_height_m});
    slot_busy_[idx] = 0;
    return;
  }
  // Trim the unoccupied tail (the scans that ended the vehicle).
  const std::size_t keep = std::min<std::size_t>(s.t_ns.size(), s.last_occupied_row + 1u);
  (void)s.t_ns.resize(keep);
  (void)s.skip_ns.resize(keep);
  (void)s.units.resize(keep);
  (void)s.raw.resize(keep * n_beams_);
  s.scans_truncated =
      s.rows_seen_at_last_occupied > keep ? static_cast<std::uint32_t>(s.rows_seen_at_last_occupied - keep) : 0u;
  if (s.scans_truncated > 0) {
    ++stats_.vehicles_truncated;
    stats_.scans_truncated += s.scans_truncated;
  }
  if (n_pending_ == pending_.size()) {  // nobody popped the earlier ones: no room
    ++stats_.vehicles_dropped_busy;
    note_rejected(
        {RejectedPass::Why::NoBuffer, s.t_start_ns, s.t_end_ns, s.occupied_rows, s.fg_points, s.max_height_m});
    slot_busy_[idx] = 0;
    return;
  }
  s.seq = next_seq_++;
  s.closed_rx_ns = scan_rx_ns_;
  pending_[(pending_head_ + n_pending_) % pending_.size()] = static_cast<int>(idx);
  ++n_pending_;
  ++stats_.vehicles_queued;
}

void VehicleFrontEnd::flush(std::int64_t rx_ns) {
  scan_rx_ns_ = rx_ns;
  if (state_ == SegmenterState::Active) {
    close_vehicle(false);
  } else if (state_ == SegmenterState::Candidate) {
    if (active_ >= 0) slot_busy_[static_cast<std::size_t>(active_)] = 0;
    active_ = -1;
    ++stats_.candidates_discarded;
    state_ = SegmenterState::Idle;
  }
}

void VehicleFrontEnd::reset_background() {
  if (active_ >= 0) slot_busy_[static_cast<std::size_t>(active_)] = 0;
  active_ = -1;
  background_.reset();
  state_ = SegmenterState::Learning;
}

// ---------------------------------------------------------------------------------------------
// Per vehicle.

const speed::PassQuery* VehicleFrontEnd::peek_pending() const {
  if (n_pending_ == 0) return nullptr;
  const Slot& s = slots_[static_cast<std::size_t>(pending_[pending_head_])];
  speed::PassQuery& q = peek_query_;
  q.vehicle_seq = s.seq;
  q.t_start_ns = s.t_start_ns;
  q.t_end_ns = s.t_end_ns;
  q.lateral_m = s.fg_points ? static_cast<float>(s.sum_y / static_cast<double>(s.fg_points)) : 0.f;
  q.height_m = s.max_height_m;
  q.far_side_y_m = s.occupied_rows > 0 ? static_cast<float>(s.sum_max_y / static_cast<double>(s.occupied_rows))
                                       : std::numeric_limits<float>::quiet_NaN();
  // far_side.hpp: from the scans' supported far edges (else the mean of the scans' largest y)
  const float far = s.far_side.far_side_m(s.max_height_m);
  if (std::isfinite(far)) q.far_side_y_m = far;
  return &peek_query_;
}

void VehicleFrontEnd::release_front() {
  slot_busy_[static_cast<std::size_t>(pending_[pending_head_])] = 0;
  pending_head_ = (pending_head_ + 1) % pending_.size();
  --n_pending_;
}

bool VehicleFrontEnd::usable_speed(const speed::PassSpeed& sp, const Slot& slot, double* mean_mps) const {
  double m = sp.mean_speed_mps;
  if (!std::isfinite(m) && !sp.samples.empty()) {
    m = speed::mean_speed_mps(sp.samples.span(), slot.t_ns[0], slot.t_ns[slot.t_ns.size() - 1]);
  }
  // A long stop's skipped time: the vehicle covered its length in the time it moved.
  const std::size_t last = slot.t_ns.size() - 1;
  const std::int64_t skipped = slot.skip_ns[last] - slot.skip_ns[0];
  if (skipped > 0) {
    const double real = static_cast<double>(slot.t_ns[last] - slot.t_ns[0]);
    m *= real / std::max(1.0, real - static_cast<double>(skipped));
  }
  *mean_mps = m;
  return std::isfinite(m) && m >= cfg_.registration.min_speed_mps && m <= cfg_.registration.max_speed_mps;
}

std::int64_t VehicleFrontEnd::closed_rx_ns() const {
  return n_pending_ == 0 ? 0 : slots_[static_cast<std::size_t>(pending_[pending_head_])].closed_rx_ns;
}

Status VehicleFrontEnd::pop_vehicle(speed::SpeedSource& source, Vehicle* out) {
  while (n_pending_ > 0) {
    const bool answered = source.pass_speed(*peek_pending(), &pass_) == Status::Ok;
    if (pop_vehicle(answered ? &pass_ : nullptr, out) == Status::Ok) return Status::Ok;
  }
  return Status::NotFound;
}

Status VehicleFrontEnd::pop_vehicle(const speed::PassSpeed* answer, Vehicle* out) {
  if (n_pending_ == 0) return Status::NotFound;
  const Slot& slot = slots_[static_cast<std::size_t>(pending_[pending_head_])];
  double mean = 0.0;
  bool fallback = false;
  const speed::PassSpeed* sp = answer;
  // The configured fallback speed, in pass_ (the caller's answer, possibly pass_ itself, is
  // not needed any more once it is replaced).
  const auto use_fallback_speed = [&] {
    pass_.clear();
    pass_.kind = speed::SpeedSourceKind::Configured;
    pass_.mean_speed_mps = cfg_.registration.fallback_speed_mps;
    mean = cfg_.registration.fallback_speed_mps;
    sp = &pass_;
    fallback = true;
    ++stats_.speed_fallbacks;
  };
  if (sp == nullptr || !usable_speed(*sp, slot, &mean)) {
    if (cfg_.registration.fallback_speed_mps <= 0.f) {
      ++stats_.vehicles_no_speed;
      release_front();
      return Status::InvalidArgument;
    }
    use_fallback_speed();
  }
  Status bs = build(slot, *sp, mean, fallback, out);
  if (bs == Status::Mismatch && !fallback && cfg_.measure.respeed_min_width_m > 0.f &&
      cfg_.registration.fallback_speed_mps > 0.f && out->measurements.width_m >= cfg_.measure.respeed_min_width_m) {
    // Too short for its width: the speed was wrong, not the object (see respeed_min_width_m).
    --stats_.vehicles_rejected_short;
    ++stats_.vehicles_respeeded;
    use_fallback_speed();
    bs = build(slot, pass_, mean, fallback, out);
  }
  release_front();
  return bs;
}

Status VehicleFrontEnd::build(const Slot& slot, const speed::PassSpeed& sp, double mean_mps, bool fallback,
                              Vehicle* out) {
  AVC_ASSERT(out->points.capacity() >= cfg_.capacity.max_points_per_vehicle &&
             out->scan_t_ns.capacity() >= cfg_.capacity.max_scans_per_vehicle);
  const std::size_t rows = slot.t_ns.size();
  out->seq = slot.seq;
  out->t_start_ns = slot.t_start_ns;
  out->t_end_ns = slot.t_end_ns;
  out->n_scans = static_cast<std::uint16_t>(rows);
  out->n_beams = static_cast<std::uint16_t>(n_beams_);
  out->speed_kind = sp.kind;
  out->speed_quality = sp.quality;
  out->diagnostics = VehicleDiagnostics{};
  out->diagnostics.truncated = slot.scans_truncated > 0;
  out->diagnostics.scans_truncated = slot.scans_truncated;
  out->diagnostics.speed_samples_dropped = static_cast<std::uint32_t>(sp.samples.dropped());
  out->diagnostics.speed_fallback = fallback;

  // Registration: offsets_[i] = distance travelled since the first scan.
  const std::span<const std::int64_t> t = slot.t_ns.span();
  out->registration = cfg_.registration.mode;
  if (cfg_.registration.mode == RegistrationMode::IntegrateSamples && !sp.samples.empty()) {
    speed::integrate_offsets(sp.samples.span(), t, offsets_.span());
    speed::speeds_at(sp.samples.span(), t, row_speed_.span());
  } else {
    for (std::size_t i = 0; i < rows; ++i) row_speed_[i] = static_cast<float>(mean_mps);
    if (cfg_.registration.mode == RegistrationMode::IntegrateSamples) {
      out->diagnostics.registration_fallback = true;
      out->registration = RegistrationMode::AccumulatedMean;
      ++stats_.registration_fallbacks;
    }
    if (slot.skip_ns[rows - 1] > slot.skip_ns[0]) {  // moving time only (stationary.hpp)
      for (std::size_t i = 0; i < rows; ++i) tc_ns_[i] = t[i] - slot.skip_ns[i];
      speed::constant_offsets(mean_mps, std::span<const std::int64_t>(tc_ns_.data(), rows), offsets_.span());
    } else {
      speed::constant_offsets(mean_mps, t, offsets_.span());
    }
  }
  out->scan_t_ns.clear();
  out->scan_x_m.clear();
  for (std::size_t i = 0; i < rows; ++i) {
    (void)out->scan_t_ns.push_back(t[i]);
    (void)out->scan_x_m.push_back(-offsets_[i]);
  }

  // Cloud: valid points inside the lane crop, vehicle frame, row-major.
  const float y_lo = cfg_.lane.near_edge_m - cfg_.lane.margin_m;
  const float y_hi = cfg_.lane.near_edge_m + cfg_.lane.width_m + cfg_.lane.margin_m;
  out->points.clear();
  out->grid.clear();
  std::uint32_t cropped = 0, dropped = 0, isolated = 0;
  const auto decode_row = [&](std::size_t s, std::span<float> r_m) {
    const std::uint16_t* row = slot.raw.data() + s * n_beams_;
    for (std::size_t b = 0; b < n_beams_; ++b) r_m[b] = decode_range_m(row[b], slot.units[s], cfg_.range);
  };
  const bool repair = slot.weather && cfg_.repair.enabled;  // rain, snow (weather_repair.hpp)
  if (repair) weather_repair_.start(rows);
  for (std::size_t s = 0; s < rows; ++s) {
    const float dx = -offsets_[s];
    const float v_row = row_speed_[s];
    if (repair) {
      const std::span<const float> fixed = weather_repair_.row(cfg_.repair, s, decode_row);
      std::copy(fixed.begin(), fixed.end(), row_ranges_.begin());
    } else {
      decode_row(s, row_ranges_.span());
    }
    for (std::size_t b = 0; b < n_beams_; ++b) {
      const float r = row_ranges_[b];
      if (!std::isfinite(r)) continue;
      if (slot.weather &&
          isolated_return(cfg_.robust, row_ranges_.span(), b, cloud_min_neighbours_at(cfg_.robust, r))) {  // rain, snow
        ++isolated;
        continue;
      }
      const PointXYZ& d = dir_[b];
      const PointXYZ p{origin_.x + r * d.x + dx - v_row * beam_dt_s_[b], origin_.y + r * d.y, origin_.z + r * d.z};
      if (p.y < y_lo || p.y > y_hi || p.z > cfg_.lane.max_height_m) {
        ++cropped;
        continue;
      }
      if (out->points.full()) {
        ++dropped;
        continue;
      }
      (void)out->points.push_back(p);
      (void)out->grid.push_back({static_cast<std::uint16_t>(s), static_cast<std::uint16_t>(b)});
    }
  }
  std::size_t flip = 0;  // a vehicle that backed out (reversal.hpp): two rows at a time
  out->reversal = detect_reversal(
      cfg_.reversal, rows, slot.background_m.span(), cfg_.background.foreground_threshold_m, [&](std::size_t s) {
        const std::span<float> buf(reversal_rows_.data() + (flip++ % 2) * n_beams_, n_beams_);
        decode_row(s, buf);
        return std::span<const float>(buf);
      });
  if (out->reversal.reversed) ++stats_.vehicles_reversed;
  out->diagnostics.points_cropped = cropped;
  out->diagnostics.points_isolated = isolated;
  out->diagnostics.weather_filter = slot.weather;
  if (repair)
    out->diagnostics.points_repaired =
        weather_repair_.counts().particles + weather_repair_.counts().dropouts + weather_repair_.counts().transient;
  out->diagnostics.points_dropped = dropped;
  stats_.points_dropped += dropped;

  // Road removal: RANSAC plane, then drop everything on or below it.
  out->road = fit_road_plane(cfg_.road, out->points.span(), index_scratch_.span());
  if (out->road.fallback) ++stats_.road_fallbacks;
  // Axles: from the low near-side returns, which road removal (and the descriptors) drop.
  axle_detector_.detect(cfg_.axles, out->points.span(), out->grid.span(), 100u / cfg_.layout.resolution_cdeg, out->road,
                        origin_, &out->axles);
  const float thr = cfg_.road.distance_threshold_m;
  std::size_t k = 0;
  for (std::size_t i = 0; i < out->points.size(); ++i) {
    if (out->road.height(out->points[i]) <= thr) continue;
    out->points[k] = out->points[i];
    out->grid[k] = out->grid[i];
    ++k;
  }
  out->diagnostics.points_road = static_cast<std::uint32_t>(out->points.size() - k);
  (void)out->points.resize(k);
  (void)out->grid.resize(k);
  if (cfg_.road.remove_static) {
    const StaticSceneView view{origin_, dir_.span(), slot.background_m.span(), cfg_.background.foreground_threshold_m,
                               thr};
    out->diagnostics.points_static = remove_static_points(view, out->road, &out->points, &out->grid);
    stats_.points_static += out->diagnostics.points_static;
  }

  // A pedestrian beside the vehicle (companion_filter.hpp).
  out->diagnostics.points_companion = static_cast<std::uint32_t>(
      drop_companions(cfg_.companion, y_lo, y_hi, cfg_.lane.near_edge_m, cfg_.lane.near_edge_m + cfg_.lane.width_m,
                      static_cast<std::uint32_t>(rows), &out->points, &out->grid));
  if (out->diagnostics.points_companion > 0) ++stats_.vehicles_with_companion;

  // A towed trailer: measured and classified is the towing vehicle (the trailer is reported).
  apply_trailer(
      find_trailer(cfg_.trailer, out->points.span(), out->grid.span(), out->road, 100u / cfg_.layout.resolution_cdeg),
      out);

  const SamplingModel sampling{100 / cfg_.layout.resolution_cdeg, cfg_.registration.rotation_period_s};
  measure(cfg_.measure, static_cast<float>(mean_mps), sampling,
          MeasureScratch{value_scratch_.span(), row_x_.span(), row_top_.span(), row_width_.span(), row_mid_.span(),
                         beam_first_.span(), beam_last_.span(), beam_count_.span()},
          out);
  if (cfg_.measure.min_length_m > 0.f && out->measurements.length_m < cfg_.measure.min_length_m) {
    ++stats_.vehicles_rejected_short;
    return Status::Mismatch;
  }
  ++stats_.vehicles_out;
  return Status::Ok;
}

}  // namespace avc::cloud
