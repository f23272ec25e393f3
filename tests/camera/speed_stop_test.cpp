// CameraSpeedSource on slow stop-and-go passes (issue 15, third round; docs/camera.md "Speed
// tail, third round"): the stop bridge across a stop without a track, the chain's speed envelope
// against a ghost the vehicle leaves behind, the older track on a tie, and speed_quality.doubtful.
// The profiles are written out here (piecewise linear, 25 fps); the expected speeds are their
// exact ∫v dt / T.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <vector>

#include "avc/speed/camera_speed_source.hpp"
#include "camera/speed_fixtures.hpp"

namespace {

using avc::Status;
using namespace avc::speed;

using avc::speed::test::pass;
using avc::speed::test::track;

using avc::speed::test::samples;

// A bus brakes from 2 m/s at 2 m/s² (12 -> 13 s), stands until 17 s and pulls away at 1 m/s²;
// pass [10, 20] s: 4 + 1 + 0 + 4.5 = 9.5 m in 10 s, 0.95 m/s. Its first track loses its
// features at 12.8 s (0.4 m/s; the standing bus is absorbed), a new one starts as it pulls away
// (17.4 s, 0.4 m/s): no track for 4.6 s (avc-sim session --vehicles 16 --classes
// truck,van,bus,suv --motion stop_and_go --max-speed-kmh 12 --seed 9701, its 10th vehicle:
// +80 % before, the first track's 2.3 m/s standing for the whole pass).
double bus_v(double t) {
  if (t < 12.0) return 2.0;
  if (t < 13.0) return 2.0 - 2.0 * (t - 12.0);
  if (t < 17.0) return 0.0;
  return t - 17.0;
}

TEST(StopBridge, ATrackLessStopBetweenTwoSlowEndsIsBridgedAsStanding) {
  for (const float bridge : {1.5f, 0.f}) {
    CameraSpeedConfig cfg;
    cfg.stop_bridge_max_mps = bridge;
    CameraSpeedSource src(cfg);
    src.add_track(track(1, 9.0, 12.8, 1.f), samples(9.0, 12.8, bus_v));
    src.add_track(track(2, 17.4, 20.6, 1.f), samples(17.4, 20.6, bus_v));
    PassSpeed out(4);
    ASSERT_EQ(src.pass_speed(pass(10.0, 20.0), &out), Status::Ok);
    EXPECT_EQ(src.last_decision().track_id, 1);  // the most forward measurements
    if (bridge > 0.f) {
      EXPECT_NEAR(out.mean_speed_mps, 0.95f, 0.02f);
      // the bridged 4.6 s are not measured: coverage (12.8 - 10 + 20 - 17.4) / 10, doubtful
      EXPECT_NEAR(out.quality.coverage, 0.54f, 0.01f);
      EXPECT_TRUE(out.quality.doubtful);
    } else {
      EXPECT_GT(out.mean_speed_mps, 1.3f);  // the first track held 1 s, the rest left out
    }
  }
}

TEST(StopBridge, NotAcrossAGapWhereTheVehicleWasFast) {
  // 3 m/s throughout; tracks 9..12 s and 14..20 s: not a stop (both ends fast), so not bridged
  // as standing: the mean of what was measured (3 m/s), not 3 * 8 / 10
  CameraSpeedSource src;
  const auto v = [](double) { return 3.0; };
  src.add_track(track(1, 9.0, 12.0, 1.f), samples(9.0, 12.0, v));
  src.add_track(track(2, 14.0, 20.5, 1.f), samples(14.0, 20.5, v));
  PassSpeed out(4);
  ASSERT_EQ(src.pass_speed(pass(10.0, 20.0), &out), Status::Ok);
  EXPECT_NEAR(out.mean_speed_mps, 3.0f, 0.01f);
}

// A van at 3.33 m/s, pass [10, 11.7] s. Its track ends at 11.0 s; a ghost it leaves (the road it
// uncovered, foreground for a moment) starts at its speed and drops to 0 within 0.5 s (seed 9701
// session above, its 9th vehicle: -18.8 % before). The joint's measurement agrees, so the chain
// took the ghost; its later measurements leave the chain's tolerance (3 m/s² from the joint's
// speed), so the envelope refuses it and the van's last speed is held.
TEST(ChainEnvelope, AGhostThatDropsToZeroDoesNotContinueTheChain) {
  for (const bool envelope : {true, false}) {
    CameraSpeedConfig cfg;
    cfg.chain_speed_envelope = envelope;
    CameraSpeedSource src(cfg);
    src.add_track(track(1, 9.0, 11.0, 1.f), samples(9.0, 11.0, [](double) { return 3.33; }));
    src.add_track(track(2, 11.1, 12.5, 1.f), samples(11.1, 12.5, [](double t) { return std::max(0.0, 3.3 - 6.4 * (t - 11.1)); }));
    PassSpeed out(4);
    ASSERT_EQ(src.pass_speed(pass(10.0, 11.7), &out), Status::Ok);
    if (envelope) {
      EXPECT_NEAR(out.mean_speed_mps, 3.33f, 0.01f);
    } else {
      EXPECT_LT(out.mean_speed_mps, 3.0f);  // the ghost's fall averaged in
    }
  }
}

// speed_quality.doubtful: a fully measured constant pass is not; a pass whose end is held over
// a pull-away (the standing track ends, the vehicle drives off unmeasured) is.
TEST(SpeedQualityDoubtful, FlagsAnEndHeldOverAStop) {
  {
    CameraSpeedSource src;
    src.add_track(track(1, 9.0, 15.0, 1.f), samples(9.0, 15.0, [](double) { return 2.0; }));
    PassSpeed out(4);
    ASSERT_EQ(src.pass_speed(pass(10.0, 14.0), &out), Status::Ok);
    EXPECT_FALSE(out.quality.doubtful);
  }
  {
    // brakes to a stop at 12 s, stands until 13 s, pulls away at 2 m/s² until the pass ends at
    // 14.5 s; its track ends standing at 13.2 s
    const auto v = [](double t) { return t < 11.0 ? 2.0 : t < 12.0 ? 2.0 - 2.0 * (t - 11.0) : t < 13.0 ? 0.0 : 2.0 * (t - 13.0); };
    CameraSpeedSource src;
    src.add_track(track(1, 9.0, 13.2, 1.f), samples(9.0, 13.0, v));
    PassSpeed out(4);
    ASSERT_EQ(src.pass_speed(pass(10.0, 14.5), &out), Status::Ok);
    EXPECT_TRUE(out.quality.doubtful);
  }
}

// Two tracks with as many forward measurements in the pass, both still active (streamed, no
// blob area known): a bike pulling away from a stop (track 15, followed since it entered the
// view) and a track started as it pulled away on the road it uncovered (track 16, from 2.2 m/s
// falling; its samples streamed first each frame). avc-sim session --vehicles 12 --classes bike
// --motion stop_and_go --max-speed-kmh 12 --seed 9702, its 9th vehicle: -34.9 % on track 16.
TEST(PassMatching, ATieGoesToTheOlderTrack) {
  CameraSpeedSource src;
  const auto bike = [](double t) { return 1.8 * (t - 70.28); };
  const auto road = [](double t) { return 2.16 - 1.4 * (t - 70.93); };
  for (double t = 70.93; t < 72.1; t += 0.04) {
    const auto at = [t](double v) {
      TrackSample x;
      x.t_ns = static_cast<std::int64_t>(std::llround(t * 1e9));
      x.measured_mps = static_cast<float>(v);
      return x;
    };
    src.add_sample(16, at(road(t)));
    src.add_sample(15, at(bike(t)));
  }
  PassSpeed out(4);
  ASSERT_EQ(src.pass_speed(pass(71.06, 71.94), &out), Status::Ok);
  EXPECT_EQ(src.last_decision().track_id, 15);
  EXPECT_NEAR(out.mean_speed_mps, 1.8 * (0.5 * (71.06 + 71.94) - 70.28), 0.02);
}

// speed_quality.doubtful from the side plane: the laser's far side more than 2.6 m beyond the
// mean y of the vehicle's points (a truck that stood 3.5 s in the plane, avc-sim session
// --vehicles 24 --motion stop_and_go --max-speed-kmh 15 --seed 9703, its first vehicle: far side
// 4.49 m, mean y 1.74 m, its side 3.65 m).
TEST(SpeedQualityDoubtful, FlagsAFarSideWiderThanAVehicle) {
  CameraSpeedConfig cfg;
  cfg.rescale_with_laser = true;
  cfg.camera_y_m = 12.5f;
  for (const float far : {4.49f, 3.65f}) {
    CameraSpeedSource src(cfg);
    src.add_track(track(1, 9.0, 15.0, 1.f), samples(9.0, 15.0, [](double) { return 1.0; }));
    PassQuery q = pass(10.0, 14.0);
    q.lateral_m = 1.74f;
    q.far_side_y_m = far;
    PassSpeed out(4);
    ASSERT_EQ(src.pass_speed(q, &out), Status::Ok);
    EXPECT_EQ(out.quality.doubtful, far > 4.f) << far;
  }
}

}  // namespace
