#include "avc/cloud/weather_repair.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace avc::cloud {

namespace {

/// True if `row` has a return within cfg.temporal_gap_m of r on beams b ± cfg.temporal_beams.
bool seen_in(const WeatherRepairConfig& cfg, std::span<const float> row, std::size_t b, float r) {
  if (row.empty()) return false;
  const std::size_t k = cfg.temporal_beams;
  const std::size_t lo = b >= k ? b - k : 0;
  const std::size_t hi = std::min(row.size() - 1, b + k);
  for (std::size_t j = lo; j <= hi; ++j)
    if (std::fabs(row[j] - r) <= cfg.temporal_gap_m) return true;  // NaN compares false
  return false;
}

/// True if the cells around beam b of `row`, each within gap_m of the next, make a run of at
/// least min_beams beams (a surface: a raindrop or a flake covers one to three beams).
bool surface_run(std::span<const float> row, std::size_t b, float gap_m, std::size_t min_beams) {
  std::size_t lo = b, hi = b;
  while (lo > 0 && std::fabs(row[lo - 1] - row[lo]) <= gap_m && hi - lo + 1 < min_beams) --lo;  // NaN: false
  while (hi + 1 < row.size() && std::fabs(row[hi + 1] - row[hi]) <= gap_m && hi - lo + 1 < min_beams) ++hi;
  return hi - lo + 1 >= min_beams;
}

std::uint32_t drop_transient(const WeatherRepairConfig& cfg, std::span<const float> prev, std::span<const float> cur,
                             std::span<const float> next, std::span<float> out) {
  std::uint32_t n = 0;
  for (std::size_t b = 0; b < out.size(); ++b) {
    const float r = out[b];
    if (!std::isfinite(r) || seen_in(cfg, prev, b, r) || seen_in(cfg, next, b, r)) continue;
    // A vehicle's front and rear faces move along the beams from one scan to the next (its
    // first and last rows), but in their own scan they are a surface across several beams.
    if (cfg.surface_run_beams > 0 && surface_run(cur, b, cfg.outlier_m, cfg.surface_run_beams)) continue;
    out[b] = std::numeric_limits<float>::quiet_NaN();
    ++n;
  }
  return n;
}

}  // namespace

WeatherRepairCounts repair_weather_row(const WeatherRepairConfig& cfg, std::span<const float> prev,
                                       std::span<const float> cur, std::span<const float> next, std::span<float> out) {
  WeatherRepairCounts c;
  const std::size_t n = cur.size();
  for (std::size_t b = 0; b < n; ++b) {
    const float r = cur[b];
    out[b] = r;
    const bool valid = std::isfinite(r);
    if (!valid && !cfg.fill_dropouts) continue;
    // The surface at (s, b), interpolated from the pairs of cells either side of it: beams
    // b-1 / b+1 and b-2 / b+2 of this scan, beam b of the scans before and after. A pair
    // counts when both read and agree within max_pair_gap_m (a particle in it does not).
    float pred = std::numeric_limits<float>::quiet_NaN();
    float best_gap = cfg.max_pair_gap_m;
    const auto pair = [&](float a, float z) {
      const float g = std::fabs(a - z);
      if (g <= best_gap) {  // NaN compares false
        best_gap = g;
        pred = 0.5f * (a + z);
      }
    };
    if (b >= 1 && b + 1 < n) pair(cur[b - 1], cur[b + 1]);
    if (b >= 2 && b + 2 < n) pair(cur[b - 2], cur[b + 2]);
    if (!prev.empty() && !next.empty()) pair(prev[b], next[b]);
    if (!std::isfinite(pred)) continue;
    if (!valid) {
      out[b] = pred;
      ++c.dropouts;
    } else if (r < pred - cfg.outlier_m) {
      out[b] = pred;
      ++c.particles;
    }
  }
  if (cfg.temporal_beams > 0 && !(prev.empty() && next.empty())) c.transient = drop_transient(cfg, prev, cur, next, out);
  return c;
}

WeatherRowRepair::WeatherRowRepair(std::size_t n_beams) : n_(n_beams), ring_(3 * n_beams), out_(n_beams) {
  (void)ring_.resize(3 * n_beams);
  (void)out_.resize(n_beams);
}

void WeatherRowRepair::start(std::size_t rows) {
  rows_ = rows;
  decoded_ = 0;
  counts_ = {};
}

}  // namespace avc::cloud
