// LMS200 driver state machine (hal/include/hal/lms200_driver.hpp; docs/serial.md).
// Protocol facts: SICK telegram listing 8007954 (TL), summarised in
// /work/shared/guides/lms200_protocol.md; section numbers below refer to TL.
#include "hal/lms200_driver.hpp"

#include "avc/lms200/link_model.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <cstring>

namespace avc::hal {
namespace {

constexpr std::uint32_t kSupportedBauds[] = {9600, 19200, 38400, 500000};

}  // namespace

const char* Lms200Driver::state_name(State s) {
  switch (s) {
    case State::Idle: return "idle";
    case State::Opening: return "opening";
    case State::Detecting: return "detecting";
    case State::Preparing: return "preparing";
    case State::SettingVariant: return "setting-variant";
    case State::Configuring: return "configuring";
    case State::SwitchingBaud: return "switching-baud";
    case State::StartingStream: return "starting-stream";
    case State::Streaming: return "streaming";
    case State::Backoff: return "backoff";
    case State::Stopped: return "stopped";
  }
  return "unknown";
}

Lms200Driver::Lms200Driver(SerialPort& port, const Lms200DriverConfig& cfg, Lms200ScanSink* sink, Lms200LinkTap* tap,
                           Clock& clock)
    : port_(port), cfg_(cfg), sink_(sink), tap_(tap), clock_(clock) {
  // Timing rules that must hold whatever the caller asks for (TL §4.3).
  cfg_.nak_retry_delay_ms = std::max(cfg_.nak_retry_delay_ms, 30);
  cfg_.ack_timeout_ms = std::max(cfg_.ack_timeout_ms, 60);
  cfg_.retries = std::max(cfg_.retries, 1);
  cfg_.detect_tries_per_baud = std::max(cfg_.detect_tries_per_baud, 1);
  cfg_.start_attempts = std::max(cfg_.start_attempts, 1);
  cfg_.backoff_initial_ms = std::max(cfg_.backoff_initial_ms, 1);
  cfg_.backoff_max_ms = std::max(cfg_.backoff_max_ms, cfg_.backoff_initial_ms);
  backoff_ms_ = cfg_.backoff_initial_ms;
  silence_bound_ms_ = cfg_.silence_timeout_ms;
}

Lms200Driver::~Lms200Driver() = default;

void Lms200Driver::log(const char* fmt, ...) {
  if (!cfg_.log_fn) return;
  char line[320];
  va_list ap;
  va_start(ap, fmt);
  std::vsnprintf(line, sizeof line, fmt, ap);
  va_end(ap);
  cfg_.log_fn(cfg_.log_ctx, line);
}

// ---------------------------------------------------------------------------------------------
// Public entry points

Status Lms200Driver::begin() {
  lms200::Baud target{};
  if (!lms200::baud_from_bps(cfg_.target_baud, &target)) {
    err_.set("target baud %u is not one the LMS200 supports (9600, 19200, 38400, 500000)", cfg_.target_baud);
    return Status::InvalidArgument;
  }
  started_ = true;
  reopen_needed_ = true;
  state_ = State::Opening;
  return Status::Ok;
}

Status Lms200Driver::start() {
  if (const Status b = begin(); b != Status::Ok) return b;
  int attempts = 0;
  for (;;) {
    if (aborted()) {
      err_.set("%s: start interrupted by a stop request", port_.name());
      port_.close();
      state_ = State::Idle;
      return Status::Closed;
    }
    const Status s = step(50);
    if (state_ == State::Streaming) return Status::Ok;
    if (state_ == State::Backoff && s != Status::Ok) {
      ++attempts;
      const bool fatal = s == Status::NotFound || s == Status::Busy || s == Status::Unsupported ||
                         s == Status::InvalidArgument || s == Status::Mismatch;
      if (fatal || attempts >= cfg_.start_attempts) {
        port_.close();
        state_ = State::Idle;
        started_ = false;
        return s;
      }
    }
  }
}

Status Lms200Driver::poll(int max_wait_ms) {
  if (stop_requested_.load()) return Status::Closed;
  if (!started_ || state_ == State::Stopped || state_ == State::Idle) {
    if (!started_) err_.set("%s: driver not started", port_.name());
    return Status::Closed;
  }
  (void)step(std::max(max_wait_ms, 0));
  return Status::Ok;
}

Status Lms200Driver::stop() {
  stopping_ = true;
  Status first = Status::Ok;
  if (port_.is_open() && device_.found) {
    if (streaming_ || state_ == State::Streaming || state_ == State::Backoff) {
      const Status s = mode_change(lms200::Mode::RequestOnly, "values on request (20 25)");
      if (s == Status::Ok)
        streaming_ = false;
      else
        first = s;
    }
    if (cfg_.stop_to_9600 && port_.baud() != 9600 && port_.is_open()) {
      const std::size_t n = lms200::encode_set_baud(tx_buf_, lms200::Baud::B9600);
      Status s = transact({tx_buf_.data(), n}, 0xA0, cfg_.mode_change_timeout_ms, cfg_.retries);
      if (s == Status::Ok) {
        (void)port_.drain(200);
        s = change_host_baud(9600);
      }
      if (s != Status::Ok && first == Status::Ok) first = s;
    }
  }
  if (port_.is_open()) {
    port_.close();
    if (tap_) tap_->on_link(clock_.now_ns(), false);
  }
  state_ = State::Stopped;
  started_ = false;
  stopping_ = false;
  stop_requested_ = false;  // a later start() is a fresh run
  return first;
}

// ---------------------------------------------------------------------------------------------
// State machine

Status Lms200Driver::step(int max_wait_ms) {
  switch (state_.load()) {
    case State::Idle:
    case State::Opening: return do_open();
    case State::Detecting: return do_detect();
    case State::Preparing: return do_prepare();
    case State::SettingVariant: return do_variant();
    case State::Configuring: return do_configure();
    case State::SwitchingBaud: return do_switch_baud();
    case State::StartingStream: return do_start_stream();
    case State::Streaming: return do_stream(max_wait_ms);
    case State::Backoff: return do_backoff(max_wait_ms);
    case State::Stopped: return Status::Closed;
  }
  return Status::Closed;
}

void Lms200Driver::enter_backoff(Status cause, bool reopen) {
  if (cause != Status::Ok) {  // Ok: a reinitialisation while running, counted by reinit()
    ++stats_.init_failures;
    ++init_failures_in_row_;
  }
  if (reopen && port_.is_open()) {
    port_.close();
    if (tap_) tap_->on_link(clock_.now_ns(), false);
  }
  if (reopen) reopen_needed_ = true;
  streaming_ = false;
  backoff_until_ns_ = clock_.now_ns() + static_cast<std::int64_t>(backoff_ms_) * kNsPerMs;
  log("backoff %d ms (%s)", backoff_ms_, err_.c_str());
  backoff_ms_ = std::min(backoff_ms_ * 2, cfg_.backoff_max_ms);
  state_ = State::Backoff;
}

void Lms200Driver::reinit(const char* why, bool reopen) {
  err_.set("%s: %s; reinitialising", port_.name(), why);
  ++stats_.reconnects;
  enter_backoff(Status::Ok, reopen);
}

Status Lms200Driver::do_backoff(int max_wait_ms) {
  const std::int64_t now = clock_.now_ns();
  const std::int64_t left = backoff_until_ns_ - now;
  if (left > 0) {
    const int wait_ms = std::min(ns_to_ms_ceil(left), std::max(max_wait_ms, 1));
    if (port_.is_open()) {
      // Keep reading: the kernel buffer must not overflow, and the tap records everything.
      const Status s = read_and_dispatch(wait_ms);
      if (s == Status::Closed || s == Status::IoError) {
        ++stats_.link_losses;
        port_.close();
        if (tap_) tap_->on_link(clock_.now_ns(), false);
        reopen_needed_ = true;
      }
    } else {
      clock_.sleep_for_ns(static_cast<std::int64_t>(wait_ms) * kNsPerMs);
    }
    return Status::Ok;
  }
  state_ = reopen_needed_ || !port_.is_open() ? State::Opening : State::Detecting;
  return Status::Ok;
}

Status Lms200Driver::do_open() {
  port_.close();
  const Status s = port_.open(cfg_.start_baud);
  if (s != Status::Ok) {
    ++stats_.open_failures;
    err_.set("%s", port_.last_error());
    enter_backoff(s, false);
    reopen_needed_ = true;
    return s;
  }
  ++stats_.opens;
  const std::int64_t now = clock_.now_ns();
  if (tap_) {
    tap_->on_link(now, true);
    tap_->on_baud(now, cfg_.start_baud);
  }
  decoder_.reset();
  reopen_needed_ = false;
  streaming_ = false;
  device_.baud = cfg_.start_baud;
  log("%s: opened (%s) at %u Bd", port_.name(), port_.backend(), cfg_.start_baud);
  state_ = State::Detecting;
  return Status::Ok;
}

Status Lms200Driver::do_detect() {
  std::array<std::uint32_t, 6> order{};
  std::size_t n = 0;
  auto add = [&](std::uint32_t b) {
    if (b == 0) return;
    for (std::size_t i = 0; i < n; ++i)
      if (order[i] == b) return;
    order[n++] = b;
  };
  add(last_good_baud_);
  add(cfg_.start_baud);
  for (std::uint32_t b : kSupportedBauds) add(b);

  std::array<std::uint8_t, 16> req{};
  const std::size_t req_len = lms200::encode_status_request(req);
  for (std::size_t i = 0; i < n; ++i) {
    if (aborted()) return Status::Closed;
    const std::uint32_t baud = order[i];
    if (port_.baud() != baud) {
      const Status s = change_host_baud(baud);
      if (s != Status::Ok) {
        enter_backoff(s, true);
        return s;
      }
      clock_.sleep_for_ns(static_cast<std::int64_t>(cfg_.baud_settle_ms) * kNsPerMs);
    }
    stats_.detect_probes += static_cast<std::uint64_t>(cfg_.detect_tries_per_baud);
    const Status s = transact({req.data(), req_len}, 0xB1, cfg_.reply_timeout_ms, cfg_.detect_tries_per_baud);
    if (s == Status::Ok) {
      lms200::StatusReply st;
      if (lms200::decode_status_reply(reply_frame(), &st) != Status::Ok) {
        err_.set("%s: malformed status reply (B1, %zu bytes) at %u Bd", port_.name(), reply_len_, baud);
        enter_backoff(Status::Corrupt, false);
        return Status::Corrupt;
      }
      device_.status = st;
      device_.found = true;
      device_.detected_baud = baud;
      ++stats_.detections;
      log("%s: LMS200 answered at %u Bd (angle %u, resolution %u/100 deg, software %s)", port_.name(), baud,
          st.angle_deg, st.resolution_cdeg, st.software_version.data());
      state_ = State::Preparing;
      return Status::Ok;
    }
    if (s == Status::Closed || s == Status::IoError) {
      if (s == Status::Closed && aborted()) return s;
      ++stats_.link_losses;
      enter_backoff(s, true);
      return s;
    }
  }
  err_.set("%s: no LMS200 answered a status request at 9600, 19200, 38400 or 500000 Bd", port_.name());
  enter_backoff(Status::Timeout, false);
  return Status::Timeout;
}

Status Lms200Driver::fail_step(Status s) {
  if (!aborted()) enter_backoff(s, s == Status::Closed || s == Status::IoError);
  return s;
}

Status Lms200Driver::a0_request(std::size_t n, const char* what) {
  const Status s = transact({tx_buf_.data(), n}, 0xA0, cfg_.mode_change_timeout_ms, cfg_.retries);
  if (s != Status::Ok) {
    if (s == Status::Timeout) err_.set("%s: no answer to %s", port_.name(), what);
    return s;
  }
  std::uint8_t result = 0xFF;
  if (lms200::decode_mode_reply(reply_frame(), &result) != Status::Ok) {
    err_.set("%s: malformed A0 reply to %s", port_.name(), what);
    return Status::Corrupt;
  }
  if (result != 0) {
    ++stats_.refused;
    err_.set("%s: device refused %s (A0 result %02X)", port_.name(), what, result);
    return Status::Unsupported;
  }
  return Status::Ok;
}

Status Lms200Driver::mode_change(lms200::Mode m, const char* what) {
  return a0_request(lms200::encode_set_mode(tx_buf_, m), what);
}

Status Lms200Driver::do_prepare() {
  // Values on request first: configuration changes while streaming are unreliable (sicktoolbox
  // SetSickVariant), and a quiet line makes the following replies prompt.
  Status s = mode_change(lms200::Mode::RequestOnly, "values on request (20 25)");
  if (s != Status::Ok) return fail_step(s);
  streaming_ = false;
  const std::size_t n = lms200::encode_type_request(tx_buf_);
  s = transact({tx_buf_.data(), n}, 0xBA, cfg_.reply_timeout_ms, cfg_.retries);
  if (s == Status::Ok) {
    if (lms200::decode_type_reply(reply_frame(), &device_.type) == Status::Ok) {
      log("%s: type '%.*s'", port_.name(), static_cast<int>(device_.type.length), device_.type.text.data());
    }
  } else if (s == Status::Closed || s == Status::IoError) {
    return fail_step(s);
  }
  state_ = State::SettingVariant;
  return Status::Ok;
}

Status Lms200Driver::do_variant() {
  if (device_.status.angle_deg == cfg_.angle_deg && device_.status.resolution_cdeg == cfg_.resolution_cdeg) {
    state_ = State::Configuring;
    return Status::Ok;
  }
  const std::size_t n = lms200::encode_set_variant(tx_buf_, cfg_.angle_deg, cfg_.resolution_cdeg);
  if (n == 0) {
    err_.set("invalid variant %u deg / %u cdeg (angle 100 or 180; resolution 100, 50, or 25 at 100 deg)",
             cfg_.angle_deg, cfg_.resolution_cdeg);
    enter_backoff(Status::InvalidArgument, false);
    return Status::InvalidArgument;
  }
  Status s = transact({tx_buf_.data(), n}, 0xBB, cfg_.mode_change_timeout_ms, cfg_.retries);
  lms200::VariantReply vr;
  if (s == Status::Ok && lms200::decode_variant_reply(reply_frame(), &vr) != Status::Ok) s = Status::Corrupt;
  if (s == Status::Ok && (!vr.ok || vr.angle_deg != cfg_.angle_deg || vr.resolution_cdeg != cfg_.resolution_cdeg)) {
    ++stats_.refused;
    err_.set("%s: device refused variant %u deg / %u cdeg (reply: ok=%d, %u deg / %u cdeg)", port_.name(),
             cfg_.angle_deg, cfg_.resolution_cdeg, vr.ok ? 1 : 0, vr.angle_deg, vr.resolution_cdeg);
    s = Status::Unsupported;
  }
  if (s != Status::Ok) return fail_step(s);
  ++stats_.variant_changes;
  device_.status.angle_deg = vr.angle_deg;
  device_.status.resolution_cdeg = vr.resolution_cdeg;
  log("%s: variant set to %u deg / %u cdeg", port_.name(), vr.angle_deg, vr.resolution_cdeg);
  state_ = State::Configuring;
  return Status::Ok;
}

Status Lms200Driver::do_configure() {
  std::size_t n = lms200::encode_read_config(tx_buf_);
  Status s = transact({tx_buf_.data(), n}, 0xF4, cfg_.reply_timeout_ms, cfg_.retries);
  if (s == Status::Ok && lms200::decode_config_reply(reply_frame(), &device_.config) != Status::Ok) {
    err_.set("%s: malformed config reply (F4, %zu bytes)", port_.name(), reply_len_);
    s = Status::Corrupt;
  }
  if (s != Status::Ok) return fail_step(s);
  const bool units_ok = device_.config.units() == cfg_.units;
  const bool mode_ok = device_.config.measuring_mode() == cfg_.measuring_mode;
  if (units_ok && mode_ok) {
    state_ = State::SwitchingBaud;
    return Status::Ok;
  }
  if (!cfg_.write_config) {
    err_.set(
        "%s: config block has units %s and measuring mode %02X, configured %s / %02X, and "
        "writing the config is disabled",
        port_.name(), device_.config.units() == lms200::Units::Mm ? "mm" : "cm",
        static_cast<unsigned>(device_.config.measuring_mode()), cfg_.units == lms200::Units::Mm ? "mm" : "cm",
        static_cast<unsigned>(cfg_.measuring_mode));
    return fail_step(Status::Mismatch);
  }
  // Installation mode with the password (TL §6.2.1), then read-modify-write of the block.
  n = lms200::encode_install_mode(tx_buf_, std::string_view(cfg_.password.data(), cfg_.password.size()));
  s = a0_request(n, "installation mode (20 00; wrong password?)");
  if (s == Status::Unsupported) s = Status::Mismatch;  // a refused password: the configuration's fault
  if (s != Status::Ok) return fail_step(s);
  lms200::ConfigBlock want = device_.config;
  want.set_units(cfg_.units);
  want.set_measuring_mode(cfg_.measuring_mode);
  n = lms200::encode_write_config(tx_buf_, want);
  s = transact({tx_buf_.data(), n}, 0xF7, cfg_.config_write_timeout_ms, cfg_.retries);
  bool accepted = false;
  lms200::ConfigBlock got;
  if (s == Status::Ok && lms200::decode_config_written_reply(reply_frame(), &accepted, &got) != Status::Ok) {
    s = Status::Corrupt;
  }
  if (s == Status::Ok && !accepted) {
    ++stats_.refused;
    err_.set("%s: device rejected the configuration block (F7 00)", port_.name());
    s = Status::Unsupported;
  }
  if (s != Status::Ok) return fail_step(s);
  ++stats_.config_writes;
  device_.config = got;
  log("%s: config written (units %s, measuring mode %02X)", port_.name(),
      got.units() == lms200::Units::Mm ? "mm" : "cm", static_cast<unsigned>(got.measuring_mode()));
  s = mode_change(lms200::Mode::RequestOnly, "leave installation mode (20 25)");
  if (s != Status::Ok) return fail_step(s);
  state_ = State::SwitchingBaud;
  return Status::Ok;
}

Status Lms200Driver::do_switch_baud() {
  if (port_.baud() == cfg_.target_baud) {
    state_ = State::StartingStream;
    return Status::Ok;
  }
  lms200::Baud b{};
  if (!lms200::baud_from_bps(cfg_.target_baud, &b)) {
    err_.set("target baud %u is not one the LMS200 supports", cfg_.target_baud);
    enter_backoff(Status::InvalidArgument, false);
    return Status::InvalidArgument;
  }
  char what[40];
  std::snprintf(what, sizeof what, "the switch to %u Bd", cfg_.target_baud);
  Status s = a0_request(lms200::encode_set_baud(tx_buf_, b), what);
  if (s == Status::Ok) {
    // The device switches after its A0 at the old rate (TL §7.4); follow it.
    (void)port_.drain(200);
    s = change_host_baud(cfg_.target_baud);
    clock_.sleep_for_ns(static_cast<std::int64_t>(cfg_.baud_settle_ms) * kNsPerMs);
  }
  if (s == Status::Ok) {
    const std::size_t n = lms200::encode_status_request(tx_buf_);
    s = transact({tx_buf_.data(), n}, 0xB1, cfg_.reply_timeout_ms, cfg_.detect_tries_per_baud);
    if (s == Status::Timeout)
      err_.set("%s: device did not answer at %u Bd after the switch", port_.name(), cfg_.target_baud);
  }
  if (s != Status::Ok) return fail_step(s);
  ++stats_.baud_switches;
  log("%s: switched to %u Bd", port_.name(), cfg_.target_baud);
  state_ = State::StartingStream;
  return Status::Ok;
}

Status Lms200Driver::do_start_stream() {
  const Status s = mode_change(cfg_.interlaced ? lms200::Mode::ContinuousPartial : lms200::Mode::ContinuousAll,
                               cfg_.interlaced ? "continuous partial scans (20 2A)" : "continuous output (20 24)");
  if (s != Status::Ok) return fail_step(s);
  streaming_ = true;
  const std::int64_t now = clock_.now_ns();
  last_good_ns_ = now;
  stream_since_ns_ = now;
  damage_base_ = decoder_.stats().crc_errors;
  last_good_baud_ = port_.baud();
  device_.baud = port_.baud();
  init_failures_in_row_ = 0;
  ++stats_.inits;
  update_silence_bound();
  log("%s: streaming at %u Bd (silence bound %d ms)", port_.name(), port_.baud(), silence_bound_ms_);
  state_ = State::Streaming;
  return Status::Ok;
}

Status Lms200Driver::do_stream(int max_wait_ms) {
  std::int64_t now = clock_.now_ns();
  const std::int64_t bound_ns = static_cast<std::int64_t>(silence_bound_ms_) * kNsPerMs;
  const int wait_ms = std::clamp(ns_to_ms_ceil(last_good_ns_ + bound_ns - now), 1, std::max(max_wait_ms, 1));
  const Status s = read_and_dispatch(wait_ms);
  if (s == Status::Closed || s == Status::IoError) {
    if (aborted()) return Status::Closed;
    ++stats_.link_losses;
    char why[340];
    std::snprintf(why, sizeof why, "link lost (%s)", port_.last_error());
    reinit(why, true);
    return s;
  }
  now = clock_.now_ns();
  if (now - last_good_ns_ > bound_ns) {
    ++stats_.silence_timeouts;
    char why[96];
    std::snprintf(why, sizeof why, "no valid telegram for %d ms", ns_to_ms_ceil(now - last_good_ns_));
    reinit(why, false);
    return Status::Timeout;
  }
  if (decoder_.stats().crc_errors - damage_base_ >= static_cast<std::uint64_t>(std::max(cfg_.damage_limit, 1))) {
    ++stats_.damage_resets;
    char why[96];
    std::snprintf(why, sizeof why, "%d damaged telegrams in a row", cfg_.damage_limit);
    reinit(why, false);
    return Status::Corrupt;
  }
  if (now - stream_since_ns_ >= static_cast<std::int64_t>(cfg_.stable_after_ms) * kNsPerMs) {
    backoff_ms_ = cfg_.backoff_initial_ms;
  }
  return Status::Ok;
}

void Lms200Driver::update_silence_bound() {
  // Expected interval between B0 telegrams: the link model (avc/lms200/link_model.hpp): the scan
  // period rounded up to cover one telegram's wire time; scans that do not fit are skipped by
  // the device (TL Table 10-17).
  const lms200::LinkLayout layout{cfg_.angle_deg, cfg_.resolution_cdeg ? cfg_.resolution_cdeg : 100u, cfg_.interlaced};
  const std::uint32_t baud = port_.baud() ? port_.baud() : 9600;
  const int interval_ms = ns_to_ms_ceil(lms200::telegram_interval_ns(layout, baud));
  silence_bound_ms_ = std::max(cfg_.silence_timeout_ms, 4 * interval_ms);
}

}  // namespace avc::hal
