// An LMS200 on a pseudo-terminal (docs/serial.md, "The emulator"). It owns the master side of
// an openpty() pair, makes a symlink to the slave, and behaves as the device does on its serial
// line (SICK telegram listing 8007954, summarised in /work/shared/guides/lms200_protocol.md):
//  - powers up at 9600 Bd in mode 25h; a new session (the slave closed and opened again) is a
//    power cycle: back to 9600 Bd and mode 25h (configuration and variant are kept: EEPROM);
//  - every valid host telegram gets ACK 06h, then after a pause the reply; a bad CRC gets NAK 15h;
//    a wrong address gets nothing; an unknown command gets 92h; a host request interrupts the
//    telegram being sent;
//  - configuration (77h) only in installation mode (20 00 + password); baud switches after the
//    A0 reply; B0 telegrams streamed at the mirror's rate (75 Hz per rotation, 2 rotations at
//    0.5 deg, 4 at 0.25 deg) and at the wire time of the baud (10 bits per byte), skipping scans
//    that do not fit as the device does;
//  - reads the client's baud from the master side (tcgetattr on the master returns the slave's
//    termios) and ignores bytes sent at the wrong rate; its own output is garbled for a client
//    at the wrong rate;
//  - faults on demand (FaultSpec): bit errors, dropped bytes, truncated telegrams, stalls, NAKs,
//    disconnects (the master is closed and the pty recreated at the same symlink).
// Scans show an empty lane (EmptyLane) or replay the B0 scans of a recording (--source).
#pragma once
#include <atomic>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <string_view>
#include <thread>
#include <vector>

#include "avc/common/status.hpp"
#include "avc/lms200/telegram.hpp"

namespace avc::sim {

/// Faults, from the --faults SPEC string: comma-separated items (docs/serial.md)
///   ber=P              flip each device->host bit with probability P
///   drop=P             drop each device->host byte with probability P
///   truncate=P         cut each B0 telegram short with probability P
///   nak=P              answer each valid host telegram with NAK instead, with probability P
///   naks=N             answer the first N valid host telegrams with NAK
///   stall=AT:DUR       at AT seconds after start, go silent (no output, no answers) for DUR s
///   disconnect=AT[:DOWN]  at AT s close the pty and recreate it after DOWN s (default 0.2)
///   seed=N             seed of the fault generator (default 1)
/// Items may repeat (several stalls / disconnects).
struct FaultSpec {
  double bit_error_rate = 0.0;
  double drop_rate = 0.0;
  double truncate_rate = 0.0;
  double nak_rate = 0.0;
  int nak_first = 0;
  struct Window {
    double at_s = 0.0;
    double dur_s = 0.0;
  };
  std::vector<Window> stalls;
  std::vector<Window> disconnects;
  std::uint64_t seed = 1;
};
/// @return Ok, or InvalidArgument with *error naming the bad item.
Status parse_fault_spec(std::string_view spec, FaultSpec* out, std::string* error);

/// The empty lane seen by the scanner: 2.75 m above the road at the roadside, its scan plane
/// vertical and across the lane. Beam angles and the mount follow the project's convention
/// (src/avc/cloud/scanner_geometry.hpp): in the default mount 0 deg points horizontally across
/// the lane, 90 deg straight down, 180 deg horizontally away from it; the lane frame has its
/// origin on the ground below the scanner, y across the lane. The ground is the footway the
/// scanner stands on (y < near_kerb_y_m, kerb_height_m high), the road (z = 0) up to the far
/// kerb at far_kerb_y_m, and the footway beyond; kerb faces are vertical. Beams that meet no
/// ground (horizontal, or above the horizon with a rolled mount) see nothing.
struct EmptyLane {
  double height_m = 2.75;       ///< scanner's optical centre above the road (m)
  double near_kerb_y_m = 0.6;   ///< near kerb: the footway under the scanner ends here (m)
  double far_kerb_y_m = 4.5;    ///< far kerb, beyond one lane and its shoulders (m)
  double kerb_height_m = 0.15;  ///< kerb / footway height above the road (m)
  double roll_deg = 0.0;        ///< mount roll about the lane axis (MountPose::roll_deg)
  double noise_mm = 5.0;        ///< std dev of the simulated range noise (mm)
  /// Range along beam `theta_deg` to the first ground hit (mm), without noise; < 0 if none.
  double range_mm(double theta_deg) const;
};

struct EmulatorConfig {
  std::string link_path;                              ///< symlink made to the pty slave ("" = none)
  std::uint32_t power_on_baud = 9600;                 ///< rate of the first session (left at another rate)
  bool reset_baud_on_new_session = true;              ///< a reopened slave is a power cycle (9600 Bd)
  bool pace_wire = true;                              ///< send at the wire time of the baud (10 bits per byte)
  int ack_gap_ms = 5;                                 ///< pause between ACK and reply (clients like CARMEN need it)
  int mode_change_ms = 10;                            ///< extra time a 20h mode change takes (device: up to 3 s)
  int config_write_ms = 30;                           ///< extra time a 77h EEPROM write takes
  int reset_ms = 200;                                 ///< 10h reset: time until the 90h power-on telegram
  double host_gap_limit_ms = 6.0;                     ///< a gap longer than this inside a host telegram voids it
  std::uint8_t address = 0x01;                        ///< own address; broadcast 0x00 is always accepted
  std::string type_string = "LMS200;301063;V02.10 ";  ///< BA reply (21 characters)
  std::uint16_t angle_deg = 180;                      ///< power-on variant
  std::uint16_t resolution_cdeg = 50;
  FaultSpec faults;
  std::string source_dir;    ///< if set: stream the B0 scans of source_dir/serial.avcrec
  bool source_once = false;  ///< stream them once, then no more scans (default: loop)
  EmptyLane lane;
  std::uint64_t seed = 7;  ///< range noise
  double seconds = 0.0;    ///< stop by itself after this long (0: run until stop())
  bool verbose = false;    ///< log commands and state changes to stderr
};

/// Counters (a consistent snapshot, published by the emulator thread every loop).
struct EmulatorStats {
  std::uint64_t sessions = 0;  ///< client opens of the slave seen
  std::uint64_t ptys_created = 0;
  std::uint64_t host_bytes = 0;
  std::uint64_t host_telegrams = 0;  ///< valid, addressed to us
  std::uint64_t bad_crc = 0;
  std::uint64_t wrong_address = 0;
  std::uint64_t wrong_baud_bytes = 0;   ///< host bytes ignored: client at another rate
  std::uint64_t host_gap_timeouts = 0;  ///< partial host telegrams voided by a > 6 ms gap
  std::uint64_t acks_sent = 0;
  std::uint64_t naks_sent = 0;
  std::uint64_t naks_injected = 0;
  std::uint64_t replies_sent = 0;
  std::uint64_t unknown_commands = 0;   ///< answered with 92h
  std::uint64_t scans_generated = 0;    ///< scans the mirror completed while streaming
  std::uint64_t scans_sent = 0;         ///< B0 telegrams written whole and undamaged
  std::uint64_t scans_skipped = 0;      ///< did not fit on the wire (the device skips them)
  std::uint64_t scans_interrupted = 0;  ///< cut short by a host request
  std::uint64_t scans_truncated = 0;    ///< cut short by the truncate fault
  std::uint64_t scans_damaged = 0;      ///< written with flipped, dropped or garbled bytes
  std::uint64_t bytes_out = 0;
  std::uint64_t bits_flipped = 0;
  std::uint64_t bytes_dropped = 0;
  std::uint64_t bytes_garbled = 0;  ///< sent while the client listened at another rate
  std::uint64_t stalls = 0;
  std::uint64_t disconnects = 0;
  std::uint64_t baud_switches = 0;
  std::uint64_t config_writes = 0;
  std::uint64_t config_refused = 0;  ///< 77h outside installation mode
  std::uint64_t variant_refused = 0;
  std::int64_t min_nak_to_resend_ns = -1;  ///< NAK on the wire -> next host telegram starts
  std::int64_t max_ack_latency_ns = -1;    ///< last host byte read -> ACK written
  std::int64_t min_reply_pause_ns = -1;    ///< ACK off the wire -> first reply byte written
  std::uint32_t baud = 9600;
  std::uint8_t mode = 0x25;
  bool connected = false;
  bool streaming = false;
};

class Lms200Emulator {
 public:
  explicit Lms200Emulator(EmulatorConfig cfg);
  ~Lms200Emulator();
  Lms200Emulator(const Lms200Emulator&) = delete;
  Lms200Emulator& operator=(const Lms200Emulator&) = delete;

  /// Creates the pty and the symlink and starts the emulator thread. False + *error on failure.
  bool start(std::string* error);
  /// Stops the thread, closes the pty and removes the symlink. Idempotent.
  void stop();
  /// True while the thread runs (false after stop() or when `seconds` ran out).
  bool running() const { return running_.load(); }
  /// Blocks until the thread ends by itself (seconds limit) or stop() was called.
  void wait();

  /// Current slave device path (/dev/pts/N); changes after a disconnect.
  std::string slave_path() const;
  EmulatorStats stats() const;

  // Thread-safe fault injection while running.
  void inject_stall(int ms);            ///< go silent for `ms`
  void inject_disconnect(int down_ms);  ///< close the pty now, recreate it after `down_ms`
  void inject_naks(int n);              ///< NAK the next `n` valid host telegrams
  void set_bit_error_rate(double p);
  void set_drop_rate(double p);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  std::thread thread_;
  std::atomic<bool> running_{false};
};

}  // namespace avc::sim
