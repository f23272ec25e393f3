// avcd record: captures a live LMS200 session through the driver into an .avcrec recording:
// every chunk of device->host bytes with its monotonic receive time, the host->device
// telegrams, baud changes and link events. docs/serial.md, "avcd record".
#include <atomic>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <string>

#include "avcd_commands.hpp"
#include "hal/clock.hpp"
#include "hal/lms200_driver.hpp"
#include "hal/recording_file.hpp"
#include "hal/serial_port.hpp"

namespace avc::avcd {
namespace {

hal::Lms200Driver* g_driver = nullptr;
volatile std::sig_atomic_t g_signalled = 0;

void on_signal(int) {
  g_signalled = 1;
  if (g_driver) g_driver->request_stop();  // an atomic store: async-signal-safe
}

class WriterTap final : public hal::Lms200LinkTap {
 public:
  explicit WriterTap(hal::RecordingWriter* w) : w_(w) {}
  void on_rx(std::int64_t t, std::span<const std::uint8_t> b) override {
    note(w_->append(t, rec::ChunkKind::DeviceToHost, b));
  }
  void on_tx(std::int64_t t, std::span<const std::uint8_t> b) override {
    note(w_->append(t, rec::ChunkKind::HostToDevice, b));
  }
  void on_baud(std::int64_t t, std::uint32_t bps) override { note(w_->append_baud(t, bps)); }
  void on_link(std::int64_t t, bool opened) override { note(w_->append_link(t, opened)); }
  std::uint64_t errors() const { return errors_; }

 private:
  void note(Status s) {
    if (s != Status::Ok) ++errors_;
  }
  hal::RecordingWriter* w_;
  std::uint64_t errors_ = 0;
};

struct CountSink final : hal::Lms200ScanSink {
  std::uint64_t scans = 0;
  void on_scan(const hal::Lms200ScanEvent&) override { ++scans; }
};

void log_line(void*, const char* line) { std::fprintf(stderr, "avcd record: %s\n", line); }

void usage(FILE* f) {
  std::fprintf(f,
               "usage: avcd record --port DEV --baud B --out FILE [options]\n"
               "  --port DEV         serial port spec: /dev/ttyUSB0 (libserialport), termios:/dev/pts/3,\n"
               "                     or any path (a pty symlink uses termios; docs/serial.md)\n"
               "  --baud B           rate to stream at: 9600, 19200, 38400 or 500000\n"
               "  --out FILE         the .avcrec recording to write (truncated if it exists)\n"
               "  --seconds S        stop after S seconds of recording (default: until SIGINT/SIGTERM)\n"
               "  --start-baud B     rate to open at and probe first (default 9600, the power-on rate)\n"
               "  --variant A/R      scan angle / resolution, e.g. 180/0.5 (default), 180/1, 100/0.25\n"
               "  --units mm|cm      range units (default mm)\n"
               "  --mode HEX         measuring mode, config byte 5 (default 00: 8 m in mm)\n"
               "  --no-config-write  never write the device's EEPROM config block; fail on mismatch\n"
               "  --fsync never|close|interval|always   recording durability (default interval, 1 s)\n"
               "  -v, --verbose      log the driver's progress to stderr\n"
               "Prints one JSON summary object to stdout when done.\n");
}

bool parse_u32(const char* s, std::uint32_t* out) {
  char* e = nullptr;
  const unsigned long long v = std::strtoull(s, &e, 10);
  if (s[0] == '\0' || *e != '\0' || v > 0xFFFFFFFFull) return false;
  *out = static_cast<std::uint32_t>(v);
  return true;
}

/// What the command line asks for.
struct RecordArgs {
  std::string port_spec, out_path;
  double seconds = 0;  ///< 0: until SIGINT/SIGTERM
  bool verbose = false;
  hal::Lms200DriverConfig cfg;
  hal::RecordingWriterConfig wcfg;
};

/// Parses argv into *args. -1: go on; otherwise the exit code (0 after --help, 2 on a usage error,
/// with the message on stderr).
int parse_record_args(int argc, char** argv, RecordArgs* args) {
  bool have_baud = false;
  for (int i = 1; i < argc; ++i) {
    const char* a = argv[i];
    auto value = [&]() -> const char* { return i + 1 < argc ? argv[++i] : nullptr; };
    auto bad = [&](const char* why) {
      std::fprintf(stderr, "avcd record: %s %s\n", a, why);
      return 2;
    };
    if (!std::strcmp(a, "--help") || !std::strcmp(a, "-h")) {
      usage(stdout);
      return 0;
    } else if (!std::strcmp(a, "--port")) {
      const char* v = value();
      if (!v) return bad("needs a port");
      args->port_spec = v;
    } else if (!std::strcmp(a, "--out")) {
      const char* v = value();
      if (!v) return bad("needs a file");
      args->out_path = v;
    } else if (!std::strcmp(a, "--baud") || !std::strcmp(a, "--start-baud")) {
      const char* v = value();
      std::uint32_t b = 0;
      lms200::Baud lb{};
      if (!v || !parse_u32(v, &b) || !lms200::baud_from_bps(b, &lb)) {
        return bad("needs an LMS200 rate: 9600, 19200, 38400 or 500000");
      }
      if (a[2] == 'b') {
        args->cfg.target_baud = b;
        have_baud = true;
      } else {
        args->cfg.start_baud = b;
      }
    } else if (!std::strcmp(a, "--seconds")) {
      const char* v = value();
      char* e = nullptr;
      if (!v) return bad("needs a number");
      args->seconds = std::strtod(v, &e);
      if (*e != '\0' || args->seconds < 0) return bad("needs a non-negative number");
    } else if (!std::strcmp(a, "--variant")) {
      const char* v = value();
      unsigned ang = 0;
      double r = 0;
      if (!v || std::sscanf(v, "%u/%lf", &ang, &r) != 2) return bad("needs ANGLE/RESOLUTION, e.g. 180/0.5");
      args->cfg.angle_deg = static_cast<std::uint16_t>(ang);
      args->cfg.resolution_cdeg = static_cast<std::uint16_t>(r * 100.0 + 0.5);
      std::array<std::uint8_t, 16> probe{};
      if (lms200::encode_set_variant(probe, args->cfg.angle_deg, args->cfg.resolution_cdeg) == 0) {
        return bad("is not an LMS200 variant (180/1, 180/0.5, 100/1, 100/0.5, 100/0.25)");
      }
    } else if (!std::strcmp(a, "--units")) {
      const char* v = value();
      if (v && !std::strcmp(v, "mm"))
        args->cfg.units = lms200::Units::Mm;
      else if (v && !std::strcmp(v, "cm"))
        args->cfg.units = lms200::Units::Cm;
      else
        return bad("needs mm or cm");
    } else if (!std::strcmp(a, "--mode")) {
      const char* v = value();
      char* e = nullptr;
      if (!v) return bad("needs a hex byte");
      const unsigned long m = std::strtoul(v, &e, 16);
      if (*e != '\0' || lms200::range_bits(static_cast<lms200::MeasuringMode>(m & 0xFF)) == 0 || m > 0xFF) {
        return bad("needs a measuring mode: 00-06 or 0F");
      }
      args->cfg.measuring_mode = static_cast<lms200::MeasuringMode>(m);
    } else if (!std::strcmp(a, "--no-config-write")) {
      args->cfg.write_config = false;
    } else if (!std::strcmp(a, "--fsync")) {
      const char* v = value();
      if (!v) return bad("needs never, close, interval or always");
      if (!std::strcmp(v, "never"))
        args->wcfg.fsync = hal::FsyncPolicy::Never;
      else if (!std::strcmp(v, "close"))
        args->wcfg.fsync = hal::FsyncPolicy::OnClose;
      else if (!std::strcmp(v, "interval"))
        args->wcfg.fsync = hal::FsyncPolicy::Interval;
      else if (!std::strcmp(v, "always"))
        args->wcfg.fsync = hal::FsyncPolicy::Always;
      else
        return bad("needs never, close, interval or always");
    } else if (!std::strcmp(a, "-v") || !std::strcmp(a, "--verbose")) {
      args->verbose = true;
    } else {
      std::fprintf(stderr, "avcd record: unknown option '%s'\n", a);
      usage(stderr);
      return 2;
    }
  }
  if (args->port_spec.empty() || args->out_path.empty() || !have_baud) {
    std::fprintf(stderr, "avcd record: --port, --baud and --out are required\n");
    usage(stderr);
    return 2;
  }
  if (args->verbose) args->cfg.log_fn = log_line;
  return -1;
}

/// Records from the port until the time is up, a signal or a lost link; prints the summary.
int record_session(RecordArgs& args) {
  const std::string& out_path = args.out_path;
  hal::Lms200DriverConfig& cfg = args.cfg;
  std::string err;
  std::unique_ptr<hal::SerialPort> port = hal::make_serial_port(args.port_spec, &err);
  if (!port) {
    std::fprintf(stderr, "avcd record: %s\n", err.c_str());
    return 2;
  }
  hal::RecordingWriter writer;
  if (writer.open(out_path, cfg.start_baud, args.wcfg) != Status::Ok) {
    std::fprintf(stderr, "avcd record: %s\n", writer.last_error());
    return 1;
  }
  WriterTap tap(&writer);
  CountSink sink;
  hal::Lms200Driver driver(*port, cfg, &sink, &tap);
  g_driver = &driver;
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);

  const Status st = driver.start();
  if (st != Status::Ok) {
    g_driver = nullptr;
    (void)writer.close();
    std::fprintf(stderr, "avcd record: %s (%s); the probes so far are in %s\n", driver.last_error(), to_string(st),
                 out_path.c_str());
    return 1;
  }
  std::fprintf(stderr, "avcd record: streaming from %s (%s) at %u Bd into %s\n", port->name(), port->backend(),
               port->baud(), out_path.c_str());
  // CRC errors while streaming, apart from those of the probes and the clean stop (a receiver at
  // the wrong rate sees framing garbage, which may look like a telegram with a bad CRC).
  const std::uint64_t crc_at_start = driver.stats().decoder.crc_errors;
  const std::int64_t t0 = hal::monotonic_ns();
  const std::int64_t end = args.seconds > 0 ? t0 + static_cast<std::int64_t>(args.seconds * 1e9) : -1;
  int rc = 0;
  while (!g_signalled && (end < 0 || hal::monotonic_ns() < end)) {
    if (driver.poll(100) != Status::Ok) break;
    if (tap.errors() > 0) {
      std::fprintf(stderr, "avcd record: writing %s failed: %s\n", out_path.c_str(), writer.last_error());
      rc = 1;
      break;
    }
  }
  const double secs = static_cast<double>(hal::monotonic_ns() - t0) / 1e9;
  const std::uint64_t stream_crc_errors = driver.stats().decoder.crc_errors - crc_at_start;
  const Status stop_st = driver.stop();
  g_driver = nullptr;
  if (stop_st != Status::Ok) std::fprintf(stderr, "avcd record: clean stop failed: %s\n", driver.last_error());
  if (writer.close() != Status::Ok) {
    std::fprintf(stderr, "avcd record: %s\n", writer.last_error());
    rc = 1;
  }
  const auto& s = driver.stats();
  std::printf(
      "{\"file\": \"%s\", \"seconds\": %.3f, \"baud\": %u, \"scans\": %llu, \"telegrams\": %llu, "
      "\"crc_errors\": %llu, \"stream_crc_errors\": %llu, \"resyncs\": %llu, \"reconnects\": %llu, "
      "\"silence_timeouts\": %llu, "
      "\"naks\": %llu, \"ack_timeouts\": %llu, \"bytes_rx\": %llu, \"bytes_tx\": %llu, \"records\": %llu}\n",
      out_path.c_str(), secs, cfg.target_baud, static_cast<unsigned long long>(sink.scans),
      static_cast<unsigned long long>(s.decoder.telegrams), static_cast<unsigned long long>(s.decoder.crc_errors),
      static_cast<unsigned long long>(stream_crc_errors), static_cast<unsigned long long>(s.decoder.resyncs),
      static_cast<unsigned long long>(s.reconnects), static_cast<unsigned long long>(s.silence_timeouts),
      static_cast<unsigned long long>(s.naks), static_cast<unsigned long long>(s.ack_timeouts),
      static_cast<unsigned long long>(s.bytes_rx), static_cast<unsigned long long>(s.bytes_tx),
      static_cast<unsigned long long>(writer.records()));
  return rc;
}

}  // namespace

int record_main(int argc, char** argv) {
  RecordArgs args;
  const int rc = parse_record_args(argc, argv, &args);
  return rc >= 0 ? rc : record_session(args);
}

}  // namespace avc::avcd
