// Camera speed estimator: time per frame on synthetic 640 x 320 frames (a textured vehicle
// crossing at 12 px/frame; tests/camera/synthetic_video.hpp), split into tracking frames and
// frames that also detect features, plus the heap allocations per frame. Prints its figures.
#include <time.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <vector>

#include "avc/vision/speed_estimator.hpp"
#include "camera/synthetic_video.hpp"
#include "support/alloc_counter.hpp"

namespace {
/// CPU time of this thread (ms): robust against other load on the machine.
double thread_cpu_ms() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) * 1e3 + static_cast<double>(ts.tv_nsec) * 1e-6;
}
}  // namespace

int main() {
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
