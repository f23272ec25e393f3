// The rows of the image in which a vehicle can appear, from the camera model and the lane
// (docs/camera.md "Cost on the board"): the background model and its mask need not cover road
// nearer to the camera than the lane, or sky above the tallest vehicle. Computed once at
// configure() from the calibration (no pixel is hard-coded).
#pragma once

#include "avc/vision/camera_model.hpp"

namespace avc::vision {

/// The space vehicles occupy, lane frame: y in [y_min_m, y_max_m] (the lane's edges and a margin),
/// heights 0 .. z_max_m, any x. y_max_m <= y_min_m: not set.
struct LaneVolume {
  double y_min_m = 0.0;
  double y_max_m = 0.0;
  double z_max_m = 4.8;
  bool set() const { return y_max_m > y_min_m; }
};

/// The lane's space from its near edge and width, a margin beyond both edges and the tallest
/// vehicle's height (avcd: [lane] near_edge_m, width_m, margin_m, max_height_m).
inline LaneVolume lane_volume(double near_edge_m, double width_m, double margin_m, double max_height_m) {
  return {near_edge_m - margin_m, near_edge_m + width_m + margin_m, max_height_m};
}

/// Full-frame rows [*first, *end) within [v0, v1) in which a pixel of columns [u0, u1) (sampled
/// every 4 px and the last) sees into `vol`: its ray meets the box in front of the camera and
/// above the road. false when none does, or for a nominal model (no pose).
bool rows_seeing(const CameraModel& m, const LaneVolume& vol, int u0, int u1, int v0, int v1, int* first, int* end);

}  // namespace avc::vision
