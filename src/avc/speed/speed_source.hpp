// The speed-source interface: how the laser front end (avc/cloud) asks for a vehicle's
// along-lane speed over the time it was in the scan plane, so that it can register the scans
// into a 3D cloud (Gómez et al. 2015 §2.1-2.2). Header only; no implementation lives here.
//
// Implementations:
//   - avc::speed::ConstantSpeedSource   (avc/speed/speed_sources.hpp): a configured speed;
//   - avc::speed::ProfileSpeedSource    (avc/speed/speed_sources.hpp): known speed profiles,
//     e.g. the simulator's truth.json;
//   - the camera estimator (avc/vision, avc/speed): MOG2 + KLT + Kalman + accumulated mean, with
//     its own fallback (configured or last good estimate) reported through `kind`.
//
// Contract (read whole before implementing):
//   - The caller (the front end) owns a PassSpeed whose `samples` storage is sized once at
//     start-up (PassSpeed(max_samples)). The source clears and fills it; it must not allocate.
//   - `mean_speed_mps` is required on Ok: the accumulated mean speed of the vehicle over its pass
//     (seed 000 registers with it). If a source only has samples it may leave it NaN, and the
//     front end then uses the time-weighted mean of the samples over [t_start_ns, t_end_ns].
//   - `samples` is optional (may stay empty): speed estimates at times t_ns on the recording
//     clock, ascending in t_ns. The front end interpolates them linearly in time, holds the first
//     and last value outside their span, and integrates them per scan (RegistrationMode::
//     IntegrateSamples). Samples may be at any rate (camera frames, scans) and may extend
//     beyond the pass; samples beyond the storage's capacity are dropped and counted by the
//     FixedVector (`samples.dropped()`), never written past.
//   - Speeds are along +x of the lane frame (direction of travel), m/s, and expected > 0; the
//     front end rejects a pass whose mean speed is not finite or <= 0 (counted).
//   - Return Status::Ok with an estimate, NotFound when the source has nothing for that pass
//     (the front end then applies its configured fallback or drops the vehicle, counted), or
//     another Status on failure. Never throw.
#pragma once
#include <cstddef>
#include <cstdint>
#include <limits>

#include "avc/common/fixed_vector.hpp"
#include "avc/common/status.hpp"

namespace avc::speed {

/// Where a speed came from; carried to the vehicle event ("speed and its source").
enum class SpeedSourceKind : std::uint8_t {
  None = 0,    ///< no estimate
  Camera,      ///< the camera estimator, for this vehicle
  Configured,  ///< a fixed, configured speed (fallback or test)
  Truth,       ///< the simulator's ground truth (truth.json)
  LastGood,    ///< the camera's last good estimate, reused (camera lost, dark, track lost)
};

/// @return a short lower-case name ("camera", "configured", ...), for logs and events.
constexpr const char* to_string(SpeedSourceKind k) {
  switch (k) {
    case SpeedSourceKind::None: return "none";
    case SpeedSourceKind::Camera: return "camera";
    case SpeedSourceKind::Configured: return "configured";
    case SpeedSourceKind::Truth: return "truth";
    case SpeedSourceKind::LastGood: return "last-good";
  }
  return "unknown";
}

/// One speed estimate.
struct SpeedSample {
  std::int64_t t_ns = 0;  ///< time of the estimate, on the recording clock (ns)
  float speed_mps = 0.f;  ///< along-lane speed, +x = direction of travel (m/s)
};

/// What the front end asks: the pass of one vehicle through the scan plane.
struct PassQuery {
  std::uint32_t vehicle_seq = 0;  ///< the front end's running vehicle number (0, 1, ...), for logs
  std::int64_t t_start_ns = 0;    ///< receive time of the first scan in which the vehicle was seen
  std::int64_t t_end_ns = 0;      ///< receive time of the last scan in which it was seen
  float lateral_m = 0.f;          ///< mean lane-frame y of its foreground points (m), for matching
  /// Its camera-facing (far, +y) side: the mean over its scans of each scan's largest foreground
  /// y (m); NaN when unknown. The camera's speed scales with the distance to this plane.
  float far_side_y_m = std::numeric_limits<float>::quiet_NaN();
  float height_m = 0.f;  ///< max foreground height seen (m), for matching
};

/// How well the source's own measurements support its answer (docs/camera.md, "Speed quality"),
/// so that a doubtful speed is visible downstream. A fallback or a fixed speed has no samples.
struct SpeedQuality {
  std::uint32_t samples = 0;  ///< per-frame measurements the answer was computed from (0: none)
  /// Their standard deviation (m/s); NaN without samples. It includes the vehicle's own speed
  /// changes (braking, stop and go) as well as measurement noise.
  float spread_mps = std::numeric_limits<float>::quiet_NaN();
  /// Fraction of the pass [t_start, t_end] spanned by consecutive measurements, [0, 1]; NaN
  /// when the answer is a whole-track mean (the track did not cover the pass window).
  float coverage = std::numeric_limits<float>::quiet_NaN();
  /// The source's own verdict that the speed may be wrong by more than a few percent: part of
  /// the pass inferred or held rather than measured, few measurements, or a fallback
  /// (CameraSpeedSource: camera_speed_quality.cpp, docs/camera.md "Speed quality").
  bool doubtful = false;
};

/// The answer. Construct once at start-up with the sample capacity; reuse for every pass.
struct PassSpeed {
  PassSpeed() = default;
  explicit PassSpeed(std::size_t max_samples) : samples(max_samples) {}

  SpeedSourceKind kind = SpeedSourceKind::None;
  /// Accumulated mean speed over the pass (m/s); NaN: derive from `samples`.
  float mean_speed_mps = std::numeric_limits<float>::quiet_NaN();
  /// Optional time series, ascending t_ns (see the contract above).
  FixedVector<SpeedSample> samples;
  SpeedQuality quality;  ///< the source's support for mean_speed_mps

  /// Resets to "no estimate" (keeps the storage).
  void clear() {
    kind = SpeedSourceKind::None;
    mean_speed_mps = std::numeric_limits<float>::quiet_NaN();
    samples.clear();
    quality = {};
  }
};

/// A provider of per-pass speeds. Implementations must not allocate in pass_speed().
class SpeedSource {
 public:
  virtual ~SpeedSource() = default;
  /// @param[in] q the pass. @param[out] out cleared and filled (storage owned by the caller).
  /// @return Ok with an estimate; NotFound if the source has none for this pass.
  virtual Status pass_speed(const PassQuery& q, PassSpeed* out) = 0;
  /// Whether the answer for `q` is final (a streaming source, such as the camera's, may still be
  /// measuring the pass). Sources that know every answer up front are always ready.
  virtual bool ready(const PassQuery& /*q*/) const { return true; }
};

}  // namespace avc::speed
