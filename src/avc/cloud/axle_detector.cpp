#include "avc/cloud/axle_detector.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace avc::cloud {

AxleDetector::AxleDetector(std::size_t max_sections) : sections_(max_sections), contact_(max_sections) {}

void AxleDetector::set_sections(std::span<const AxleSection> s) {
  sections_.clear();
  for (const AxleSection& a : s) (void)sections_.push_back(a);
}

namespace {

/// True when a beam next to point i in its turn (beam ± turns) also returned from above the road
/// within confirm_max_dy_m across and 0.25 m up of it: a surface facing the scanner (a tyre's
/// face), not a mixed pixel between a sill's edge and the road behind it (which lies ~0.1 m
/// beyond the sill's return in y: issue 12 §1, the phantom axles between low cars' wheels).
/// Or the face continues below it into the road band: a return lower down, at least
/// foot_min_height_m up, within foot_max_dy_m across and steeper than 5:1 (a tyre whose other
/// neighbour is a part nearer the scanner, a motorcycle's exhaust over its rear tyre).
bool confirmed(const AxleConfig& cfg, std::span<const PointXYZ> points, std::span<const GridIndex> grid,
               std::size_t begin, std::size_t end, std::size_t i, std::size_t turns, const RoadPlane& road) {
  const int b = grid[i].beam;
  const float h = road.height(points[i]);
  for (std::size_t j = begin; j < end; ++j) {
    const int d = static_cast<int>(grid[j].beam) - b;
    if (d != static_cast<int>(turns) && d != -static_cast<int>(turns)) continue;
    const float hj = road.height(points[j]);
    const float dy = std::fabs(points[j].y - points[i].y);
    if (hj > cfg.road_band_m && dy < cfg.confirm_max_dy_m && hj - h < 0.25f) return true;
    if (hj >= cfg.foot_min_height_m && hj < h && dy <= cfg.foot_max_dy_m && 5.f * dy <= h - hj) return true;
  }
  return false;
}

}  // namespace

void AxleDetector::add_section(const AxleConfig& cfg, std::span<const PointXYZ> points, std::span<const GridIndex> grid,
                               std::size_t begin, std::size_t end, std::size_t turns, std::size_t turn,
                               const RoadPlane& road, const PointXYZ& origin) {
  constexpr float kInf = std::numeric_limits<float>::infinity();
  // The near-side wall: the smallest y among the returns above the road up to side_max.
  float y_side = kInf;
  for (std::size_t i = begin; i < end; ++i) {
    if (grid[i].beam % turns != turn) continue;
    const float h = road.height(points[i]);
    if (h > cfg.road_band_m && h <= cfg.side_max_height_m) y_side = std::min(y_side, points[i].y);
  }
  if (!(y_side < kInf)) return;
  // Its lowest return.
  // Its lowest return that the next beam of the same turn confirms (a surface, not a noisy or
  // mixed road reading).
  float low = kInf, y_low = 0.f, x_low = 0.f;
  for (std::size_t i = begin; i < end; ++i) {
    if (grid[i].beam % turns != turn) continue;
    const PointXYZ& p = points[i];
    const float h = road.height(p);
    if (!(h > cfg.road_band_m && p.y <= y_side + cfg.wall_band_m && h < low)) continue;
    if (!confirmed(cfg, points, grid, begin, end, i, turns, road)) continue;
    low = h;
    y_low = p.y;
    x_low = p.x;
  }
  // Beams that went below it and beyond its plane passed under the wall: where they crossed it.
  // (Beams that went over a low, narrow wall, a bicycle's wheel, cross its plane higher up.)
  float gap = -1.f;
  for (std::size_t i = begin; i < end; ++i) {
    if (grid[i].beam % turns != turn) continue;
    const PointXYZ& p = points[i];
    if (!(p.y > y_low + cfg.under_margin_m)) continue;
    const float t = (y_low - origin.y) / (p.y - origin.y);
    const PointXYZ c{origin.x + (p.x - origin.x) * t, y_low, origin.z + (p.z - origin.z) * t};
    const float hc = road.height(c);
    if (hc < low - 0.01f) gap = std::max(gap, std::max(0.f, hc));
  }
  (void)sections_.push_back({x_low, low, gap});
}

void AxleDetector::sort_sections() {
  // Rows arrive in time order, so the records are nearly sorted: insertion sort, descending x.
  AxleSection* s = sections_.data();
  for (std::size_t i = 1; i < sections_.size(); ++i) {
    const AxleSection v = s[i];
    std::size_t j = i;
    while (j > 0 && s[j - 1].x_m < v.x_m) {
      s[j] = s[j - 1];
      --j;
    }
    s[j] = v;
  }
}

void AxleDetector::detect(const AxleConfig& cfg, std::span<const PointXYZ> points, std::span<const GridIndex> grid,
                          std::size_t turns, const RoadPlane& road, const PointXYZ& origin, AxleMeasurements* out) {
  *out = AxleMeasurements{};
  sections_.clear();
  if (!cfg.enabled || points.empty() || turns == 0) return;
  float front_x = -std::numeric_limits<float>::infinity();
  std::size_t begin = 0;
  while (begin < points.size()) {
    std::size_t end = begin;
    while (end < points.size() && grid[end].scan == grid[begin].scan) ++end;
    for (std::size_t k = 0; k < turns; ++k) add_section(cfg, points, grid, begin, end, turns, k, road, origin);
    begin = end;
  }
  for (std::size_t i = 0; i < points.size(); ++i)
    if (road.height(points[i]) > cfg.road_band_m) front_x = std::max(front_x, points[i].x);
  sort_sections();
  find_axles(cfg, front_x, out);
  if (out->axles == 0) return;
  const float xa = front_x - out->positions_m[0];
  float top = 0.f;
  for (std::size_t i = 0; i < points.size(); ++i)
    if (std::fabs(points[i].x - xa) <= cfg.axle_window_m) top = std::max(top, road.height(points[i]));
  out->height_over_first_axle_m = top;
}

namespace {

/// Appends an axle at distance d from the front, merging it with the last one when closer than
/// min_spacing (their mean); counts beyond the array without listing them.
void add_axle(float d, float min_spacing, std::array<float, kMaxAxles>& pos, std::uint8_t* n, bool* truncated) {
  if (*n > 0 && *n <= kMaxAxles && d - pos[*n - 1u] < min_spacing) {
    pos[*n - 1u] = 0.5f * (pos[*n - 1u] + d);
    return;
  }
  if (*n < kMaxAxles)
    pos[*n] = d;
  else
    *truncated = true;
  if (*n < 255) ++*n;
}

/// A record on a wheel's face that a beam passed under just above the road (noise at the tyre's
/// foot): low enough for a contact, the beam under it at most bridge_max_gap_m up.
bool tyre_like(const AxleConfig& cfg, const AxleSection& s) {
  return s.low_m <= cfg.contact_max_height_m && s.gap_m <= cfg.bridge_max_gap_m;
}

}  // namespace

void AxleDetector::find_axles(const AxleConfig& cfg, float front_x_m, AxleMeasurements* out) {
  const std::size_t n = sections_.size();
  out->sections = static_cast<std::uint16_t>(std::min<std::size_t>(n, 65535u));
  (void)contact_.resize(n);
  const AxleSection* s = sections_.data();
  // Contact: no beam passed under the wall here nor in most of the cross-sections within
  // combine_m (both mirror turns of a slow vehicle's scan), and the lowest return is near the road.
  std::size_t lo = 0, hi = 0;
  for (std::size_t i = 0; i < n; ++i) {
    while (s[lo].x_m > s[i].x_m + cfg.combine_m) ++lo;
    while (hi + 1 < n && s[hi + 1].x_m >= s[i].x_m - cfg.combine_m) ++hi;
    if (hi < i) hi = i;
    std::size_t under = 0;
    float low = std::numeric_limits<float>::infinity();
    for (std::size_t j = lo; j <= hi; ++j) {
      under += s[j].gap_m >= 0.f ? 1u : 0u;
      low = std::min(low, s[j].low_m);
    }
    contact_[i] = s[i].gap_m < 0.f && 2 * under < hi - lo + 1 && low <= cfg.contact_max_height_m;
  }
  // Runs of contact sections (nearly touching runs merged) are the grounded axles.
  std::size_t i = 0;
  while (i < n) {
    if (!contact_[i]) {
      ++i;
      continue;
    }
    const float x0 = s[i].x_m;
    float x1 = x0;
    std::size_t j = i + 1;
    while (j < n) {
      if (x1 - s[j].x_m >= cfg.merge_gap_m) break;  // (no cross-section in between: a high floor)
      if (contact_[j]) {
        x1 = s[j].x_m;
        ++j;
      } else if (tyre_like(cfg, s[j]) && j + 1 < n && contact_[j + 1] && x1 - s[j + 1].x_m < cfg.bridge_max_m) {
        x1 = s[j + 1].x_m;  // one record a beam passed under just above the road, inside a wheel
        j += 2;
      } else {
        ++j;  // a short interruption: look further
      }
    }
    // A wheel's centre is at least its radius behind the front: a run that ends within
    // min_from_front_m of the front is a low bumper or step (issue 12 §1: phantom axles at 0.0 m on
    // jeeps, hatchbacks, tractors).
    if (front_x_m - x1 >= cfg.min_from_front_m)
      add_axle(front_x_m - 0.5f * (x0 + x1), cfg.min_spacing_m, out->positions_m, &out->axles, &out->truncated);
    i = j;
  }
  // Raised axles: a short run of sections that beams pass under, whose lowest return dips at
  // least raised_min_dip_m below most of the underside on both sides, away from grounded wheels.
  i = 0;
  while (i < n) {
    if (contact_[i] || s[i].low_m > cfg.raised_max_height_m) {
      ++i;
      continue;
    }
    std::size_t j = i;
    while (j + 1 < n && !contact_[j + 1] && s[j + 1].low_m <= cfg.raised_max_height_m) ++j;
    if (raised_dip(cfg, i, j))
      add_axle(front_x_m - 0.5f * (s[i].x_m + s[j].x_m), cfg.min_spacing_m, out->raised_positions_m, &out->raised_axles,
               &out->truncated);
    i = j + 1;
  }
}

bool AxleDetector::raised_dip(const AxleConfig& cfg, std::size_t i, std::size_t j) const {
  const AxleSection* s = sections_.data();
  const std::size_t n = sections_.size();
  const float x0 = s[i].x_m, x1 = s[j].x_m;
  if (x0 - x1 > cfg.raised_max_span_m) return false;
  float m = s[i].low_m, top = s[i].low_m;
  std::size_t under = 0;
  for (std::size_t k = i; k <= j; ++k) {
    m = std::min(m, s[k].low_m);
    top = std::max(top, s[k].low_m);
    under += s[k].gap_m >= 0.f ? 1u : 0u;
  }
  if (2 * under < j - i + 1 || top - m < 0.5f * cfg.raised_min_dip_m) return false;
  // Each side: at least two sections within 0.7 m, 60 % of them at least dip above m, and no
  // grounded wheel within 0.3 m.
  const auto side_ok = [&](bool before) {
    std::size_t total = 0, high = 0;
    for (std::size_t step = 1;; ++step) {
      if (before ? step > i : j + step >= n) break;
      const std::size_t k = before ? i - step : j + step;
      const float dist = before ? s[k].x_m - x0 : x1 - s[k].x_m;
      if (dist > 0.7f) break;
      if (contact_[k] && dist < 0.3f) return false;
      ++total;
      high += s[k].low_m >= m + cfg.raised_min_dip_m ? 1u : 0u;
    }
    return total >= 2 && 10 * high >= 6 * total;
  };
  return side_ok(true) && side_ok(false);
}

}  // namespace avc::cloud
