// VisionConfig fields set from text ("key=value"), for trying a parameter without rebuilding:
// bench-camera --set KEY=VALUE and AVC_VISION_SET="k=v,k=v" in vision_sim_test (test aids only;
// avcd has its own [camera] keys). Numbers only; booleans as 0/1.
#pragma once
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

#include "avc/vision/speed_estimator.hpp"

namespace avc::test {

struct VisionKey {
  const char* name;
  void (*set)(avc::vision::VisionConfig&, double);
};

#define AVC_VISION_KEY(field)                                                                            \
  VisionKey {                                                                                            \
#field, [](avc::vision::VisionConfig & c, double v) { c.field = static_cast<decltype(c.field)>(v); } \
  }
inline const VisionKey kVisionKeys[] = {
    AVC_VISION_KEY(mog2_history),
    AVC_VISION_KEY(mog2_var_threshold),
    AVC_VISION_KEY(mog2_detect_shadows),
    AVC_VISION_KEY(foreground_decimation),
    AVC_VISION_KEY(open_kernel_px),
    AVC_VISION_KEY(close_kernel_px),
    AVC_VISION_KEY(min_blob_area_px),
    AVC_VISION_KEY(max_blobs),
    AVC_VISION_KEY(max_features),
    AVC_VISION_KEY(min_features),
    AVC_VISION_KEY(redetect_interval_frames),
    AVC_VISION_KEY(feature_quality),
    AVC_VISION_KEY(feature_min_distance_px),
    AVC_VISION_KEY(feature_block_size),
    AVC_VISION_KEY(feature_margin_px),
    AVC_VISION_KEY(detect_on_motion),
    AVC_VISION_KEY(motion_dilate_px),
    AVC_VISION_KEY(lk_window_px),
    AVC_VISION_KEY(lk_max_level),
    AVC_VISION_KEY(lk_max_iterations),
    AVC_VISION_KEY(lk_epsilon),
    AVC_VISION_KEY(exposure_time_constant_s),
    AVC_VISION_KEY(foreground_subsample),
    AVC_VISION_KEY(mog2_mixtures),
    AVC_VISION_KEY(mog2_opencv),
    AVC_VISION_KEY(background_update_interval),
    AVC_VISION_KEY(lane_band),
    AVC_VISION_KEY(lane_band_margin_px),
};
#undef AVC_VISION_KEY

/// Applies one "key=value". @return false for an unknown key or no '='.
inline bool apply_vision_override(const char* kv, avc::vision::VisionConfig* cfg) {
  const char* eq = std::strchr(kv, '=');
  if (!eq) return false;
  const std::string key(kv, eq);
  for (const VisionKey& k : kVisionKeys) {
    if (key == k.name) {
      k.set(*cfg, std::atof(eq + 1));
      return true;
    }
  }
  return false;
}

/// Applies AVC_VISION_SET ("k=v,k=v"), if set; prints what it applied. @return false on a bad entry.
inline bool apply_vision_overrides_from_env(avc::vision::VisionConfig* cfg) {
  const char* env = std::getenv("AVC_VISION_SET");
  if (!env || !*env) return true;
  std::string all(env);
  std::size_t start = 0;
  while (start <= all.size()) {
    const std::size_t end = std::min(all.find(',', start), all.size());
    const std::string kv = all.substr(start, end - start);
    if (!kv.empty() && !apply_vision_override(kv.c_str(), cfg)) {
      std::fprintf(stderr, "AVC_VISION_SET: unknown entry '%s'\n", kv.c_str());
      return false;
    }
    start = end + 1;
  }
  std::printf("AVC_VISION_SET: %s\n", env);
  return true;
}

}  // namespace avc::test
