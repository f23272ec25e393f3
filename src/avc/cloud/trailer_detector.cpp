#include "avc/cloud/trailer_detector.hpp"

#include <algorithm>
#include <limits>
#include <cstdio>
#include <cstdlib>

namespace avc::cloud {
namespace {

/// One scan row of the cloud: points [begin, end), their mean x, and its kind.
struct Row {
  std::size_t begin = 0, end = 0;
  float x_hi = 0.f, x_lo = 0.f;
  bool bar = false;   ///< a few low returns close together
  bool body = false;  ///< enough returns to be the vehicle or the trailer
  float bot_m = 0.f;  ///< lowest and highest return above the road (m)
  float top_m = 0.f;
  std::size_t points = 0;  ///< returns in this turn
};

/// The points of mirror turn `turn` of the scan starting at `begin` (turns interleave by beam).
Row read_row(const TrailerConfig& cfg, std::span<const PointXYZ> p, std::span<const GridIndex> g, const RoadPlane& road,
             std::size_t begin, std::size_t turns, std::size_t turn) {
  Row r;
  r.begin = begin;
  r.end = begin;
  std::size_t n = 0;
  float y_lo = std::numeric_limits<float>::infinity(), y_hi = -y_lo;
  r.x_hi = -std::numeric_limits<float>::infinity();
  r.x_lo = std::numeric_limits<float>::infinity();
  bool low = true;
  std::size_t on_bar = 0;
  for (; r.end < p.size() && g[r.end].scan == g[begin].scan; ++r.end) {
    if (g[r.end].beam % turns != turn) continue;
    ++n;
    const PointXYZ& q = p[r.end];
    r.x_hi = std::max(r.x_hi, q.x);
    r.x_lo = std::min(r.x_lo, q.x);
    const float h = road.height(q);
    r.top_m = std::max(r.top_m, h);
    r.bot_m = n == 1 ? h : std::min(r.bot_m, h);
    if (h < cfg.bar_min_height_m) continue;  // mixed pixels between the bar and the road
    low = low && h <= cfg.bar_max_height_m;
    ++on_bar;
    y_lo = std::min(y_lo, q.y);
    y_hi = std::max(y_hi, q.y);
  }
  r.points = n;
  r.bar = n <= cfg.max_bar_points && on_bar > 0 && low && y_hi - y_lo <= cfg.bar_max_width_m;
  r.body = static_cast<float>(n) >= cfg.min_body_points;
  return r;
}

/// A tractor + semitrailer (no tow bar): at least semi_min_cab_m of a tall cab (rows reaching
/// lower than semi_floor_min_m), then rows of chassis and fifth wheel only (all below
/// semi_gap_max_height_m) and a row reaching semi_rise_m above them: the semitrailer's front,
/// with at least semi_min_trailer_m of vehicle behind it. A semitrailer whose front overlaps the
/// cab (no chassis row seen) is not found: a high floor right behind a cab is also a rigid
/// truck's body. A rigid truck's box behind a visible chassis gap is shorter than
/// semi_min_trailer_m.
TrailerFound find_semitrailer(const TrailerConfig& cfg, std::span<const PointXYZ> p, std::span<const GridIndex> g,
                              const RoadPlane& road, std::size_t turns, float front, float rear) {
  TrailerFound out;
  float cab_lo = front;  // rearmost x of the cab rows
  float gap_top = -1.f;  // highest return of the rows between cab and semitrailer; -1: none yet
  bool cab = false;
  std::size_t i = 0, k = 0;
  while (i < p.size()) {
    const Row r = read_row(cfg, p, g, road, i, turns, k);
    if (++k == turns) {
      k = 0;
      i = r.end;
    }
    if (r.x_hi < r.x_lo) continue;
    if (!cab || front - cab_lo < cfg.semi_min_cab_m) {  // the cab
      if (r.top_m >= cfg.semi_cab_min_height_m) {
        cab = true;
        cab_lo = std::min(cab_lo, r.x_lo);
      } else if (cab) {
        return out;
      }
      continue;
    }
    if (gap_top < 0.f && r.top_m >= cfg.semi_cab_min_height_m && r.bot_m < cfg.semi_floor_min_m) {
      cab_lo = std::min(cab_lo, r.x_lo);  // more cab
      continue;
    }
    if (r.top_m <= cfg.semi_gap_max_height_m) {  // chassis rails and fifth wheel
      gap_top = std::max(gap_top, r.top_m);
      continue;
    }
    // The semitrailer's front, high above the fifth wheel. (A high floor right behind the cab, with
    // no chassis row seen, is no cue: a rigid truck's body rides as high.)
    const bool front_row = gap_top >= 0.f && r.top_m >= gap_top + cfg.semi_rise_m;
    if (!front_row || r.x_hi - rear < cfg.semi_min_trailer_m || cab_lo - r.x_hi > cfg.max_gap_m) return out;
    out.present = out.semitrailer = true;
    out.towing_points = p.size();  // the combination is measured and classified as one body
    out.gap_front_m = front - cab_lo;
    out.gap_end_m = front - std::min(r.x_hi, cab_lo);
    out.trailer_length_m = r.x_hi - rear;
    return out;
  }
  return out;
}

}  // namespace

TrailerFound find_trailer(const TrailerConfig& cfg, std::span<const PointXYZ> points, std::span<const GridIndex> grid,
                          const RoadPlane& road, std::size_t turns) {
  TrailerFound out;
  if (!cfg.enabled || points.empty()) return out;
  float front = -std::numeric_limits<float>::infinity(), rear = -front;
  for (const PointXYZ& q : points) {
    front = std::max(front, q.x);
    rear = std::min(rear, q.x);
  }
  // Walk the rows: body, then a run of bar rows (a missed bar scan may be empty: rows are only
  // the scans with points, so an empty scan simply leaves a larger x step), then body again.
  if (turns == 0) turns = 1;
  std::size_t i = 0, k = 0;  // scan start, turn
  float body_lo = 0.f;       // the rearmost x of the body rows so far
  bool seen_body = false;
  while (i < points.size()) {
    const Row r = read_row(cfg, points, grid, road, i, turns, k);
    if (++k == turns) {
      k = 0;
      i = r.end;
    }
    if (r.x_hi < r.x_lo) continue;  // no point in this turn
    if (r.body || !r.bar) {
      body_lo = seen_body ? std::min(body_lo, r.x_lo) : r.x_lo;
      seen_body = true;
      continue;
    }
    if (!seen_body || front - body_lo < cfg.min_front_m) continue;
    // A bar run: its rows until the next body row.
    const std::size_t gap_begin = r.begin;
    // A sparse row that is no bar (the bar and a stray return beside it, the trailer's front
    // edge: up to max_stray_rows in a row) does not end the run; there are no more of them than bar
    // rows (one mirror turn may see a stray return beside the bar in every scan), and then most bar
    // rows are thin (at most thin_bar_points: a bar is 2-3 returns high; a narrow upright part of
    // a vehicle, 5-8 returns in every row, with stray rows between, is no tow bar).
    std::size_t j = i, kj = k, bars = 1, strays = 0, in_a_row = 0;
    std::size_t thin = r.points <= cfg.thin_bar_points ? 1 : 0;
    Row next{};
    bool closed = false;
    while (j < points.size()) {
      next = read_row(cfg, points, grid, road, j, turns, kj);
      if (++kj == turns) {
        kj = 0;
        j = next.end;
      }
      if (next.x_hi < next.x_lo) continue;
      if (next.body) {
        closed = true;
        break;
      }
      if (!next.bar) {
        ++strays;
        if (++in_a_row > cfg.max_stray_rows) break;
        continue;
      }
      in_a_row = 0;
      ++bars;
      thin += next.points <= cfg.thin_bar_points ? 1 : 0;
    }
    if (!closed) continue;
    const float gap_m = body_lo - next.x_hi;
    if (gap_m >= cfg.min_gap_m && gap_m <= cfg.max_gap_m && next.x_hi - rear >= cfg.min_trailer_m && bars >= strays &&
        (strays == 0 || 2 * thin >= bars)) {
      out.present = true;
      out.towing_points = gap_begin;
      out.gap_front_m = front - body_lo;
      out.gap_end_m = front - next.x_hi;
      out.trailer_length_m = next.x_hi - rear;
      return out;
    }
  }
  if (cfg.semitrailers) return find_semitrailer(cfg, points, grid, road, turns, front, rear);
  return out;
}

void apply_trailer(const TrailerFound& t, Vehicle* v) {
  v->trailer = TrailerMeasurements{};
  if (!t.present) return;
  v->trailer.present = true;
  v->trailer.length_m = t.trailer_length_m;
  v->trailer.gap_m = t.gap_end_m - t.gap_front_m;
  v->trailer.semitrailer = t.semitrailer;
  // A semitrailer's front rides on the tractor's drive axles: its own axles are those behind
  // its middle.
  const float from_m = t.semitrailer ? t.gap_end_m + 0.5f * t.trailer_length_m : t.gap_front_m;
  for (std::size_t i = 0; i < v->axles.axles && i < kMaxAxles; ++i)
    if (v->axles.positions_m[i] > from_m) ++v->trailer.axles;
  (void)v->points.resize(t.towing_points);
  (void)v->grid.resize(t.towing_points);
}

}  // namespace avc::cloud
