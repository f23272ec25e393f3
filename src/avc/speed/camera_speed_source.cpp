#include "avc/speed/camera_speed_source.hpp"

#include "avc/speed/accumulated_mean.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace avc::speed {
namespace {
constexpr double kNsPerS = 1e9;
}

void CameraSpeedSource::TimeAverage::add(std::int64_t t_ns, float v, std::int64_t t0_ns, std::int64_t t1_ns) {
  // ∫ of the line from (last_t, last_v) to (t, v), clipped to [t0, t1]
  if (has_last && t_ns > last_t_ns) {
    const std::int64_t a = std::max(last_t_ns, t0_ns), b = std::min(t_ns, t1_ns);
    if (b > a) {
      const double span = static_cast<double>(t_ns - last_t_ns);
      const double va = last_v + (v - last_v) * static_cast<double>(a - last_t_ns) / span;
      const double vb = last_v + (v - last_v) * static_cast<double>(b - last_t_ns) / span;
      integral += 0.5 * (va + vb) * static_cast<double>(b - a);
      covered_ns += b - a;
    }
  }
  if (!has_last) {
    first_t_ns = t_ns;
    first_v = v;
  }
  has_last = true;
  last_t_ns = t_ns;
  last_v = v;
}

double CameraSpeedSource::TimeAverage::mean(std::int64_t t0_ns, std::int64_t t1_ns, std::int64_t hold_ns) const {
  const std::int64_t head = std::clamp<std::int64_t>(first_t_ns - t0_ns, 0, hold_ns);
  const std::int64_t tail = std::clamp<std::int64_t>(t1_ns - last_t_ns, 0, hold_ns);
  const double sum = integral + first_v * static_cast<double>(head) + last_v * static_cast<double>(tail);
  return sum / static_cast<double>(covered_ns + inferred_ns + head + tail);
}

CameraSpeedSource::CameraSpeedSource(const CameraSpeedConfig& cfg)
    : cfg_(cfg),
      ring_(std::make_unique<Entry[]>(cfg.max_tracks > 0 ? cfg.max_tracks : 1)),
      samples_(std::make_unique<Sample[]>(cfg.max_samples > 0 ? cfg.max_samples : 1)) {
  if (cfg_.max_tracks == 0) cfg_.max_tracks = 1;
  if (cfg_.max_samples == 0) cfg_.max_samples = 1;
}

CameraSpeedSource::~CameraSpeedSource() = default;

void CameraSpeedSource::add_sample(std::uint32_t track_id, const TrackSample& s) {
  if (!std::isfinite(s.measured_mps)) return;
  samples_[sample_head_] = Sample{track_id, s.t_ns, s.measured_mps};
  sample_head_ = (sample_head_ + 1) % cfg_.max_samples;
  if (sample_count_ < cfg_.max_samples) ++sample_count_;
  note_used_sample(track_id, s.t_ns, s.measured_mps);
}

void CameraSpeedSource::add_track(const SpeedTrack& t, std::span<const TrackSample> samples) {
  for (const TrackSample& s : samples) add_sample(t.id, s);
  Entry& e = ring_[head_];
  if (e.occupied && !e.used) ++stats_.tracks_overwritten;
  e.track = t;
  e.used = id_used(t.id);  // already answered a pass from its streamed measurements
  e.occupied = true;
  head_ = (head_ + 1) % cfg_.max_tracks;
  ++stats_.tracks;
}

const CameraSpeedSource::Entry* CameraSpeedSource::entry_of(std::uint32_t id) const {
  for (std::size_t i = 0; i < cfg_.max_tracks; ++i)
    if (ring_[i].occupied && ring_[i].track.id == id) return &ring_[i];
  return nullptr;
}

CameraSpeedSource::WindowBest CameraSpeedSource::best_in_window(const PassQuery& q) const {
  // Every track with measurements inside the pass window, finished or still active: the one
  // with the most forward measurements (ties: the larger blob of a finished track). The mean
  // takes all of its measurements in the window (a vehicle that stops in the scan plane has
  // speeds near 0 there). At most kCandidates distinct tracks are considered (a few vehicles
  // are in view at once).
  constexpr std::size_t kCandidates = 16;
  struct Cand {
    std::uint32_t id;
    std::uint32_t forward, all;
    AccumulatedMean m;
    TimeAverage ta;
  };
  std::array<Cand, kCandidates> c{};
  std::size_t nc = 0;
  const auto pad_ns = static_cast<std::int64_t>(cfg_.pass_window_pad_s * kNsPerS);
  const std::int64_t w0 = q.t_start_ns - pad_ns, w1 = q.t_end_ns + pad_ns;
  const std::size_t oldest = (sample_head_ + cfg_.max_samples - sample_count_) % cfg_.max_samples;
  for (std::size_t k = 0; k < sample_count_; ++k) {
    const Sample& s = samples_[(oldest + k) % cfg_.max_samples];  // oldest first: in time per track
    if (s.t_ns < w0 || s.t_ns > w1) continue;
    std::size_t j = 0;
    while (j < nc && c[j].id != s.track_id) ++j;
    if (j == nc) {
      if (nc == kCandidates || !free_at(s.track_id, s.t_ns)) continue;
      c[nc++] = Cand{s.track_id, 0, 0, {}, {}};
    }
    c[j].forward += s.speed_mps > cfg_.min_speed_mps;
    c[j].m.add(s.speed_mps);
    c[j].ta.add(s.t_ns, s.speed_mps, q.t_start_ns, q.t_end_ns);
  }
  WindowBest best;
  float best_area = -1.f;
  std::size_t jb = nc;
  std::array<std::uint32_t, kCandidates> ids{};
  std::size_t n_ids = 0;
  for (std::size_t j = 0; j < nc; ++j) {
    if (c[j].forward == 0) continue;
    ids[n_ids++] = c[j].id;
    const Entry* e = entry_of(c[j].id);
    const float area = e != nullptr ? e->track.max_blob_area_px : 0.f;
    // ties: the larger blob; then the older track (ids rise with the start: one that followed
    // the vehicle into the view, not one started on a fragment or on the road it uncovered)
    const bool tie = best.found && c[j].forward == best.forward;
    if (!best.found || c[j].forward > best.forward || (tie && area > best_area) ||
        (tie && area == best_area && c[j].id < best.track_id)) {
      best.found = true;
      best.track_id = c[j].id;
      best.forward = c[j].forward;
      best_area = area;
      jb = j;
    }
  }
  if (!best.found) return best;
  const Cand& b = c[jb];
  best.all = b.m.count();
  best.spread_mps = b.m.stddev();
  TimeAverage ta = b.ta;
  if (cfg_.time_weighted_pass_mean && ta.covered_ns > 0) chain_ends(q, std::span(ids.data(), n_ids), b.id, &ta);
  best.coverage =
      q.t_end_ns > q.t_start_ns
          ? std::min(1.0, static_cast<double>(ta.covered_ns) / static_cast<double>(q.t_end_ns - q.t_start_ns))
          : 0.0;
  best.slow_hold_s = slow_hold_s(ta, q.t_start_ns, q.t_end_ns);
  best.mean = (cfg_.time_weighted_pass_mean && ta.covered_ns > 0)
                  ? ta.mean(q.t_start_ns, q.t_end_ns, static_cast<std::int64_t>(cfg_.pass_hold_s * kNsPerS))
                  : b.m.mean();
  return best;
}

void CameraSpeedSource::note_camera_state(CameraState s, std::int64_t t_ns) {
  state_ = s;
  state_t_ns_ = t_ns;
}

bool CameraSpeedSource::ready(const PassQuery& q) const {
  if (state_ == CameraState::Missing || state_ == CameraState::Dark) return true;
  const auto wait_ns = static_cast<std::int64_t>(cfg_.clear_view_s * kNsPerS);
  if (camera_time_ns_ >= q.t_end_ns + wait_ns) return true;
  // Early: the pass window is complete and already holds enough measurements of one track.
  const auto pad_ns = static_cast<std::int64_t>(cfg_.pass_window_pad_s * kNsPerS);
  if (camera_time_ns_ < q.t_end_ns + pad_ns) return false;
  const WindowBest b = best_in_window(q);
  return b.found && b.forward >= cfg_.min_pass_samples;
}

Status CameraSpeedSource::answer(std::uint32_t track_id, float plane_y_m, const PassQuery& q, float speed,
                                 std::uint32_t n_pass, double overlap, const SpeedQuality& quality, PassSpeed* out) {
  float scale = 1.f;
  const float side_y = std::isfinite(q.far_side_y_m) ? q.far_side_y_m : q.lateral_m + cfg_.far_side_offset_m;
  if (!std::isfinite(plane_y_m)) plane_y_m = cfg_.plane_y_m;
  if (cfg_.rescale_with_laser && std::isfinite(cfg_.camera_y_m) && std::isfinite(side_y) && std::isfinite(plane_y_m)) {
    const float d_used = std::fabs(cfg_.camera_y_m - plane_y_m);
    const float d_new = std::fabs(cfg_.camera_y_m - side_y);
    if (d_used > 0.3f && d_new > 0.3f) scale = std::clamp(d_new / d_used, 0.5f, 2.0f);
  }
  decision_.kind = SpeedSourceKind::Camera;
  decision_.speed_mps = speed * scale;
  decision_.track_id = track_id;
  decision_.reason = "camera";
  decision_.overlap_s = overlap;
  decision_.pass_samples = n_pass;
  decision_.plane_scale = scale;
  out->kind = decision_.kind;
  out->mean_speed_mps = decision_.speed_mps;
  out->quality = quality;
  out->quality.spread_mps *= scale;  // in the same plane as the speed
  ++stats_.matched;
  return Status::Ok;
}

Status CameraSpeedSource::pass_speed(const PassQuery& q, PassSpeed* out) {
  out->clear();
  decision_ = {};
  const double q0 = static_cast<double>(q.t_start_ns) / kNsPerS;
  const double q1 = static_cast<double>(q.t_end_ns) / kNsPerS;

  // 1. The track (finished or still active) with the most forward measurements inside the
  //    pass window: its accumulated mean over the window.
  {
    const WindowBest b = best_in_window(q);
    if (b.found && b.all >= cfg_.min_pass_samples && b.mean > cfg_.min_speed_mps) {
      const Entry* e = entry_of(b.track_id);
      const float plane = e != nullptr ? e->track.plane_y_m : std::numeric_limits<float>::quiet_NaN();
      mark_used(b.track_id, q.t_end_ns);
      SpeedQuality sq;
      sq.samples = b.all;
      sq.spread_mps = static_cast<float>(b.spread_mps);
      sq.coverage = static_cast<float>(b.coverage);
      sq.doubtful = doubtful(b, q);
      return answer(b.track_id, plane, q, static_cast<float>(b.mean), b.all, 0.0, sq, out);
    }
  }

  // 2. By the view's time relationship: the usable track whose predicted laser interval overlaps
  //    the pass most (unusable ones only name the reason for the fallback).
  std::size_t best = cfg_.max_tracks, best_any = cfg_.max_tracks;
  double best_overlap = -cfg_.match_slack_s, best_any_overlap = -cfg_.match_slack_s;
  for (std::size_t i = 0; i < cfg_.max_tracks; ++i) {
    const Entry& e = ring_[i];
    if (!e.occupied || e.used) continue;
    const SpeedTrack& t = e.track;
    const bool usable = t.valid && std::isfinite(t.mean_speed_mps) && t.mean_speed_mps > cfg_.min_speed_mps;
    const double ts = static_cast<double>(t.t_start_ns) / kNsPerS;
    const double te = static_cast<double>(t.t_end_ns) / kNsPerS;
    double p0 = ts, p1 = te;
    const double v = usable ? t.mean_speed_mps : cfg_.configured_speed_mps;
    if (std::isfinite(t.view_x_min_m) && std::isfinite(t.view_x_max_m) && v > 0.0) {
      p0 = ts - t.view_x_min_m / v;
      p1 = te - t.view_x_max_m / v;
      if (p1 < p0) {  // a vehicle shorter than the view: use the middle of the span
        const double mid = 0.5 * (p0 + p1);
        p0 = p1 = mid;
      }
    }
    // overlap (> 0) or minus the gap (< 0) between [p0, p1] and [q0, q1]
    const double overlap = std::min(p1, q1) - std::max(p0, q0);
    if (usable && overlap > best_overlap) {
      best_overlap = overlap;
      best = i;
    }
    if (overlap > best_any_overlap) {
      best_any_overlap = overlap;
      best_any = i;
    }
  }
  if (best < cfg_.max_tracks) {
    const SpeedTrack& t = ring_[best].track;
    mark_used(t.id, q.t_end_ns);
    SpeedQuality sq;  // the whole track's measurements: coverage of this pass unknown
    sq.samples = t.measurements;
    sq.spread_mps = t.measured_sigma_mps;
    sq.doubtful = true;  // the pass itself was not measured
    return answer(t.id, t.plane_y_m, q, t.mean_speed_mps, 0, best_overlap, sq, out);
  }

  const char* why = nullptr;
  if (best_any < cfg_.max_tracks) {
    Entry& e = ring_[best_any];
    mark_used(e.track.id, q.t_end_ns);
    why = e.track.issue == TrackIssue::Dark ? "track lost (dark)" : "track lost";
    decision_.track_id = e.track.id;
  } else if (state_ == CameraState::Missing) {
    why = "camera missing";
  } else if (state_ == CameraState::Dark) {
    why = "camera dark";
  } else {
    why = "no camera track";
  }

  // 3. Fallbacks.
  if (cfg_.fallback_last_good) {
    const SpeedTrack* last = nullptr;
    const auto max_age_ns = static_cast<std::int64_t>(cfg_.last_good_max_age_s * kNsPerS);
    for (std::size_t i = 0; i < cfg_.max_tracks; ++i) {
      const Entry& e = ring_[i];
      if (!e.occupied || !e.track.valid || !(e.track.mean_speed_mps > cfg_.min_speed_mps)) continue;
      if (e.track.t_end_ns > q.t_end_ns) continue;  // only estimates from before this pass ended
      if (q.t_start_ns - e.track.t_end_ns > max_age_ns) continue;
      if (!last || e.track.t_end_ns > last->t_end_ns) last = &e.track;
    }
    if (last) {
      decision_.kind = SpeedSourceKind::LastGood;
      decision_.speed_mps = last->mean_speed_mps;
      decision_.reason = why;
      out->kind = decision_.kind;
      out->mean_speed_mps = decision_.speed_mps;
      out->quality.doubtful = true;
      ++stats_.fallback_last_good;
      return Status::Ok;
    }
  }
  if (cfg_.fallback_configured) {
    decision_.kind = SpeedSourceKind::Configured;
    decision_.speed_mps = cfg_.configured_speed_mps;
    decision_.reason = why;
    out->kind = decision_.kind;
    out->mean_speed_mps = decision_.speed_mps;
    out->quality.doubtful = true;
    ++stats_.fallback_configured;
    return Status::Ok;
  }
  decision_.reason = why;
  ++stats_.not_found;
  return Status::NotFound;
}

void pass_speed_from_profile(const SpeedTrack& t, const TrackSample* samples, std::size_t n, bool use_kalman,
                             PassSpeed* out) {
  out->clear();
  out->kind = SpeedSourceKind::Camera;
  if (!use_kalman) {
    out->mean_speed_mps = t.mean_speed_mps;  // the seed's choice: one speed for the pass
    return;
  }
  // NaN mean: the front end integrates the per-frame filtered speeds instead.
  out->mean_speed_mps = std::numeric_limits<float>::quiet_NaN();
  for (std::size_t i = 0; i < n; ++i) {
    if (!std::isfinite(samples[i].kalman_mps)) continue;
    SpeedSample o;
    o.t_ns = samples[i].t_ns;
    o.speed_mps = samples[i].kalman_mps;
    (void)out->samples.push_back(o);
  }
}

}  // namespace avc::speed
