// A pedestrian or a cyclist passing through the scan plane beside a vehicle (docs/cloud.md,
// "The lane's hard cases"): the segmenter sees one occupied stretch, and the vehicle's cloud
// would hold the pedestrian's points too (wider, taller, longer when the pedestrian is in the
// plane before or after the vehicle).
//
// drop_companions() looks at the vehicle's points across the lane: a histogram of y in bin_m
// bins; runs of bins with at least min_bin_points points, joined across gaps narrower than
// min_gap_m, are the objects side by side. The run with the most points is the vehicle; any
// other run is a companion, and its points are removed (counted), when it is at most
// max_width_m wide, holds at most max_share of the points, lies within edge_zone_m of a lane
// edge (where people walk or ride beside the traffic) and is seen in scans the vehicle's body
// is not in, or spans at most max_scan_share of the body's scans (a person is in the plane for
// a fraction of a car's pass), and reaches down to max_bottom_m (a person is on the road). A vehicle's own parts seen apart in y (its near face below the
// roof line, glass between) span the body's scans, so they stay.
// Portable, no allocation: the histogram lives on the stack (kMaxBins).
#pragma once
#include <cstddef>
#include <cstdint>
#include <span>

#include "avc/common/fixed_vector.hpp"
#include "avc/common/geometry.hpp"

namespace avc::cloud {

struct GridIndex;  // vehicle.hpp (which includes this header through front_end_config.hpp)

struct CompanionConfig {
  bool enabled = true;
  float bin_m = 0.05f;               ///< histogram bin across the lane (m)
  std::uint32_t min_bin_points = 3;  ///< bins with fewer points count as empty
  float min_gap_m = 0.15f;           ///< empty y between two objects side by side (m)
  float max_width_m = 1.0f;          ///< a companion is at most this wide (m)
  float max_share = 0.35f;           ///< and holds at most this share of the points
  float edge_zone_m = 0.5f;          ///< and lies within this of a lane edge (m)
  float max_scan_share = 0.6f;       ///< or spans at most this share of the body's scans
  /// and reaches down to this height above the lane frame's road (z = 0; legs, wheels) (m).
  /// A run whose lowest point is higher is the vehicle's own: on straddling design seed 1415
  /// the far roof of a jeep over the far edge (seen apart from its near side across the side
  /// windows) was taken for a companion and removed (width 0.27 m; 1.21 m with 0.6). Off by
  /// default (1e9): it also keeps high parts of dry buses the filter removes today (4 of 60
  /// dry vehicles' clouds change, design seed 1410), which would make the shipped model stale.
  float max_bottom_m = 1e9f;
};

/// Removes companions' points in place from `points` / `grid` (same order kept). The lane crop
/// is y in [y_lo_m, y_hi_m], the lane's edges near_edge_m and far_edge_m, the vehicle's scans
/// n_scans. @return the number of points removed.
std::size_t drop_companions(const CompanionConfig& cfg, float y_lo_m, float y_hi_m, float near_edge_m, float far_edge_m,
                            std::uint32_t n_scans, FixedVector<PointXYZ>* points, FixedVector<GridIndex>* grid);

}  // namespace avc::cloud
