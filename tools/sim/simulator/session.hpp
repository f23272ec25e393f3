// A simulated session: traffic plan, the LMS200 byte stream, camera frames and ground truth.
#pragma once
#include <array>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "hard_cases.hpp"
#include "motion.hpp"
#include "recording.hpp"
#include "scanner.hpp"
#include "scene.hpp"
#include "vehicle_factory.hpp"
#include "vehicles_combos.hpp"
#include "weather.hpp"

namespace avc::sim {

/// The true scanner mount minus the surveyed one that scene.json records (what the device is
/// configured with): an installation's calibration error. Zero by default.
struct MountError {
  double height_m = 0.0, roll_deg = 0.0, pitch_deg = 0.0, yaw_deg = 0.0;
  bool zero() const { return height_m == 0.0 && roll_deg == 0.0 && pitch_deg == 0.0 && yaw_deg == 0.0; }
};

struct SessionConfig {
  int vehicles = 10;
  std::uint64_t seed = 1;
  ScannerConfig scanner;
  LaneConfig lane;
  CameraConfig camera;
  MotionConfig motion;
  bool frames = true;         ///< render frames.avcf
  bool init_preamble = true;  ///< start with a driver's initialisation (replies at 9600 Bd)
  bool pedestrians = true;
  double pedestrian_rate_per_min = 0.5;
  std::array<double, 9> class_weights{1, 1, 1, 1, 1, 1, 1, 1, 1};  ///< order of kClassNames
  std::size_t chunk_bytes = 128;   ///< bytes per recorded device->host chunk (host read size)
  double lead_in_s = 4.0;          ///< empty road after streaming starts, before the first vehicle
  double tail_s = 2.0;             ///< after the last object has left the camera's view
  double p_tailgate = 0.25;        ///< share of vehicles following at 0.4-1.5 s
  double p_long_gap = 0.12;        ///< share of 8-40 s empty stretches
  double max_lane_offset_m = 0.6;  ///< |lateral offset| of a vehicle's centre from the lane centre
  double lane_offset_sd_m = 0.22;  ///< sd of the (truncated normal) lateral offset, cars and larger
  double max_yaw_deg = 3.0;
  Variety variety = Variety::Default;  ///< vehicle shape variety (vehicle_factory.hpp)
  MountError mount_error;              ///< applied to the simulated scanner only (scene.json: surveyed)
  WeatherConfig weather;               ///< rain, snow, a blocked front screen (weather.hpp; off)
  HardCaseConfig hard;                 ///< lane changes, straddling, reversing, pedestrians beside (off)
  bool quiet = false;                  ///< no progress on stderr
  ComboOptions combos;                 ///< trailers, multi-axle and lifted axles (default: none)
};

struct PlannedVehicle {
  Vehicle vehicle;
  SimObject object;
  double lane_offset_m = 0.0;
  double yaw_deg = 0.0;
};

struct PlannedPedestrian {
  Body body;
  SimObject object;
  std::string where;  ///< lane | near_sidewalk | island
  int direction = 1;  ///< +1 walks along +x, -1 against the traffic
};

struct SessionPlan {
  std::vector<std::unique_ptr<PlannedVehicle>> vehicles;
  std::vector<std::unique_ptr<PlannedPedestrian>> pedestrians;
  double t_stream_s = 0.0;  ///< first moment B0 telegrams may flow (after the preamble)
  double duration_s = 0.0;
  double mirror_phase_s = 0.0;  ///< the mirror passes 0 deg at mirror_phase_s + k T
  double camera_phase_s = 0.0;  ///< first frame time
};

/// Counters of a finished run.
struct SessionResult {
  std::uint64_t scans_measured = 0;  ///< complete scans the mirror produced while streaming
  std::uint64_t telegrams = 0;       ///< B0 telegrams transmitted
  std::uint64_t scans_dropped = 0;   ///< complete scans not sent: the line was busy
  std::uint64_t frames = 0;
  std::uint64_t serial_bytes = 0, frame_bytes = 0;
  ScanStats scan_stats;
  WeatherStats weather_stats;
  /// Per vehicle id: telegrams whose scan was measured while the vehicle was in the plane.
  std::vector<std::uint32_t> scans_in_plane;
};

/// Progress callback: (phase, done, total).
using ProgressFn = std::function<void(const char*, double, double)>;

/// Draws the traffic of a session (deterministic from cfg.seed).
SessionPlan plan_session(const SessionConfig& cfg);

/// A plan with exactly one given body driving with `profile` (distance from 40 m upstream;
/// see draw_profile): for datasets and tests. t_enter is placed lead_in_s after streaming
/// starts.
SessionPlan plan_single(const SessionConfig& cfg, Vehicle vehicle, SpeedProfile profile, double lane_offset_m,
                        double yaw_deg);

/// One dataset pass: a single vehicle of class `cls` (shape, motion and lane position drawn
/// from cfg.seed), no pedestrians; its truth id is `id`.
SessionPlan plan_pass(const SessionConfig& cfg, int cls, int id);

/// Wide variety's installation draw (docs/simulator.md, "Shape variety"): the surveyed scanner
/// height and lateral position, a calibration error (height, roll, pitch, yaw), range noise,
/// extra dropouts and a wider lateral spread of the vehicle in the lane.
void draw_installation(SessionConfig* cfg, Rng& r);
/// Broad variety's installation draw (broad_variety.cpp): the wide one, then scanner height
/// nominal +- 0.3 m, roll, pitch and yaw N(0, 0.6 deg) within +- 2 deg, noise sigma 3.5-10 mm,
/// extra dropouts 0-10 %.
void draw_broad_installation(SessionConfig* cfg, Rng& r);
/// The scanner as simulated: cfg.scanner with cfg.mount_error applied.
ScannerConfig true_scanner(const SessionConfig& cfg);

/// The standard upstream distance of every profile (m).
inline constexpr double kUpstreamM = 40.0;
inline constexpr double kDownstreamM = 40.0;

/// Runs the plan: writes the recording to `serial` and (if cfg.frames and `frames` is not null)
/// the frames file to `frames`.
SessionResult run_session(const SessionConfig& cfg, SessionPlan& plan, ByteSink* serial, ByteSink* frames,
                          const ProgressFn& progress);

}  // namespace avc::sim
