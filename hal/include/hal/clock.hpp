// Monotonic time for the HAL and the tools: one clock (CLOCK_MONOTONIC, in ns) behind a small
// interface, so the LMS200 driver and the replay source can run on an injected clock in tests.
#pragma once
#include <cstdint>
#include <ctime>

namespace avc::hal {

/// Nanoseconds on CLOCK_MONOTONIC (never jumps; not related to wall-clock time).
inline std::int64_t monotonic_ns() {
  timespec ts{};
  ::clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000LL + ts.tv_nsec;
}

/// Nanoseconds since the Unix epoch (CLOCK_REALTIME): only for labelling recordings.
inline std::int64_t unix_ns() {
  timespec ts{};
  ::clock_gettime(CLOCK_REALTIME, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000LL + ts.tv_nsec;
}

/// Sleeps for `ns` nanoseconds (no-op for ns <= 0); restarts after signals until done.
inline void sleep_ns(std::int64_t ns) {
  if (ns <= 0) return;
  timespec req{static_cast<time_t>(ns / 1'000'000'000LL), static_cast<long>(ns % 1'000'000'000LL)};
  timespec rem{};
  while (::nanosleep(&req, &rem) != 0) req = rem;
}

/// Sleeps until monotonic time `t_ns` (returns at once if it has passed).
inline void sleep_until_ns(std::int64_t t_ns) { sleep_ns(t_ns - monotonic_ns()); }

inline constexpr std::int64_t kNsPerMs = 1'000'000;
inline constexpr std::int64_t kNsPerUs = 1'000;
inline constexpr std::int64_t kNsPerS = 1'000'000'000;

/// `ns` in whole milliseconds, rounded up (0 for ns <= 0): a wait that must not end early.
inline int ns_to_ms_ceil(std::int64_t ns) {
  if (ns <= 0) return 0;
  return static_cast<int>((ns + kNsPerMs - 1) / kNsPerMs);
}

/// An injectable clock. The default (steady_clock()) is CLOCK_MONOTONIC and real sleeps.
class Clock {
 public:
  virtual ~Clock() = default;
  /// Monotonic time in nanoseconds.
  virtual std::int64_t now_ns() = 0;
  /// Blocks (or advances simulated time) for `ns` nanoseconds.
  virtual void sleep_for_ns(std::int64_t ns) = 0;
};

/// CLOCK_MONOTONIC with real sleeps.
class SteadyClock final : public Clock {
 public:
  std::int64_t now_ns() override { return monotonic_ns(); }
  void sleep_for_ns(std::int64_t ns) override { sleep_ns(ns); }
};

/// The process-wide steady clock.
inline Clock& steady_clock() {
  static SteadyClock clock;
  return clock;
}

}  // namespace avc::hal
