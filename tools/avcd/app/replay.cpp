// avcd replay SESSION_DIR --model FILE [...]: a recorded or simulated session through the same
// pipeline as `avcd run` (runtime.hpp), with replay backends instead of devices and the fake
// GPIO backend.
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "commands.hpp"
#include "config.hpp"
#include "export.hpp"
#include "runtime.hpp"

namespace {

void replay_usage(std::FILE* out) {
  std::fprintf(out,
               "usage: avcd replay SESSION_DIR --model FILE [options]\n"
               "  SESSION_DIR         serial.avcrec (+ frames.avcf, scene.json, truth.json)\n"
               "  --model FILE        the .avcm model (overrides model.path)\n"
               "  --events OUT        JSON Lines event log (default: none, events on stdout only)\n"
               "  --realtime          original timing (default: as fast as possible, no drops)\n"
               "  --config FILE       avcd config (default: built-in defaults); scene.json's\n"
               "                      scanner, lane and camera blocks override it\n"
               "  --speed SOURCE      camera (frames.avcf, default), truth (truth.json), config\n"
               "  --head HEAD         default, svm, vote, vfh (overrides model.head)\n"
               "  --gpio-log FILE|-   write every (fake) GPIO line change to FILE or stderr\n"
               "  --status-interval S status line period (s, default from the config; 0 off)\n"
               "  --quiet             no events on stdout\n"
               "  --export-dir DIR    each event's vehicle cloud as DIR/event_<id>.pcd + DIR/vehicles.csv\n"
               "  --capture           no model: front end, speed and registration only (class unknown)\n");
}

}  // namespace

int avcd_replay_main(int argc, char** argv) {
  avcd::RunMode mode;
  mode.replay = true;
  std::string config_path, model, events, head, status, export_dir;
  bool have_events = false, quiet = false;
  for (int i = 1; i < argc; ++i) {
    const char* a = argv[i];
    auto value = [&](std::string* out) {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "avcd replay: %s needs a value\n", a);
        return false;
      }
      *out = argv[++i];
      return true;
    };
    if (std::strcmp(a, "--model") == 0) {
      if (!value(&model)) return 2;
    } else if (std::strcmp(a, "--events") == 0) {
      if (!value(&events)) return 2;
      have_events = true;
    } else if (std::strcmp(a, "--realtime") == 0) {
      mode.realtime = true;
    } else if (std::strcmp(a, "--config") == 0) {
      if (!value(&config_path)) return 2;
    } else if (std::strcmp(a, "--speed") == 0) {
      if (!value(&mode.speed)) return 2;
      if (mode.speed != "camera" && mode.speed != "truth" && mode.speed != "config") {
        std::fprintf(stderr, "avcd replay: --speed '%s': not one of camera, truth, config\n", mode.speed.c_str());
        return 2;
      }
    } else if (std::strcmp(a, "--head") == 0) {
      if (!value(&head)) return 2;
    } else if (std::strcmp(a, "--gpio-log") == 0) {
      if (!value(&mode.gpio_log)) return 2;
    } else if (std::strcmp(a, "--status-interval") == 0) {
      if (!value(&status)) return 2;
    } else if (std::strcmp(a, "--quiet") == 0) {
      quiet = true;
    } else if (std::strcmp(a, "--export-dir") == 0) {
      if (!value(&export_dir)) return 2;
    } else if (std::strcmp(a, "--capture") == 0) {
      mode.capture = true;
    } else if (std::strcmp(a, "--help") == 0 || std::strcmp(a, "-h") == 0) {
      replay_usage(stdout);
      return 0;
    } else if (a[0] == '-') {
      std::fprintf(stderr, "avcd replay: unknown option '%s'\n", a);
      replay_usage(stderr);
      return 2;
    } else if (mode.session_dir.empty()) {
      mode.session_dir = a;
    } else {
      std::fprintf(stderr, "avcd replay: more than one session directory ('%s')\n", a);
      return 2;
    }
  }
  if (mode.session_dir.empty()) {
    replay_usage(stderr);
    return 2;
  }
  avcd::AvcdConfig cfg;
  std::vector<avcd::ConfigError> errors;
  // Command-line overrides go through the same key table, so they are checked the same way.
  std::string overrides;
  if (!model.empty()) overrides += "[model]\npath = " + model + "\n";
  if (!head.empty()) overrides += "[model]\nhead = " + head + "\n";
  if (!status.empty()) overrides += "[status]\ninterval_s = " + status + "\n";
  if (quiet) overrides += "[events]\necho_stdout = false\n";
  if (!config_path.empty()) avcd::load_config_file(config_path, &cfg, &errors);
  if (errors.empty() && !overrides.empty()) {
    // Split per section so that repeated [model] headers do not trip the duplicate check.
    std::size_t start = 0;
    while (start < overrides.size() && errors.empty()) {
      std::size_t next = overrides.find("\n[", start + 1);
      next = next == std::string::npos ? overrides.size() : next + 1;
      avcd::parse_config_text(overrides.substr(start, next - start), "command line", &cfg, &errors);
      start = next;
    }
  }
  if (!errors.empty()) {
    for (const auto& e : errors) std::fprintf(stderr, "avcd: config: %s\n", e.to_string().c_str());
    return 2;
  }
  // avcd.conf of --export-dir: the configuration as read (a valid config file: events.path is
  // not emptied) with the session's scene.json applied, as run_pipeline runs it.
  avcd::AvcdConfig ran = cfg;
  cfg.events.path = have_events ? events : std::string();  // replay: no log file unless asked
  avcd::ExportSink exporter;
  if (!export_dir.empty()) {
    std::string err = avcd::replay_config(mode.session_dir, &ran);
    if (err.empty()) err = exporter.open(export_dir, ran);
    if (!err.empty()) return std::fprintf(stderr, "avcd replay: %s\n", err.c_str()), 2;
    mode.sink = &exporter;
  }
  const int rc = avcd::run_pipeline(cfg, mode, nullptr, nullptr);
  if (!export_dir.empty())
    std::fprintf(stderr, "avcd: exported %llu vehicle clouds to %s (%llu failed)\n",
                 static_cast<unsigned long long>(exporter.written()), export_dir.c_str(),
                 static_cast<unsigned long long>(exporter.errors()));
  return rc;
}
