// CameraSpeedSource: a pass covered by several camera tracks one after the other (issue 15,
// docs/camera.md "Speed tail"). A vehicle longer than the view (a bus, an 11 m truck) that
// stops and drives off in it often breaks into tracks: its first track ends or loses its
// features while the vehicle is still in the scan plane and another track, started on the
// moving part, follows it from there. The best track alone covered only part of such a pass and
// its last measurement was held over the rest for pass_hold_s (a white bus that drove off at
// 5 m/s after its first track ended at 2.5 m/s: -23 %). Here the uncovered ends of the best
// track are filled by the tracks that continue it: a track with measurements beyond the covered
// part whose measurement nearest the joint agrees with the chain's speed there (within
// chain_max_jump_mps or chain_max_jump_ratio of it, plus chain_max_accel_mps2 times the time
// between the two measurements), preferring the one with the most forward
// measurements on the uncovered side (a ghost that stays at 0 m/s while the vehicle drives off
// has none). No allocation: scans of the sample ring only.
#include <algorithm>
#include <cmath>

#include "avc/speed/camera_speed_source.hpp"

namespace avc::speed {

bool CameraSpeedSource::value_near(std::uint32_t id, std::int64_t t_ns, std::int64_t max_dt_ns, float* v,
                                   std::int64_t* dt_ns) const {
  const std::size_t oldest = (sample_head_ + cfg_.max_samples - sample_count_) % cfg_.max_samples;
  std::int64_t best_dt = max_dt_ns + 1;
  for (std::size_t k = 0; k < sample_count_; ++k) {
    const Sample& s = samples_[(oldest + k) % cfg_.max_samples];
    if (s.track_id != id) continue;
    const std::int64_t dt = s.t_ns > t_ns ? s.t_ns - t_ns : t_ns - s.t_ns;
    if (dt < best_dt) {
      best_dt = dt;
      *v = s.speed_mps;
    }
  }
  *dt_ns = best_dt;
  return best_dt <= max_dt_ns;
}

float CameraSpeedSource::chain_tolerance(float joint_v, std::int64_t dt_ns) const {
  // the speed may have changed over the time between the two measurements
  return std::max(cfg_.chain_max_jump_mps, cfg_.chain_max_jump_ratio * std::fabs(joint_v)) +
         cfg_.chain_max_accel_mps2 * static_cast<float>(static_cast<double>(dt_ns) / kNsPerSecond);
}

bool CameraSpeedSource::within_envelope(const PassQuery& q, std::uint32_t id, std::int64_t joint_ns, float joint_v,
                                        bool forward_in_time) const {
  const auto pad_ns = static_cast<std::int64_t>(cfg_.pass_window_pad_s * kNsPerSecond);
  const std::size_t oldest = (sample_head_ + cfg_.max_samples - sample_count_) % cfg_.max_samples;
  for (std::size_t k = 0; k < sample_count_; ++k) {
    const Sample& s = samples_[(oldest + k) % cfg_.max_samples];
    if (s.track_id != id || s.t_ns < q.t_start_ns - pad_ns || s.t_ns > q.t_end_ns + pad_ns) continue;
    if (forward_in_time ? s.t_ns <= joint_ns : s.t_ns >= joint_ns) continue;
    const std::int64_t dt_ns = forward_in_time ? s.t_ns - joint_ns : joint_ns - s.t_ns;
    if (std::fabs(s.speed_mps - joint_v) > chain_tolerance(joint_v, dt_ns)) return false;
  }
  return true;
}

CameraSpeedSource::ChainLink CameraSpeedSource::resume_link(const PassQuery& q, std::span<const std::uint32_t> ids,
                                                            std::span<const std::uint32_t> in_chain,
                                                            std::int64_t joint_ns, float joint_v, bool tail,
                                                            std::int64_t* resume_ns, float* resume_v) const {
  ChainLink best;
  const float slow = cfg_.stop_bridge_max_mps;
  if (!(slow > 0.f) || std::fabs(joint_v) > slow) return best;
  const auto gap_ns = static_cast<std::int64_t>(cfg_.chain_max_gap_s * kNsPerSecond);
  const std::size_t oldest = (sample_head_ + cfg_.max_samples - sample_count_) % cfg_.max_samples;
  for (const std::uint32_t id : ids) {
    if (std::find(in_chain.begin(), in_chain.end(), id) != in_chain.end()) continue;
    // its measurement nearest the joint on the uncovered side, inside the pass, and its far end
    ChainLink l;
    l.track_id = id;
    std::int64_t near_ns = 0;
    float near_v = 0.f;
    bool any = false;
    for (std::size_t k = 0; k < sample_count_; ++k) {
      const Sample& s = samples_[(oldest + k) % cfg_.max_samples];
      if (s.track_id != id || s.t_ns < q.t_start_ns || s.t_ns > q.t_end_ns) continue;
      if (tail ? s.t_ns <= joint_ns : s.t_ns >= joint_ns) continue;
      l.forward += s.speed_mps > cfg_.min_speed_mps;
      if (!any || (tail ? s.t_ns < near_ns : s.t_ns > near_ns)) {
        near_ns = s.t_ns;
        near_v = s.speed_mps;
      }
      if (!any || (tail ? s.t_ns > l.end_ns : s.t_ns < l.end_ns)) {
        l.end_ns = s.t_ns;
        l.end_v = s.speed_mps;
      }
      any = true;
    }
    if (!any || l.forward == 0 || std::fabs(near_v) > slow) continue;
    const std::int64_t gap = tail ? near_ns - joint_ns : joint_ns - near_ns;
    if (gap <= gap_ns) continue;  // a short gap: next_link's rule (the speeds disagreed)
    // the track that resumes nearest the joint
    if (!best.found || (tail ? near_ns < *resume_ns : near_ns > *resume_ns)) {
      best = l;
      best.found = true;
      *resume_ns = near_ns;
      *resume_v = near_v;
    }
  }
  return best;
}

void CameraSpeedSource::add_stop_bridge(const PassQuery& q, std::int64_t a_ns, double va, std::int64_t b_ns,
                                        double vb, TimeAverage* into) const {
  // to 0 m/s and back at the bridge's acceleration (each ramp at most half the gap), clipped
  const double acc = std::max(0.1, static_cast<double>(cfg_.stop_bridge_accel_mps2));
  const double half_ns = 0.5 * static_cast<double>(b_ns - a_ns);
  const auto down_ns = static_cast<std::int64_t>(std::min(half_ns, std::fabs(va) / acc * kNsPerSecond));
  const auto up_ns = static_cast<std::int64_t>(std::min(half_ns, std::fabs(vb) / acc * kNsPerSecond));
  TimeAverage seg;
  seg.add(a_ns, static_cast<float>(va), q.t_start_ns, q.t_end_ns);
  seg.add(a_ns + down_ns, 0.f, q.t_start_ns, q.t_end_ns);
  seg.add(b_ns - up_ns, 0.f, q.t_start_ns, q.t_end_ns);
  seg.add(b_ns, static_cast<float>(vb), q.t_start_ns, q.t_end_ns);
  into->integral += seg.integral;
  into->inferred_ns += seg.covered_ns;
}

CameraSpeedSource::ChainLink CameraSpeedSource::next_link(const PassQuery& q, std::span<const std::uint32_t> ids,
                                                          std::span<const std::uint32_t> in_chain,
                                                          std::int64_t joint_ns, float joint_v,
                                                          bool forward_in_time) const {
  const auto pad_ns = static_cast<std::int64_t>(cfg_.pass_window_pad_s * kNsPerSecond);
  const auto near_ns = static_cast<std::int64_t>(cfg_.chain_max_gap_s * kNsPerSecond);
  const std::int64_t w0 = q.t_start_ns - pad_ns, w1 = q.t_end_ns + pad_ns;
  const std::size_t oldest = (sample_head_ + cfg_.max_samples - sample_count_) % cfg_.max_samples;
  ChainLink best;
  for (const std::uint32_t id : ids) {
    if (std::find(in_chain.begin(), in_chain.end(), id) != in_chain.end()) continue;
    float v_joint = 0.f;
    std::int64_t dt_ns = 0;
    if (!value_near(id, joint_ns, near_ns, &v_joint, &dt_ns)) continue;
    // the speed may have changed over the time between the two measurements
    if (std::fabs(v_joint - joint_v) > chain_tolerance(joint_v, dt_ns)) continue;
    if (cfg_.chain_speed_envelope && !within_envelope(q, id, joint_ns, joint_v, forward_in_time)) continue;
    ChainLink l;
    l.track_id = id;
    bool any = false;
    for (std::size_t k = 0; k < sample_count_; ++k) {
      const Sample& s = samples_[(oldest + k) % cfg_.max_samples];
      if (s.track_id != id || s.t_ns < w0 || s.t_ns > w1) continue;
      if (forward_in_time ? s.t_ns <= joint_ns : s.t_ns >= joint_ns) continue;
      l.forward += s.speed_mps > cfg_.min_speed_mps;
      if (!any || (forward_in_time ? s.t_ns > l.end_ns : s.t_ns < l.end_ns)) {
        l.end_ns = s.t_ns;
        l.end_v = s.speed_mps;
      }
      any = true;
    }
    if (!any || l.forward == 0) continue;
    const bool further = forward_in_time ? l.end_ns > best.end_ns : l.end_ns < best.end_ns;
    if (!best.found || l.forward > best.forward || (l.forward == best.forward && further)) {
      best = l;
      best.found = true;
    }
  }
  return best;
}

void CameraSpeedSource::add_segment(const PassQuery& q, std::uint32_t id, std::int64_t joint_ns, double joint_v,
                                    bool tail, TimeAverage* into) const {
  // ∫ of that track's profile beyond the joint, clipped to the pass, linear from the joint's
  // speed to its first measurement there (the time between two tracks counts too)
  TimeAverage seg;
  const std::size_t oldest = (sample_head_ + cfg_.max_samples - sample_count_) % cfg_.max_samples;
  if (tail) seg.add(joint_ns, static_cast<float>(joint_v), q.t_start_ns, q.t_end_ns);
  for (std::size_t k = 0; k < sample_count_; ++k) {
    const Sample& s = samples_[(oldest + k) % cfg_.max_samples];
    if (s.track_id == id && (tail ? s.t_ns > joint_ns : s.t_ns < joint_ns))
      seg.add(s.t_ns, s.speed_mps, q.t_start_ns, q.t_end_ns);
  }
  if (!tail) seg.add(joint_ns, static_cast<float>(joint_v), q.t_start_ns, q.t_end_ns);
  into->integral += seg.integral;
  into->covered_ns += seg.covered_ns;
}

void CameraSpeedSource::chain_ends(const PassQuery& q, std::span<const std::uint32_t> ids, std::uint32_t best_id,
                                   TimeAverage* ta) const {
  if (cfg_.chain_max_links == 0 || !ta->has_last) return;
  std::array<std::uint32_t, 1 + 2 * kMaxChainLinks> chain{};
  std::size_t n = 0;
  chain[n++] = best_id;
  const auto slack_ns = static_cast<std::int64_t>(cfg_.chain_min_uncovered_s * kNsPerSecond);
  const std::size_t links = std::min(cfg_.chain_max_links, kMaxChainLinks);
  // the tail (after the best track's last measurement), then the head (before its first)
  for (const bool tail : {true, false}) {
    std::int64_t& joint_ns = tail ? ta->last_t_ns : ta->first_t_ns;
    double& joint_v = tail ? ta->last_v : ta->first_v;
    for (std::size_t i = 0; i < links; ++i) {
      if (tail ? joint_ns >= q.t_end_ns - slack_ns : joint_ns <= q.t_start_ns + slack_ns) break;
      const std::span<const std::uint32_t> in_chain(chain.data(), n);
      ChainLink l = next_link(q, ids, in_chain, joint_ns, static_cast<float>(joint_v), tail);
      if (!l.found) {  // the stop bridge
        std::int64_t r_ns = 0;
        float r_v = 0.f;
        l = resume_link(q, ids, in_chain, joint_ns, static_cast<float>(joint_v), tail, &r_ns, &r_v);
        if (!l.found) break;
        if (tail) {
          add_stop_bridge(q, joint_ns, joint_v, r_ns, r_v, ta);
        } else {
          add_stop_bridge(q, r_ns, r_v, joint_ns, joint_v, ta);
        }
        joint_ns = r_ns;
        joint_v = r_v;
      }
      add_segment(q, l.track_id, joint_ns, joint_v, tail, ta);
      chain[n++] = l.track_id;
      joint_ns = l.end_ns;
      joint_v = l.end_v;
    }
  }
}

}  // namespace avc::speed
