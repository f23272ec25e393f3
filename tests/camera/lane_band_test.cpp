// The rows the background model covers (lane_band.hpp): from the camera pose and the lane's space.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>

#include "avc/vision/lane_band.hpp"
#include "avc/vision/speed_estimator.hpp"

namespace {

using namespace avc::vision;

constexpr double kDeg = 3.14159265358979323846 / 180.0;

// The simulator's camera (avc-sim session scene.json): 2.82 m high at y = 12.5 m, looking back
// across the lane (yaw -90) 11.5 deg down; the lane from y = 1.0 m, 3.5 m wide, margin 0.3 m.
CameraModel sim_camera(double pitch_deg) {
  return side_plane_model(820.0, 820.0, 319.5, 159.5, {0.0, 12.5, 2.82}, -90.0, pitch_deg, 0.0, 3.65);
}

TEST(LaneBand, EndsAtTheRowWhereTheLanesFarSideMeetsTheRoad) {
  const LaneVolume vol = lane_volume(1.0, 3.5, 0.3, 4.8);
  int first = -1, end = -1;
  ASSERT_TRUE(rows_seeing(sim_camera(11.5), vol, 0, 640, 0, 320, &first, &end));
  EXPECT_EQ(first, 0);  // the top row sees the far part of the lane below 4.8 m
  // Below the row of the road at the far edge + margin (y = 4.8 m, 7.7 m from the camera) every
  // ray meets the road nearer to the camera than the lane. Rows are parallel to the lane here.
  const double v_edge = 159.5 + 820.0 * std::tan(std::atan(2.82 / (12.5 - 4.8)) - 11.5 * kDeg);
  EXPECT_EQ(end, static_cast<int>(std::floor(v_edge)) + 1) << "v_edge " << v_edge;
  // Looking further down, more of the image is road in front of the lane.
  int first2 = -1, end2 = -1;
  ASSERT_TRUE(rows_seeing(sim_camera(20.0), vol, 0, 640, 0, 320, &first2, &end2));
  EXPECT_LT(end2, end - 100);
}

TEST(LaneBand, NoRowWhenTheCameraDoesNotSeeTheLane) {
  int first = -1, end = -1;
  EXPECT_FALSE(rows_seeing(sim_camera(-30.0), lane_volume(1.0, 3.5, 0.3, 1.0), 0, 640, 0, 320, &first, &end));
  CameraModel nominal;
  nominal.nominal_m_per_px = 0.02;
  EXPECT_FALSE(rows_seeing(nominal, lane_volume(1.0, 3.5, 0.3, 4.8), 0, 640, 0, 320, &first, &end));
  EXPECT_FALSE(rows_seeing(sim_camera(11.5), LaneVolume{}, 0, 640, 0, 320, &first, &end));  // not set
}

TEST(LaneBand, TheEstimatorCoversTheBandAndRefusesALaneOutOfView) {
  VisionConfig c;
  c.camera = sim_camera(11.5);
  c.lane = lane_volume(1.0, 3.5, 0.3, 4.8);
  c.lane_band = true;
  SpeedEstimator est;
  ASSERT_EQ(est.configure(c), avc::Status::Ok) << est.last_error();
  int first = -1, end = -1;
  est.foreground_rows(&first, &end);
  const double v_edge = 159.5 + 820.0 * std::tan(std::atan(2.82 / (12.5 - 4.8)) - 11.5 * kDeg);
  EXPECT_EQ(first, 0);
  EXPECT_EQ(end, static_cast<int>(std::floor(v_edge)) + 1 + c.lane_band_margin_px);
  c.lane_band = false;
  ASSERT_EQ(est.configure(c), avc::Status::Ok) << est.last_error();
  est.foreground_rows(&first, &end);
  EXPECT_EQ(first, 0);
  EXPECT_EQ(end, 320);
  c.lane_band = true;
  c.camera = sim_camera(-30.0);
  c.lane.z_max_m = 1.0;
  EXPECT_EQ(est.configure(c), avc::Status::InvalidArgument);
  EXPECT_NE(std::strstr(est.last_error(), "vision.lane"), nullptr) << est.last_error();
}

}  // namespace
