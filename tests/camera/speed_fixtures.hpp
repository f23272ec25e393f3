// Test fixtures of the camera SpeedSource's tests (speed_test.cpp, speed_stop_test.cpp): a
// finished track summary, a pass query and a track's per-frame measurements.
#pragma once
#include <cmath>
#include <cstdint>
#include <functional>
#include <limits>
#include <vector>

#include "avc/speed/speed_source.hpp"
#include "avc/speed/speed_track.hpp"

namespace avc::speed::test {

inline SpeedTrack track(std::uint32_t id, double t0_s, double t1_s, float v, bool valid = true) {
  SpeedTrack t;
  t.id = id;
  t.t_start_ns = static_cast<std::int64_t>(t0_s * 1e9);
  t.t_end_ns = static_cast<std::int64_t>(t1_s * 1e9);
  t.mean_speed_mps = v;
  t.valid = valid;
  t.measurements = valid ? 40 : 2;
  t.issue = valid ? TrackIssue::None : TrackIssue::TooFewMeasurements;
  t.view_x_min_m = -3.f;
  t.view_x_max_m = 3.f;
  t.plane_y_m = 2.f;
  return t;
}
inline PassQuery pass(double t0_s, double t1_s) {
  PassQuery q;
  q.t_start_ns = static_cast<std::int64_t>(t0_s * 1e9);
  q.t_end_ns = static_cast<std::int64_t>(t1_s * 1e9);
  q.lateral_m = std::numeric_limits<float>::quiet_NaN();
  return q;
}

/// One measurement per 40 ms frame over [t0, t1] of v(t).
inline std::vector<TrackSample> samples(double t0_s, double t1_s, const std::function<double(double)>& v) {
  std::vector<TrackSample> s;
  for (int k = 0;; ++k) {
    const double t = t0_s + 0.04 * k;
    if (t > t1_s + 1e-9) break;
    TrackSample x;
    x.t_ns = static_cast<std::int64_t>(std::llround(t * 1e9));
    x.measured_mps = static_cast<float>(v(t));
    s.push_back(x);
  }
  return s;
}

}  // namespace avc::speed::test
