// The SICK LMS200 driver: a state machine over a SerialPort (docs/serial.md has the diagram).
//
//   Opening -> Detecting -> Preparing -> SettingVariant -> Configuring -> SwitchingBaud
//           -> StartingStream -> Streaming
//   any failure / silence / repeated damage / lost link -> Backoff -> (Opening|Detecting)
//   stop(): continuous output off, back to 9600 Bd, close -> Stopped
//
// Detecting sends a status request (31h) at each supported rate until a B1 reply arrives (the
// device powers up at 9600 Bd but may have been left at another rate). Preparing switches the
// device to values-on-request (20 25) and reads its type (3Ah). SettingVariant (3Bh) runs only if
// the device's angle/resolution differ from the configuration; Configuring reads the config
// block (74h) and, only if units or measuring mode differ, enters installation mode with the
// password and writes the block back modified (77h; an EEPROM write, so never done needlessly).
// SwitchingBaud asks for the target rate (20 4x), follows after the A0 reply and verifies with a
// status request. StartingStream sends 20 24; Streaming decodes B0 telegrams and hands each scan
// with its receive timestamp to a sink.
//
// Timing rules (TL §4.3): ACK/NAK within 60 ms (ack_timeout_ms adds host slack); after a NAK wait
// >= 30 ms before resending; replies within 1 s; mode changes up to 3 s; host bytes >= 55 us apart
// (written one by one when a byte takes less than that on the wire, i.e. at 500 kBd).
//
// Threading: every call except request_stop() must come from one thread (the driver's owner).
// Memory: buffers are members sized by the protocol's maxima; Streaming allocates nothing.
#pragma once
#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string_view>

#include "avc/common/status.hpp"
#include "avc/lms200/stream_decoder.hpp"
#include "avc/lms200/telegram.hpp"
#include "hal/clock.hpp"
#include "hal/serial_port.hpp"

namespace avc::hal {

struct Lms200DriverConfig {
  std::uint32_t start_baud = 9600;          ///< bps the port opens at and detection tries first
  std::uint32_t target_baud = 500000;       ///< bps to stream at: 9600, 19200, 38400 or 500000 (RS-422)
  std::uint16_t angle_deg = 180;            ///< variant: scan angle, 100 or 180 (deg)
  std::uint16_t resolution_cdeg = 50;       ///< variant: resolution, 100, 50 or 25 (1/100 deg)
  lms200::Units units = lms200::Units::Mm;  ///< range units written to the config block
  lms200::MeasuringMode measuring_mode = lms200::MeasuringMode::M8m_FieldsAB_Dazzle;  ///< config byte 5
  bool write_config = true;  ///< false: never write the EEPROM; a mismatch is an error
  std::array<char, 8> password{'S', 'I', 'C', 'K', '_', 'L', 'M', 'S'};  ///< installation mode
  bool interlaced = false;  ///< stream partial scans (20 2A) instead of whole scans (20 24)

  int ack_timeout_ms = 100;            ///< wait for ACK/NAK: the device sends it within 60 ms (TL §4.3) + host slack
  int nak_retry_delay_ms = 30;         ///< pause after a NAK before resending; at least 30 ms (TL §4.3)
  int reply_timeout_ms = 1000;         ///< reply after the ACK (sicktoolbox uses 1 s)
  int mode_change_timeout_ms = 3000;   ///< mode changes take up to 3 s (TL §4.3)
  int config_write_timeout_ms = 5000;  ///< 77h writes the EEPROM
  int retries = 3;                     ///< sends per command (after ACK timeouts, NAKs, reply timeouts)
  int detect_tries_per_baud = 2;       ///< status requests per rate while detecting
  int baud_settle_ms = 20;             ///< pause after changing the host's rate
  int byte_spacing_us = 55;            ///< min gap between host bytes (TL §4.3; sicktoolbox 55 us)
  int garbage_limit_bytes = 64;        ///< a command's wait ends early after this many bytes that form
                                       ///< no telegram (and no valid telegram): the wrong rate
  int rx_gap_timeout_ms = 100;         ///< a partial telegram after a read that timed out with no
                                       ///< byte for this long is truncated (the device pauses <= 14 ms
                                       ///< inside one, TL §4.3; USB adapters add ~16 ms), e.g. a B0
                                       ///< cut short by our own request

  int silence_timeout_ms = 500;  ///< reinitialise after this long without a valid telegram while
                                 ///< streaming; raised to 4 scan intervals at slow rates
  int damage_limit = 8;          ///< reinitialise after this many CRC-failed telegrams in a row
                                 ///< (no valid telegram in between)
  int backoff_initial_ms = 100;  ///< first pause before reinitialising; doubles per failure
  int backoff_max_ms = 5000;     ///< cap of the doubling backoff
  int stable_after_ms = 5000;    ///< streaming this long resets the backoff to its initial value
  int start_attempts = 2;        ///< start(): whole initialisations tried before giving up
  bool stop_to_9600 = true;      ///< stop(): return the device to its power-on rate

  void (*log_fn)(void* ctx, const char* line) = nullptr;  ///< optional progress log (one line per call)
  void* log_ctx = nullptr;
};

/// Counters for everything the driver does. Monotonic over the driver's lifetime.
struct Lms200DriverStats {
  std::uint64_t opens = 0;  ///< successful port opens
  std::uint64_t open_failures = 0;
  std::uint64_t detect_probes = 0;  ///< status requests sent while detecting
  std::uint64_t detections = 0;     ///< device found
  std::uint64_t inits = 0;          ///< initialisations that reached Streaming
  std::uint64_t reconnects = 0;     ///< reinitialisations after a failure while running
  std::uint64_t init_failures = 0;
  std::uint64_t silence_timeouts = 0;
  std::uint64_t damage_resets = 0;  ///< reinitialisations for repeated damage
  std::uint64_t link_losses = 0;    ///< the port reported Closed / IoError
  std::uint64_t commands = 0;       ///< host telegrams sent (each resend counts)
  std::uint64_t resends = 0;
  std::uint64_t acks = 0;  ///< ACKs acted on while waiting for one (raw counts: decoder)
  std::uint64_t naks = 0;  ///< NAKs acted on (each caused a resend after >= 30 ms)
  std::uint64_t ack_timeouts = 0;
  std::uint64_t replies_without_ack = 0;
  std::uint64_t reply_timeouts = 0;
  std::uint64_t garbage_aborts = 0;    ///< waits cut short by garbage (line at another rate)
  std::uint64_t not_acknowledged = 0;  ///< 92h: the device did not understand a command
  std::uint64_t refused = 0;           ///< A0 01, BB not ok, F7 not accepted
  std::uint64_t variant_changes = 0;
  std::uint64_t config_writes = 0;
  std::uint64_t baud_switches = 0;
  std::uint64_t unexpected_telegrams = 0;
  std::uint64_t scans = 0;      ///< B0 scans delivered to the sink
  std::uint64_t bad_scans = 0;  ///< B0 telegrams that failed to decode
  std::uint64_t bytes_rx = 0;
  std::uint64_t bytes_tx = 0;
  std::int64_t min_nak_resend_ns = -1;  ///< shortest NAK -> resend gap seen (-1: none)
  lms200::DecoderStats decoder;         ///< the stream decoder's counters (cumulative)
};

/// What the driver learnt about the device.
struct Lms200DeviceInfo {
  bool found = false;
  std::uint32_t detected_baud = 0;  ///< the rate it answered at when last detected (bps)
  std::uint32_t baud = 0;           ///< current line rate (bps)
  lms200::TypeReply type;
  lms200::StatusReply status;
  lms200::ConfigBlock config;
};

/// One delivered scan. `scan` is valid only during the callback.
struct Lms200ScanEvent {
  const lms200::Scan* scan = nullptr;
  std::int64_t t_rx_ns = 0;  ///< monotonic receive time of the read that completed the telegram
  std::uint64_t seq = 0;     ///< 0-based index among delivered scans
  lms200::MeasuringMode measuring_mode = lms200::MeasuringMode::M8m_FieldsAB_Dazzle;
};

class Lms200ScanSink {
 public:
  virtual ~Lms200ScanSink() = default;
  virtual void on_scan(const Lms200ScanEvent& e) = 0;
};

/// Sees the raw traffic (for recording). All times are monotonic ns.
class Lms200LinkTap {
 public:
  virtual ~Lms200LinkTap() = default;
  virtual void on_rx(std::int64_t t_ns, std::span<const std::uint8_t> bytes) = 0;
  virtual void on_tx(std::int64_t t_ns, std::span<const std::uint8_t> bytes) = 0;
  virtual void on_baud(std::int64_t t_ns, std::uint32_t baud_bps) = 0;
  virtual void on_link(std::int64_t t_ns, bool opened) = 0;
};

class Lms200Driver {
 public:
  enum class State : std::uint8_t {
    Idle,
    Opening,
    Detecting,
    Preparing,
    SettingVariant,
    Configuring,
    SwitchingBaud,
    StartingStream,
    Streaming,
    Backoff,
    Stopped,
  };
  static const char* state_name(State s);

  Lms200Driver(SerialPort& port, const Lms200DriverConfig& cfg, Lms200ScanSink* sink, Lms200LinkTap* tap = nullptr,
               Clock& clock = steady_clock());
  ~Lms200Driver();
  Lms200Driver(const Lms200Driver&) = delete;
  Lms200Driver& operator=(const Lms200Driver&) = delete;

  /// Opens the port and initialises the device up to Streaming (blocking). Tries
  /// `start_attempts` whole initialisations. @return Ok when streaming; otherwise the cause
  /// (NotFound/Busy/Unsupported from the port, Timeout when no device answered at any rate,
  /// Mismatch/Unsupported when the device refuses the configuration); last_error() explains.
  Status start();

  /// Arms the state machine without waiting: poll() then opens, detects, configures and streams,
  /// and on any failure (port missing, no device, refused configuration) goes through Backoff
  /// and tries again until stopped: never gives up (the daemon, whose scanner may be absent at
  /// start). @return Ok; InvalidArgument for a target baud the LMS200 does not support.
  Status begin();

  /// One step of the state machine, waiting at most about `max_wait_ms` for input while
  /// streaming. Reinitialises with backoff on silence, repeated damage or a lost link.
  /// @return Ok; Closed after request_stop() or stop(); the port's status if start() was never called.
  Status poll(int max_wait_ms);

  /// Clean stop: continuous output off, device back to 9600 Bd (stop_to_9600), port closed.
  /// Scans arriving meanwhile are still delivered. @return the first failure, if any.
  Status stop();

  /// Thread-safe: makes start()/poll() return Closed soon (waits are cut short).
  void request_stop() { stop_requested_.store(true); }

  State state() const { return state_.load(); }
  const Lms200DriverStats& stats() const { return stats_; }
  const Lms200DeviceInfo& device() const { return device_; }
  const char* last_error() const { return err_.c_str(); }
  /// The current silence bound (ms) used while streaming.
  int silence_bound_ms() const { return silence_bound_ms_; }

 private:
  enum class Wait : std::uint8_t { None, Ack, Reply };

  Status step(int max_wait_ms);
  Status do_open();
  Status do_detect();
  Status do_prepare();
  Status do_variant();
  Status do_configure();
  Status do_switch_baud();
  Status do_start_stream();
  Status do_stream(int max_wait_ms);
  Status do_backoff(int max_wait_ms);
  void enter_backoff(Status cause, bool reopen);
  /// A start-up step failed with `s`: backs off (reopening the port after a lost or failed
  /// device) unless a stop was requested; returns `s`.
  Status fail_step(Status s);
  void reinit(const char* why, bool reopen);

  /// Sends `req` and waits for its ACK and the reply `reply_cmd` (copied to reply_data_).
  Status transact(std::span<const std::uint8_t> req, std::uint8_t reply_cmd, int reply_timeout_ms, int tries);
  /// One send's wait for its answer: returns Ok when the wait ended (got_reply_, got_92_,
  /// got_nak_ or `*garbage` say how; none of them: timed out), Closed on a stop request, or the
  /// port's Closed/IoError. `*saw_ack` is set when the ACK arrived.
  Status await_answer(int reply_timeout_ms, bool* saw_ack, bool* garbage);
  /// After a NAK: reads on until nak_retry_delay_ms has passed (TL §4.3), so a resend keeps the
  /// device's 30 ms. Ok, or Closed/IoError.
  Status wait_after_nak();
  Status send(std::span<const std::uint8_t> req);
  /// Reads once (up to `timeout_ms`), taps, decodes and dispatches events.
  Status read_and_dispatch(int timeout_ms);
  /// Abandons a partial candidate that has seen no byte for rx_gap_timeout_ms.
  void expire_partial(std::int64_t now);
  /// Acts on the last ACK/NAK of a decoder batch (see on_event()).
  void apply_batch();
  void on_event(const lms200::DecoderEvent& e);
  Status change_host_baud(std::uint32_t bps);
  /// Sends the request in tx_buf_[0, n), which the device answers with A0, and checks A0's
  /// result byte. Ok: accepted. Unsupported: refused (counted; err_ names `what` and the
  /// result). Timeout, Corrupt (malformed A0), Closed, IoError: err_ names `what` too.
  Status a0_request(std::size_t n, const char* what);
  Status mode_change(lms200::Mode m, const char* what);
  bool aborted() const { return stop_requested_.load() && !stopping_; }
  void log(const char* fmt, ...) __attribute__((format(printf, 2, 3)));
  void update_silence_bound();
  lms200::Frame reply_frame() const;

  SerialPort& port_;
  Lms200DriverConfig cfg_;
  Lms200ScanSink* sink_;
  Lms200LinkTap* tap_;
  Clock& clock_;

  std::atomic<State> state_{State::Idle};
  std::atomic<bool> stop_requested_{false};
  bool stopping_ = false;
  bool started_ = false;
  bool reopen_needed_ = true;
  Lms200DriverStats stats_;
  Lms200DeviceInfo device_;
  ErrorText err_;

  lms200::StreamDecoder decoder_{lms200::Direction::FromDevice};
  std::array<std::uint8_t, 4096> rx_buf_{};
  std::array<std::uint8_t, lms200::kMaxFrameBytes> tx_buf_{};
  std::int64_t t_rx_ns_ = 0;     // receive time of the chunk being decoded
  std::int64_t last_rx_ns_ = 0;  // receive time of the last byte read

  // Transaction state (filled by on_event).
  Wait wait_ = Wait::None;
  std::uint8_t want_cmd_ = 0;
  std::uint8_t batch_acknak_ = 0;  // last ACK (1) / NAK (2) event of the current batch
  bool got_ack_ = false;
  bool got_nak_ = false;
  bool got_reply_ = false;
  bool got_92_ = false;
  std::int64_t t_nak_ns_ = 0;
  std::array<std::uint8_t, lms200::kMaxLen> reply_data_{};
  std::size_t reply_len_ = 0;
  std::uint8_t reply_status_ = 0;

  lms200::Scan scan_;
  bool streaming_ = false;  // the device is in continuous mode (B0s expected)
  std::int64_t last_good_ns_ = 0;
  std::int64_t stream_since_ns_ = 0;
  std::uint64_t damage_base_ = 0;  // decoder CRC errors at the last valid telegram
  int silence_bound_ms_ = 500;
  int backoff_ms_ = 100;
  std::int64_t backoff_until_ns_ = 0;
  int init_failures_in_row_ = 0;
  std::uint32_t last_good_baud_ = 0;
};

}  // namespace avc::hal
