// The emulator's state and its member functions, private to the emulator (lms200_emulator.hpp is
// the interface). One thread, the emulator's, owns everything below except the members guarded by
// `mu`. The functions live in one file per job:
//   lms200_emulator.cpp    the public API, fault injection and the main loop
//   emulator_pty.cpp       the pseudo-terminal, its symlink and the client's sessions
//   emulator_output.cpp    the transmit queue and the wire's pacing, faults on the way out
//   emulator_scans.cpp     building and offering scans (empty lane or --source recording)
//   emulator_commands.cpp  host telegrams: framing, CRC, NAK and the command handlers
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <deque>
#include <memory>
#include <mutex>
#include <random>
#include <span>
#include <string>
#include <vector>

#include "avc/lms200/telegram.hpp"
#include "hal/clock.hpp"
#include "lms200_emulator.hpp"
#include "scan_source.hpp"

namespace avc::sim {
namespace lms = avc::lms200;

struct Lms200Emulator::Impl {
  /// One item of device output: queued, then paced onto the wire byte by byte.
  struct TxItem {
    enum class Kind : std::uint8_t { Ack, Nak, Reply, Scan, PowerOn };
    Kind kind = Kind::Reply;
    std::vector<std::uint8_t> bytes;
    std::size_t pos = 0;
    std::int64_t not_before_ns = 0;
    std::uint32_t switch_baud_after = 0;  // the device changes rate after the A0 (TL §7.4)
    bool reset_after = false;
    bool damaged = false;
  };

  explicit Impl(EmulatorConfig c) : cfg(std::move(c)), fault_rng(cfg.faults.seed), noise_rng(cfg.seed) {}
  ~Impl();

  EmulatorConfig cfg;
  std::atomic<bool> stop{false};

  // Shared with other threads (guarded by mu).
  mutable std::mutex mu;
  EmulatorStats pub;
  std::string slave_pub;
  int req_stall_ms = 0;
  int req_disconnect_ms = -1;
  int req_naks = 0;
  double req_ber = -1.0;
  double req_drop = -1.0;

  // Owned by the emulator thread.
  EmulatorStats st;
  int master = -1;
  std::string slave;
  bool connected = false;
  // Sessions: inotify IN_OPEN / IN_CLOSE on the slave node count the client's opens exactly,
  // even a close and reopen faster than a poll (POLLHUP on the master is the fallback).
  int inotify_fd = -1;
  int watch = -1;
  int open_count = 0;
  bool first_session = true;
  std::uint32_t baud = 9600;
  std::uint8_t mode = 0x25;
  bool install = false;
  std::uint16_t angle = 180, res = 50;
  lms::ConfigBlock config = lms::ConfigBlock::factory_default();

  std::array<std::uint8_t, lms::kMaxFrameBytes + 8> rx{};
  std::size_t rx_len = 0;
  std::int64_t last_rx_ns = 0;
  // Time spent waiting in poll() with nothing to read since the last host byte: a lower bound
  // of the line's silence that does not count this thread's own scheduling delays.
  std::int64_t idle_since_rx_ns = 0;
  std::int64_t telegram_end_ns = 0;
  std::int64_t nak_on_wire_ns = -1;
  std::int64_t ack_off_wire_ns = -1;  // when the last ACK finished on the wire

  std::deque<TxItem> txq;
  std::vector<std::uint8_t> out_pending;
  std::int64_t wire_free_ns = 0;
  double garble_acc = 0.0;  // fraction of a garbage character owed to a client at another rate

  std::int64_t t_start = 0;
  std::int64_t next_rotation_ns = 0;
  std::uint64_t rotation = 0;
  std::int64_t stall_until = 0;
  std::int64_t reopen_at = -1;
  std::int64_t poweron_at = -1;
  std::vector<bool> stall_done, disconnect_done;
  double ber = 0, drop = 0;
  int naks_pending = 0;
  std::mt19937_64 fault_rng;
  std::mt19937_64 noise_rng;
  std::uniform_real_distribution<double> uni{0.0, 1.0};
  std::normal_distribution<double> gauss{0.0, 1.0};

  lms::Scan scan;
  std::uint16_t scan_index = 0;
  std::unique_ptr<ScanSource> source;
  bool have_src = false;
  lms::Scan src_scan;
  lms::Scan last_src_scan;
  bool have_last_src = false;
  std::int64_t src_t_rel = 0;
  std::int64_t stream_start_ns = 0;

  // --- logging, faults and control, main loop (lms200_emulator.cpp) ---------------------
  void log(const char* fmt, ...) __attribute__((format(printf, 2, 3)));
  bool stalled(std::int64_t now) const { return now < stall_until || (poweron_at >= 0 && now < poweron_at); }
  std::uint32_t client_bps() const;
  void start_stall(std::int64_t now, std::int64_t dur_ns);
  void start_disconnect(std::int64_t now, std::int64_t down_ns);
  void apply_requests(std::int64_t now);
  void publish();
  void run();

  // --- pty and sessions (emulator_pty.cpp) ----------------------------------------------
  bool create_pty(std::string* error);
  void close_pty();
  void remove_link();
  void power_cycle_state(bool first);
  void new_session(std::int64_t now);
  void end_session();
  void drain_inotify(std::int64_t now);

  // --- output (emulator_output.cpp) -----------------------------------------------------
  void clear_output(bool count_interrupt);
  // A host request interrupts whatever the device is transmitting (TL §4.3).
  void interrupt_output();
  void queue(TxItem::Kind kind, std::vector<std::uint8_t> bytes, std::int64_t not_before, std::uint32_t baud_after = 0,
             bool reset_after = false);
  void queue_reply(lms::Reply r, std::span<const std::uint8_t> data, std::int64_t not_before,
                   std::uint32_t baud_after = 0, bool reset_after = false);
  // Moves due bytes from the queue onto the "wire" (out_pending), paced at 10 bits per byte.
  void transmit(std::int64_t now);
  void flush_out();
  void finish_item(const TxItem& it, std::int64_t now);

  // --- scans (emulator_scans.cpp) -------------------------------------------------------
  int value_bits() const;
  std::uint16_t encode_range(double range_mm) const;
  // Re-encodes a recorded value word for the current units and measuring mode.
  std::uint16_t convert_value(std::uint16_t raw) const;
  std::uint16_t full_count() const { return static_cast<std::uint16_t>(angle * 100u / res + 1u); }
  // Builds one B0 scan of the empty lane. partial: one rotation's share (interlaced mode).
  std::vector<std::uint8_t> make_lane_scan(bool partial, unsigned part);
  std::uint16_t lane_value(double theta_deg);
  std::vector<std::uint8_t> encode_current_scan();
  std::vector<std::uint8_t> make_source_scan(const lms::Scan& s);
  // Whether the line is free at time t, in wire time: the queued bytes' transmission is
  // computed from their due times, so a late emulator thread (a loaded host) that handles
  // several rotations in one go does not skip scans a real device would have sent.
  bool line_idle(std::int64_t t) const;
  void offer_scan(std::vector<std::uint8_t> bytes, std::int64_t now);
  void on_rotation(std::int64_t now);
  void source_tick(std::int64_t now);

  // --- host telegrams (emulator_commands.cpp) -------------------------------------------
  void on_host_bytes(const std::uint8_t* p, std::size_t n, std::int64_t now);
  void feed(std::uint8_t b, std::int64_t now);
  void rescan_from(std::size_t from, std::int64_t now);
  void send_nak(std::int64_t now);
  // The reply starts ack_gap_ms after the ACK has left the wire (+ the command's own time).
  std::int64_t reply_time(std::int64_t now, int extra_ms) const;
  void handle(std::uint8_t cmd, std::span<const std::uint8_t> data, std::int64_t now);
  // The reply to a well-formed command; false for one the device does not know (it answers 92h).
  bool answer(std::uint8_t cmd, std::span<const std::uint8_t> data, std::int64_t now);
  void answer_mode(std::span<const std::uint8_t> data, std::int64_t now);     // 20h, data not empty
  void answer_scan_request(std::int64_t now);                                 // 30 01
  void answer_status(std::int64_t now);                                       // 31h
  void answer_variant(std::span<const std::uint8_t> data, std::int64_t now);  // 3Bh, 4 data bytes
  void answer_write_config(std::uint8_t cmd, std::span<const std::uint8_t> data, std::int64_t now);  // 77h
};

}  // namespace avc::sim
