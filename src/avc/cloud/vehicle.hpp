// One segmented, registered vehicle: its cloud in the vehicle frame, the organised (scan, beam)
// index of every point, its times, measurements and diagnostics. Storage is sized once from
// FrontEndCapacity; the caller owns a Vehicle and reuses it for every pop_vehicle().
//
// Vehicle frame (common/geometry.hpp): the lane frame shifted along x so that x = 0 is the
// vehicle's front when it entered the scan plane (its first scan); the vehicle extends towards
// -x (a point seen after the front travelled D metres is at x = x_lane - D, so x is in
// about [-length, 0]); y and z are the lane frame's (z = 0 is the nominal road surface).
#pragma once
#include <array>
#include <cstddef>
#include <cstdint>
#include <limits>

#include "avc/cloud/front_end_config.hpp"
#include "avc/common/fixed_vector.hpp"
#include "avc/common/geometry.hpp"
#include "avc/speed/speed_source.hpp"

namespace avc::cloud {

/// Bins of the height profile (front = bin 0).
inline constexpr std::size_t kHeightProfileBins = 16;

/// Axles reported per vehicle at most (more are counted but not listed).
inline constexpr std::size_t kMaxAxles = 12;

/// What the axle detector found on one vehicle.
struct AxleMeasurements {
  std::uint8_t axles = 0;         ///< axles whose wheels touch the road (twin tyres count once)
  std::uint8_t raised_axles = 0;  ///< lifted axles, clear of the road (not in `axles`)
  /// Distance of each grounded axle from the vehicle's front (m), ascending; first `axles`
  /// entries (at most kMaxAxles).
  std::array<float, kMaxAxles> positions_m{};
  std::array<float, kMaxAxles> raised_positions_m{};  ///< same for the raised axles
  /// Highest point above the road within ±axle_window_m of the first axle (m); NaN without axles.
  float height_over_first_axle_m = std::numeric_limits<float>::quiet_NaN();
  std::uint16_t sections = 0;  ///< cross-sections with a near-side wall
  bool truncated = false;      ///< more axles than kMaxAxles (the rest are not listed)
};

/// A towed trailer (trailer_detector.hpp): the vehicle's points, length and class are the
/// towing vehicle's; the axles (axles.axles) count both.
struct TrailerMeasurements {
  bool present = false;
  float length_m = std::numeric_limits<float>::quiet_NaN();  ///< the trailer's own length (m)
  std::uint8_t axles = 0;  ///< grounded axles behind the gap (included in AxleMeasurements::axles)
  float gap_m = 0.f;       ///< between the towing vehicle's rear and the trailer's front (m)
  bool semitrailer = false;  ///< a tractor's semitrailer (fifth wheel): points, length and class
                             ///< are the whole combination's
};

/// Position of a point in the vehicle's range image (scans × beams, scan-major).
struct GridIndex {
  std::uint16_t scan = 0;  ///< row: 0 = the vehicle's first scan
  std::uint16_t beam = 0;  ///< column: beam index of the scan (ScanLayout::beam_deg)
};

/// The road plane n·p + d = 0 with n the upward unit normal (lane / vehicle frame: same y, z).
struct RoadPlane {
  float nx = 0.f, ny = 0.f, nz = 1.f;
  float d = 0.f;
  std::uint32_t inliers = 0;  ///< road points supporting it
  bool fallback = false;      ///< true: RANSAC found no plane; z = 0 was used
  /// Signed height of p above the plane (m).
  float height(const PointXYZ& p) const { return nx * p.x + ny * p.y + nz * p.z + d; }
};

/// Geometric features for the classifier (docs/cloud.md, "Measurements").
struct VehicleMeasurements {
  float length_m = 0.f;  ///< front-to-back extent over the beams + the mean end sampling gaps
  float width_m = 0.f;   ///< q90 over the occupied scans of each scan's robust y extent
  float height_m = 0.f;  ///< highest occupied scan top (non-isolated) above the road plane
  /// Robust top height (m above the road) in 16 equal bins of the length, bin 0 at the front;
  /// bins no scan fell in are linearly interpolated from their neighbours.
  std::array<float, kHeightProfileBins> height_profile_m{};
  float lateral_m = 0.f;             ///< median over the occupied scans of their y-extent midpoints (m)
  float speed_mps = 0.f;             ///< mean speed used for registration (m/s)
  float scan_period_s = 0.f;         ///< mean time between the vehicle's scans (s)
  std::uint16_t occupied_scans = 0;  ///< scans with at least min_scan_points vehicle points
};

/// What went wrong or was cut, per vehicle.
struct VehicleDiagnostics {
  bool truncated = false;                   ///< longer than max_scans_per_vehicle: later scans not stored
  std::uint32_t scans_truncated = 0;        ///< scans seen but not stored
  std::uint32_t points_dropped = 0;         ///< points beyond max_points_per_vehicle
  std::uint32_t points_cropped = 0;         ///< valid points outside the lane crop
  std::uint32_t points_road = 0;            ///< points removed as road (on or below the plane)
  std::uint32_t points_static = 0;          ///< points removed as static scene (kerb, barrier: static_scene.hpp)
  std::uint32_t speed_samples_dropped = 0;  ///< samples the PassSpeed storage refused
  bool speed_fallback = false;              ///< the source had no estimate; fallback_speed_mps was used
  bool registration_fallback = false;       ///< IntegrateSamples asked but no samples: mean used
  std::uint32_t points_isolated = 0;        ///< isolated returns dropped (rain, snow: weather_filter)
  std::uint32_t points_repaired = 0;        ///< weather: particles and dropouts replaced (weather_repair.hpp)
  bool weather_filter = false;              ///< rain or snow was detected: isolated returns dropped
  std::uint32_t points_companion = 0;       ///< points of a pedestrian beside the vehicle, removed
};

struct Vehicle {
  Vehicle() = default;
  /// Sizes every buffer (start-up only).
  explicit Vehicle(const FrontEndCapacity& cap)
      : points(cap.max_points_per_vehicle),
        grid(cap.max_points_per_vehicle),
        scan_t_ns(cap.max_scans_per_vehicle),
        scan_x_m(cap.max_scans_per_vehicle) {}

  std::uint32_t seq = 0;        ///< running vehicle number of the front end (0, 1, ...)
  std::int64_t t_start_ns = 0;  ///< receive time of the first scan in which it was seen
  std::int64_t t_end_ns = 0;    ///< receive time of the last scan in which it was seen
  std::uint16_t n_scans = 0;    ///< rows of the range image (stored scans)
  std::uint16_t n_beams = 0;    ///< columns (beams per scan)

  FixedVector<PointXYZ> points;         ///< vehicle points (road removed), vehicle frame, row-major order
  FixedVector<GridIndex> grid;          ///< grid[i] = (scan, beam) of points[i]
  FixedVector<std::int64_t> scan_t_ns;  ///< per row: receive time (ns)
  FixedVector<float> scan_x_m;          ///< per row: registration offset -D(t) applied to that scan (m)

  RoadPlane road;
  VehicleMeasurements measurements;
  speed::SpeedSourceKind speed_kind = speed::SpeedSourceKind::None;
  speed::SpeedQuality speed_quality;  ///< the speed source's support for its answer
  RegistrationMode registration = RegistrationMode::AccumulatedMean;
  VehicleDiagnostics diagnostics;
  AxleMeasurements axles;  ///< axle_detector.hpp (before road removal)
  TrailerMeasurements trailer;
  ReversalResult reversal;  ///< it stopped in the plane and backed out (reversal.hpp): not a pass
};

}  // namespace avc::cloud
