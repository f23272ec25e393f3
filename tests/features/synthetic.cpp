#include "features/synthetic.hpp"

#include <cmath>
#include <limits>

namespace avc::test {

std::vector<PointXYZ> box_surface(std::uint32_t n, float sx, float sy, float sz, PointXYZ c, float noise,
                                  std::uint32_t seed) {
  Rng rng(seed);
  std::vector<PointXYZ> out;
  out.reserve(n);
  const float a[3] = {sy * sz, sx * sz, sx * sy};  // faces normal to x, y, z
  const float total = 2.f * (a[0] + a[1] + a[2]);
  for (std::uint32_t i = 0; i < n; ++i) {
    float t = rng.uniform() * total;
    int face = 0;
    while (face < 5 && t >= a[face / 2]) t -= a[face / 2], ++face;
    const float sgn = (face % 2) ? 1.f : -1.f;
    float x = rng.uniform(-0.5f, 0.5f) * sx, y = rng.uniform(-0.5f, 0.5f) * sy, z = rng.uniform(-0.5f, 0.5f) * sz;
    if (face / 2 == 0) x = sgn * 0.5f * sx;
    if (face / 2 == 1) y = sgn * 0.5f * sy;
    if (face / 2 == 2) z = sgn * 0.5f * sz;
    out.push_back({c.x + x + rng.gauss(noise), c.y + y + rng.gauss(noise), c.z + z + rng.gauss(noise)});
  }
  return out;
}

std::vector<PointXYZ> cylinder_surface(std::uint32_t n, float r, float h, PointXYZ c, float noise, std::uint32_t seed) {
  Rng rng(seed);
  std::vector<PointXYZ> out;
  out.reserve(n);
  for (std::uint32_t i = 0; i < n; ++i) {
    const float phi = rng.uniform(0.f, 6.28318530718f);
    const float rr = r + rng.gauss(noise);
    out.push_back({c.x + rr * std::cos(phi), c.y + rr * std::sin(phi), c.z + rng.uniform(-0.5f, 0.5f) * h});
  }
  return out;
}

std::vector<PointXYZ> plane_patch(std::uint32_t n, float sx, float sy, float a, float b, PointXYZ c, float noise,
                                  std::uint32_t seed) {
  Rng rng(seed);
  std::vector<PointXYZ> out;
  out.reserve(n);
  for (std::uint32_t i = 0; i < n; ++i) {
    const float x = rng.uniform(-0.5f, 0.5f) * sx, y = rng.uniform(-0.5f, 0.5f) * sy;
    out.push_back({c.x + x, c.y + y, c.z + a * x + b * y + rng.gauss(noise)});
  }
  return out;
}

void add_duplicates(std::vector<PointXYZ>& pts, std::uint32_t count, std::uint32_t seed) {
  Rng rng(seed);
  const auto n = static_cast<std::uint32_t>(pts.size());
  for (std::uint32_t i = 0; i < count; ++i) pts.push_back(pts[rng.below(n)]);
}

void add_nonfinite(std::vector<PointXYZ>& pts, std::uint32_t count, std::uint32_t seed) {
  Rng rng(seed);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (std::uint32_t i = 0; i < count; ++i) {
    const auto at = rng.below(static_cast<std::uint32_t>(pts.size()) + 1);
    PointXYZ p{nan, nan, nan};
    if (i == 0) p = {std::numeric_limits<float>::infinity(), 0.f, 0.f};
    if (i == 1) p = {0.f, nan, 0.f};
    pts.insert(pts.begin() + at, p);
  }
}

VehicleShape sedan_shape() {
  VehicleShape v;
  v.length_m = 4.5f;
  v.boxes.push_back({0.0f, 4.5f, 0.0f, 1.8f, 0.30f, 1.00f});  // body
  v.boxes.push_back({1.2f, 3.6f, 0.1f, 1.7f, 1.00f, 1.45f});  // cabin
  v.boxes.push_back({0.6f, 1.0f, 0.0f, 0.1f, 0.0f, 0.30f});   // wheels (near side)
  v.boxes.push_back({3.4f, 3.8f, 0.0f, 0.1f, 0.0f, 0.30f});
  return v;
}

VehicleShape bus_shape() {
  VehicleShape v;
  v.length_m = 12.0f;
  v.boxes.push_back({0.0f, 12.0f, 0.0f, 2.5f, 0.35f, 3.20f});
  v.boxes.push_back({1.5f, 2.5f, 0.0f, 0.1f, 0.0f, 0.35f});
  v.boxes.push_back({8.5f, 9.5f, 0.0f, 0.1f, 0.0f, 0.35f});
  return v;
}

PointXYZ scanner_viewpoint(const ScanPassConfig& cfg) { return {0.f, -cfg.near_side_y_m, cfg.scanner_height_m}; }

std::vector<PointXYZ> scan_vehicle(const VehicleShape& v, const ScanPassConfig& cfg, std::uint32_t seed,
                                   std::vector<PointXYZ>* organised, std::uint32_t* rows, std::uint32_t* cols) {
  Rng rng(seed);
  std::vector<PointXYZ> out;
  const int n_beams = static_cast<int>(std::lround(180.0 / cfg.beam_step_deg)) + 1;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  // Scanner at (x, -near_side_y, height) in the vehicle frame (vehicle near side at y = 0).
  const float sy = -cfg.near_side_y_m, sz = cfg.scanner_height_m;
  std::uint32_t n_rows = 0;
  if (organised) organised->clear();
  for (float x = 0.5f * cfg.step_min_m; x < v.length_m; x += rng.uniform(cfg.step_min_m, cfg.step_max_m)) {
    ++n_rows;
    for (int b = 0; b < n_beams; ++b) {
      // The project's default mount (docs/cloud.md): beam 0 deg horizontal towards the lane,
      // 90 deg straight down, 180 deg horizontal away from it: direction (0, cos, -sin).
      const double ang = b * static_cast<double>(cfg.beam_step_deg) * 3.14159265358979323846 / 180.0;
      const double dy = std::cos(ang), dz = -std::sin(ang);
      double best = std::numeric_limits<double>::infinity();
      for (const VehicleShape::Box& bx : v.boxes) {
        if (x < bx.x0 || x > bx.x1) continue;
        // Slab intersection in the y-z plane.
        double t0 = 0.0, t1 = std::numeric_limits<double>::infinity();
        const double o[2] = {sy, sz}, d[2] = {dy, dz}, lo[2] = {bx.y0, bx.z0}, hi[2] = {bx.y1, bx.z1};
        bool hit = true;
        for (int a = 0; a < 2 && hit; ++a) {
          if (std::fabs(d[a]) < 1e-12) {
            if (o[a] < lo[a] || o[a] > hi[a]) hit = false;
            continue;
          }
          double ta = (lo[a] - o[a]) / d[a], tb = (hi[a] - o[a]) / d[a];
          if (ta > tb) std::swap(ta, tb);
          t0 = std::max(t0, ta);
          t1 = std::min(t1, tb);
          if (t0 > t1) hit = false;
        }
        if (hit && t0 > 0.0) best = std::min(best, t0);
      }
      PointXYZ p{nan, nan, nan};
      if (best < cfg.max_range_m) {
        const double r = best + static_cast<double>(rng.gauss(cfg.range_noise_m));
        p = {x, static_cast<float>(sy + r * dy), static_cast<float>(sz + r * dz)};
        out.push_back(p);
      }
      if (organised) organised->push_back(p);
    }
  }
  if (rows) *rows = n_rows;
  if (cols) *cols = static_cast<std::uint32_t>(n_beams);
  return out;
}

}  // namespace avc::test
