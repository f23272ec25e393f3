#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "commands.hpp"
#include "config.hpp"
#include "export.hpp"
#include "runtime.hpp"

namespace {

void run_usage(std::FILE* out) {
  std::fprintf(out,
               "usage: avcd run [--config FILE] [--print-config] [--gpio-log FILE|-] [--export-dir DIR]\n"
               "  --config FILE    config file (docs/avcd.md); default: built-in defaults\n"
               "  --print-config   print the effective config and exit\n"
               "  --gpio-log F     with gpio.backend = fake: write every line change to F (- = stderr)\n"
               "  --export-dir DIR each event's vehicle cloud as DIR/event_<id>.pcd + DIR/vehicles.csv\n"
               "Live: the LMS200 on serial.port, the camera on camera.device, GPIO on gpio.chip;\n"
               "events to events.path and stdout. SIGTERM/SIGINT: drain, sync, exit 0.\n");
}

}  // namespace

int avcd_run_main(int argc, char** argv) {
  std::string config_path, gpio_log, export_dir;
  bool print = false;
  for (int i = 1; i < argc; ++i) {
    const char* a = argv[i];
    if (std::strcmp(a, "--config") == 0 && i + 1 < argc) {
      config_path = argv[++i];
    } else if (std::strcmp(a, "--print-config") == 0) {
      print = true;
    } else if (std::strcmp(a, "--gpio-log") == 0 && i + 1 < argc) {  // gpio.backend = fake only
      gpio_log = argv[++i];
    } else if (std::strcmp(a, "--export-dir") == 0 && i + 1 < argc) {
      export_dir = argv[++i];
    } else if (std::strcmp(a, "--print-config-markdown") == 0) {  // docs/avcd.md's key table
      avcd::print_config_markdown(stdout);
      return 0;
    } else if (std::strcmp(a, "--help") == 0 || std::strcmp(a, "-h") == 0) {
      run_usage(stdout);
      return 0;
    } else {
      std::fprintf(stderr, "avcd run: unknown argument '%s'\n", a);
      run_usage(stderr);
      return 2;
    }
  }
  avcd::AvcdConfig cfg;
  std::vector<avcd::ConfigError> errors;
  if (!config_path.empty()) {
    avcd::load_config_file(config_path, &cfg, &errors);
  } else {
    avcd::validate_config(cfg, &errors);
  }
  if (!errors.empty()) {
    for (const auto& e : errors) std::fprintf(stderr, "avcd: config: %s\n", e.to_string().c_str());
    std::fprintf(stderr, "avcd: refusing to start: %zu config error(s)\n", errors.size());
    return 2;
  }
  if (print) {
    avcd::print_config(cfg, stdout);
    return 0;
  }
  avcd::RunMode mode;  // live: serial driver, V4L2 camera, libgpiod
  mode.gpio_log = gpio_log;
  avcd::ExportSink exporter;
  if (!export_dir.empty()) {
    const std::string err = exporter.open(export_dir, cfg);
    if (!err.empty()) return std::fprintf(stderr, "avcd run: %s\n", err.c_str()), 2;
    mode.sink = &exporter;
  }
  return avcd::run_pipeline(cfg, mode, nullptr, nullptr);
}
