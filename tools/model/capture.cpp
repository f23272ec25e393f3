#include "capture.hpp"

#include <pthread.h>

#include <csignal>
#include <cstring>

#include "config.hpp"
#include "hal/recording_file.hpp"
#include "hal/session.hpp"
#include "runtime.hpp"
#include "vehicle_sink.hpp"

namespace avc::tools {
namespace {

/// Keeps every vehicle (allocates: training only).
class Collector final : public avcd::VehicleSink {
 public:
  explicit Collector(std::vector<CapturedVehicle>* out) : out_(out) {}
  void on_vehicle(const cloud::Vehicle& v, const pipeline::Event& e) override {
    CapturedVehicle c;
    c.event_id = e.id;
    c.t_start_s = e.t_start_s;
    c.t_end_s = e.t_end_s;
    c.speed_mps = e.speed_mps;
    c.speed_source = std::string(e.speed_source.view());
    c.points.assign(v.points.begin(), v.points.end());
    c.measurements = v.measurements;
    out_->push_back(std::move(c));
  }

 private:
  std::vector<CapturedVehicle>* out_;
};

std::string read_times(const hal::SessionPaths& paths, CaptureResult* out) {
  hal::RecordingReader reader;
  std::string err = hal::open_recording(paths, &reader);
  if (!err.empty()) return err;
  out->t0_unix_ns = reader.header().t0_unix_ns;
  rec::Chunk c;
  Status s;
  while ((s = reader.next(&c)) == Status::Ok) out->duration_s = static_cast<double>(c.t_ns) * 1e-9;
  return s == Status::Closed ? "" : paths.serial + ": " + reader.last_error();
}

}  // namespace

std::string recording_times(const std::string& session_dir, CaptureResult* out) {
  hal::SessionPaths paths;
  const std::string err = hal::find_session(session_dir, &paths);
  return err.empty() ? read_times(paths, out) : err;
}

std::string front_end_config_for(const std::string& session_dir, cloud::FrontEndConfig* cfg) {
  avcd::AvcdConfig ac;
  const std::string err = avcd::replay_config(session_dir, &ac);
  if (!err.empty()) return err;
  *cfg = ac.front_end;
  return "";
}

std::string front_end_config_file(const std::string& conf_path, cloud::FrontEndConfig* cfg) {
  avcd::AvcdConfig ac;
  std::vector<avcd::ConfigError> errors;
  if (!avcd::load_config_file(conf_path, &ac, &errors)) {
    std::string err;
    for (const avcd::ConfigError& e : errors) err += (err.empty() ? "" : "; ") + e.to_string();
    return err;
  }
  *cfg = ac.front_end;
  return "";
}

std::string capture_session(const std::string& session_dir, const std::string& speed, CaptureResult* out) {
  *out = CaptureResult{};
  hal::SessionPaths paths;
  std::string err = hal::find_session(session_dir, &paths);
  if (err.empty()) err = read_times(paths, out);
  if (err.empty()) err = front_end_config_for(session_dir, &out->front_end);
  if (!err.empty()) return err;
  avcd::AvcdConfig cfg;  // avcd's defaults; run_pipeline applies scene.json itself
  cfg.events.path.clear();
  cfg.events.echo_stdout = false;
  cfg.status.interval_s = 0.0;
  cfg.gpio.backend = "none";
  avcd::RunMode mode;
  mode.replay = true;
  mode.capture = true;
  mode.session_dir = session_dir;
  mode.speed = !speed.empty() ? speed : paths.frames.empty() ? "config" : "camera";
  mode.print_summary = false;
  Collector collector(&out->vehicles);
  mode.sink = &collector;
  avcd::RunResult res;
  // run_pipeline blocks the stop signals for its main thread's sigtimedwait; the tool restores
  // its mask afterwards, and a stop signal during the replay ends the tool (no partial session).
  sigset_t mask;
  pthread_sigmask(SIG_SETMASK, nullptr, &mask);
  const int rc = avcd::run_pipeline(cfg, mode, nullptr, &res);
  pthread_sigmask(SIG_SETMASK, &mask, nullptr);
  if (res.stop_signal != 0) return session_dir + ": interrupted (" + strsignal(res.stop_signal) + ")";
  if (rc != 0) return session_dir + ": replay failed: " + res.error;
  return "";
}

}  // namespace avc::tools
