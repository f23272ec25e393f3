// Robustness of the per-scan segmentation against the lane's hard cases (docs/cloud.md,
// "Weather and a dirty screen"): rain and snow return from isolated beams near the scanner,
// and a wet, snowy or dirty front screen loses a share of the road's returns.
//
//   - Isolated foreground: a foreground beam counts only if another foreground beam within
//     `neighbour_beams` reads within `max_range_gap_m` of it. A raindrop or a snowflake is
//     smaller than the beam spacing (1.3 cm at 1.5 m and 0.5 deg): it is one beam; every part
//     of a vehicle spans several. (Charron et al. 2018 and Kurup & Bos 2021 remove snow from
//     lidar clouds by the same sparsity: weather returns have no near neighbours.)
//   - Road visibility: the share of the lane's road beams that read the road on idle scans,
//     as a running mean. A scan is "clear" (the tailgating split) when the share seen reaches
//     clear_fraction·min(1, visibility / reference): unchanged on a dry road, lower when rain,
//     snow or a dirty screen hide part of the road on every scan.
// Portable, no allocation: the filter works in place on the front end's per-beam buffers.
#pragma once
#include <cstddef>
#include <cstdint>
#include <span>

#include "avc/common/geometry.hpp"

namespace avc::cloud {

struct ScanRobustnessConfig {
  bool drop_isolated = true;           ///< ignore foreground beams without a foreground neighbour
  std::uint16_t neighbour_beams = 2;   ///< how many beams either side count as neighbours
  float max_range_gap_m = 0.2f;        ///< a neighbour's range must be this close (m)
  bool adapt_clear = true;             ///< scale clear_fraction by the measured road visibility
  float visibility_reference = 0.95f;  ///< visibility at or above which nothing changes
  float visibility_rate = 0.01f;       ///< weight of an idle scan in the visibility's running mean
  float min_clear_fraction = 0.3f;     ///< the adapted clear fraction never goes below this
  /// Weather: when the idle scans' isolated foreground beams average at least this many per
  /// scan, vehicles closed meanwhile also drop isolated returns from their clouds (a raindrop
  /// in front of a vehicle would otherwise count as its top or width); 0 = always.
  float weather_isolated_per_scan = 0.2f;
  /// In that case a cloud point needs this many neighbours (within neighbour_beams, ranges
  /// within max_range_gap_m): two drops side by side are not a vehicle's top either.
  std::uint16_t cloud_min_neighbours = 2;
  /// ... but only within this range of the scanner (m): farther, cloud_min_neighbours_far. The
  /// particles are near the front screen (docs/simulator.md: in 25 mm/h rain 2.1 % of the beams
  /// read a drop at 0.7-2 m, 0.01 % beyond), while a far silhouette edge with a screen dropout
  /// beside it has one neighbour only (two eroded a van 5-14 cm narrow in rain).
  float cloud_near_range_m = 2.0f;
  std::uint16_t cloud_min_neighbours_far = 1;
};

/// The neighbours a cloud point at range r_m needs in weather (cloud_min_neighbours near the
/// scanner, cloud_min_neighbours_far beyond cloud_near_range_m).
inline std::uint16_t cloud_min_neighbours_at(const ScanRobustnessConfig& cfg, float r_m) {
  return r_m < cfg.cloud_near_range_m ? cfg.cloud_min_neighbours : cfg.cloud_min_neighbours_far;
}

/// True if beam b's valid range has fewer than `min_neighbours` valid neighbours within
/// cfg.neighbour_beams whose ranges are within cfg.max_range_gap_m (a raindrop, a snowflake).
bool isolated_return(const ScanRobustnessConfig& cfg, std::span<const float> ranges_m, std::size_t b,
                     std::uint16_t min_neighbours);

/// Clears foreground flags (fg[b] != 0) of beams that have no foreground neighbour within
/// cfg.neighbour_beams whose range is within cfg.max_range_gap_m. @return beams cleared.
std::uint32_t drop_isolated_foreground(const ScanRobustnessConfig& cfg, std::span<const float> ranges_m,
                                       std::span<std::uint8_t> fg);

/// Sums of a scan's foreground beams (what the segmenter keeps per scan).
struct ForegroundSummary {
  std::uint32_t n = 0;
  float max_z_m = 0.f;
  double sum_y_m = 0.0;
  float max_y_m = 0.f;
};
ForegroundSummary summarize_foreground(std::span<const float> ranges_m, std::span<const std::uint8_t> fg,
                                       std::span<const PointXYZ> dir, const PointXYZ& origin);

/// Running share of the lane's road beams that read the road while the lane is empty.
class RoadVisibility {
 public:
  explicit RoadVisibility(const ScanRobustnessConfig& cfg) : cfg_(cfg) {}
  /// One idle, unoccupied scan: `seen` of `total` road beams read the road, `isolated`
  /// foreground beams were ignored.
  void update(std::uint32_t seen, std::uint32_t total, std::uint32_t isolated);
  float visibility() const { return vis_; }
  /// Isolated foreground beams per idle scan (running mean).
  float isolated_per_scan() const { return iso_; }
  /// Rain or snow: see ScanRobustnessConfig::weather_isolated_per_scan.
  bool weather() const { return iso_ >= cfg_.weather_isolated_per_scan; }
  /// The clear fraction to use instead of `clear_fraction`.
  float clear_fraction(float clear_fraction) const;

 private:
  ScanRobustnessConfig cfg_;
  float vis_ = 1.f;
  float iso_ = 0.f;
};

}  // namespace avc::cloud
