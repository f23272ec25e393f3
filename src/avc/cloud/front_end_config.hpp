// Configuration of the laser front end: scans -> segmented, registered vehicle clouds.
// One struct per stage, aggregated in FrontEndConfig (style G3). Every buffer is sized from
// FrontEndCapacity at construction. Defaults follow Gómez et al. 2015 where it says something
// (2.75 m mount, 7 m distance filter, d = 0.98453·L + 15.233 mm, RANSAC road removal,
// accumulated-mean registration) and docs/cloud.md otherwise.
#pragma once
#include <cstdint>

#include "avc/cloud/companion_filter.hpp"
#include "avc/cloud/range_calibration.hpp"
#include "avc/cloud/reversal.hpp"
#include "avc/cloud/scan_robustness.hpp"
#include "avc/cloud/scanner_geometry.hpp"
#include "avc/cloud/stationary.hpp"
#include "avc/cloud/weather_repair.hpp"

namespace avc::cloud {

/// The monitored lane, in the lane frame (common/geometry.hpp).
struct LaneConfig {
  float near_edge_m = 1.0f;   ///< y of the lane's edge on the scanner's side (m)
  float width_m = 3.5f;       ///< lane width (m); the far edge is near_edge_m + width_m
  float margin_m = 0.3f;      ///< foreground and the cloud crop extend this far beyond both edges (m)
  float max_height_m = 4.8f;  ///< points higher than this are ignored (m)
};

/// The per-beam model of the empty lane.
struct BackgroundConfig {
  std::uint32_t learn_scans = 10;        ///< scans at start whose per-beam median is the background
  float min_valid_fraction = 0.5f;       ///< a beam valid in fewer learning scans has no background (+inf)
  float foreground_threshold_m = 0.15f;  ///< foreground: closer than the background by more than this (m)
  float update_rate = 0.02f;             ///< weight of a matching reading in the background's running mean
  std::uint32_t relearn_scans = 25;      ///< a beam reading consistently farther (or newly returning
                                         ///< outside the vehicle gates) this many scans adopts the reading
  std::uint32_t absorb_scans = 4500;     ///< a beam foreground this many consecutive scans is absorbed
                                         ///< into the background (a static object); 0 = never
};

/// Vehicle start / end / split / minimum-size rules (docs/cloud.md, "Segmentation").
struct SegmenterConfig {
  float min_point_height_m = 0.2f;         ///< a foreground beam's point must be this high above z = 0 (m)
  std::uint16_t min_foreground_beams = 3;  ///< foreground beams for a scan to be "occupied"
  std::uint16_t start_scans = 2;           ///< consecutive occupied scans that start a vehicle
  std::uint16_t end_scans = 3;             ///< consecutive unoccupied scans that end it
  std::uint16_t split_clear_scans = 1;     ///< consecutive *clear* scans (road seen across the lane)
                                           ///< that end it: the tailgating split
  float clear_fraction = 0.85f;            ///< share of the lane's road beams that must read background
                                           ///< for an unoccupied scan to be clear
  std::uint16_t min_scans = 2;             ///< vehicles seen in fewer occupied scans are rejected
  std::uint32_t min_points = 30;           ///< vehicles with fewer foreground points are rejected
  float min_height_m = 0.5f;               ///< vehicles lower than this (max foreground z) are rejected (m)
};

/// How scans are placed along the lane.
enum class RegistrationMode : std::uint8_t {
  AccumulatedMean = 0,  ///< x = -v_mean·(t - t_first): Gómez et al. 2015 §2.1 (registers better)
  IntegrateSamples,     ///< x = -∫ v(t) dt over the source's samples (falls back to the mean)
};
constexpr const char* to_string(RegistrationMode m) {
  return m == RegistrationMode::AccumulatedMean ? "accumulated-mean" : "integrate-samples";
}

struct RegistrationConfig {
  RegistrationMode mode = RegistrationMode::AccumulatedMean;  ///< see RegistrationMode
  float fallback_speed_mps = 0.f;      ///< used (kind Configured) when the source has no estimate;
                                       ///< 0 = drop the vehicle (counted)
  float min_speed_mps = 0.1f;          ///< slower mean speeds are unusable (m/s)
  float max_speed_mps = 60.f;          ///< faster mean speeds are unusable (m/s)
  float rotation_period_s = 0.01332f;  ///< LMS200 mirror turn (75 Hz). Beam i of a scan is taken
                                       ///< at (i mod turns)·T + theta_i/360·T after the scan starts
                                       ///< (turns = 100 / resolution_cdeg, interlaced; TL §3.4) and is
                                       ///< registered at that time; 0 = every beam at the scan's time
};

/// RANSAC road-plane removal (Gómez et al. 2015 §2.2; Fischler & Bolles 1981), then least squares.
struct RoadRemovalConfig {
  std::uint32_t seed = 20150220u;      ///< PRNG seed (xorshift32), reset for every vehicle
  std::uint16_t max_iterations = 100;  ///< RANSAC hypotheses
  float distance_threshold_m = 0.06f;  ///< inlier band; points below plane + this are removed (m)
  float search_band_m = 0.3f;          ///< road candidates: |z| below this (lane frame) (m)
  float max_tilt_deg = 10.f;           ///< hypotheses tilted more than this from horizontal are rejected
  std::uint32_t min_inliers = 20;      ///< fewer: fall back to the plane z = 0 (counted)
  bool refine = true;                  ///< least-squares refit z = a·x + b·y + c on the inliers
  /// Also drop the static scene inside the crop (kerb, barrier, posts): points whose beam reads
  /// its background where that background is more than distance_threshold_m above the road
  /// plane (static_scene.hpp; docs/cloud.md, "Static scene"). false = keep them (before issue 10).
  bool remove_static = true;
};

/// Vehicle measurements for the classifier (docs/cloud.md, "Measurements").
struct MeasureConfig {
  float width_quantile = 0.9f;          ///< width = this quantile, over the occupied scans, of each
                                        ///< scan's y extent (second-smallest to second-largest y)
  float height_quantile = 1.0f;         ///< height = this quantile of the scans' top heights above
                                        ///< the road plane (1 = the highest scan top)
  std::uint16_t min_scan_points = 3;    ///< a scan with fewer vehicle points does not count for length
  float isolation_m = 0.25f;            ///< a point farther than this from both beam neighbours is
                                        ///< isolated: ignored for top, width and lateral position (m)
  float max_edge_correction_m = 0.15f;  ///< cap of the half-beam-step edge correction (m)
  bool length_end_correction = true;    ///< add the mean travel between an end and its nearest
                                        ///< sample, at each end (measurements.hpp)
  float min_length_m = 1.2f;            ///< shorter objects are rejected (pedestrians) (m); 0 = off
  /// An object shorter than min_length_m at its speed but at least this wide (wider than a
  /// pedestrian or a bike: the width does not depend on the speed) is a vehicle whose speed was
  /// wrong (a camera track that measured ~0): it is registered again with
  /// registration.fallback_speed_mps instead of being dropped (counted: vehicles_respeeded,
  /// speed_fallbacks) (m); 0 = off.
  float respeed_min_width_m = 1.2f;
};

/// Axle detector settings (axle_detector.hpp, docs/cloud.md "Axles").
struct AxleConfig {
  bool enabled = true;
  float road_band_m = 0.05f;           ///< returns lower than this above the road plane are road (m)
  float side_max_height_m = 1.2f;      ///< the near-side wall is found among returns up to this height (m)
  float wall_band_m = 0.25f;           ///< returns within this of the nearest one (in y) are the wall (m)
  float under_margin_m = 0.015f;       ///< a return this far beyond the wall's lowest point passed under it (m)
  float confirm_max_dy_m = 0.05f;      ///< the wall's lowest return needs a beam neighbour this close
                                       ///< across (m): 0.1 took sill-edge mixed pixels for tyres
  float foot_max_dy_m = 0.02f;         ///< ... or a lower return (the face's foot) this close across (m) ...
  float foot_min_height_m = 0.01f;     ///< ... at least this high (m); foot_max_dy_m 0: off
  float contact_max_height_m = 0.19f;  ///< lowest wall return of a wheel on the road: at most this (m)
  float combine_m = 0.07f;             ///< cross-sections this close along the lane are judged together (m)
  float merge_gap_m = 0.2f;            ///< wheel runs closer than this are one axle (m)
  float bridge_max_gap_m = 0.06f;      ///< one record inside a run whose beam under passed at most this
  float bridge_max_m = 0.45f;          ///< high (m) and whose neighbours are this close keeps the run (m)
  float min_from_front_m = 0.15f;      ///< a grounded run ending closer to the front is a bumper (m)
  float min_spacing_m = 0.5f;          ///< axles closer than this are one axle (twin/duplicate runs) (m)
  float raised_min_dip_m = 0.10f;      ///< a raised tyre's lowest point is this far below the underside
                                       ///< either side of it (m)
  float raised_max_height_m = 0.40f;   ///< ... and at most this high (m)
  float raised_max_span_m = 1.1f;      ///< ... over at most this length (m)
  float axle_window_m = 0.3f;          ///< height_over_first_axle_m window half-length (m)
};

/// Trailer detection (trailer_detector.hpp, docs/cloud.md "Trailers").
struct TrailerConfig {
  bool enabled = true;
  std::uint16_t max_bar_points = 8;  ///< a gap scan has at most this many points ...
  float bar_min_height_m = 0.25f;    ///< ... all between these heights ...
  float bar_max_height_m = 1.1f;
  float bar_max_width_m = 0.35f;       ///< ... within this lateral extent (m)
  std::uint16_t min_body_points = 12;  ///< scans with at least this many points are body
  std::uint16_t max_stray_rows = 2;    ///< sparse rows that are no bar, in a row, inside a bar run
  std::uint16_t thin_bar_points = 4;   ///< ... allowed when most bar rows have at most this many points
  float min_gap_m = 0.15f;             ///< gap length along the lane (m)
  float max_gap_m = 2.5f;
  float min_front_m = 2.0f;    ///< the towing vehicle is at least this long (m)
  float min_trailer_m = 1.0f;  ///< the trailer is at least this long (m)
  // Tractor + semitrailer (no tow bar; trailer_detector.cpp find_semitrailer):
  bool semitrailers = true;
  float semi_cab_min_height_m = 2.2f;  ///< cab rows reach at least this high (m) ...
  float semi_min_cab_m = 0.5f;         ///< ... over at least this length (m)
  float semi_gap_max_height_m = 1.5f;  ///< rows between cab and semitrailer (chassis, fifth wheel) stay below (m)
  float semi_rise_m = 0.2f;            ///< the semitrailer's front rises this far above them (m)
  float semi_floor_min_m = 0.9f;       ///< a cab row reaches lower than this (higher: a body riding high) (m)
  float semi_min_trailer_m = 10.0f;    ///< the semitrailer is at least this long (a rigid truck's box is shorter) (m)
};

/// Start-up sizes. Exceeding any is counted and flagged, never written past. The defaults are
/// sized from the worst case avcd must take whole (docs/avcd.md, "Memory budget"): a 13.5 m bus
/// slow enough to fill the 1024 rows (0.5 m/s; at walking pace, 1 m/s, it is about 520 scans
/// at 37.5 Hz), with up to ~140 points per scan inside the lane crop (~107 on the bus, the rest
/// road until RANSAC removes it; the simulator's 13.35 m bus at 2 km/h: 905 scans, ~113 k).
/// Buffers are reserved, not touched: a page is resident only once a vehicle writes it.
struct FrontEndCapacity {
  std::uint32_t max_scans_per_vehicle = 1024;     ///< rows of a vehicle's range image; longer: truncated
  std::uint32_t max_points_per_vehicle = 147456;  ///< points of a vehicle cloud (lane crop, before road
                                                  ///< removal); more: dropped. 1024 rows x 144 points
  std::uint16_t max_pending_vehicles = 2;        ///< completed vehicles waiting for pop_vehicle()
  std::uint32_t max_speed_samples = 4096;        ///< PassSpeed storage
};

struct FrontEndConfig {
  ScanLayout layout;        ///< the scans' variant (full scans only)
  MountPose mount;          ///< scanner pose (scanner_geometry.hpp)
  RangeDecodeConfig range;  ///< measuring mode, calibration, distance filter
  LaneConfig lane;
  BackgroundConfig background;
  SegmenterConfig segmenter;
  RegistrationConfig registration;
  RoadRemovalConfig road;
  MeasureConfig measure;
  AxleConfig axles;
  TrailerConfig trailer;
  FrontEndCapacity capacity;
  ScanRobustnessConfig robust;  ///< rain, snow, a dirty screen (scan_robustness.hpp)
  StationaryConfig stationary;  ///< vehicles standing in the plane (stationary.hpp)
  CompanionConfig companion;    ///< pedestrians beside a vehicle (companion_filter.hpp)
  WeatherRepairConfig repair;   ///< particles and dropouts in a vehicle cloud (weather_repair.hpp)
  ReversalConfig reversal;      ///< a vehicle that backs out of the plane (reversal.hpp)

  /// @return nullptr if usable, else a sentence naming the first bad field.
  const char* validate() const;
};

}  // namespace avc::cloud
