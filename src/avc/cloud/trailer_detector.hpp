// Trailers (issue 12 §2; docs/cloud.md, "Trailers"): a vehicle and the trailer it tows pass as
// one segmented vehicle, because the tow bar's few returns keep the scans of the gap between them
// from looking empty or clear. This finds that gap in the registered cloud: scans with only a few
// low returns close together (the bar), after at least min_front_m of vehicle and before at
// least min_trailer_m of trailer. Two vehicles tailgating show empty scans in their gap instead
// (no bar), so they are never joined here. A tractor's semitrailer has no tow bar: it is found
// by its floor riding high right behind a tall cab (find_semitrailer in the .cpp; the combination
// stays one measured and classified body). No allocation; a pure function of the cloud.
#pragma once
#include <cstddef>
#include <span>

#include "avc/cloud/vehicle.hpp"

namespace avc::cloud {

struct TrailerFound {
  bool present = false;
  bool semitrailer = false;       ///< on a fifth wheel (no tow bar): the whole cloud stays the vehicle's
  std::size_t towing_points = 0;  ///< points[0 .. towing_points) are the towing vehicle's
  float gap_front_m = 0.f;        ///< distance from the front to the gap's start (m)
  float gap_end_m = 0.f;          ///< ... and to the trailer's front (m)
  float trailer_length_m = 0.f;   ///< the trailer's own length (m)
};

/// Records `t` in v->trailer (axles behind the gap: trailer axles) and keeps only the towing
/// vehicle's points in v->points (the part measured and classified).
void apply_trailer(const TrailerFound& t, Vehicle* v);

/// Looks for a tow-bar gap in a vehicle cloud (points after road removal, row-major).
/// turns: mirror turns per scan (each turn is a cross-section of its own).
TrailerFound find_trailer(const TrailerConfig& cfg, std::span<const PointXYZ> points, std::span<const GridIndex> grid,
                          const RoadPlane& road, std::size_t turns);

}  // namespace avc::cloud
