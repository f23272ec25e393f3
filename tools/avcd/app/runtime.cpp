// run_pipeline: start-up (startup.cpp), the serial, camera and processing threads
// (serial_source.cpp, camera_worker.cpp, processor.cpp) and the main thread's supervision
// (supervisor.cpp) until the end; then the final status.
#include "runtime.hpp"

#include <cstdio>
#include <memory>
#include <string>
#include <thread>

#include "daemon.hpp"
#include "memory_trim.hpp"
#include "processor.hpp"
#include "runtime_shared.hpp"
#include "serial_source.hpp"
#include "session_recorder.hpp"
#include "startup.hpp"
#include "supervisor.hpp"
#include "uplink.hpp"
#if AVCD_HAVE_VISION
#include "camera_worker.hpp"
#endif

namespace avcd {

int run_pipeline(const AvcdConfig& cfg_in, const RunMode& mode, const AllocHooks* hooks, RunResult* result) {
  using avc::hal::monotonic_ns;
  RunResult local;
  RunResult& res = result ? *result : local;
  auto refuse = [&](const rt::StartError& e) {
    rt::log_line("%s", e.why.c_str());
    res.error = e.why;
    res.exit_code = e.code;
    return e.code;
  };
  // Stop signals are taken by the main thread only (sigtimedwait); block them before any thread.
  block_stop_signals();
  // The loader's and the static constructors' file pages leave the resident set before start-up
  // adds the model and the buffers (the start-up peak), the rest of start-up's after it.
  release_startup_file_pages();
  auto start = std::make_unique<rt::Startup>();
  rt::Startup& st = *start;
  if (const rt::StartError e = rt::prepare(cfg_in, mode, &st); e.code != 0) return refuse(e);
  const AvcdConfig& cfg = st.cfg;

  auto shared = std::make_unique<rt::Shared>(static_cast<std::size_t>(cfg.queues.scans),
                                             static_cast<std::size_t>(cfg.queues.camera));
  rt::Shared& sh = *shared;
  sh.backpressure = mode.replay && !mode.realtime;
  sh.hooks = hooks;
  sh.result = &res;
  sh.t0_mono_ns = monotonic_ns();
  sh.counters.link_state.store(mode.capture     ? 0
                               : st.link.sparse ? 2
                                                : 1);  // link budget: the status line's link= field
  sh.counters.link_xsec_per_m.store(static_cast<float>(st.link.xsec_per_m));
  sh.counters.model_xsec_per_m.store(static_cast<float>(st.link.model_xsec_per_m));
  std::unique_ptr<SessionRecorder> recorder;  // [record]: the live session kept on the device
  if (!mode.replay && !cfg.record.dir.empty()) {
    recorder =
        std::make_unique<SessionRecorder>(cfg.record, recorded_scene_json(cfg), cfg.driver.start_baud, sh.counters);
    recorder->start();
    sh.recorder = recorder.get();
  }
  if (const rt::StartError e = rt::open_camera(mode, sh, &st); e.code != 0) return refuse(e);
  // [uplink] (docs/fleet.md): seq continues from the log (and the broker's offset); the
  // uplink thread reads the log behind the processing thread.
  sh.first_seq =
      uplink::next_event_seq(st.log.path(), cfg.events.keep, cfg.uplink.enabled ? cfg.uplink.offset_file : "");
  std::unique_ptr<uplink::Uplink> up;
  if (cfg.uplink.enabled) {
    up = std::make_unique<uplink::Uplink>(uplink::UplinkSetup{cfg.uplink, st.log.path(), cfg.events.keep,
                                                              mode.capture ? "none" : st.model->view().model_id(),
                                                              AVCD_VERSION, &sh.counters, &sh.logged_seq});
    if (std::string why = up->start(); !why.empty()) return refuse({2, why});
  }

  // Start-up is done: the file pages it read (the model's validation, set-up code) leave too.
  release_startup_file_pages();
  SdNotify notify;
  rt::Processor proc(sh, cfg, mode, *st.pipeline, *st.source, st.cam_source.get(), st.log, st.gout);
  std::thread serial_t([&] {
    if (mode.replay)
      rt::serial_thread_replay(sh, st.reader, mode.realtime);
    else
      rt::serial_thread_live(sh, cfg);
  });
  std::thread camera_t;
#if AVCD_HAVE_VISION
  if (st.want_camera)
    camera_t = std::thread([&] { rt::camera_thread(sh, st.cs); });
  else
    sh.camera_done.store(true);
#else
  sh.camera_done.store(true);
#endif
  std::thread proc_t([&] { proc.run(); });
  notify.send("READY=1");
  if (!mode.replay)
    rt::log_line("running: serial %s, model %s (%s), events %s", cfg.serial_port.c_str(),
                 mode.capture ? "none (capture)" : st.model->view().model_id(), mode.capture ? "-" : st.model->path(),
                 st.log.path().c_str());

  const int stop_sig = rt::supervise(sh, cfg, mode, notify);
  sh.stop.store(true);
  serial_t.join();
  if (camera_t.joinable()) camera_t.join();
  proc_t.join();
  if (recorder) recorder->stop();
  if (up) up->stop(mode.replay ? 10.0 : 2.0);  // drain: what is left goes at the next start
  st.log.close();

  res.counters = snapshot(sh.counters);
  res.stop_signal = stop_sig;
  if (mode.print_summary) {
    char line[512];
    format_status_line(res.counters, static_cast<double>(monotonic_ns() - sh.t0_mono_ns) * 1e-9, line, sizeof line);
    std::fprintf(stderr, "%s (final)\n", line);
  }
  if (sh.fatal.load()) {
    res.exit_code = 1;
    res.error = "a device thread failed (see above)";
    return 1;
  }
  res.exit_code = 0;
  return 0;
}

}  // namespace avcd
