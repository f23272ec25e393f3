// The speed estimator on simulated sessions (avc-sim session: frames.avcf + scene.json +
// truth.json, docs/simulator.md): every simulated vehicle's laser pass is matched to a camera
// track through the camera SpeedSource, and its speed is compared with the truth over the pass.
// Also the seed's finding on these sessions, and the along-lane length the speed registers.
// Host only: needs avc-sim from the same build (skips with a message without it).
//
// AVC_SIM_SESSION_DIR=DIR runs on an existing session instead of simulating one (DIR,DIR: several);
// AVC_VISION_SET="key=value,..." overrides estimator parameters (camera/vision_overrides.hpp).
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "avc/speed/camera_speed_source.hpp"
#include "avc/vision/speed_estimator.hpp"
#include "camera/vision_overrides.hpp"
#include "hal/camera.hpp"

namespace {

using avc::Status;
namespace fs = std::filesystem;
using json = nlohmann::json;

double sec(std::int64_t ns) { return static_cast<double>(ns) / 1e9; }

struct Truth {
  int id = 0;
  std::string cls, kind;
  double t_enter = 0, t_exit = 0, length = 0, width = 0, lane_y = 0;
  std::vector<double> t, v;  ///< speed profile
  double v_at(double x) const {
    if (x <= t.front()) return v.front();
    if (x >= t.back()) return v.back();
    const auto it = std::upper_bound(t.begin(), t.end(), x);
    const std::size_t i = static_cast<std::size_t>(it - t.begin());
    return v[i - 1] + (v[i] - v[i - 1]) * (x - t[i - 1]) / (t[i] - t[i - 1]);
  }
  /// ∫ v dt over [a, b] (m), trapezoids on a fine grid (the profile is piecewise linear).
  double travelled(double a, double b) const {
    const int n = 400;
    double d = 0;
    for (int k = 0; k < n; ++k) {
      const double x0 = a + (b - a) * k / n, x1 = a + (b - a) * (k + 1) / n;
      d += 0.5 * (v_at(x0) + v_at(x1)) * (x1 - x0);
    }
    return d;
  }
  double pass_speed() const { return travelled(t_enter, t_exit) / (t_exit - t_enter); }
};

/// The estimator's configuration for a session's scene.json: its camera, the side plane at the
/// lane centre + a nominal half width (the laser's lateral measurement refines it later).
avc::vision::VisionConfig config_for(const json& scene, double* plane_y, double* camera_y) {
  const json& c = scene.at("camera");
  const json& lane = scene.at("lane");
  avc::vision::VisionConfig v;
  v.frame_width = c.at("width_px").get<std::uint16_t>();
  v.frame_height = c.at("height_px").get<std::uint16_t>();
  v.roi = {0, 0, v.frame_width, v.frame_height};
  const auto p = c.at("position_m");
  *plane_y = lane.at("near_edge_m").get<double>() + 0.5 * lane.at("width_m").get<double>() + 0.9;
  *camera_y = p[1].get<double>();
  v.camera = avc::vision::side_plane_model(c.at("fx_px"), c.at("fy_px"), c.at("cx_px"), c.at("cy_px"),
                                           {p[0].get<double>(), p[1].get<double>(), p[2].get<double>()},
                                           c.at("yaw_deg"), c.at("pitch_deg"), c.at("roll_deg"), *plane_y);
  // the lane's space as avcd takes it (lane_band): [lane] margin_m 0.3 and max_height_m 4.8, avcd's defaults
  v.lane = avc::vision::lane_volume(lane.at("near_edge_m").get<double>(), lane.at("width_m").get<double>(), 0.3, 4.8);
  return v;
}

/// The sessions to test: AVC_SIM_SESSION_DIR, or two simulated here (seeds 17 and 15: 10
/// vehicles of every class size (bike .. bus) and speed profile kind: 4 constant, 2 accelerating,
/// 1 braking, 3 stop and go).
std::vector<fs::path> sessions(std::string* why, bool* generated) {
  *generated = false;
  if (const char* env = std::getenv("AVC_SIM_SESSION_DIR")) {
    std::vector<fs::path> out;
    const std::string all(env);
    for (std::size_t a = 0; a <= all.size();) {
      const std::size_t b = std::min(all.find(',', a), all.size());
      if (b > a) out.emplace_back(all.substr(a, b - a));
      a = b + 1;
    }
    return out;
  }
  const fs::path sim = fs::path(AVC_BIN_DIR) / "avc-sim";
  if (!fs::exists(sim)) {
    *why = "avc-sim not built in " + std::string(AVC_BIN_DIR) + ": simulated sessions not tested";
    return {};
  }
  std::vector<fs::path> out;
  for (int seed : {17, 15}) {
    const fs::path dir =
        fs::temp_directory_path() / ("avc_camsim_" + std::to_string(::getpid()) + "_" + std::to_string(seed));
    const std::string cmd = sim.string() + " session --vehicles 5 --seed " + std::to_string(seed) +
                            " --lead-in-s 2 --quiet --out '" + dir.string() + "'";
    if (std::system(cmd.c_str()) != 0) {
      *why = "avc-sim failed: " + cmd;
      return {};
    }
    out.push_back(dir);
  }
  *generated = true;
  return out;
}

struct Errors {
  std::vector<double> nominal, laser, length, scan_mean, scan_kf;
  /// Vehicles that stood still in view (a zero-speed stretch in the profile): who, laser-plane
  /// error (1 when the camera did not answer).
  std::vector<std::pair<std::string, double>> stopped;
};

/// True when the speed profile stands still for a stretch (two successive knots at 0 m/s).
bool stands_still(const Truth& v) {
  for (std::size_t i = 0; i + 1 < v.v.size(); ++i)
    if (v.v[i] == 0.0 && v.v[i + 1] == 0.0) return true;
  return false;
}

/// Runs one session through the estimator and the camera SpeedSource; appends the errors.
void run_session(const fs::path& dir, Errors* err) {
  json scene, truth;
  std::ifstream(dir / "scene.json") >> scene;
  std::ifstream(dir / "truth.json") >> truth;
  double plane_y = 0, camera_y = 0;
  avc::vision::VisionConfig cfg = config_for(scene, &plane_y, &camera_y);
  ASSERT_TRUE(avc::test::apply_vision_overrides_from_env(&cfg));
  // The simulator's rotation and ours agree (one convention, scene.json "R_lane_cam").
  const json& R = scene.at("camera").at("R_lane_cam");
  for (std::size_t i = 0; i < 3; ++i)
    for (std::size_t j = 0; j < 3; ++j) ASSERT_NEAR(cfg.camera.R_lane_cam[3 * i + j], R[i][j].get<double>(), 1e-9);

  std::vector<Truth> vehicles;
  for (const json& v : truth.at("vehicles")) {
    Truth t;
    t.id = v.at("id");
    t.cls = v.at("class");
    t.kind = v.at("speed_profile").at("kind");
    t.t_enter = v.at("t_enter_s");
    t.t_exit = v.at("t_exit_s");
    t.length = v.at("length_m");
    t.width = v.at("width_m");
    t.lane_y = v.at("lane_y_m");
    t.t = v.at("speed_profile").at("t_s").get<std::vector<double>>();
    t.v = v.at("speed_profile").at("speed_mps").get<std::vector<double>>();
    vehicles.push_back(t);
  }
  ASSERT_FALSE(vehicles.empty());

  avc::vision::SpeedEstimator est;
  ASSERT_EQ(est.configure(cfg), Status::Ok) << est.last_error();
  avc::hal::ReplayCameraOptions ro;
  ro.realtime = false;
  auto cam = avc::hal::make_replay_camera((dir / "frames.avcf").c_str(), ro);
  ASSERT_EQ(cam->configure(cfg.frame_width, cfg.frame_height, avc::hal::PixelFormat::Gray8), Status::Ok)
      << cam->last_error();
  avc::hal::FrameBuffer fb;
  ASSERT_EQ(fb.allocate(cfg.frame_width, cfg.frame_height), Status::Ok);
  ASSERT_EQ(cam->start(), Status::Ok);

  avc::speed::CameraSpeedConfig scfg;
  scfg.camera_y_m = static_cast<float>(camera_y);
  avc::speed::CameraSpeedSource nominal(scfg);  // side plane at the nominal lane-centre + 0.9 m
  scfg.rescale_with_laser = true;
  scfg.far_side_offset_m = 0.f;  // per pass below: the measured half width
  std::vector<avc::speed::SpeedTrack> tracks;
  std::vector<std::vector<avc::speed::TrackSample>> profiles;
  std::uint32_t frames = 0;
  auto drain = [&] {
    while (est.finished_count() > 0) {
      tracks.push_back(est.finished(0));
      const auto s = est.finished_samples(0);
      profiles.emplace_back(s.begin(), s.end());
      nominal.add_track(est.finished(0), est.finished_samples(0));
      est.pop_finished();
    }
  };
  for (;;) {
    const Status s = cam->grab_into(fb, 0);
    if (s == Status::Closed) break;
    ASSERT_EQ(s, Status::Ok) << cam->last_error();
    const avc::vision::GrayFrame f{fb.data(), fb.width(), fb.height(), fb.stride(), static_cast<std::int64_t>(fb.t_ns),
                                   fb.index};
    ASSERT_EQ(est.process(f), Status::Ok) << est.last_error();
    ++frames;
    // debugging aid: AVC_CAMERA_DUMP_DIR + AVC_CAMERA_DUMP_FRAMES="i,j,..." write those frames,
    // the foreground and the tracks' features (frame_i.pgm, mask_i.pgm, tracks_i.csv)
    if (const char* list = std::getenv("AVC_CAMERA_DUMP_FRAMES"); list && std::getenv("AVC_CAMERA_DUMP_DIR")) {
      const std::string want = std::string(",") + list + ",";
      if (want.find("," + std::to_string(fb.index) + ",") != std::string::npos) {
        const fs::path d = std::getenv("AVC_CAMERA_DUMP_DIR");
        fs::create_directories(d);
        const std::string n = std::to_string(fb.index);
        std::ofstream pf(d / ("frame_" + n + ".pgm"), std::ios::binary);
        pf << "P5\n" << fb.width() << " " << fb.height() << "\n255\n";
        pf.write(reinterpret_cast<const char*>(fb.data()), static_cast<std::streamsize>(fb.size_bytes()));
        std::ofstream mf(d / ("mask_" + n + ".pgm"), std::ios::binary);
        mf << "P5\n" << cfg.roi.width << " " << cfg.roi.height << "\n255\n";
        for (int y = 0; y < cfg.roi.height; ++y)
          mf.write(
              reinterpret_cast<const char*>(est.foreground() + static_cast<std::size_t>(y) * est.foreground_stride()),
              cfg.roi.width);
        std::ofstream tf(d / ("tracks_" + n + ".csv"));
        tf << "id,x0,y0,x1,y1,fx,fy,px,py,measured_mps,kalman_mps\n";
        for (std::size_t k = 0; k < est.active_tracks(); ++k) {
          const auto tv = est.track(k);
          for (std::size_t j = 0; j < tv.features.size(); ++j) {
            tf << tv.id << "," << tv.x0 << "," << tv.y0 << "," << tv.x1 << "," << tv.y1 << "," << tv.features[j].x
               << "," << tv.features[j].y << "," << (j < tv.previous.size() ? tv.previous[j].x : NAN) << ","
               << (j < tv.previous.size() ? tv.previous[j].y : NAN) << "," << tv.measured_mps << "," << tv.kalman_mps
               << "\n";
          }
        }
      }
    }
    drain();
  }
  est.flush();
  drain();
  if (const char* dump = std::getenv("AVC_CAMERA_DUMP_DIR")) {
    fs::create_directories(dump);
    std::ofstream f(fs::path(dump) / "sim_samples.csv");
    f << "id,t_s,measured_mps,kalman_mps,mean_mps,features\n";
    for (std::size_t k = 0; k < tracks.size(); ++k)
      for (const auto& x : profiles[k])
        f << tracks[k].id << "," << sec(x.t_ns) << "," << x.measured_mps << "," << x.kalman_mps << "," << x.mean_mps
          << "," << x.features << "\n";
  }
  std::printf("%s: %u frames, %zu vehicles, %zu camera tracks; the ROI spans x = %.2f .. %.2f m on the side plane\n",
              dir.c_str(), frames, vehicles.size(), tracks.size(), est.view_x_min_m(), est.view_x_max_m());
  for (const auto& t : tracks) {
    std::printf(
        "  track %u: %.2f..%.2f s, %u frames, %u measured, mean %.3f m/s, Kalman %.3f, spread %.3f, area %.0f%s\n",
        t.id, sec(t.t_start_ns), sec(t.t_end_ns), t.frames, t.measurements, t.mean_speed_mps, t.kalman_speed_mps,
        t.measured_sigma_mps, t.max_blob_area_px, t.valid ? "" : " (not valid)");
  }

  std::vector<double>& err_nominal = err->nominal;
  std::vector<double>& err_laser = err->laser;
  std::vector<double>& len_err = err->length;
  std::vector<double>& sp_mean = err->scan_mean;
  std::vector<double>& sp_kf = err->scan_kf;
  for (const Truth& v : vehicles) {
    avc::speed::PassQuery q;
    q.vehicle_seq = static_cast<std::uint32_t>(v.id);
    q.t_start_ns = static_cast<std::int64_t>(v.t_enter * 1e9);
    q.t_end_ns = static_cast<std::int64_t>(v.t_exit * 1e9);
    avc::speed::PassSpeed out(4);
    ASSERT_EQ(nominal.pass_speed(q, &out), Status::Ok);
    const auto d = nominal.last_decision();
    const double truth_v = v.pass_speed();
    const double e_nom = (out.mean_speed_mps - truth_v) / truth_v;
    // with the laser's lateral measurement (here: the truth's far side, lane_y + width / 2)
    const double d_used = camera_y - plane_y, d_true = camera_y - (v.lane_y + 0.5 * v.width);
    const double v_laser = out.mean_speed_mps * d_true / d_used;
    const double e_las = (v_laser - truth_v) / truth_v;
    const double L = v_laser * (v.t_exit - v.t_enter);
    std::printf(
        "  vehicle %d %-9s %-12s pass %.2f..%.2f s: truth %.3f m/s; camera %-10s track %lld: nominal plane %.3f "
        "(%+.1f%%), laser plane %.3f (%+.1f%%); length %.2f m vs %.2f m (%+.1f%%)\n",
        v.id, v.cls.c_str(), v.kind.c_str(), v.t_enter, v.t_exit, truth_v, avc::speed::to_string(out.kind),
        static_cast<long long>(d.track_id), out.mean_speed_mps, 100 * e_nom, v_laser, 100 * e_las, L, v.length,
        100 * (L - v.length) / v.length);
    if (stands_still(v)) {
      err->stopped.emplace_back("vehicle " + std::to_string(v.id) + " (" + v.cls + ")",
                                out.kind == avc::speed::SpeedSourceKind::Camera ? e_las : 1.0);
    }
    if (out.kind != avc::speed::SpeedSourceKind::Camera) {
      err_nominal.push_back(1.0);
      err_laser.push_back(1.0);
      continue;
    }
    err_nominal.push_back(std::fabs(e_nom));
    err_laser.push_back(std::fabs(e_las));
    len_err.push_back(std::fabs(L - v.length) / v.length);
    // the seed's finding on this vehicle: speed error per scan (75 Hz over the pass)
    std::size_t k = 0;
    for (; k < tracks.size() && static_cast<std::int64_t>(tracks[k].id) != d.track_id; ++k) {}
    if (k == tracks.size() || v.kind != "constant") continue;
    const double scale = d_true / d_used;
    double e2m = 0, e2k = 0;
    int n = 0;
    for (double t = v.t_enter; t < v.t_exit; t += 1.0 / 75, ++n) {
      double vk = std::nan("");
      for (std::size_t j = 0; j + 1 < profiles[k].size(); ++j) {
        const auto& a = profiles[k][j];
        const auto& b = profiles[k][j + 1];
        if (sec(a.t_ns) <= t && t <= sec(b.t_ns)) {
          vk = a.kalman_mps + (b.kalman_mps - a.kalman_mps) * (t - sec(a.t_ns)) / (sec(b.t_ns) - sec(a.t_ns));
        }
      }
      if (std::isnan(vk))
        vk = t < sec(profiles[k].front().t_ns) ? profiles[k].front().kalman_mps : profiles[k].back().kalman_mps;
      e2m += std::pow(v_laser - v.v_at(t), 2);
      e2k += std::pow(vk * scale - v.v_at(t), 2);
    }
    sp_mean.push_back(std::sqrt(e2m / n) / truth_v);
    sp_kf.push_back(std::sqrt(e2k / n) / truth_v);
  }
}

double median(std::vector<double> e) {
  std::sort(e.begin(), e.end());
  return e.empty() ? 1.0 : (e.size() % 2 ? e[e.size() / 2] : 0.5 * (e[e.size() / 2 - 1] + e[e.size() / 2]));
}

TEST(SimSession, SpeedWithinFivePercentAndTheSeedsFinding) {
  std::string why;
  bool generated = false;
  const std::vector<fs::path> dirs = sessions(&why, &generated);
  if (dirs.empty()) GTEST_SKIP() << why;
  Errors e;
  for (const fs::path& d : dirs) {
    run_session(d, &e);
    if (::testing::Test::HasFatalFailure()) return;
  }
  std::printf(
      "all sessions, %zu vehicles: median speed error: nominal side plane %.2f%%, laser side plane %.2f%%; "
      "median registered length error %.2f%%\n",
      e.laser.size(), 100 * median(e.nominal), 100 * median(e.laser), 100 * median(e.length));
  EXPECT_LE(median(e.laser), 0.05);    // the criterion, with the laser's lateral measurement
  EXPECT_LE(median(e.nominal), 0.10);  // without it (the side plane at the nominal lane centre + 0.9 m)
  EXPECT_LE(median(e.length), 0.05);
  ASSERT_FALSE(e.scan_mean.empty()) << "no constant-speed vehicle in the sessions";
  std::printf(
      "seed's finding, %zu constant-speed vehicles: median speed error per scan: accumulated mean %.2f%%, "
      "per-frame Kalman %.2f%%\n",
      e.scan_mean.size(), 100 * median(e.scan_mean), 100 * median(e.scan_kf));
  // The simulator's frames are clean: the per-frame measurements are nearly noise-free and the
  // filtered speed is as good as the mean (the two tie within half a percent). The seed's
  // finding needs noisy measurements; it is asserted strictly on jittered frames in
  // vision_finding_test. Here: the accumulated mean is no worse than the filter, and both are
  // accurate.
  EXPECT_LE(median(e.scan_mean), median(e.scan_kf) + 0.005);
  EXPECT_LT(median(e.scan_mean), 0.02);
  if (generated)
    for (const fs::path& d : dirs) fs::remove_all(d);
}

/// The session in $env, else one simulated with `avc-sim session ARGS` into a temporary
/// directory (*generated set); empty when avc-sim is not built (a failed run fails the test).
fs::path session_or_simulate(const char* env, const std::string& tag, const std::string& args, bool* generated) {
  *generated = false;
  if (const char* d = std::getenv(env)) return d;
  const fs::path sim = fs::path(AVC_BIN_DIR) / "avc-sim";
  if (!fs::exists(sim)) return {};
  const fs::path dir = fs::temp_directory_path() / (tag + std::to_string(::getpid()));
  const std::string cmd = sim.string() + " session " + args + " --quiet --out '" + dir.string() + "'";
  EXPECT_EQ(std::system(cmd.c_str()), 0) << "avc-sim failed: " << cmd;
  *generated = true;
  return dir;
}

// Stop and go (docs/camera.md, "Stop and go: ghosts"): four buses, trucks and vans that each
// brake to a standstill in view, stand 5-7 s and drive off (seed 81: a van, a bus longer than
// the view, two trucks; 76 s, 1,911 frames). Every one's camera pass speed (laser side plane)
// is within 5 % of ∫v dt / pass time. Before the ghost guards and the time-weighted pass mean
// (docs/camera.md) they were +13.0 %, +4.0 %, -4.6 % and +8.8 %; with them -0.9 %, +0.6 %,
// -0.9 %, +0.7 % (x86-64). AVC_STOP_GO_SESSION_DIR=DIR runs on an existing session instead.
TEST(SimSession, StopAndGoEveryStoppedVehicleWithinFivePercent) {
  bool generated = false;
  const fs::path dir =
      session_or_simulate("AVC_STOP_GO_SESSION_DIR", "avc_stopgo_",
                          "--vehicles 4 --classes bus,truck,van --motion stop_and_go --dwell-s 5,7"
                          " --min-speed-kmh 15 --max-speed-kmh 40 --seed 81 --lead-in-s 2 --no-pedestrians",
                          &generated);
  if (dir.empty()) GTEST_SKIP() << "avc-sim not built in " << AVC_BIN_DIR;
  if (::testing::Test::HasFatalFailure()) return;
  Errors e;
  run_session(dir, &e);
  if (::testing::Test::HasFatalFailure()) return;
  ASSERT_FALSE(e.stopped.empty()) << "no vehicle stood still in " << dir;
  for (const auto& [who, err] : e.stopped) EXPECT_LE(err, 0.05) << who << " stood still in view";
  std::printf("stop and go: %zu stopped vehicles, largest laser-plane speed error %.2f%%\n", e.stopped.size(),
              100 * std::max_element(e.stopped.begin(), e.stopped.end(), [](const auto& a, const auto& b) {
                      return a.second < b.second;
                    })->second);
  if (generated) fs::remove_all(dir);
}

}  // namespace

// Long buses in stop and go (issue 15, docs/camera.md "Speed tail"): six buses (7.4-11.9 m,
// longer than the view) that brake to a standstill in view and drive off
// (`avc-sim session --vehicles 6 --classes bus --motion stop_and_go --seed 1`; seed 1 is the first
// seed tried, not a choice). Two causes: a standing track whose features all lay on static
// background kept them (no re-detection while standing) and measured 0 m/s while the bus pulled
// away; and a bus's track that ended while it drove off had its last speed held over the rest of
// the pass, where another track followed it. Laser-plane errors before (x86-64, Release): -9.1,
// -4.0, +0.4, -22.8, -28.8, -0.9 %; with the re-detection only -4.1, -7.2, +0.5, -4.9, -23.4,
// -0.9 %; with the chaining of tracks too -4.1, -1.7, +0.5, -4.9, -0.9, -0.9 %.
// AVC_BUS_SESSION_DIR=DIR runs on an existing session instead.
TEST(SimSession, LongBusesInStopAndGoNotCutShortByTheirTracks) {
  bool generated = false;
  const fs::path dir = session_or_simulate("AVC_BUS_SESSION_DIR", "avc_buses_",
                                           "--vehicles 6 --classes bus --motion stop_and_go --seed 1", &generated);
  if (dir.empty()) GTEST_SKIP() << "avc-sim not built in " << AVC_BIN_DIR;
  if (::testing::Test::HasFatalFailure()) return;
  Errors e;
  run_session(dir, &e);
  if (::testing::Test::HasFatalFailure()) return;
  ASSERT_EQ(e.laser.size(), 6u);
  const double worst = *std::max_element(e.laser.begin(), e.laser.end());
  std::printf("long buses, stop and go: median laser-plane speed error %.2f%%, largest %.2f%%\n", 100 * median(e.laser),
              100 * worst);
  EXPECT_LE(median(e.laser), 0.03);
  EXPECT_LE(worst, 0.06);
  if (generated) fs::remove_all(dir);
}
