// CameraSpeedSource: speed_quality.doubtful (issue 15, docs/camera.md "Speed quality"). The
// camera's pass speed is the time average of the matched track's measurements over the laser
// pass; where the pass was not measured it is inferred (an end held from the nearest
// measurement for up to pass_hold_s, a stop bridged as standing, camera_speed_chain.cpp). The
// inference is right for a vehicle at a steady speed and wrong by tens of percent for one that
// stopped or pulled away in the unmeasured part (avc-sim stop-and-go design sessions: a red SUV
// whose standing track ended as it drove off, its last 1.2 s held at 0 m/s: -31 %). So an answer
// is doubtful when too little of the pass was measured, when it rests on few measurements, or
// when an end was held from a standing or crawling measurement: the vehicle's motion there is
// not known; or when the laser's far side, the side plane the speed is scaled to, is wider than a
// vehicle. A whole-track mean (the pass not measured at all) and a fallback are doubtful too
// (camera_speed_source.cpp).
#include <algorithm>
#include <cmath>

#include "avc/speed/camera_speed_source.hpp"

namespace avc::speed {

double CameraSpeedSource::slow_hold_s(const TimeAverage& ta, std::int64_t t0_ns, std::int64_t t1_ns) const {
  if (!ta.has_last) return 0.0;
  const auto hold_ns = static_cast<std::int64_t>(cfg_.pass_hold_s * kNsPerSecond);
  const std::int64_t head = std::clamp<std::int64_t>(ta.first_t_ns - t0_ns, 0, hold_ns);
  const std::int64_t tail = std::clamp<std::int64_t>(t1_ns - ta.last_t_ns, 0, hold_ns);
  const double slow = static_cast<double>(cfg_.stop_bridge_max_mps);
  double s = 0.0;
  if (std::fabs(ta.first_v) < slow) s = std::max(s, static_cast<double>(head) / kNsPerSecond);
  if (std::fabs(ta.last_v) < slow) s = std::max(s, static_cast<double>(tail) / kNsPerSecond);
  return s;
}

bool CameraSpeedSource::doubtful(const WindowBest& b, const PassQuery& q) const {
  // the side plane: the mean y of a vehicle's points lies between its near and far sides, so a
  // far side more than the widest vehicle beyond it holds points of something else (a truck
  // that stood 3.5 s in the plane: far side 4.49 m, its side 3.65 m, mean y 1.74 m: -9.2 %)
  const bool wide = cfg_.rescale_with_laser && std::isfinite(q.far_side_y_m) && std::isfinite(q.lateral_m) &&
                    q.far_side_y_m - q.lateral_m > cfg_.doubt_far_side_offset_m;
  return b.coverage < static_cast<double>(cfg_.doubt_min_coverage) || b.all < cfg_.doubt_min_samples ||
         b.slow_hold_s > cfg_.doubt_slow_hold_s || wide;
}

}  // namespace avc::speed
