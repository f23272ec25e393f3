// FrontEndConfig::validate(): every stage's settings checked once, at start-up (docs/cloud.md).
#include "avc/cloud/front_end_config.hpp"

namespace avc::cloud {

const char* FrontEndConfig::validate() const {
  if (!layout.valid()) return "layout: angle_deg must be 180 or 100 and resolution_cdeg 100, 50 or 25 (25 only at 100)";
  if (!(mount.height_m > 0.0)) return "mount.height_m must be > 0";
  if (!(range.calibration.a > 0.0)) return "range.calibration.a must be > 0";
  if (!(range.max_range_m > range.min_range_m) || !(range.min_range_m >= 0.f))
    return "range: need 0 <= min_range_m < max_range_m";
  if (!(lane.width_m > 0.f) || !(lane.margin_m >= 0.f) || !(lane.max_height_m > 0.f))
    return "lane: width_m and max_height_m must be > 0, margin_m >= 0";
  if (background.learn_scans == 0) return "background.learn_scans must be >= 1";
  if (!(background.foreground_threshold_m > 0.f)) return "background.foreground_threshold_m must be > 0";
  if (!(background.update_rate >= 0.f && background.update_rate <= 1.f))
    return "background.update_rate must be in [0, 1]";
  if (background.relearn_scans == 0) return "background.relearn_scans must be >= 1";
  if (segmenter.start_scans == 0 || segmenter.end_scans == 0 || segmenter.split_clear_scans == 0)
    return "segmenter: start_scans, end_scans and split_clear_scans must be >= 1";
  if (segmenter.min_foreground_beams == 0) return "segmenter.min_foreground_beams must be >= 1";
  if (!(segmenter.clear_fraction > 0.f && segmenter.clear_fraction <= 1.f))
    return "segmenter.clear_fraction must be in (0, 1]";
  if (!(registration.min_speed_mps > 0.f) || !(registration.max_speed_mps > registration.min_speed_mps))
    return "registration: need 0 < min_speed_mps < max_speed_mps";
  if (!(registration.fallback_speed_mps >= 0.f)) return "registration.fallback_speed_mps must be >= 0";
  if (!(registration.rotation_period_s >= 0.f && registration.rotation_period_s < 1.f))
    return "registration.rotation_period_s must be in [0, 1)";
  if (road.max_iterations == 0) return "road.max_iterations must be >= 1";
  if (!(road.distance_threshold_m > 0.f) || !(road.search_band_m > 0.f))
    return "road: distance_threshold_m and search_band_m must be > 0";
  if (!(road.max_tilt_deg > 0.f && road.max_tilt_deg < 90.f)) return "road.max_tilt_deg must be in (0, 90)";
  const auto q_ok = [](float q) { return q >= 0.f && q <= 1.f; };
  if (!q_ok(measure.width_quantile) || !q_ok(measure.height_quantile))
    return "measure: width_quantile and height_quantile must be in [0, 1]";
  if (!(axles.road_band_m > 0.f) || !(axles.wall_band_m > 0.f) || !(axles.combine_m >= 0.f))
    return "axles: road_band_m and wall_band_m must be > 0, combine_m >= 0";
  if (!(trailer.min_gap_m >= 0.f && trailer.max_gap_m > trailer.min_gap_m))
    return "trailer: need 0 <= min_gap_m < max_gap_m";
  if (!(axles.confirm_max_dy_m > 0.f) || !(axles.contact_max_height_m > axles.road_band_m))
    return "axles: need confirm_max_dy_m > 0 and contact_max_height_m > road_band_m";
  if (capacity.max_scans_per_vehicle < 2 || capacity.max_scans_per_vehicle > 65535)
    return "capacity.max_scans_per_vehicle must be in [2, 65535]";
  if (capacity.max_points_per_vehicle == 0) return "capacity.max_points_per_vehicle must be >= 1";
  if (capacity.max_pending_vehicles == 0) return "capacity.max_pending_vehicles must be >= 1";
  if (!(robust.max_range_gap_m > 0.f) || !(robust.visibility_rate >= 0.f && robust.visibility_rate <= 1.f))
    return "robust: max_range_gap_m must be > 0 and visibility_rate in [0, 1]";
  if (!(stationary.change_m > 0.f) || !(stationary.max_changed_fraction >= 0.f))
    return "stationary: change_m must be > 0 and max_changed_fraction >= 0";
  if (!(companion.bin_m > 0.f)) return "companion.bin_m must be > 0";
  if (!(repair.max_pair_gap_m > 0.f) || !(repair.outlier_m > 0.f) || !(repair.temporal_gap_m > 0.f))
    return "repair: max_pair_gap_m, outlier_m and temporal_gap_m must be > 0 (weather.repair_*)";
  return nullptr;
}

}  // namespace avc::cloud
