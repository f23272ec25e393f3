// Vehicle clouds for training, from exactly the code path of `avcd replay`: avcd::run_pipeline in
// capture mode (no model: front end, speed -- camera, truth or configured -- and registration)
// with a VehicleSink that keeps every emitted vehicle (tools/avcd/app/vehicle_sink.hpp).
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "avc/cloud/front_end_config.hpp"
#include "avc/cloud/vehicle.hpp"
#include "avc/common/geometry.hpp"

namespace avc::tools {

/// One vehicle as avcd emitted it.
struct CapturedVehicle {
  std::uint64_t event_id = 0;
  double t_start_s = 0.0, t_end_s = 0.0;  ///< recording clock, as in avcd's events
  float speed_mps = 0.f;
  std::string speed_source;
  std::vector<PointXYZ> points;  ///< registered cloud, vehicle frame
  cloud::VehicleMeasurements measurements;
};

struct CaptureResult {
  std::vector<CapturedVehicle> vehicles;
  cloud::FrontEndConfig front_end;  ///< the configuration avcd ran (defaults + scene.json)
  std::int64_t t0_unix_ns = 0;      ///< the recording header's wall-clock zero (0 unknown)
  double duration_s = 0.0;          ///< time of the recording's last record
};

/// Replays session_dir through avcd's pipeline. speed: "camera", "truth", "config", or "" =
/// camera when frames.avcf exists, else config (as `avcd replay --speed`).
/// @return "" or the error (naming the session).
std::string capture_session(const std::string& session_dir, const std::string& speed, CaptureResult* out);

/// The recording's header wall-clock zero and last record time only (out->vehicles left empty).
std::string recording_times(const std::string& session_dir, CaptureResult* out);

/// The front-end configuration avcd runs for a session (its defaults with scene.json applied).
std::string front_end_config_for(const std::string& session_dir, cloud::FrontEndConfig* cfg);

/// The front-end configuration of an avcd config file (an export's avcd.conf). @return "" or
/// the errors (file:line).
std::string front_end_config_file(const std::string& conf_path, cloud::FrontEndConfig* cfg);

}  // namespace avc::tools
