// Camera speed estimator: time per frame on synthetic 640 x 320 frames (a textured vehicle
// crossing at 12 px/frame; tests/camera/synthetic_video.hpp), split into tracking frames and
// frames that also detect features, plus the heap allocations per frame. Prints its figures.
//
//   bench-camera                                   synthetic frames (above)
//   bench-camera --session DIR [--stage-marks] [--set KEY=VALUE ...]
//
// --session replays a session's frames.avcf (avc-sim session) through the estimator configured
// as avcd configures it from the session's scene.json (defaults elsewhere), and prints the frame
// count, the tracks and the per-stage CPU time. --stage-marks makes the estimator's stage hook
// (SpeedEstimator::set_stage_hook) issue a marker system call (number kStageMarkSyscall, unknown
// to Linux: it returns ENOSYS) on entering each stage; tools/qemu_insn_plugin.c sees it and
// charges the guest instructions to the stage (tools/bench_camera_arm.sh). --set overrides a
// VisionConfig field for trying a parameter without rebuilding (tests/camera/vision_overrides.hpp).
#include <sys/syscall.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <vector>

#include <cstdlib>
#include <cstring>
#include <string>

#include "avc/cloud/front_end_config.hpp"
#include "avc/vision/speed_estimator.hpp"
#include "camera/synthetic_video.hpp"
#include "camera/vision_overrides.hpp"
#include "hal/camera.hpp"
#include "hal/session.hpp"
#include "support/alloc_counter.hpp"

namespace {
/// CPU time of this thread (ms): robust against other load on the machine.
double thread_cpu_ms() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) * 1e3 + static_cast<double>(ts.tv_nsec) * 1e-6;
}

/// The marker system call of --stage-marks; tools/qemu_insn_plugin.c knows these numbers.
constexpr long kStageMarkSyscall = 0xA7C5;
constexpr long kStageMarkMagic = 0x61766373;  // "avcs"

struct StageClock {
  avc::vision::Stage current = avc::vision::Stage::Outside;
  double since_ms = 0.0;
  double ms[avc::vision::kStageCount] = {};
  bool marks = false;
};

void on_stage(void* ctx, avc::vision::Stage s) {
  auto* c = static_cast<StageClock*>(ctx);
  if (c->marks) ::syscall(kStageMarkSyscall, static_cast<long>(s), kStageMarkMagic);
  const double now = thread_cpu_ms();
  c->ms[static_cast<std::size_t>(c->current)] += now - c->since_ms;
  c->since_ms = now;
  c->current = s;
}

/// The estimator's configuration for a session, as avcd builds it (tools/avcd/app/runtime.cpp:
/// the [camera] defaults, scene.json's camera keys over them, the ROI the whole frame).
bool session_config(const std::string& dir, avc::vision::VisionConfig* v) {
  avc::hal::SessionScene sc;
  const std::string err = avc::hal::load_scene(dir + "/scene.json", &sc);
  if (!err.empty()) {
    std::fprintf(stderr, "bench-camera: %s\n", err.c_str());
    return false;
  }
  std::array<double, 3> pos{0.0, 6.0, 2.82};  // avcd's [camera] defaults (tools/avcd/app/config.hpp)
  if (sc.cam_position_m) pos = *sc.cam_position_m;
  v->camera = avc::vision::side_plane_model(sc.cam_fx_px.value_or(500.0), sc.cam_fy_px.value_or(500.0),
                                            sc.cam_cx_px.value_or(320.0), sc.cam_cy_px.value_or(240.0), pos,
                                            sc.cam_yaw_deg.value_or(0.0), sc.cam_pitch_deg.value_or(0.0),
                                            sc.cam_roll_deg.value_or(0.0), sc.cam_plane_y_m.value_or(3.0));
  avc::cloud::FrontEndConfig fe;  // the lane as avcd takes it from scene.json (lane_band)
  avc::hal::apply_scene(sc, &fe);
  v->lane = avc::vision::lane_volume(fe.lane.near_edge_m, fe.lane.width_m, fe.lane.margin_m, fe.lane.max_height_m);
  return true;
}

int run_session(const std::string& dir, bool marks, avc::vision::VisionConfig cfg) {
  auto cam = avc::hal::make_replay_camera((dir + "/frames.avcf").c_str(), avc::hal::ReplayCameraOptions{false});
  if (cam->configure(0, 0, avc::hal::PixelFormat::Gray8) != avc::Status::Ok || cam->start() != avc::Status::Ok) {
    std::fprintf(stderr, "bench-camera: %s\n", cam->last_error());
    return 1;
  }
  cfg.frame_width = cam->width();
  cfg.frame_height = cam->height();
  cfg.roi = {0, 0, cfg.frame_width, cfg.frame_height};
  avc::vision::SpeedEstimator est;
  if (est.configure(cfg) != avc::Status::Ok) {
    std::fprintf(stderr, "bench-camera: %s\n", est.last_error());
    return 1;
  }
  avc::hal::FrameBuffer fb;
  if (fb.allocate(cfg.frame_width, cfg.frame_height) != avc::Status::Ok) return 1;
  StageClock clk;
  clk.marks = marks;
  clk.since_ms = thread_cpu_ms();
  est.set_stage_hook(on_stage, &clk);
  std::uint32_t frames = 0, with_blobs = 0;
  std::uint64_t features = 0, detections = 0;
  for (;;) {
    const avc::Status s = cam->grab_into(fb, 0);
    if (s == avc::Status::Closed) break;
    if (s != avc::Status::Ok) {
      std::fprintf(stderr, "bench-camera: %s\n", cam->last_error());
      return 1;
    }
    const avc::vision::GrayFrame f{fb.data(), fb.width(), fb.height(), fb.stride(), static_cast<std::int64_t>(fb.t_ns),
                                   fb.index};
    avc::vision::FrameResult r;
    if (est.process(f, &r) != avc::Status::Ok) {
      std::fprintf(stderr, "bench-camera: %s\n", est.last_error());
      return 1;
    }
    ++frames;
    with_blobs += r.blobs > 0;
    features += r.features;
    detections += r.detections;
    while (est.finished_count() > 0) {
      const avc::speed::SpeedTrack& t = est.finished(0);
      std::printf("bench-camera: track %u %.2f..%.2f s, %u measured, mean %.3f m/s%s\n", t.id,
                  static_cast<double>(t.t_start_ns) * 1e-9, static_cast<double>(t.t_end_ns) * 1e-9, t.measurements,
                  static_cast<double>(t.mean_speed_mps), t.valid ? "" : " (invalid)");
      est.pop_finished();
    }
  }
  on_stage(&clk, avc::vision::Stage::Outside);
  std::printf("bench-camera: frames: %u (%u with blobs), features tracked per frame %.1f, detections %llu\n", frames,
              with_blobs, frames ? static_cast<double>(features) / frames : 0.0,
              static_cast<unsigned long long>(detections));
  for (std::size_t i = 1; i < avc::vision::kStageCount; ++i) {
    std::printf("bench-camera: stage %-10s thread CPU %.3f ms per frame\n",
                avc::vision::to_string(static_cast<avc::vision::Stage>(i)), frames ? clk.ms[i] / frames : 0.0);
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  std::string session;
  bool marks = false;
  avc::vision::VisionConfig scfg;
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--session") == 0 && i + 1 < argc) {
      session = argv[++i];
    } else if (std::strcmp(argv[i], "--stage-marks") == 0) {
      marks = true;
    } else if (std::strcmp(argv[i], "--set") == 0 && i + 1 < argc &&
               avc::test::apply_vision_override(argv[i + 1], &scfg)) {
      ++i;
    } else {
      std::fprintf(stderr, "usage: bench-camera [--session DIR [--stage-marks] [--set KEY=VALUE ...]]\n");
      return 2;
    }
  }
  if (!session.empty()) return session_config(session, &scfg) ? run_session(session, marks, scfg) : 1;

  using clock = std::chrono::steady_clock;
  avc::vision::VisionConfig cfg;  // the default installation's camera; synthetic frames fill the ROI
  avc::vision::SpeedEstimator est;
  if (est.configure(cfg) != avc::Status::Ok) {
    std::fprintf(stderr, "bench-camera: %s\n", est.last_error());
    return 1;
  }
  avc::test::SyntheticScene sc;
  avc::test::SyntheticVideo video(sc);
  std::vector<double> track_ms, detect_ms, idle_ms, track_cpu, detect_cpu, idle_cpu;
  std::vector<std::uint64_t> track_allocs;
  const int passes = 8;
  std::int64_t t = 0;
  int frame = 0;
  for (int p = 0; p < passes; ++p) {
    for (int i = -30; i < 80; ++i, ++frame, t += 40'000'000) {
      const double x = i < 0 ? std::nan("") : 650.0 - 12.0 * i;
      const std::uint8_t* px = video.render(x > -sc.car_w - 1.0 ? x : std::nan(""));
      const avc::vision::GrayFrame f{px, 640, 320, 640, t, static_cast<std::uint32_t>(frame)};
      avc::vision::FrameResult r;
      avc::test::AllocScope scope;
      const auto t0 = clock::now();
      const double c0 = thread_cpu_ms();
      if (est.process(f, &r) != avc::Status::Ok) return 1;
      const double cpu = thread_cpu_ms() - c0;
      const double ms = std::chrono::duration<double, std::milli>(clock::now() - t0).count();
      const std::uint64_t allocs = scope.count();
      if (r.state != avc::vision::FrameState::Ok) continue;
      if (r.detections > 0) {
        detect_ms.push_back(ms);
        detect_cpu.push_back(cpu);
      } else if (r.tracks > 0) {
        track_ms.push_back(ms);
        track_cpu.push_back(cpu);
        track_allocs.push_back(allocs);
      } else {
        idle_ms.push_back(ms);
        idle_cpu.push_back(cpu);
      }
      while (est.finished_count() > 0) est.pop_finished();
    }
  }
  auto report = [](const char* what, std::vector<double> v) {
    if (v.empty()) return;
    std::sort(v.begin(), v.end());
    double sum = 0;
    for (double x : v) sum += x;
    std::printf("bench-camera: %-34s %4zu frames: mean %.2f ms, median %.2f ms, p99 %.2f ms, max %.2f ms\n", what,
                v.size(), sum / static_cast<double>(v.size()), v[v.size() / 2], v[v.size() * 99 / 100], v.back());
  };
  report("empty road, wall", idle_ms);
  report("empty road, thread CPU", idle_cpu);
  report("tracking a vehicle, wall", track_ms);
  report("tracking a vehicle, thread CPU", track_cpu);
  report("tracking + detection, wall", detect_ms);
  report("tracking + detection, thread CPU", detect_cpu);
  std::uint64_t amax = 0;
  for (auto a : track_allocs) amax = std::max(amax, a);
  std::printf("bench-camera: heap allocations per tracking frame: max %llu (%s)\n",
              static_cast<unsigned long long>(amax), avc::test::counts_malloc() ? "new + malloc" : "new");
  return 0;
}
