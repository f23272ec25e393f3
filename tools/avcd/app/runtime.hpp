// avcd's run time: the three threads and what joins them (docs/avcd.md, "Threads").
//
//   serial thread      (serial_source.cpp) live: the LMS200 driver (hal/lms200) over the
//                      configured port, which detects, configures and reconnects with its
//                      backoff by itself, from the start (Lms200Driver::begin);
//                      replay: the session's serial.avcrec decoded as the driver decodes
//                      (hal/recording_decode), at its recorded pace (--realtime) or at once.
//                      Each B0 scan goes into the scan queue (SpscRing, drop-newest, counted).
//   camera thread      (camera_worker.cpp) live: camera.device (hal::make_camera: V4L2, or
//                      a .avcf file camera on a bench); replay: the session's frames.avcf.
//                      Each frame goes through the speed estimator (avc/vision: MOG2, KLT, Kalman,
//                      accumulated mean); finished speed tracks, frame times and the camera's
//                      health go into the camera queue (SpscRing).
//   processing thread  (processor.cpp) the VehiclePipeline (front end -> descriptors ->
//                      classifier), the speed source (camera tracks matched by time, or the
//                      fallback), the event log (write + fdatasync per event), stdout, and the
//                      GPIO lines.
//   main thread        (supervisor.cpp) signals (SIGTERM/SIGINT: stop, drain, flush, exit 0),
//                      the status line, the systemd watchdog.
// Start-up (startup.cpp) builds what they run on and refuses a bad model, session or backend;
// run_pipeline (runtime.cpp) wires them; runtime_shared.hpp has what they share.
// Replay without --realtime never drops: the producers wait for room instead (backpressure),
// so a replay gives the same events whatever the machine's speed.
#pragma once
#include <cstdint>
#include <string>

#include "config.hpp"
#include "counters.hpp"
#include "vehicle_sink.hpp"

namespace avcd {

struct RunMode {
  bool replay = false;
  std::string session_dir;       ///< replay: serial.avcrec, frames.avcf, scene.json, truth.json
  bool realtime = false;         ///< replay: original timing (else as fast as possible)
  std::string speed = "camera";  ///< replay: camera (frames.avcf), truth (truth.json), config
  std::string gpio_log;          ///< "" none; "-" stderr; else a file: every GPIO line change
  bool print_summary = true;     ///< final status line on stderr
  /// No model: front end + speed + registration only; events have class unknown, head "none"
  /// (VehiclePipeline::init_capture). The model compiler captures training clouds this way.
  bool capture = false;
  /// Called on the processing thread after each event is logged (--export-dir, training). It
  /// may allocate: the allocation-free steady state holds only without a sink.
  VehicleSink* sink = nullptr;
};

/// Test hooks: per-thread heap allocation counting after warm-up (tests/avcd links
/// tests/support/alloc_counter). Null members: not measured.
struct AllocHooks {
  void (*begin)() = nullptr;           ///< start counting on the calling thread
  std::uint64_t (*count)() = nullptr;  ///< allocations on the calling thread since begin()
};

struct RunResult {
  int exit_code = 0;
  CountersSnapshot counters{};
  static constexpr std::uint64_t kNotMeasured = ~0ull;
  std::uint64_t allocs_serial = kNotMeasured;      ///< serial thread, after its first scan
  std::uint64_t allocs_processing = kNotMeasured;  ///< processing thread, after the first event
  std::uint64_t allocs_camera = kNotMeasured;      ///< camera thread, after the warm-up frames
  std::uint64_t frames_measured = 0;               ///< frames counted in allocs_camera
  std::uint64_t allocs_frame_hook = 0;             ///< of allocs_camera: inside the recorder's frame hook
  std::uint64_t events_measured = 0;               ///< events counted in allocs_processing
  std::uint64_t scans_measured = 0;                ///< scans counted in allocs_serial
  int stop_signal = 0;                             ///< the stop signal that ended the run (0 none)
  std::string error;                               ///< why it failed (also on stderr)
};

/// Runs until a stop signal (live) or the end of the session (replay).
/// @return the exit code: 0 clean stop / end; 1 runtime failure (event log, GPIO, devices);
/// 2 refused at start (model corrupt or mismatched, bad session, bad backend).
int run_pipeline(const AvcdConfig& cfg, const RunMode& mode, const AllocHooks* hooks, RunResult* result);

/// Replay: `cfg` with the session's scene.json applied (see apply_scene_json), as run_pipeline
/// runs it; the model compiler binds its models to the same configuration. @return "" or why not.
std::string replay_config(const std::string& session_dir, AvcdConfig* cfg);

/// Replay: copies the scanner mount, range calibration, lane and camera calibration of a
/// session's scene.json into `cfg` (the session says how it was recorded). @return "" or why not.
std::string apply_scene_json(const std::string& scene_path, AvcdConfig* cfg);

}  // namespace avcd
