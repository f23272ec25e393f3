#include "avc/vision/lane_band.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace avc::vision {
namespace {

// Narrows [*lo, *hi] (ray parameter t) to where c + t d lies in [a, b]; false if empty.
bool clip_slab(double c, double d, double a, double b, double* lo, double* hi) {
  if (std::fabs(d) < 1e-12) return c >= a && c <= b;
  double t0 = (a - c) / d, t1 = (b - c) / d;
  if (t0 > t1) std::swap(t0, t1);
  *lo = std::max(*lo, t0);
  *hi = std::min(*hi, t1);
  return *lo <= *hi;
}

bool pixel_sees(const CameraModel& m, const LaneVolume& vol, double u, double v) {
  const double xn = (u - m.cx_px) / m.fx_px, yn = (v - m.cy_px) / m.fy_px;
  const auto& R = m.R_lane_cam;
  const double dy = R[3] * xn + R[4] * yn + R[5], dz = R[6] * xn + R[7] * yn + R[8];
  double lo = 0.0, hi = std::numeric_limits<double>::infinity();
  return clip_slab(m.position_m[1], dy, vol.y_min_m, vol.y_max_m, &lo, &hi) &&
         clip_slab(m.position_m[2], dz, 0.0, vol.z_max_m, &lo, &hi) && hi > 0.0;
}

}  // namespace

bool rows_seeing(const CameraModel& m, const LaneVolume& vol, int u0, int u1, int v0, int v1, int* first, int* end) {
  if (m.nominal_m_per_px > 0.0 || !vol.set() || u1 <= u0 || v1 <= v0) return false;
  int a = v1, b = v0;
  for (int v = v0; v < v1; ++v) {
    bool seen = pixel_sees(m, vol, u1 - 1, v);
    for (int u = u0; u < u1 && !seen; u += 4) seen = pixel_sees(m, vol, u, v);
    if (!seen) continue;
    a = std::min(a, v);
    b = std::max(b, v + 1);
  }
  if (a >= b) return false;
  *first = a;
  *end = b;
  return true;
}

}  // namespace avc::vision
