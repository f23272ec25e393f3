// Process plumbing for avcd: termination signals and systemd's notify protocol.
//
// Signals: SIGTERM, SIGINT and SIGHUP are blocked in every thread (block_stop_signals() runs in
// main before any thread starts, and threads inherit the mask) and taken synchronously by the
// main thread with sigtimedwait(), so no code runs in a signal handler. SIGPIPE is ignored
// (stdout may be a closed pipe; write() then fails with EPIPE and is counted).
//
// sd_notify without libsystemd: a datagram "READY=1", "WATCHDOG=1", "STOPPING=1", "STATUS=..."
// to the AF_UNIX socket named by $NOTIFY_SOCKET ('@' = abstract namespace), as sd_notify(3)
// documents. $WATCHDOG_USEC (and $WATCHDOG_PID, if set, must be our pid) gives the watchdog
// period; avcd pings at half of it, and only while its processing thread makes progress.
#pragma once
#include <cstdint>
#include <string>

namespace avcd {

/// Blocks the stop signals in the calling thread (inherited by threads created later) and
/// ignores SIGPIPE.
void block_stop_signals();
/// Waits up to `timeout_ms` for a stop signal. @return its number, or 0 on timeout.
int wait_stop_signal(int timeout_ms);

class SdNotify {
 public:
  SdNotify();  ///< reads the environment; disabled when $NOTIFY_SOCKET is unset
  ~SdNotify();
  SdNotify(const SdNotify&) = delete;
  SdNotify& operator=(const SdNotify&) = delete;

  bool enabled() const { return fd_ >= 0; }
  /// Half the watchdog period in ns (0: no watchdog requested).
  std::int64_t watchdog_ping_ns() const { return watchdog_ping_ns_; }
  /// Sends one state string ("READY=1", ...). @return false when disabled or the send failed.
  bool send(const char* state);

 private:
  int fd_ = -1;
  std::string address_;
  std::int64_t watchdog_ping_ns_ = 0;
};

}  // namespace avcd
