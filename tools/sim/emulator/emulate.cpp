// avc-sim emulate: an LMS200 on a pseudo-terminal (docs/serial.md, "The emulator").
#include <cerrno>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

#include "hal/clock.hpp"
#include "lms200_emulator.hpp"
#include "sim_commands.hpp"

namespace avc::sim {
namespace {

volatile std::sig_atomic_t g_stop = 0;
void on_signal(int) { g_stop = 1; }

void usage(FILE* f) {
  std::fprintf(f,
               "usage: avc-sim emulate --link PATH [options]\n"
               "  --link PATH        make PATH a symlink to the emulator's pty (required)\n"
               "  --baud B           rate of the first session: 9600 (default), 19200, 38400, 500000\n"
               "                     (as if the device had been left at that rate)\n"
               "  --faults SPEC      comma-separated faults: ber=P drop=P truncate=P nak=P naks=N\n"
               "                     stall=AT:DUR disconnect=AT[:DOWN] seed=N (times in s)\n"
               "  --source DIR       stream the B0 scans of DIR/serial.avcrec instead of the empty lane\n"
               "  --once             with --source: stream them once, then send no more scans (default: loop)\n"
               "  --seconds S        exit after S seconds (default: run until SIGINT/SIGTERM)\n"
               "  --variant A/R      power-on variant, e.g. 180/0.5 (default), 180/1, 100/0.25\n"
               "  --no-pace          send replies and scans without wire-time pacing\n"
               "  --keep-baud        keep the rate and mode when the client reopens the line\n"
               "  --ack-gap-ms N     pause between ACK and reply (default 5)\n"
               "  --mode-delay-ms N  extra time a mode change takes (default 10)\n"
               "  --seed N           range-noise seed (default 7)\n"
               "  --noise-mm X       range noise std dev in mm (default 5)\n"
               "  -v, --verbose      log commands and state changes to stderr\n"
               "On exit prints one JSON object with the emulator's counters to stdout.\n");
}

bool parse_uint(const char* s, unsigned long long* out) {
  char* e = nullptr;
  errno = 0;
  *out = std::strtoull(s, &e, 10);
  return s[0] != '\0' && *e == '\0' && errno == 0;
}

void print_stats(const EmulatorStats& s) {
  std::printf(
      "{\"sessions\": %llu, \"ptys_created\": %llu, \"host_bytes\": %llu, \"host_telegrams\": %llu, "
      "\"bad_crc\": %llu, \"wrong_address\": %llu, \"wrong_baud_bytes\": %llu, \"host_gap_timeouts\": %llu, "
      "\"acks_sent\": %llu, \"naks_sent\": %llu, \"naks_injected\": %llu, \"replies_sent\": %llu, "
      "\"unknown_commands\": %llu, \"scans_generated\": %llu, \"scans_sent\": %llu, \"scans_skipped\": %llu, "
      "\"scans_interrupted\": %llu, \"scans_truncated\": %llu, \"scans_damaged\": %llu, \"bytes_out\": %llu, "
      "\"bits_flipped\": %llu, \"bytes_dropped\": %llu, \"bytes_garbled\": %llu, \"stalls\": %llu, "
      "\"disconnects\": %llu, \"baud_switches\": %llu, \"config_writes\": %llu, \"config_refused\": %llu, "
      "\"baud\": %u}\n",
      static_cast<unsigned long long>(s.sessions), static_cast<unsigned long long>(s.ptys_created),
      static_cast<unsigned long long>(s.host_bytes), static_cast<unsigned long long>(s.host_telegrams),
      static_cast<unsigned long long>(s.bad_crc), static_cast<unsigned long long>(s.wrong_address),
      static_cast<unsigned long long>(s.wrong_baud_bytes), static_cast<unsigned long long>(s.host_gap_timeouts),
      static_cast<unsigned long long>(s.acks_sent), static_cast<unsigned long long>(s.naks_sent),
      static_cast<unsigned long long>(s.naks_injected), static_cast<unsigned long long>(s.replies_sent),
      static_cast<unsigned long long>(s.unknown_commands), static_cast<unsigned long long>(s.scans_generated),
      static_cast<unsigned long long>(s.scans_sent), static_cast<unsigned long long>(s.scans_skipped),
      static_cast<unsigned long long>(s.scans_interrupted), static_cast<unsigned long long>(s.scans_truncated),
      static_cast<unsigned long long>(s.scans_damaged), static_cast<unsigned long long>(s.bytes_out),
      static_cast<unsigned long long>(s.bits_flipped), static_cast<unsigned long long>(s.bytes_dropped),
      static_cast<unsigned long long>(s.bytes_garbled), static_cast<unsigned long long>(s.stalls),
      static_cast<unsigned long long>(s.disconnects), static_cast<unsigned long long>(s.baud_switches),
      static_cast<unsigned long long>(s.config_writes), static_cast<unsigned long long>(s.config_refused), s.baud);
  std::fflush(stdout);
}

}  // namespace

int emulate_main(int argc, char** argv) {
  EmulatorConfig cfg;
  for (int i = 1; i < argc; ++i) {
    const char* a = argv[i];
    auto value = [&](const char* name) -> const char* {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "avc-sim emulate: %s needs a value\n", name);
        return nullptr;
      }
      return argv[++i];
    };
    unsigned long long u = 0;
    if (!std::strcmp(a, "--help") || !std::strcmp(a, "-h")) {
      usage(stdout);
      return 0;
    } else if (!std::strcmp(a, "--link")) {
      const char* v = value(a);
      if (!v) return 2;
      cfg.link_path = v;
    } else if (!std::strcmp(a, "--baud")) {
      const char* v = value(a);
      if (!v || !parse_uint(v, &u) || u > 0xFFFFFFFFull) {
        std::fprintf(stderr, "avc-sim emulate: --baud needs a rate in bps\n");
        return 2;
      }
      cfg.power_on_baud = static_cast<std::uint32_t>(u);
    } else if (!std::strcmp(a, "--faults")) {
      const char* v = value(a);
      if (!v) return 2;
      std::string err;
      if (parse_fault_spec(v, &cfg.faults, &err) != Status::Ok) {
        std::fprintf(stderr, "avc-sim emulate: %s\n", err.c_str());
        return 2;
      }
    } else if (!std::strcmp(a, "--source")) {
      const char* v = value(a);
      if (!v) return 2;
      cfg.source_dir = v;
    } else if (!std::strcmp(a, "--once")) {
      cfg.source_once = true;
    } else if (!std::strcmp(a, "--seconds")) {
      const char* v = value(a);
      char* e = nullptr;
      if (!v) return 2;
      cfg.seconds = std::strtod(v, &e);
      if (*e != '\0' || cfg.seconds < 0) {
        std::fprintf(stderr, "avc-sim emulate: --seconds needs a non-negative number\n");
        return 2;
      }
    } else if (!std::strcmp(a, "--variant")) {
      const char* v = value(a);
      if (!v) return 2;
      unsigned ang = 0;
      double r = 0;
      if (std::sscanf(v, "%u/%lf", &ang, &r) != 2) {
        std::fprintf(stderr, "avc-sim emulate: --variant needs ANGLE/RESOLUTION, e.g. 180/0.5\n");
        return 2;
      }
      cfg.angle_deg = static_cast<std::uint16_t>(ang);
      cfg.resolution_cdeg = static_cast<std::uint16_t>(r * 100.0 + 0.5);
      const bool ok = (ang == 100 || ang == 180) && (cfg.resolution_cdeg == 100 || cfg.resolution_cdeg == 50 ||
                                                     (cfg.resolution_cdeg == 25 && ang == 100));
      if (!ok) {
        std::fprintf(
            stderr,
            "avc-sim emulate: --variant %s is not an LMS200 variant (180/1, 180/0.5, 100/1, 100/0.5, 100/0.25)\n", v);
        return 2;
      }
    } else if (!std::strcmp(a, "--no-pace")) {
      cfg.pace_wire = false;
    } else if (!std::strcmp(a, "--keep-baud")) {
      cfg.reset_baud_on_new_session = false;
    } else if (!std::strcmp(a, "--ack-gap-ms") || !std::strcmp(a, "--mode-delay-ms")) {
      const char* v = value(a);
      if (!v || !parse_uint(v, &u) || u > 10000) {
        std::fprintf(stderr, "avc-sim emulate: %s needs milliseconds (0..10000)\n", a);
        return 2;
      }
      (a[2] == 'a' ? cfg.ack_gap_ms : cfg.mode_change_ms) = static_cast<int>(u);
    } else if (!std::strcmp(a, "--seed")) {
      const char* v = value(a);
      if (!v || !parse_uint(v, &u)) {
        std::fprintf(stderr, "avc-sim emulate: --seed needs an unsigned integer\n");
        return 2;
      }
      cfg.seed = u;
    } else if (!std::strcmp(a, "--noise-mm")) {
      const char* v = value(a);
      char* e = nullptr;
      if (!v) return 2;
      cfg.lane.noise_mm = std::strtod(v, &e);
      if (*e != '\0' || cfg.lane.noise_mm < 0) {
        std::fprintf(stderr, "avc-sim emulate: --noise-mm needs a non-negative number\n");
        return 2;
      }
    } else if (!std::strcmp(a, "-v") || !std::strcmp(a, "--verbose")) {
      cfg.verbose = true;
    } else {
      std::fprintf(stderr, "avc-sim emulate: unknown option '%s'\n", a);
      usage(stderr);
      return 2;
    }
  }
  if (cfg.link_path.empty()) {
    std::fprintf(stderr, "avc-sim emulate: --link PATH is required\n");
    usage(stderr);
    return 2;
  }
  Lms200Emulator emu(cfg);
  std::string err;
  if (!emu.start(&err)) {
    std::fprintf(stderr, "avc-sim emulate: %s\n", err.c_str());
    return 1;
  }
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  std::fprintf(stderr, "avc-sim emulate: LMS200 on %s -> %s at %u Bd%s\n", cfg.link_path.c_str(),
               emu.slave_path().c_str(), cfg.power_on_baud, cfg.source_dir.empty() ? " (empty lane)" : "");
  while (!g_stop && emu.running()) hal::sleep_ns(20 * hal::kNsPerMs);
  emu.stop();
  print_stats(emu.stats());
  return 0;
}

}  // namespace avc::sim
