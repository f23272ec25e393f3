// Speed module: the eq. 1 Kalman filter against a generic matrix Kalman filter (oracle), the
// accumulated mean, and the camera SpeedSource's matching and fallbacks.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <random>
#include <vector>

#include "avc/speed/accumulated_mean.hpp"
#include "avc/speed/camera_speed_source.hpp"
#include "avc/speed/kalman_cv.hpp"
#include "camera/speed_fixtures.hpp"
#include "support/alloc_counter.hpp"

namespace {

using avc::Status;
using namespace avc::speed;
using avc::speed::test::pass;
using avc::speed::test::track;

// --- Oracle: textbook Kalman filter with explicit matrices (long double, general products) ---
using M2 = std::array<std::array<long double, 2>, 2>;
M2 mul(const M2& a, const M2& b) {
  M2 c{};
  for (int i = 0; i < 2; ++i)
    for (int j = 0; j < 2; ++j)
      for (int k = 0; k < 2; ++k) c[i][j] += a[i][k] * b[k][j];
  return c;
}
M2 tr(const M2& a) { return {{{a[0][0], a[1][0]}, {a[0][1], a[1][1]}}}; }
M2 add(const M2& a, const M2& b) {
  return {{{a[0][0] + b[0][0], a[0][1] + b[0][1]}, {a[1][0] + b[1][0], a[1][1] + b[1][1]}}};
}

struct OracleKf {
  std::array<long double, 2> x{};
  M2 P{};
  long double q, r;
  void predict(long double dt) {
    const M2 F{{{1, dt}, {0, 1}}};
    const M2 Q{{{q * dt * dt * dt / 3, q * dt * dt / 2}, {q * dt * dt / 2, q * dt}}};  // eq. 1
    x = {x[0] + dt * x[1], x[1]};
    P = add(mul(mul(F, P), tr(F)), Q);
  }
  void update(long double z) {
    // H = [0 1]; S = H P H' + R; K = P H' S^-1; x += K (z - H x); P = (I - K H) P
    const long double S = P[1][1] + r;
    const std::array<long double, 2> K{P[0][1] / S, P[1][1] / S};
    const long double y = z - x[1];
    x = {x[0] + K[0] * y, x[1] + K[1] * y};
    const M2 IKH{{{1, -K[0]}, {0, 1 - K[1]}}};
    P = mul(IKH, P);
  }
};

TEST(Kalman, MatchesTheMatrixFormOfEquation1) {
  KalmanConfig cfg;
  cfg.process_noise_q = 0.7;
  cfg.measurement_sigma_mps = 0.4;
  cfg.initial_speed_sigma_mps = 1.5;
  cfg.initial_pos_sigma_m = 2.0;
  ConstantVelocityKalman kf(cfg);
  OracleKf o{{0, 0}, {}, 0.7L, 0.16L};
  std::mt19937 rng(42);
  std::uniform_real_distribution<double> dtd(0.02, 0.08), zd(3.0, 12.0);
  const double z0 = 8.0;
  kf.reset(z0);
  o.x = {0, z0};
  o.P = {{{4.0L, 0}, {0, 2.25L}}};
  for (int k = 0; k < 500; ++k) {
    const double dt = dtd(rng), z = zd(rng);
    kf.predict(dt);
    o.predict(dt);
    if (k % 7 != 3) {  // some frames without a measurement
      kf.update(z);
      o.update(z);
    }
    ASSERT_NEAR(kf.position_m(), static_cast<double>(o.x[0]), 1e-9 * (1 + std::fabs(static_cast<double>(o.x[0])))) << k;
    ASSERT_NEAR(kf.speed_mps(), static_cast<double>(o.x[1]), 1e-9) << k;
    const double* P = kf.covariance();
    ASSERT_NEAR(P[0], static_cast<double>(o.P[0][0]), 1e-9 * (1 + static_cast<double>(o.P[0][0]))) << k;
    ASSERT_NEAR(P[1], static_cast<double>(o.P[0][1]), 1e-9) << k;
    ASSERT_NEAR(P[3], static_cast<double>(o.P[1][1]), 1e-9) << k;
  }
}

TEST(Kalman, TracksAConstantSpeedAndTheMeanBeatsItOnAPass) {
  // Constant 5 m/s measured with sigma 0.5 at 25 fps for 2 s (a pass): the filter's speed is
  // unbiased but keeps its steady-state noise; the accumulated mean's error shrinks as 1/sqrt(N).
  KalmanConfig cfg;
  ConstantVelocityKalman kf(cfg);
  std::mt19937 rng(7);
  std::normal_distribution<double> noise(0.0, 0.5);
  double kf_sq = 0.0, mean_sq = 0.0;
  const int trials = 200, n = 50;
  for (int t = 0; t < trials; ++t) {
    kf = ConstantVelocityKalman(cfg);
    AccumulatedMean mean;
    for (int k = 0; k < n; ++k) {
      const double z = 5.0 + noise(rng);
      kf.step(0.04, z);
      mean.add(z);
    }
    kf_sq += (kf.speed_mps() - 5.0) * (kf.speed_mps() - 5.0);
    mean_sq += (mean.mean() - 5.0) * (mean.mean() - 5.0);
  }
  const double kf_rms = std::sqrt(kf_sq / trials), mean_rms = std::sqrt(mean_sq / trials);
  std::printf(
      "constant 5 m/s, sigma 0.5, 50 frames: rms error Kalman (last frame) %.3f m/s, accumulated mean %.3f m/s\n",
      kf_rms, mean_rms);
  EXPECT_NEAR(mean_rms, 0.5 / std::sqrt(50.0), 0.02);
  EXPECT_LT(mean_rms, kf_rms);
  EXPECT_LT(kf_rms, 0.5);  // still a real filter: better than one raw measurement
}

TEST(AccumulatedMean, MeanAndSpread) {
  AccumulatedMean m;
  EXPECT_EQ(m.count(), 0u);
  const double v[] = {4.0, 5.0, 6.0, 5.0, 5.0};
  for (double x : v) m.add(x);
  EXPECT_EQ(m.count(), 5u);
  EXPECT_DOUBLE_EQ(m.mean(), 5.0);
  EXPECT_NEAR(m.stddev(), std::sqrt(0.5), 1e-12);  // sum of squares 2 over n-1 = 4
}


TEST(CameraSpeedSource, MatchesByTimeThroughTheViewGeometry) {
  CameraSpeedSource src;
  // A 4.5 m car at 3 m/s; the view spans x in [-3, 3]: the camera sees it from
  // t_enter - 1 s (front at x = -3) to t_exit + 1 s (back at x = +3).
  // Vehicle A in the scan plane over [10.0, 11.5]; vehicle B over [14.0, 15.5].
  src.add_track(track(1, 9.0, 12.5, 3.0f));
  src.add_track(track(2, 13.0, 16.5, 3.3f));
  PassSpeed out(16);
  src.note_frame_time(static_cast<std::int64_t>(12.0e9));
  EXPECT_FALSE(src.ready(pass(10.0, 11.5)));  // the camera has not seen the car leave yet
  src.note_frame_time(static_cast<std::int64_t>(20.0e9));
  EXPECT_TRUE(src.ready(pass(10.0, 11.5)));
  std::uint64_t allocs;
  {
    avc::test::AllocScope scope;
    ASSERT_EQ(src.pass_speed(pass(14.0, 15.5), &out), Status::Ok);
    allocs = scope.count();
  }
  EXPECT_EQ(allocs, 0u);
  EXPECT_EQ(out.kind, SpeedSourceKind::Camera);
  EXPECT_FLOAT_EQ(out.mean_speed_mps, 3.3f);
  EXPECT_EQ(src.last_decision().track_id, 2);
  EXPECT_GT(src.last_decision().overlap_s, 1.0);
  ASSERT_EQ(src.pass_speed(pass(10.0, 11.5), &out), Status::Ok);
  EXPECT_EQ(out.kind, SpeedSourceKind::Camera);
  EXPECT_FLOAT_EQ(out.mean_speed_mps, 3.0f);
  EXPECT_EQ(src.last_decision().track_id, 1);
  EXPECT_EQ(src.stats().matched, 2u);
  EXPECT_TRUE(out.samples.empty());
}

TEST(CameraSpeedSource, FallbacksNameTheirSource) {
  CameraSpeedConfig cfg;
  cfg.configured_speed_mps = 2.5f;
  CameraSpeedSource src(cfg);
  PassSpeed out(4);
  // nothing known yet: configured speed, "no camera track"
  ASSERT_EQ(src.pass_speed(pass(1.0, 2.0), &out), Status::Ok);
  EXPECT_EQ(out.kind, SpeedSourceKind::Configured);
  EXPECT_FLOAT_EQ(out.mean_speed_mps, 2.5f);
  EXPECT_STREQ(src.last_decision().reason, "no camera track");
  // a good track, then a pass with no track: last good estimate
  src.add_track(track(1, 9.0, 12.5, 3.0f));
  ASSERT_EQ(src.pass_speed(pass(10.0, 11.5), &out), Status::Ok);
  EXPECT_EQ(out.kind, SpeedSourceKind::Camera);
  src.note_camera_state(CameraState::Missing, static_cast<std::int64_t>(30e9));
  ASSERT_EQ(src.pass_speed(pass(40.0, 41.0), &out), Status::Ok);
  EXPECT_EQ(out.kind, SpeedSourceKind::LastGood);
  EXPECT_FLOAT_EQ(out.mean_speed_mps, 3.0f);
  EXPECT_STREQ(src.last_decision().reason, "camera missing");
  EXPECT_TRUE(src.ready(pass(40.0, 41.0)));  // a missing camera never makes the front end wait
  // a lost track (too few measurements) matches but is not used
  src.note_camera_state(CameraState::Ok, static_cast<std::int64_t>(50e9));
  src.add_track(track(2, 49.0, 52.5, 9.0f, false));
  ASSERT_EQ(src.pass_speed(pass(50.0, 51.5), &out), Status::Ok);
  EXPECT_EQ(out.kind, SpeedSourceKind::LastGood);
  EXPECT_EQ(src.last_decision().track_id, 2);
  EXPECT_STREQ(src.last_decision().reason, "track lost");
  // dark, and the last good one too old: configured
  src.note_camera_state(CameraState::Dark, static_cast<std::int64_t>(2000e9));
  ASSERT_EQ(src.pass_speed(pass(2000.0, 2001.0), &out), Status::Ok);
  EXPECT_EQ(out.kind, SpeedSourceKind::Configured);
  EXPECT_STREQ(src.last_decision().reason, "camera dark");
  EXPECT_EQ(src.stats().fallback_last_good, 2u);
  EXPECT_EQ(src.stats().fallback_configured, 2u);
  // both fallbacks off: NotFound
  CameraSpeedConfig none;
  none.fallback_last_good = false;
  none.fallback_configured = false;
  CameraSpeedSource strict(none);
  EXPECT_EQ(strict.pass_speed(pass(1.0, 2.0), &out), Status::NotFound);
  EXPECT_EQ(out.kind, SpeedSourceKind::None);
}

TEST(CameraSpeedSource, AveragesTheMeasurementsTakenDuringThePass) {
  // An accelerating vehicle: 2 m/s + 1 m/s^2 from t = 9 s; its pass is [11, 12] s. The whole-track
  // mean (9..13.5 s) lags; the mean over the pass window is the speed during the pass.
  SpeedTrack t = track(1, 9.0, 13.5, 0.f);
  std::vector<TrackSample> s;
  AccumulatedMean all;
  for (int k = 0; k <= 112; ++k) {
    TrackSample x;
    x.t_ns = static_cast<std::int64_t>((9.0 + 0.04 * k) * 1e9);
    x.measured_mps = static_cast<float>(2.0 + 0.04 * k);
    all.add(x.measured_mps);
    s.push_back(x);
  }
  t.mean_speed_mps = static_cast<float>(all.mean());
  // a pedestrian walking the other way at the same time, and one walking forwards slowly
  SpeedTrack p = track(2, 10.0, 13.0, -1.2f);
  std::vector<TrackSample> ps;
  for (int k = 0; k < 75; ++k) {
    TrackSample x;
    x.t_ns = static_cast<std::int64_t>((10.0 + 0.04 * k) * 1e9);
    x.measured_mps = -1.2f;
    ps.push_back(x);
  }
  CameraSpeedConfig cfg;
  cfg.pass_window_pad_s = 0.0;
  CameraSpeedSource src(cfg);
  src.add_track(p, ps);
  src.add_track(t, s);
  PassSpeed out(4);
  std::uint64_t allocs;
  {
    avc::test::AllocScope scope;
    ASSERT_EQ(src.pass_speed(pass(11.0, 12.0), &out), Status::Ok);
    allocs = scope.count();
  }
  EXPECT_EQ(allocs, 0u);
  EXPECT_EQ(out.kind, SpeedSourceKind::Camera);
  EXPECT_EQ(src.last_decision().track_id, 1);
  EXPECT_EQ(src.last_decision().pass_samples, 26u);  // frames at 11.00, 11.04, ..., 12.00
  EXPECT_NEAR(out.mean_speed_mps, 4.5f, 1e-4);       // speed at the middle of the pass
  EXPECT_NEAR(t.mean_speed_mps, 4.24f, 1e-3);        // what the whole track would have said
}

// A vehicle that stops in the pass (docs/camera.md, "Stop and go: ghosts"): 4 m/s for 1 s,
// standing 6 s, 4 m/s for 1 s; pass [10, 18] s: ∫v dt / T = 8 m / 8 s = 1 m/s. While it moves only
// every other frame is measured (gated, too few features), while it stands every frame; the
// pad's frames (0.1 s each side) are at 4 m/s. The plain mean of the measurements in the padded
// window says 0.63 m/s; the time-weighted mean 1 m/s (within the steps' half frame).
std::vector<TrackSample> stop_in_pass_samples(double t_last_s) {
  std::vector<TrackSample> s;
  for (int k = 0;; ++k) {
    const double t = 9.5 + 0.04 * k;
    if (t > t_last_s + 1e-9) break;
    const bool moving = t < 11.0 || t >= 17.0;
    if (moving && k % 2) continue;
    TrackSample x;
    x.t_ns = static_cast<std::int64_t>(std::llround(t * 1e9));
    x.measured_mps = moving ? 4.f : 0.f;
    s.push_back(x);
  }
  return s;
}

TEST(CameraSpeedSource, TimeWeightedPassMeanOfAVehicleThatStops) {
  const std::vector<TrackSample> s = stop_in_pass_samples(18.5);
  CameraSpeedConfig cfg;
  cfg.pass_window_pad_s = 0.1;
  for (bool tw : {true, false}) {
    cfg.time_weighted_pass_mean = tw;
    CameraSpeedSource src(cfg);
    src.add_track(track(1, 9.5, 18.5, 1.f), s);
    PassSpeed out(4);
    ASSERT_EQ(src.pass_speed(pass(10.0, 18.0), &out), Status::Ok);
    EXPECT_EQ(src.last_decision().track_id, 1);
    if (tw) {
      EXPECT_NEAR(out.mean_speed_mps, 1.0f, 0.03f);
    } else {
      EXPECT_LT(out.mean_speed_mps, 0.7f);  // the bias the time weighting removes
    }
  }
}

TEST(CameraSpeedSource, TimeWeightedPassMeanHoldsTheLastMeasurementOverALostEnd) {
  // the track's measurements end at 17.6 s, 0.4 s before the pass end (features lost as a long
  // vehicle drives off): its last speed (4 m/s) is held over [17.6, 18]; without the hold the
  // mean would cover [10, 17.6] only (4 m + 2.4 m in 7.6 s: 0.84 m/s)
  CameraSpeedConfig cfg;
  CameraSpeedSource src(cfg);
  src.add_track(track(1, 9.5, 17.6, 1.f), stop_in_pass_samples(17.6));
  PassSpeed out(4);
  ASSERT_EQ(src.pass_speed(pass(10.0, 18.0), &out), Status::Ok);
  EXPECT_NEAR(out.mean_speed_mps, 1.0f, 0.03f);
  cfg.pass_hold_s = 0.0;
  CameraSpeedSource no_hold(cfg);
  no_hold.add_track(track(1, 9.5, 17.6, 1.f), stop_in_pass_samples(17.6));
  ASSERT_EQ(no_hold.pass_speed(pass(10.0, 18.0), &out), Status::Ok);
  EXPECT_NEAR(out.mean_speed_mps, 0.6f * 4.f / 7.6f + 4.f / 7.6f, 0.03f);
}

// A long vehicle broken into tracks (camera_speed_chain.cpp, docs/camera.md "Speed tail"): it
// stands until 14 s and pulls away at 1 m/s², pass [10, 18] s: ∫v dt / T = 8 m / 8 s = 1 m/s.
// Track 1 follows it until 16.0 s (2 m/s), track 2 takes over from 16.3 s; beside them a ghost
// (track 3, standing at 0.05 m/s: no forward measurement) and another vehicle (track 4, 6 m/s:
// not continuous at the joint). Track 1 alone, its last speed held 1 s: (2 + 2) m / 7 s =
// 0.571 m/s; chained to track 2: 1 m/s.
std::vector<TrackSample> ramp_samples(double t0_s, double t1_s, double ramp_start_s, double offset_mps = 0.0,
                                      double slope = 1.0) {
  return avc::speed::test::samples(
      t0_s, t1_s, [&](double t) { return offset_mps + slope * std::max(0.0, t - ramp_start_s); });
}

TEST(CameraSpeedSource, ChainsTheTracksThatContinueALongVehicle) {
  for (const std::size_t links : {3u, 0u}) {
    CameraSpeedConfig cfg;
    cfg.chain_max_links = links;
    CameraSpeedSource src(cfg);
    src.add_track(track(1, 9.5, 16.0, 1.f), ramp_samples(9.5, 16.0, 14.0));
    src.add_track(track(2, 16.3, 18.5, 3.f), ramp_samples(16.3, 18.5, 14.0));
    src.add_track(track(3, 15.0, 18.5, 0.05f), ramp_samples(15.0, 18.5, 99.0, 0.05));
    src.add_track(track(4, 16.1, 17.0, 6.f), ramp_samples(16.1, 17.0, 99.0, 6.0));
    PassSpeed out(4);
    ASSERT_EQ(src.pass_speed(pass(10.0, 18.0), &out), Status::Ok);
    EXPECT_EQ(src.last_decision().track_id, 1);
    if (links > 0) {
      EXPECT_NEAR(out.mean_speed_mps, 1.0f, 0.02f);
      EXPECT_NEAR(out.quality.coverage, 1.0f, 1e-3f);
    } else {
      EXPECT_NEAR(out.mean_speed_mps, 4.0f / 7.0f, 0.02f);  // the hold only
      EXPECT_NEAR(out.quality.coverage, 6.0f / 8.0f, 0.01f);
    }
  }
}

TEST(CameraSpeedSource, SpeedQualityTellsWhatTheAnswerRestsOn) {
  // The answer from the window: the measurements in [t_start - pad, t_end + pad], their spread
  // (computed here independently), and the part of the pass they span.
  const std::vector<TrackSample> s = stop_in_pass_samples(18.5);
  CameraSpeedConfig cfg;
  cfg.pass_window_pad_s = 0.1;
  CameraSpeedSource src(cfg);
  src.add_track(track(1, 9.5, 18.5, 1.f), s);
  PassSpeed out(4);
  ASSERT_EQ(src.pass_speed(pass(10.0, 18.0), &out), Status::Ok);
  std::vector<double> in;
  for (const TrackSample& x : s) {
    const double t = static_cast<double>(x.t_ns) * 1e-9;
    if (t >= 9.9 - 1e-9 && t <= 18.1 + 1e-9) in.push_back(x.measured_mps);
  }
  double mean = 0, ss = 0;
  for (double v : in) mean += v / static_cast<double>(in.size());
  for (double v : in) ss += (v - mean) * (v - mean);
  EXPECT_EQ(out.quality.samples, in.size());
  EXPECT_NEAR(out.quality.spread_mps, std::sqrt(ss / static_cast<double>(in.size() - 1)), 1e-4);
  EXPECT_NEAR(out.quality.coverage, 1.0f, 1e-3f);  // measurements before and after the pass
  // measurements end 0.4 s before the pass does: 7.6 s of 8 covered (the rest is held)
  CameraSpeedSource lost(cfg);
  lost.add_track(track(1, 9.5, 17.6, 1.f), stop_in_pass_samples(17.6));
  ASSERT_EQ(lost.pass_speed(pass(10.0, 18.0), &out), Status::Ok);
  EXPECT_NEAR(out.quality.coverage, 7.6f / 8.f, 0.01f);
  // a fallback rests on no measurement
  CameraSpeedSource none(cfg);
  ASSERT_EQ(none.pass_speed(pass(1.0, 2.0), &out), Status::Ok);
  EXPECT_EQ(out.kind, SpeedSourceKind::Configured);
  EXPECT_EQ(out.quality.samples, 0u);
  EXPECT_TRUE(std::isnan(out.quality.spread_mps));
  EXPECT_TRUE(std::isnan(out.quality.coverage));
}

TEST(CameraSpeedSource, RescalesToTheLaserSidePlane) {
  CameraSpeedConfig cfg;
  cfg.rescale_with_laser = true;
  cfg.camera_y_m = 6.0f;
  cfg.far_side_offset_m = 0.9f;
  CameraSpeedSource src(cfg);
  src.add_track(track(1, 9.0, 12.5, 3.0f));  // computed for the plane y = 2 (4 m from the camera)
  PassQuery q = pass(10.0, 11.5);
  q.lateral_m = 0.1f;  // far side at y = 1.0: 5 m from the camera
  PassSpeed out(4);
  ASSERT_EQ(src.pass_speed(q, &out), Status::Ok);
  EXPECT_NEAR(out.mean_speed_mps, 3.0f * 5.0f / 4.0f, 1e-5);
  EXPECT_NEAR(src.last_decision().plane_scale, 1.25f, 1e-6);
}

TEST(CameraSpeedSource, RescalesToTheLaserFarSideWhenTheFrontEndMeasuredIt) {
  CameraSpeedConfig cfg;
  cfg.rescale_with_laser = true;
  cfg.camera_y_m = 6.0f;
  cfg.plane_y_m = 2.0f;  // the camera model's plane (used for a track that carries none)
  CameraSpeedSource src(cfg);
  SpeedTrack t = track(1, 9.0, 12.5, 3.0f);
  t.plane_y_m = std::numeric_limits<float>::quiet_NaN();
  src.add_track(t);
  PassQuery q = pass(10.0, 11.5);
  q.lateral_m = 0.1f;     // would say 1.0 with the fixed offset
  q.far_side_y_m = 3.0f;  // the laser's far side: 3 m from the camera instead of 4
  PassSpeed out(4);
  ASSERT_EQ(src.pass_speed(q, &out), Status::Ok);
  EXPECT_NEAR(out.mean_speed_mps, 3.0f * 3.0f / 4.0f, 1e-5);
}

TEST(CameraSpeedSource, StreamedMeasurementsAnswerBeforeTheTrackFinishes) {
  // A slow vehicle (1.5 m/s): its camera track lasts long after its laser pass [20, 23] s. The
  // measurements streamed while the track is active answer the pass as soon as the camera has
  // processed the window (+ pad), not clear_view_s later; the track, when it finishes, is not
  // matched again; and a second pass later is not given the same track.
  CameraSpeedConfig cfg;
  cfg.clear_view_s = 2.0;
  cfg.pass_window_pad_s = 0.1;
  CameraSpeedSource src(cfg);
  src.note_camera_state(CameraState::Ok, 0);
  const PassQuery q = pass(20.0, 23.0);
  std::int64_t t_ns = static_cast<std::int64_t>(17.0 * 1e9);
  bool ready_at_pad = false;
  for (; t_ns <= static_cast<std::int64_t>(30.0 * 1e9); t_ns += 40'000'000) {
    TrackSample x;
    x.t_ns = t_ns;
    x.measured_mps = 1.5f;
    src.add_sample(7, x);
    src.note_frame_time(t_ns);
    if (t_ns < q.t_end_ns + 100'000'000) {
      EXPECT_FALSE(src.ready(q)) << "window not complete at t = " << static_cast<double>(t_ns) * 1e-9;
    } else if (!ready_at_pad) {
      ready_at_pad = src.ready(q);
      EXPECT_TRUE(ready_at_pad) << "window complete, 78 measurements in it";
      PassSpeed out(4);
      std::uint64_t allocs;
      {
        avc::test::AllocScope scope;
        ASSERT_EQ(src.pass_speed(q, &out), Status::Ok);
        allocs = scope.count();
      }
      EXPECT_EQ(allocs, 0u);
      EXPECT_EQ(out.kind, SpeedSourceKind::Camera);
      EXPECT_EQ(src.last_decision().track_id, 7);
      EXPECT_NEAR(out.mean_speed_mps, 1.5f, 1e-6);
    }
  }
  EXPECT_TRUE(ready_at_pad);
  SpeedTrack done = track(7, 17.0, 30.0, 1.5f);
  src.add_track(done);  // finished later: already used
  PassSpeed out(4);
  ASSERT_EQ(src.pass_speed(pass(24.0, 25.0), &out), Status::Ok);
  EXPECT_NE(out.kind, SpeedSourceKind::Camera) << "track 7 answered the first pass already";
  // Without enough measurements in the window, ready() waits for clear_view_s.
  CameraSpeedSource quiet(cfg);
  quiet.note_camera_state(CameraState::Ok, 0);
  quiet.note_frame_time(static_cast<std::int64_t>(24.0 * 1e9));
  EXPECT_FALSE(quiet.ready(q));
  quiet.note_frame_time(static_cast<std::int64_t>(25.0 * 1e9));
  EXPECT_TRUE(quiet.ready(q));
}

TEST(CameraSpeedSource, AQueueOfTwoVehiclesOnOneTrack) {
  // As on avc-sim's `--vehicles 8 --classes bike,suv --motion stop_and_go --seed 1`: track 1
  // measures vehicle A through its pass [10, 15] s at 3 m/s, then (A gone, 3.6 m after its
  // pass) stands on vehicle B queued behind it, and measures B pulling away (1.2 m/s²) through
  // B's pass [21.8, 23.3] s; track 2 is a fragment of B at 1.2 m/s. B's speed is track 1's over
  // its pass (2.34 m/s), not the fragment's; with reuse off (the rule before) it was the fragment.
  for (const float reuse_m : {4.0f, 0.0f}) {
    CameraSpeedConfig cfg;
    cfg.track_reuse_distance_m = reuse_m;
    CameraSpeedSource src(cfg);
    src.note_camera_state(CameraState::Ok, 0);
    PassSpeed out(4);
    bool asked_a = false;
    for (std::int64_t t_ns = 10'000'000'000; t_ns <= 24'000'000'000; t_ns += 40'000'000) {
      const double t = static_cast<double>(t_ns) * 1e-9;
      TrackSample x;
      x.t_ns = t_ns;
      x.measured_mps = t <= 16.2 ? 3.f : static_cast<float>(1.2 * std::max(0.0, t - 20.6));
      src.add_sample(1, x);
      if (t >= 22.6) src.add_sample(2, TrackSample{t_ns, 1.2f});
      src.note_frame_time(t_ns);
      if (!asked_a && src.ready(pass(10.0, 15.0))) {
        ASSERT_EQ(src.pass_speed(pass(10.0, 15.0), &out), Status::Ok);
        EXPECT_EQ(src.last_decision().track_id, 1);
        EXPECT_NEAR(out.mean_speed_mps, 3.f, 1e-4f);
        asked_a = true;
      }
    }
    ASSERT_TRUE(asked_a);
    ASSERT_EQ(src.pass_speed(pass(21.8, 23.3), &out), Status::Ok);
    if (reuse_m > 0.f) {
      EXPECT_EQ(src.last_decision().track_id, 1);
      EXPECT_NEAR(out.mean_speed_mps, 2.34f, 0.02f);
      EXPECT_NEAR(out.quality.coverage, 1.f, 0.02f);
    } else {
      EXPECT_EQ(src.last_decision().track_id, 2);
      EXPECT_LT(out.mean_speed_mps, 1.3f);
    }
  }
}

TEST(CameraSpeedSource, RingOverwritesTheOldestAndCountsIt) {
  CameraSpeedConfig cfg;
  cfg.max_tracks = 2;
  CameraSpeedSource src(cfg);
  src.add_track(track(1, 1, 2, 3.f));
  src.add_track(track(2, 3, 4, 3.f));
  src.add_track(track(3, 5, 6, 3.f));
  EXPECT_EQ(src.stats().tracks_overwritten, 1u);
  PassSpeed out(4);
  ASSERT_EQ(src.pass_speed(pass(2.0, 3.0), &out), Status::Ok);  // track 1 is gone
  EXPECT_NE(src.last_decision().track_id, 1);
}

TEST(PassSpeedFromProfile, MeanOrPerFrameKalman) {
  SpeedTrack t = track(1, 0, 1, 4.f);
  std::vector<TrackSample> s(5);
  for (int i = 0; i < 5; ++i) {
    s[static_cast<std::size_t>(i)].t_ns = i * 40'000'000LL;
    s[static_cast<std::size_t>(i)].kalman_mps = 3.5f + 0.1f * static_cast<float>(i);
  }
  s[2].kalman_mps = std::numeric_limits<float>::quiet_NaN();
  PassSpeed out(8);
  pass_speed_from_profile(t, s.data(), s.size(), false, &out);
  EXPECT_FLOAT_EQ(out.mean_speed_mps, 4.f);
  EXPECT_TRUE(out.samples.empty());
  pass_speed_from_profile(t, s.data(), s.size(), true, &out);
  EXPECT_TRUE(std::isnan(out.mean_speed_mps));
  ASSERT_EQ(out.samples.size(), 4u);
  EXPECT_FLOAT_EQ(out.samples[2].speed_mps, 3.8f);
}

}  // namespace
