// The camera speed estimator on synthetic frames with a known answer (synthetic_video.hpp):
// speed error, track times, two vehicles matched to laser passes, the dark fallback, stop and go
// beside a ghost (static foreground merged into a slow vehicle's blob), the seed's
// finding (accumulated mean vs per-frame Kalman for registration), and the heap allocations left
// per frame (reported in docs/camera.md).
// AVC_VISION_SET="key=value,..." overrides the synthetic configuration (camera/vision_overrides.hpp), for
// trials such as docs/camera.md "After the ghost guards"; unset, the tests run on the defaults.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <numeric>
#include <random>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/video.hpp>

#include "aligned_alloc_counter.hpp"
#include "avc/speed/camera_speed_source.hpp"
#include "avc/vision/camera_model.hpp"
#include "avc/vision/speed_estimator.hpp"
#include "camera/vision_overrides.hpp"
#include "support/alloc_counter.hpp"
#include "synthetic_video.hpp"

namespace {

using avc::Status;
using namespace avc::vision;

constexpr std::int64_t kPeriodNs = 40'000'000;  // 25 fps
constexpr double kFx = 500.0, kZ = 4.0;         // 0.008 m per px on the side plane

VisionConfig synthetic_config() {
  VisionConfig c;
  c.frame_width = 640;
  c.frame_height = 320;
  c.roi = {0, 0, 640, 320};
  // camera at y = 6 m, level, looking along -y at the side plane y = 2 m (Z = 4 m)
  c.camera = side_plane_model(kFx, kFx, 320.0, 160.0, {0.0, 6.0, 1.2}, -90.0, 0.0, 0.0, 2.0);
  EXPECT_TRUE(avc::test::apply_vision_overrides_from_env(&c));
  return c;
}

double sec(std::int64_t ns) { return static_cast<double>(ns) / 1e9; }

/// All allocations on this thread so far (operator new + malloc + aligned).
std::uint64_t all_allocs(const avc::test::AllocScope& s, std::uint64_t aligned0) {
  return s.count() + (avc::test::aligned_count() - aligned0);
}

struct PassResult {
  std::vector<avc::speed::SpeedTrack> tracks;
  std::vector<std::vector<avc::speed::TrackSample>> samples;
  double t_enter_s = 0, t_exit_s = 0;   ///< laser truth: front / back cross x = 0 (u = 320)
  double t_appear_s = 0, t_gone_s = 0;  ///< first / last frame with any vehicle pixel in view
  double truth_mps = 0;
  std::vector<std::uint64_t> allocs_plain, allocs_detect;  ///< per frame after warm-up
};

void collect(SpeedEstimator& est, PassResult* r) {
  while (est.finished_count() > 0) {
    r->tracks.push_back(est.finished(0));
    const auto s = est.finished_samples(0);
    r->samples.emplace_back(s.begin(), s.end());
    est.pop_finished();
  }
}

/// One vehicle crossing right to left at px_per_frame; jitter_ns: capture-time jitter (the frame
/// shows the vehicle at the jittered time but is stamped with the nominal time).
PassResult run_pass(SpeedEstimator& est, avc::test::SyntheticVideo& video, double px_per_frame, std::int64_t t0_ns,
                    int warmup, std::int64_t jitter_ns = 0, std::uint32_t seed = 5) {
  PassResult r;
  const auto& sc = video.scene();
  r.truth_mps = px_per_frame * 25.0 * kZ / kFx;
  std::mt19937 rng(seed);
  std::uniform_int_distribution<std::int64_t> jit(-jitter_ns, jitter_ns);
  const double x_start = sc.width + 5.0;  // left edge; moves left
  const int n_move = static_cast<int>(std::ceil((x_start + sc.car_w + 5.0) / px_per_frame));
  const int n = warmup + n_move + 10;
  // x_left(t) = x_start - px_per_frame * (t - t_move0) / period
  const double t_move0 = static_cast<double>(t0_ns + warmup * kPeriodNs) / 1e9;
  const double pxps = px_per_frame * 25.0;
  r.t_enter_s = t_move0 + (x_start - 320.0) / pxps;
  r.t_exit_s = t_move0 + (x_start + sc.car_w - 320.0) / pxps;
  r.t_appear_s = t_move0 + (x_start - (sc.width - 1)) / pxps;
  r.t_gone_s = t_move0 + (x_start + sc.car_w) / pxps;
  for (int i = 0; i < n; ++i) {
    const std::int64_t t = t0_ns + i * kPeriodNs;
    const std::int64_t t_true = t + (i >= warmup ? jit(rng) : 0);
    const double x = i < warmup ? std::nan("") : x_start - pxps * (static_cast<double>(t_true) / 1e9 - t_move0);
    const std::uint8_t* px = video.render(x > -sc.car_w - 1.0 ? x : std::nan(""));
    GrayFrame f{px,
                static_cast<std::uint16_t>(sc.width),
                static_cast<std::uint16_t>(sc.height),
                static_cast<std::size_t>(sc.width),
                t,
                static_cast<std::uint32_t>(i)};
    FrameResult fr;
    const std::uint64_t a0 = avc::test::aligned_count();
    avc::test::AllocScope scope;
    const Status s = est.process(f, &fr);
    const std::uint64_t a = all_allocs(scope, a0);
    EXPECT_EQ(s, Status::Ok) << est.last_error();
    if (fr.state == FrameState::Ok && i > warmup + 1) (fr.detections ? r.allocs_detect : r.allocs_plain).push_back(a);
    collect(est, &r);
  }
  est.flush();
  collect(est, &r);
  return r;
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0.0 : (v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]));
}

TEST(SpeedEstimator, ConstantSpeedGivesOneAccurateTrackPerVehicle) {
  std::vector<double> errors;
  for (double v : {6.0, 12.0, 24.0}) {  // 1.2, 2.4 and 4.8 m/s
    SpeedEstimator est;
    ASSERT_EQ(est.configure(synthetic_config()), Status::Ok) << est.last_error();
    avc::test::SyntheticScene sc;
    sc.seed = static_cast<std::uint32_t>(v);
    avc::test::SyntheticVideo video(sc);
    const PassResult r = run_pass(est, video, v, 1'000'000'000, 30);
    for (const auto& t : r.tracks) {
      std::printf("  track %u: t %.3f..%.3f s (visible %.3f..%.3f), %u frames, %u measured, mean %.3f, area %.0f, %s\n",
                  t.id, sec(t.t_start_ns), sec(t.t_end_ns), r.t_appear_s, r.t_gone_s, t.frames, t.measurements,
                  t.mean_speed_mps, t.max_blob_area_px, t.valid ? "valid" : to_string(t.issue));
    }
    ASSERT_EQ(r.tracks.size(), 1u) << v << " px/frame";
    const auto& t = r.tracks[0];
    EXPECT_TRUE(t.valid);
    const double err = (t.mean_speed_mps - r.truth_mps) / r.truth_mps;
    errors.push_back(std::fabs(err));
    std::printf(
        "%4.0f px/frame: truth %.3f m/s, mean %.4f m/s (%+.2f%%), Kalman %.4f m/s, %u measurements, "
        "image speed %.1f px/s, t_start %+.3f s / t_end %+.3f s from first/last visibility\n",
        v, r.truth_mps, t.mean_speed_mps, 100 * err, t.kalman_speed_mps, t.measurements, t.mean_image_speed_pxps,
        sec(t.t_start_ns) - r.t_appear_s, sec(t.t_end_ns) - r.t_gone_s);
    EXPECT_LT(std::fabs(err), 0.02) << v << " px/frame";
    EXPECT_NEAR(t.mean_image_speed_pxps, v * 25.0, 0.02 * v * 25.0);
    // the track spans the vehicle's visibility (blob area threshold and the closing delay a few frames)
    EXPECT_NEAR(sec(t.t_start_ns), r.t_appear_s, 1500.0 / (v * 25.0 * 100.0) + 0.2);
    EXPECT_NEAR(sec(t.t_end_ns), r.t_gone_s, 0.25);
    EXPECT_NEAR(t.view_x_min_m, -320 * kZ / kFx, 1e-6);
    EXPECT_NEAR(t.view_x_max_m, 320 * kZ / kFx, 1e-6);
    EXPECT_NEAR(t.plane_distance_m, 4.0, 1e-9);
    EXPECT_EQ(r.samples[0].size(), t.frames - 1);  // no speed in the track's first frame
  }
  EXPECT_LT(median(errors), 0.01);
}

TEST(SpeedEstimator, TwoVehiclesAreMatchedToTheirLaserPasses) {
  SpeedEstimator est;
  ASSERT_EQ(est.configure(synthetic_config()), Status::Ok);
  avc::test::SyntheticScene sc;
  sc.seed = 3;
  avc::test::SyntheticVideo video(sc);
  const PassResult a = run_pass(est, video, 10.0, 0, 30);
  const PassResult b = run_pass(est, video, 16.0, 10'000'000'000, 0);  // same background model
  ASSERT_EQ(a.tracks.size(), 1u);
  ASSERT_EQ(b.tracks.size(), 1u);
  avc::speed::CameraSpeedSource src;
  src.add_track(a.tracks[0]);
  src.add_track(b.tracks[0]);
  avc::speed::PassSpeed out(4);
  for (const PassResult* p : {&b, &a}) {  // ask in the other order on purpose
    avc::speed::PassQuery q;
    q.t_start_ns = static_cast<std::int64_t>(p->t_enter_s * 1e9);
    q.t_end_ns = static_cast<std::int64_t>(p->t_exit_s * 1e9);
    q.lateral_m = std::nanf("");
    ASSERT_EQ(src.pass_speed(q, &out), Status::Ok);
    EXPECT_EQ(out.kind, avc::speed::SpeedSourceKind::Camera);
    EXPECT_EQ(src.last_decision().track_id, p->tracks[0].id);
    EXPECT_NEAR(out.mean_speed_mps, p->truth_mps, 0.02 * p->truth_mps);
    // the view-mapped interval matches the laser's: overlap close to the whole pass
    EXPECT_GT(src.last_decision().overlap_s, 0.7 * (p->t_exit_s - p->t_enter_s));
  }
}

TEST(SpeedEstimator, DarkFramesEndTheTrackAndAreReported) {
  VisionConfig cfg = synthetic_config();
  SpeedEstimator est;
  ASSERT_EQ(est.configure(cfg), Status::Ok);
  avc::test::SyntheticScene sc;
  avc::test::SyntheticVideo video(sc);
  int dark = 0;
  for (int i = 0; i < 60; ++i) {
    const bool lights_off = i >= 33;
    const double x = i < 30 ? std::nan("") : 600.0 - 10.0 * (i - 30);
    const std::uint8_t* px = lights_off ? video.render_dark() : video.render(x);
    GrayFrame f{px, 640, 320, 640, i * kPeriodNs, static_cast<std::uint32_t>(i)};
    FrameResult fr;
    ASSERT_EQ(est.process(f, &fr), Status::Ok);
    if (lights_off) {
      EXPECT_EQ(fr.state, FrameState::Dark);
      EXPECT_LT(fr.mean_luma, cfg.dark_luma);
      ++dark;
    }
  }
  EXPECT_EQ(est.stats().dark_frames, static_cast<std::uint64_t>(dark));
  ASSERT_EQ(est.finished_count(), 1u);
  const auto& t = est.finished(0);
  EXPECT_FALSE(t.valid);  // two frames of measurement before the lights went off
  EXPECT_EQ(t.issue, avc::speed::TrackIssue::Dark);
  // ... so the speed source falls back and says why
  avc::speed::CameraSpeedConfig scfg;
  scfg.configured_speed_mps = 2.0f;
  avc::speed::CameraSpeedSource src(scfg);
  src.add_track(t);
  src.note_camera_state(avc::speed::CameraState::Dark, 59 * kPeriodNs);
  avc::speed::PassSpeed out(4);
  avc::speed::PassQuery q;
  q.t_start_ns = t.t_start_ns;
  q.t_end_ns = t.t_end_ns + 1'000'000'000;
  ASSERT_EQ(src.pass_speed(q, &out), Status::Ok);
  EXPECT_EQ(out.kind, avc::speed::SpeedSourceKind::Configured);
  EXPECT_STREQ(src.last_decision().reason, "track lost (dark)");
}

/// v(t) of samples linear in time, held outside their span (the front end's rule for a speed
/// profile, avc/speed/speed_profile.hpp).
double kalman_at(const std::vector<avc::speed::TrackSample>& s, double t) {
  std::vector<std::pair<double, double>> p;
  for (const auto& x : s)
    if (std::isfinite(x.kalman_mps)) p.emplace_back(sec(x.t_ns), x.kalman_mps);
  if (p.empty()) return std::nan("");
  if (t <= p.front().first) return p.front().second;
  if (t >= p.back().first) return p.back().second;
  const auto it = std::upper_bound(p.begin(), p.end(), t, [](double a, const auto& b) { return a < b.first; });
  const auto& hi = *it;
  const auto& lo = *(it - 1);
  return lo.second + (hi.second - lo.second) * (t - lo.first) / (hi.first - lo.first);
}

TEST(SpeedEstimator, AccumulatedMeanRegistersBetterThanPerFrameKalman) {
  // The seed's finding (Gómez et al. 2015 §2.1, Fig. 2b): registering the scans with the
  // per-frame filtered speed "did not get proper results"; the accumulated mean does. Frames are
  // captured with +-20 ms timing jitter (the seed's analog camera went through an EasyCap USB
  // grabber, whose frame times are irregular), so per-frame speeds are noisy.
  // Registration places the scan taken at time t at x(t) = ∫_{t_enter}^{t} v dt. Two measures,
  // over scans at 75 Hz during the laser pass:
  //   speed error   rms over scans of (v_used(t) - v_true) / v_true: how much each slice of the
  //                 cloud is stretched or squeezed (the cloud's shape);
  //   length error  |x(t_exit) - L| / L, L = 220 px * 0.008 m/px = 1.76 m (the cloud's size).
  std::vector<double> sp_mean, sp_kf, len_mean, len_kf;
  const double length_m = 220 * kZ / kFx;
  for (std::uint32_t seed = 1; seed <= 6; ++seed) {
    SpeedEstimator est;
    ASSERT_EQ(est.configure(synthetic_config()), Status::Ok);
    avc::test::SyntheticScene sc;
    sc.seed = seed + 10;
    avc::test::SyntheticVideo video(sc);
    const double v = 8.0 + 2.0 * seed;
    const PassResult r = run_pass(est, video, v, 0, 30, 20'000'000, seed);
    ASSERT_EQ(r.tracks.size(), 1u);
    const double mean = r.tracks[0].mean_speed_mps;
    double e2_mean = 0, e2_kf = 0, x_kf = 0;
    int n = 0;
    const double dt = 1.0 / 75.0;
    for (double t = r.t_enter_s; t < r.t_exit_s; t += dt, ++n) {
      const double vk = kalman_at(r.samples[0], t);
      e2_mean += (mean - r.truth_mps) * (mean - r.truth_mps);
      e2_kf += (vk - r.truth_mps) * (vk - r.truth_mps);
      x_kf += vk * std::min(dt, r.t_exit_s - t);
    }
    sp_mean.push_back(std::sqrt(e2_mean / n) / r.truth_mps);
    sp_kf.push_back(std::sqrt(e2_kf / n) / r.truth_mps);
    len_mean.push_back(std::fabs(mean * (r.t_exit_s - r.t_enter_s) - length_m) / length_m);
    len_kf.push_back(std::fabs(x_kf - length_m) / length_m);
    std::printf(
        "seed %u, %.0f px/frame (%d scans): speed error per scan: accumulated mean %.2f%%, per-frame Kalman "
        "%.2f%%; length error: mean %.2f%%, Kalman %.2f%%\n",
        seed, v, n, 100 * sp_mean.back(), 100 * sp_kf.back(), 100 * len_mean.back(), 100 * len_kf.back());
  }
  auto rms = [](const std::vector<double>& e) {
    return std::sqrt(std::inner_product(e.begin(), e.end(), e.begin(), 0.0) / static_cast<double>(e.size()));
  };
  std::printf(
      "rms over 6 passes: speed error per scan: accumulated mean %.2f%%, per-frame Kalman %.2f%%; "
      "length error: mean %.2f%%, Kalman %.2f%%\n",
      100 * rms(sp_mean), 100 * rms(sp_kf), 100 * rms(len_mean), 100 * rms(len_kf));
  EXPECT_LT(rms(sp_mean), 0.5 * rms(sp_kf));  // the cloud's slices: the mean is much better
  EXPECT_LT(rms(len_mean), 0.03);             // and the length is right
}

struct StageAllocs {
  std::uint64_t mog2 = 0, pyramid = 0, lk = 0, gftt = 0;
  std::size_t lk_points = 0, corners = 0;
};

/// What OpenCV itself allocates per call of each stage, on preallocated outputs, 1 thread
/// (after warm-up calls: OpenCV creates some per-thread state lazily).
StageAllocs opencv_stage_allocs() {
  cv::setNumThreads(1);
  avc::test::SyntheticScene sc;
  avc::test::SyntheticVideo video(sc);
  cv::Mat img(320, 640, CV_8UC1);
  auto next = [&](double x) { std::memcpy(img.data, video.render(x), 640 * 320); };
  auto mog2 = cv::createBackgroundSubtractorMOG2(500, 16.0, true);
  cv::Mat fg(320, 640, CV_8UC1);
  std::vector<cv::Mat> p0, p1;
  next(std::nan(""));
  for (int i = 0; i < 5; ++i) mog2->apply(img, fg);
  // image levels only, as the estimator builds them (kPyramidDerivatives: calc() derives them)
  constexpr bool derivs = false;
  cv::buildOpticalFlowPyramid(img, p0, cv::Size(21, 21), 3, derivs, cv::BORDER_REFLECT_101, cv::BORDER_CONSTANT, true);
  cv::buildOpticalFlowPyramid(img, p1, cv::Size(21, 21), 3, derivs, cv::BORDER_REFLECT_101, cv::BORDER_CONSTANT, true);
  auto lk = cv::SparsePyrLKOpticalFlow::create(cv::Size(21, 21), 3);
  std::vector<cv::Point2f> a, b, corners;
  std::vector<unsigned char> st;
  std::vector<float> err;
  a.reserve(200);
  b.reserve(200);
  st.reserve(200);
  err.reserve(200);
  corners.reserve(200);
  cv::Mat mask(320, 640, CV_8UC1, cv::Scalar(255));
  auto count = [](auto&& fn) {
    const std::uint64_t a0 = avc::test::aligned_count();
    avc::test::AllocScope s;
    fn();
    return all_allocs(s, a0);
  };
  next(300.0);
  StageAllocs r;
  for (int i = 0; i < 3; ++i) {
    r.mog2 = count([&] { mog2->apply(img, fg); });
    r.pyramid = count([&] {
      cv::buildOpticalFlowPyramid(img, p1, cv::Size(21, 21), 3, derivs, cv::BORDER_REFLECT_101, cv::BORDER_CONSTANT,
                                  true);
    });
    const cv::Rect box(300, 150, 220, 100);
    r.gftt = count([&] { cv::goodFeaturesToTrack(img(box), corners, 120, 0.01, 5, mask(box), 5); });
    a.assign(corners.begin(), corners.end());
    for (auto& p : a) p += cv::Point2f(300, 150);
    b = a;
    r.lk = count([&] { lk->calc(p0, p1, a, b, st, err); });
  }
  r.lk_points = a.size();
  r.corners = corners.size();
  return r;
}

// Stop and go with a ghost (docs/camera.md, "Stop and go: ghosts"): a plain-bodied vehicle (few
// corners, little of it changes between frames when slow) drives in at 8 px/frame (1.6 m/s),
// brakes at 1.07 m/s² to a stop, stands 4 s and pulls away. From the moment it brakes, the road
// behind it (the 120 px it has just uncovered) is 30 grey levels brighter, as when the camera's
// auto-exposure reacts to a large dark vehicle: static foreground merged into its blob. The
// distance the camera measures (∫ measured dt over the track) must match the truth within 5 %,
// and the vehicle must be seen moving until it has nearly stopped and as soon as it pulls away.
// Without the ghost guards the features settle on the bright road and the track measures
// 0 m/s while the vehicle still moves (printed, not asserted).
struct StopGoResult {
  double measured_m = 0, truth_m = 0;
  double last_moving_s = 0, first_moving_again_s = 0;  ///< measured > 0.3 m/s around the stop
  double truth_stop_s = 0, truth_go_s = 0;
};

StopGoResult run_stop_and_go(const GhostFilterConfig& ghost) {
  VisionConfig cfg = synthetic_config();
  cfg.ghost = ghost;
  SpeedEstimator est;
  EXPECT_EQ(est.configure(cfg), Status::Ok) << est.last_error();
  avc::test::SyntheticScene sc;
  sc.car_texture_amp = 4;
  avc::test::SyntheticVideo video(sc);
  const int warmup = 40;
  const double v0 = 8.0, a = 64.0 / 300.0;           // px/frame, px/frame²: 150 px to stop
  const double s1 = 345.0, tb = v0 / a, tc = 100.0;  // cruise distance, braking and standing frames
  const double x_start = 645.0, x_stop = x_start - s1 - 150.0;
  auto pos = [&](double k, double* v) {  // left edge and speed at frame k after warm-up
    const double ta = s1 / v0;
    if (k < ta) {
      *v = v0;
      return x_start - v0 * k;
    }
    if (k < ta + tb) {
      const double u = k - ta;
      *v = v0 - a * u;
      return x_start - s1 - v0 * u + 0.5 * a * u * u;
    }
    if (k < ta + tb + tc) {
      *v = 0.0;
      return x_stop;
    }
    const double u = k - ta - tb - tc;
    *v = std::min(v0, a * u);
    return x_stop - (u < v0 / a ? 0.5 * a * u * u : 0.5 * v0 * v0 / a + v0 * (u - v0 / a));
  };
  const double t_move0 = warmup * 0.04, brake_k = s1 / v0;
  StopGoResult r;
  r.truth_stop_s = t_move0 + (brake_k + tb) * 0.04;
  r.truth_go_s = r.truth_stop_s + tc * 0.04;
  std::vector<std::uint8_t> frame(static_cast<std::size_t>(sc.width) * sc.height);
  PassResult pr;
  for (int i = 0;; ++i) {
    double v = 0.0;
    const double k = i - warmup;
    const double x = i < warmup ? std::nan("") : pos(k, &v);
    if (!std::isnan(x) && x < -sc.car_w - 10.0) break;
    std::memcpy(frame.data(), video.render(x), frame.size());
    if (k >= brake_k) {  // the bright road behind the vehicle, where the car does not cover it
      for (int y = sc.car_y; y < sc.car_y + sc.car_h; ++y)
        for (int u = static_cast<int>(x_stop) + sc.car_w; u < static_cast<int>(x_stop) + sc.car_w + 120; ++u) {
          if (u >= x && u <= x + sc.car_w) continue;
          std::uint8_t& p = frame[static_cast<std::size_t>(y) * sc.width + u];
          p = static_cast<std::uint8_t>(std::min(255, p + 30));
        }
    }
    const GrayFrame f{frame.data(),
                      static_cast<std::uint16_t>(sc.width),
                      static_cast<std::uint16_t>(sc.height),
                      static_cast<std::size_t>(sc.width),
                      i * kPeriodNs,
                      static_cast<std::uint32_t>(i)};
    EXPECT_EQ(est.process(f), Status::Ok) << est.last_error();
    collect(est, &pr);
  }
  est.flush();
  collect(est, &pr);
  // the track with the most measurements, its ∫ measured dt against the truth over its span
  std::size_t best = 0;
  for (std::size_t i = 0; i < pr.tracks.size(); ++i)
    if (pr.tracks[i].measurements > pr.tracks[best].measurements) best = i;
  EXPECT_FALSE(pr.tracks.empty());
  if (pr.tracks.empty()) return r;
  const auto& smp = pr.samples[best];
  double t_prev = std::nan(""), v_prev = 0;
  r.first_moving_again_s = 1e9;
  for (const auto& x : smp) {
    if (!std::isfinite(x.measured_mps)) continue;
    const double t = sec(x.t_ns);
    if (!std::isnan(t_prev)) {
      r.measured_m += 0.5 * (v_prev + x.measured_mps) * (t - t_prev);
      double va = 0, vb = 0;
      (void)pos((t_prev - t_move0) / 0.04, &va);
      (void)pos((t - t_move0) / 0.04, &vb);
      r.truth_m += 0.5 * (va + vb) * 25.0 * kZ / kFx * (t - t_prev);
    }
    if (x.measured_mps > 0.3 && t < r.truth_stop_s + 1.0) r.last_moving_s = t;
    if (x.measured_mps > 0.3 && t > r.truth_stop_s + 1.0) r.first_moving_again_s = std::min(r.first_moving_again_s, t);
    t_prev = t;
    v_prev = x.measured_mps;
  }
  return r;
}

TEST(SpeedEstimator, StopAndGoBesideAGhostKeepsTheDistance) {
  const StopGoResult on = run_stop_and_go(GhostFilterConfig{});
  GhostFilterConfig off_cfg;
  off_cfg.motion_detect_when_moving = false;
  off_cfg.static_feature_min_px = 0.f;
  const StopGoResult off = run_stop_and_go(off_cfg);
  for (const auto* r : {&on, &off}) {
    std::printf(
        "ghost guards %s: measured %.3f m vs truth %.3f m (%+.1f%%); last moving at %.2f s (stop at %.2f s), "
        "moving again at %.2f s (start at %.2f s)\n",
        r == &on ? "on " : "off", r->measured_m, r->truth_m, 100 * (r->measured_m - r->truth_m) / r->truth_m,
        r->last_moving_s, r->truth_stop_s, r->first_moving_again_s, r->truth_go_s);
  }
  ASSERT_GT(on.truth_m, 1.0);
  EXPECT_NEAR(on.measured_m, on.truth_m, 0.05 * on.truth_m);
  // 0.3 m/s is reached 0.28 s before the stop and 0.28 s after the start (1.07 m/s²)
  EXPECT_GT(on.last_moving_s, on.truth_stop_s - 0.5);
  EXPECT_LT(on.first_moving_again_s, on.truth_go_s + 0.5);
}

TEST(SpeedEstimator, MeasurementsAreStampedInTheMiddleOfTheFrameInterval) {
  // A vehicle accelerating from 3 px/frame at 0.08 px/frame² (0.6 m/s at 0.4 m/s²): a frame's
  // displacement is the mean speed over the interval from the frame before, so its sample is
  // stamped half a frame earlier (measurement_t_ns); stamped at the frame's own time it read
  // a/2 = 0.04 px/frame (0.4-1.3 %) slow (issue 15: cars pulling away from a stop 2-6 % slow).
  VisionConfig cfg = synthetic_config();
  SpeedEstimator est;
  ASSERT_EQ(est.configure(cfg), Status::Ok) << est.last_error();
  avc::test::SyntheticVideo video(avc::test::SyntheticScene{});
  const auto& sc = video.scene();
  const int warmup = 40;
  const double v0 = 3.0, a = 0.08;  // px/frame, px/frame²
  PassResult pr;
  for (int i = 0;; ++i) {
    const double k = i - warmup;
    const double x = i < warmup ? std::nan("") : sc.width + 5.0 - v0 * k - 0.5 * a * k * k;
    if (!std::isnan(x) && x < -sc.car_w - 10.0) break;
    const GrayFrame f{video.render(x), static_cast<std::uint16_t>(sc.width), static_cast<std::uint16_t>(sc.height),
                      static_cast<std::size_t>(sc.width), i * kPeriodNs, static_cast<std::uint32_t>(i)};
    ASSERT_EQ(est.process(f), Status::Ok) << est.last_error();
    if (i > 0) {
      EXPECT_EQ(est.measurement_t_ns(), i * kPeriodNs - kPeriodNs / 2);
    }
    collect(est, &pr);
  }
  est.flush();
  collect(est, &pr);
  ASSERT_FALSE(pr.tracks.empty());
  std::vector<double> at_stamp, at_frame;  // measured - truth (px/frame)
  const double px_per_mps = kFx / kZ / 25.0;
  for (const auto& smp : pr.samples)
    for (const auto& x : smp) {
      if (!std::isfinite(x.measured_mps)) continue;
      const double k = sec(x.t_ns) / 0.04 - warmup;  // frames since the start, at the stamp
      at_stamp.push_back(x.measured_mps * px_per_mps - (v0 + a * k));
      at_frame.push_back(x.measured_mps * px_per_mps - (v0 + a * (k + 0.5)));
    }
  ASSERT_GT(at_stamp.size(), 40u);
  std::printf("accelerating vehicle, %zu measurements: median error %+.4f px/frame at their stamp, %+.4f at the frame time\n",
              at_stamp.size(), median(at_stamp), median(at_frame));
  EXPECT_NEAR(median(at_stamp), 0.0, 0.015);
  EXPECT_NEAR(median(at_frame), -a / 2, 0.015);
}

TEST(SpeedEstimator, OpenCvStagesAllocations) {
  const StageAllocs s = opencv_stage_allocs();
  std::printf(
      "OpenCV allocations per call (preallocated outputs, 1 thread): MOG2 apply %llu, "
      "buildOpticalFlowPyramid %llu, SparsePyrLK calc (%zu points) %llu, goodFeaturesToTrack (%zu corners) %llu\n",
      static_cast<unsigned long long>(s.mog2), static_cast<unsigned long long>(s.pyramid), s.lk_points,
      static_cast<unsigned long long>(s.lk), s.corners, static_cast<unsigned long long>(s.gftt));
  EXPECT_GT(s.corners, 20u);
}

TEST(SpeedEstimator, AllocationsPerFrameAfterConfigure) {
  const StageAllocs stages = opencv_stage_allocs();
  SpeedEstimator est;
  ASSERT_EQ(est.configure(synthetic_config()), Status::Ok);
  avc::test::SyntheticScene sc;
  sc.seed = 21;
  avc::test::SyntheticVideo video(sc);
  const PassResult r = run_pass(est, video, 8.0, 0, 30);
  ASSERT_EQ(r.tracks.size(), 1u);
  ASSERT_FALSE(r.allocs_plain.empty());
  ASSERT_FALSE(r.allocs_detect.empty());
  const auto [pmin, pmax] = std::minmax_element(r.allocs_plain.begin(), r.allocs_plain.end());
  const auto [dmin, dmax] = std::minmax_element(r.allocs_detect.begin(), r.allocs_detect.end());
  const double pmean =
      std::accumulate(r.allocs_plain.begin(), r.allocs_plain.end(), 0.0) / static_cast<double>(r.allocs_plain.size());
  const double dmean = std::accumulate(r.allocs_detect.begin(), r.allocs_detect.end(), 0.0) /
                       static_cast<double>(r.allocs_detect.size());
  std::printf(
      "heap allocations per frame (%s): tracking frames %zu: min %llu max %llu mean %.1f; "
      "frames with a feature detection %zu: min %llu max %llu mean %.1f\n",
      avc::test::counts_aligned() ? "malloc + new + posix_memalign" : "ASan hook: every allocation",
      r.allocs_plain.size(), static_cast<unsigned long long>(*pmin), static_cast<unsigned long long>(*pmax), pmean,
      r.allocs_detect.size(), static_cast<unsigned long long>(*dmin), static_cast<unsigned long long>(*dmax), dmean);
  // Oracle: a tracking frame allocates no more than its three OpenCV calls do on their own, so
  // our code (masks, blobs, association, Kalman, samples) allocates nothing.
  const std::uint64_t opencv_per_frame = stages.mog2 + stages.pyramid + stages.lk;
  std::printf("OpenCV's own per-frame calls allocate %llu (MOG2 %llu + pyramid %llu + LK %llu)\n",
              static_cast<unsigned long long>(opencv_per_frame), static_cast<unsigned long long>(stages.mog2),
              static_cast<unsigned long long>(stages.pyramid), static_cast<unsigned long long>(stages.lk));
  EXPECT_LE(*pmax, opencv_per_frame);
  // A detection frame adds goodFeaturesToTrack's allocations (they grow with the candidates).
  EXPECT_LE(*dmax, opencv_per_frame + 2 * stages.gftt);
}

TEST(SpeedEstimator, RefusesBadConfigAndFrames) {
  SpeedEstimator est;
  GrayFrame none;
  EXPECT_EQ(est.process(none), Status::InvalidArgument);
  VisionConfig c = synthetic_config();
  c.roi = {100, 50, 640, 320};
  EXPECT_EQ(est.configure(c), Status::InvalidArgument);
  EXPECT_NE(std::strstr(est.last_error(), "vision.roi"), nullptr) << est.last_error();
  c = synthetic_config();
  c.close_kernel_px = 4;
  EXPECT_EQ(est.configure(c), Status::InvalidArgument);
  EXPECT_NE(std::strstr(est.last_error(), "close_kernel_px"), nullptr) << est.last_error();
  c = synthetic_config();
  c.camera.fx_px = 0;
  EXPECT_EQ(est.configure(c), Status::InvalidArgument);
  EXPECT_NE(std::strstr(est.last_error(), "vision.camera"), nullptr) << est.last_error();
  ASSERT_EQ(est.configure(synthetic_config()), Status::Ok);
  std::vector<std::uint8_t> px(640 * 360, 100);
  GrayFrame f{px.data(), 640, 360, 640, 0, 0};
  EXPECT_EQ(est.process(f), Status::Mismatch);
  EXPECT_NE(std::strstr(est.last_error(), "640x360"), nullptr) << est.last_error();
  f.height = 320;
  f.t_ns = 1'000'000'000;
  EXPECT_EQ(est.process(f), Status::Ok);
  f.t_ns = 500'000'000;
  EXPECT_EQ(est.process(f), Status::InvalidArgument);
  EXPECT_NE(std::strstr(est.last_error(), "older"), nullptr) << est.last_error();
}

TEST(CameraModel, JacobianMatchesFiniteDifferencesOfTheProjection) {
  // Oracle: project a plane point, move it along the motion, project again.
  const CameraModel m = side_plane_model(610.0, 600.0, 330.0, 170.0, {0.4, 6.5, 2.82}, -82.0, 14.0, -3.0, 1.9);
  ASSERT_EQ(validate(m), Status::Ok);
  auto project = [&](const std::array<double, 3>& p, double* u, double* v) {
    const auto& R = m.R_lane_cam;
    const double d[3] = {p[0] - m.position_m[0], p[1] - m.position_m[1], p[2] - m.position_m[2]};
    const double xc = R[0] * d[0] + R[3] * d[1] + R[6] * d[2];
    const double yc = R[1] * d[0] + R[4] * d[1] + R[7] * d[2];
    const double zc = R[2] * d[0] + R[5] * d[1] + R[8] * d[2];
    *u = m.fx_px * xc / zc + m.cx_px;
    *v = m.fy_px * yc / zc + m.cy_px;
  };
  for (double u : {50.0, 320.0, 600.0})
    for (double v : {40.0, 160.0, 300.0}) {
      std::array<double, 3> p{};
      ASSERT_TRUE(pixel_on_plane(m, u, v, &p));
      EXPECT_NEAR(p[1], 1.9, 1e-9);
      double u0, v0, u1, v1;
      project(p, &u0, &v0);
      EXPECT_NEAR(u0, u, 1e-6);
      EXPECT_NEAR(v0, v, 1e-6);
      const double h = 1e-4;
      project({p[0] + h, p[1], p[2]}, &u1, &v1);
      double ju, jv;
      ASSERT_TRUE(motion_jacobian(m, u, v, &ju, &jv));
      EXPECT_NEAR(ju, (u1 - u0) / h, 1e-3 * std::fabs(ju) + 1e-3);
      EXPECT_NEAR(jv, (v1 - v0) / h, 1e-3 * std::fabs(ju) + 1e-3);
    }
  // The level camera's special case is du·Z/fx: J = (-fx/Z, 0) (vehicles move leftwards).
  const CameraModel level = side_plane_model(500.0, 500.0, 320.0, 160.0, {0.0, 6.0, 1.5}, -90, 0, 0, 2.0);
  double ju, jv;
  ASSERT_TRUE(motion_jacobian(level, 123.0, 45.0, &ju, &jv));
  EXPECT_NEAR(ju, -500.0 / 4.0, 1e-9);
  EXPECT_NEAR(jv, 0.0, 1e-9);
  EXPECT_NEAR(plane_distance_m(level), 4.0, 1e-12);
  // pitch > 0 looks down; yaw -90 with no pitch is the level camera of the default model
  const auto R = rotation_from_ypr_deg(-90, 30, 0);
  EXPECT_NEAR(R[8], -0.5, 1e-12);  // optical axis z component = -sin(30°)
  const auto R14 = rotation_from_ypr_deg(-90, 14, 0);
  const CameraModel def;  // the documented default pose
  for (int i = 0; i < 9; ++i)
    EXPECT_NEAR(R14[static_cast<std::size_t>(i)], def.R_lane_cam[static_cast<std::size_t>(i)], 1e-12) << i;
  EXPECT_EQ(validate(def), Status::Ok);
  EXPECT_NEAR(plane_distance_m(def), 10.4 - 3.65, 1e-12);
  // the simulator's formula (tools/sim/simulator/scene.cpp) at one pose, typed out: f, r0, d0
  {
    const double y = 20.0 * 3.14159265358979323846 / 180, p = 10.0 * 3.14159265358979323846 / 180;
    const double f[3] = {std::cos(p) * std::cos(y), std::cos(p) * std::sin(y), -std::sin(p)};
    const double r0[3] = {std::sin(y), -std::cos(y), 0.0};
    const auto Rs = rotation_from_ypr_deg(20, 10, 0);
    for (int i = 0; i < 3; ++i) {
      EXPECT_NEAR(Rs[static_cast<std::size_t>(3 * i)], r0[i], 1e-12);
      EXPECT_NEAR(Rs[static_cast<std::size_t>(3 * i + 2)], f[i], 1e-12);
    }
  }
}

}  // namespace
