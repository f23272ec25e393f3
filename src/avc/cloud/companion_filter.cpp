#include "avc/cloud/companion_filter.hpp"

#include <algorithm>
#include <array>
#include <cmath>

#include "avc/cloud/vehicle.hpp"

namespace avc::cloud {

namespace {
constexpr std::size_t kMaxBins = 256;

struct Run {
  std::size_t lo = 0, hi = 0;  ///< bins, inclusive
  std::size_t points = 0;
  std::uint32_t scan_lo = 0xFFFFFFFFu, scan_hi = 0;  ///< scans its points come from
  float min_z_m = 1e9f;                               ///< its lowest point (m)
};
}  // namespace

std::size_t drop_companions(const CompanionConfig& cfg, float y_lo_m, float y_hi_m, float near_edge_m, float far_edge_m,
                            std::uint32_t n_scans, FixedVector<PointXYZ>* points, FixedVector<GridIndex>* grid) {
  if (!cfg.enabled || points->empty() || !(cfg.bin_m > 0.f) || !(y_hi_m > y_lo_m)) return 0;
  const std::size_t n_bins = std::min(kMaxBins, static_cast<std::size_t>(std::ceil((y_hi_m - y_lo_m) / cfg.bin_m)) + 1);
  const auto bin_of = [&](float y) {
    const float f = std::clamp((y - y_lo_m) / cfg.bin_m, 0.f, static_cast<float>(n_bins - 1));
    return static_cast<std::size_t>(f);
  };
  std::array<std::uint32_t, kMaxBins> hist{};
  for (const PointXYZ& p : points->span()) ++hist[bin_of(p.y)];

  // Runs of occupied bins, joined across gaps narrower than min_gap_m.
  const auto gap_bins = static_cast<std::size_t>(std::ceil(cfg.min_gap_m / cfg.bin_m));
  std::array<Run, kMaxBins> runs{};
  std::size_t n_runs = 0;
  for (std::size_t b = 0; b < n_bins; ++b) {
    if (hist[b] < cfg.min_bin_points) continue;
    if (n_runs > 0 && b - runs[n_runs - 1].hi <= gap_bins) {
      runs[n_runs - 1].hi = b;
    } else {
      runs[n_runs++] = Run{b, b, 0};
    }
  }
  if (n_runs < 2) return 0;
  std::array<std::uint8_t, kMaxBins> run_of{};  // bin -> run + 1 (0: none)
  std::size_t main = 0;
  for (std::size_t k = 0; k < n_runs; ++k) {
    for (std::size_t b = runs[k].lo; b <= runs[k].hi; ++b) {
      runs[k].points += hist[b];
      run_of[b] = static_cast<std::uint8_t>(std::min<std::size_t>(k + 1, 255));
    }
    if (runs[k].points > runs[main].points) main = k;
  }
  for (std::size_t i = 0; i < points->size(); ++i) {
    const std::uint8_t k = run_of[bin_of((*points)[i].y)];
    if (k == 0) continue;
    Run& r = runs[k - 1u];
    r.scan_lo = std::min<std::uint32_t>(r.scan_lo, (*grid)[i].scan);
    r.scan_hi = std::max<std::uint32_t>(r.scan_hi, (*grid)[i].scan);
    r.min_z_m = std::min(r.min_z_m, (*points)[i].z);
  }
  // Bins to drop: each companion's run, widened by one bin.
  std::array<std::uint8_t, kMaxBins> drop{};
  bool any = false;
  const auto total = static_cast<float>(points->size());
  for (std::size_t k = 0; k < n_runs; ++k) {
    if (k == main) continue;
    const float width = static_cast<float>(runs[k].hi - runs[k].lo + 1) * cfg.bin_m;
    if (width > cfg.max_width_m || static_cast<float>(runs[k].points) > cfg.max_share * total) continue;
    const float y0 = y_lo_m + static_cast<float>(runs[k].lo) * cfg.bin_m;
    const float y1 = y_lo_m + static_cast<float>(runs[k].hi + 1) * cfg.bin_m;
    if (!(y1 <= near_edge_m + cfg.edge_zone_m || y0 >= far_edge_m - cfg.edge_zone_m)) continue;
    // A person walks or rides on the road: a run that stays high (a straddling car's far roof,
    // seen apart from its near side across the side windows) is the vehicle's.
    if (runs[k].min_z_m > cfg.max_bottom_m) continue;
    // Seen in scans the vehicle's body is not in, or in a short part of them.
    const Run& m = runs[main];
    const bool outside = runs[k].scan_lo < m.scan_lo || runs[k].scan_hi > m.scan_hi;
    const auto span = static_cast<float>(runs[k].scan_hi - runs[k].scan_lo + 1);
    const auto main_span = static_cast<float>(std::min<std::uint32_t>(m.scan_hi - m.scan_lo + 1, n_scans));
    if (!outside && span > cfg.max_scan_share * main_span) continue;
    const std::size_t lo = runs[k].lo > 0 ? runs[k].lo - 1 : 0;
    const std::size_t hi = std::min(n_bins - 1, runs[k].hi + 1);
    for (std::size_t b = lo; b <= hi; ++b) drop[b] = 1;
    any = true;
  }
  if (!any) return 0;
  for (std::size_t b = runs[main].lo; b <= runs[main].hi; ++b) drop[b] = 0;  // never the vehicle's
  std::size_t k = 0;
  for (std::size_t i = 0; i < points->size(); ++i) {
    if (drop[bin_of((*points)[i].y)]) continue;
    (*points)[k] = (*points)[i];
    (*grid)[k] = (*grid)[i];
    ++k;
  }
  const std::size_t removed = points->size() - k;
  (void)points->resize(k);
  (void)grid->resize(k);
  return removed;
}

}  // namespace avc::cloud
