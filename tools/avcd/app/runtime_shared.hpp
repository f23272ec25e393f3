// What avcd's threads share (runtime.hpp has the picture): the scan and camera queues, the
// counters, the stop / done flags and the clock zero. Internal to the run time: serial_source,
// camera_worker, processor, startup and runtime.cpp include it.
#pragma once
#include <atomic>
#include <cstddef>
#include <cstdint>

#include "avc/lms200/telegram.hpp"
#include "avc/speed/camera_speed_source.hpp"
#include "counters.hpp"
#include "hal/clock.hpp"
#include "log_line.hpp"
#include "runtime.hpp"
#include "spsc_queue.hpp"

namespace avcd {

class SessionRecorder;

namespace rt {

constexpr std::int64_t kNsPerMs = 1'000'000;

/// One scan between the serial thread and the processing thread.
struct ScanItem {
  avc::lms200::Scan scan;
  std::int64_t t_ns = 0;        ///< recording clock (ns)
  std::int64_t rx_mono_ns = 0;  ///< CLOCK_MONOTONIC when the serial thread had it
};

/// One message from the camera thread.
struct CameraMsg {
  enum class Kind : std::uint8_t { FrameTime, Sample, Track, State, End } kind = Kind::FrameTime;
  std::int64_t t_ns = 0;  ///< recording clock
  avc::speed::CameraState state = avc::speed::CameraState::Unknown;
  avc::speed::SpeedTrack track;    ///< Track
  std::uint32_t track_id = 0;      ///< Sample: an active track's measurement in this frame
  avc::speed::TrackSample sample;  ///< Sample
};

/// Everything the threads share. Each queue has one producer and one consumer thread.
struct Shared {
  Shared(std::size_t scans, std::size_t camera) : scan_q(scans), camera_q(camera) {}
  avcd::SpscRing<ScanItem> scan_q;
  avcd::SpscRing<CameraMsg> camera_q;
  Counters counters;
  std::atomic<bool> stop{false};             ///< main -> all: stop (signal)
  std::atomic<bool> serial_done{false};      ///< serial thread finished producing
  std::atomic<bool> camera_done{false};      ///< camera thread finished producing (or none)
  std::atomic<bool> processing_done{false};  ///< processing thread finished
  std::atomic<bool> fatal{false};            ///< a thread hit an unrecoverable error
  std::atomic<std::uint64_t> camera_msg_drops{0};
  bool backpressure = false;                            ///< replay, as fast as possible: producers wait
  std::int64_t t0_mono_ns = 0;                          ///< recording clock zero (CLOCK_MONOTONIC)
  std::atomic<std::int64_t> first_scan_rx_mono_ns{-1};  ///< live: the stream's start (a file camera's zero)
  const AllocHooks* hooks = nullptr;
  RunResult* result = nullptr;
  SessionRecorder* recorder = nullptr;       ///< [record] (live only): the driver's tap, frames, passes
  std::uint64_t first_seq = 1;               ///< the first event's seq (recovered from the log at start)
  std::atomic<std::uint64_t> logged_seq{0};  ///< processing -> uplink: the last seq synced to the log
};

// log_line (one line on stderr, "avcd: " first): log_line.hpp.

/// Waits for a free slot (backpressure) or gives up at once (drop-newest, counted by the queue).
template <class T>
T* acquire_slot(avcd::SpscRing<T>& q, Shared& sh) {
  if (!sh.backpressure) return q.try_acquire();
  for (;;) {
    if (T* slot = q.try_acquire_no_drop()) return slot;
    if (sh.stop.load(std::memory_order_relaxed)) return nullptr;
    avc::hal::sleep_ns(100'000);
  }
}

}  // namespace rt
}  // namespace avcd
