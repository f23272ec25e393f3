// A hook on avcd's processing thread for every emitted vehicle (runtime.hpp, RunMode::sink):
// the registered cloud and measurements (VehiclePipeline::last_vehicle()) with the event that
// was logged for it. Used by --export-dir (export.hpp) and by the model compiler, which gets its
// training clouds from exactly the code path of `avcd replay` (tools/model/capture.hpp).
//
// Called after the event is logged (never before or instead of it). A sink may allocate and do
// file I/O: avcd's steady state is allocation-free only without a sink (tests/avcd/replay_test).
#pragma once
#include "avc/cloud/vehicle.hpp"
#include "avc/pipeline/event.hpp"

namespace avcd {

class VehicleSink {
 public:
  virtual ~VehicleSink() = default;
  /// `v` (points in the vehicle frame, measurements, t_start_ns/t_end_ns, speed_kind) is valid
  /// only during the call; `e` is the event as logged (id, times, speed, class, confidence).
  virtual void on_vehicle(const avc::cloud::Vehicle& v, const avc::pipeline::Event& e) = 0;
};

}  // namespace avcd
