// avcd's processing thread (runtime.hpp, "processing thread"): scans and camera messages into
// the VehiclePipeline, its events to the event log, stdout, the sink and the GPIO lines.
#pragma once
#include <array>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <vector>

#include "avc/pipeline/event.hpp"
#include "avc/pipeline/vehicle_pipeline.hpp"
#include "avc/speed/camera_speed_source.hpp"
#include "config.hpp"
#include "event_log.hpp"
#include "hal/gpio.hpp"
#include "latency_stats.hpp"
#include "runtime_shared.hpp"
#include "toll.hpp"

namespace avcd::rt {

/// The GPIO lines as the processing thread drives them (no lines: gpio null).
struct GpioOut {
  avc::hal::Gpio* gpio = nullptr;
  avc::hal::FakeGpio* fake = nullptr;
  std::FILE* log = nullptr;  ///< --gpio-log
  std::size_t logged = 0;
  bool present = false;
  bool fault = false;
  std::uint64_t errors = 0;

  /// --gpio-log: the fake's line changes since the last call.
  void flush_log();
  void check(avc::Status s) {
    if (s != avc::Status::Ok) ++errors;
  }
};

class Processor {
 public:
  Processor(Shared& sh, const AvcdConfig& cfg, const RunMode& mode, avc::pipeline::VehiclePipeline& pipeline,
            avc::speed::SpeedSource& source, avc::speed::CameraSpeedSource* camera_source, EventLog& log, GpioOut& gpio)
      : sh_(sh),
        cfg_(cfg),
        mode_(mode),
        pipe_(pipeline),
        source_(source),
        camera_feed_(camera_source),
        pass_(cfg.front_end.capacity.max_speed_samples),
        log_(log),
        gpio_(gpio),
        group_(cfg.front_end.capacity.max_pending_vehicles + 1u) {
    // Validated at start (config.cpp); loaded again here for this thread's own copy.
    if (!cfg.toll.table.empty()) (void)load_toll_table(cfg.toll.table, &toll_);
  }

  /// The thread's body: until the input is over and every pending vehicle is out.
  void run();

 private:
  std::uint64_t gpio_now() const {
    // Replay: the data's own clock (deterministic GPIO logs); live: the recording clock.
    const std::int64_t t = mode_.replay ? last_data_ns_ : avc::hal::monotonic_ns() - sh_.t0_mono_ns;
    return t > 0 ? static_cast<std::uint64_t>(t) : 0;
  }
  bool drain_camera();
  bool push_scans(std::size_t max_pending);
  bool emit_ready(bool final_pass);
  void note_discarded(avc::Status why, double q0_s, double q1_s);
  void note_rejected_at_end();
  /// Group commit (event_log.hpp): emit() writes the event's line, commit_group() syncs every
  /// line written since the last commit once and only then reports each event (report()).
  /// emit_ready() commits the events it found ready; with a sink each event is its own group
  /// (the sink needs the vehicle, valid only until the next event).
  struct Staged {
    avc::pipeline::Event e;
    std::uint8_t toll_code = 0;
    avc::Status written = avc::Status::Ok;
    std::size_t n = 0;
    std::array<char, avc::pipeline::kMaxEventJsonBytes> line{};
  };
  void emit(avc::pipeline::Event& e);
  void commit_group();
  void report(const Staged& g, avc::Status s);
  void update_gpio();
  void publish();
  void finish();

  Shared& sh_;
  const AvcdConfig& cfg_;
  const RunMode& mode_;
  avc::pipeline::VehiclePipeline& pipe_;
  avc::speed::SpeedSource& source_;             ///< asked about every pass (pass_speed, ready)
  avc::speed::CameraSpeedSource* camera_feed_;  ///< the same object when the camera runs: fed its messages
  avc::speed::PassSpeed pass_;                  ///< the source's answer for the oldest pass
  EventLog& log_;
  GpioOut& gpio_;
  avcd::LatencyStats latency_;
  std::int64_t last_data_ns_ = 0;
  bool camera_ended_ = false;
  bool begun_ = false;
  std::uint64_t events_ = 0;
  std::uint64_t next_seq_ = 1;  ///< seq of the next event (docs/fleet.md)
  std::uint64_t log_errors_at_start_ = 0;
  avc::pipeline::TollScheme toll_;  ///< toll.table (not loaded: no toll classes)
  std::vector<Staged> group_;       ///< sized at start: at most every pending vehicle per group
  std::size_t n_group_ = 0;
};

}  // namespace avcd::rt
