// The camera's answer to the laser front end's speed question (speed_source.hpp). The camera
// thread hands over each finished speed track (avc/vision's SpeedEstimator) with its per-frame
// measurements; they are kept in fixed rings. A vehicle's pass through the scan plane is
// answered with the accumulated mean of the measured speed over the pass (Gómez et al. 2015
// §2.1): the mean of the matched track's measurements taken during [t_start, t_end] of the pass
// (a vehicle has one speed at a time, whichever part of it the camera sees), or, when the track
// has too few measurements in that window, the mean over the whole track.
//
// Matching: the track with the most forward-speed measurements inside the pass window (ties:
// the larger blob). Without such a track (a camera view away from x = 0, or summaries only),
// the time relationship of the view (docs/camera.md): the ROI spans x in
// [view_x_min_m, view_x_max_m] on the motion plane; a vehicle moving +x at speed v enters it with
// its front at x_min at t_start and leaves it with its back at x_max at t_end, so the laser
// (plane x = 0) should see it over [t_start - x_min / v, t_end - x_max / v]; the track whose
// predicted interval overlaps the pass most is taken.
// When no usable track matches (camera missing, dark, track lost, no track) the fallback is the
// last good camera estimate, then the configured speed, and the answer says which one it is.
// The front end should ask only once the camera has processed frames up to the pass's end plus
// the time the vehicle needs to clear the view (ready()).
//
// Single-threaded: add_track/note_* and pass_speed are called from the same (processing) thread;
// the camera thread hands finished SpeedTrack values over through a queue.
#pragma once
#include <array>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <memory>
#include <span>

#include "avc/speed/speed_source.hpp"
#include "avc/speed/speed_track.hpp"

namespace avc::speed {

/// The camera's health as last reported by the camera thread.
enum class CameraState : std::uint8_t { Unknown = 0, Ok, Missing, Dark };

constexpr const char* to_string(CameraState s) {
  switch (s) {
    case CameraState::Unknown: return "unknown";
    case CameraState::Ok: return "ok";
    case CameraState::Missing: return "missing";
    case CameraState::Dark: return "dark";
  }
  return "unknown";
}

struct CameraSpeedConfig {
  std::size_t max_tracks = 64;         ///< finished tracks kept for matching (ring)
  double match_slack_s = 1.0;          ///< allowed gap between predicted and laser intervals (s)
  bool fallback_last_good = true;      ///< fall back to the last good camera estimate
  double last_good_max_age_s = 600.0;  ///< ... if it is at most this old (s)
  bool fallback_configured = true;     ///< then to configured_speed_mps (false: NotFound)
  float configured_speed_mps = 2.78f;  ///< the configured speed (m/s); 10 km/h
  float min_speed_mps = 0.1f;          ///< a track mean below this is not a pass (m/s)
  /// Rescale a track's speed to the laser's lateral measurement: the side plane is taken at
  /// y = q.far_side_y_m (else q.lateral_m + far_side_offset_m) and speed scales with the
  /// camera-to-plane distance (exact for a plane parallel to the motion: all depths scale
  /// together). Needs camera_y_m, and the plane the camera model assumed (plane_y_m, or the
  /// track's).
  bool rescale_with_laser = false;
  float camera_y_m = std::numeric_limits<float>::quiet_NaN();  ///< camera centre y (m)
  float plane_y_m = std::numeric_limits<float>::quiet_NaN();   ///< the camera model's side plane y (m)
  float far_side_offset_m = 0.9f;      ///< far (camera-side) face = lateral_m + this (m), without far_side_y_m
  double clear_view_s = 2.0;           ///< ready(): wait this long after the pass end (s), unless
                                       ///< streamed measurements already cover the pass
  std::size_t max_samples = 16384;     ///< per-frame measurements kept (ring; ~11 min at 25 fps)
  double pass_window_pad_s = 0.1;      ///< the pass window is [t_start - pad, t_end + pad] (s)
  std::uint32_t min_pass_samples = 5;  ///< fewer measurements in the window: whole-track mean
  /// The pass's speed is the time average of the track's measurements over exactly
  /// [t_start, t_end] (linear between measurements: ∫v dt / the time they cover), so that frames
  /// without a measurement (gated, too few features) and the pad's frames do not bias it: a
  /// vehicle that stops in the pass has few fast and many slow frames, and the pad's fast ones
  /// would weigh as much as its stop. false: the plain mean of the measurements in the padded
  /// window (the seed's accumulated mean).
  bool time_weighted_pass_mean = true;
  /// Time-weighted: a track that starts after the pass start or ends before its end (a long
  /// vehicle's features lost as it drives off) holds its first / last measurement over the
  /// uncovered part, for at most this long (s) at each end.
  double pass_hold_s = 1.0;
  /// Time-weighted: the parts of the pass before the best track's first and after its last
  /// measurement are filled from up to this many tracks that continue it (camera_speed_chain.cpp:
  /// a long vehicle broken into tracks); 0: off. A continuing track has a measurement within
  /// chain_max_gap_s of the joint that differs from the chain's there by at most the larger of
  /// chain_max_jump_mps and chain_max_jump_ratio of it (plus chain_max_accel_mps2 times the time
  /// between the two), and forward measurements beyond it.
  std::size_t chain_max_links = 3;
  double chain_max_gap_s = 0.5;
  float chain_max_jump_mps = 0.5f;
  float chain_max_jump_ratio = 0.25f;
  float chain_max_accel_mps2 = 3.f;
  double chain_min_uncovered_s = 0.08;  ///< smaller uncovered ends are only held
  /// A continuing track's every measurement in the pass window (not only the one at the joint)
  /// lies within that tolerance of the joint's speed, the acceleration term growing with its
  /// time from the joint (camera_speed_chain.cpp: a ghost the vehicle leaves behind starts at its
  /// speed and drops to 0 m/s within frames). false: the joint's measurement only.
  bool chain_speed_envelope = true;
  /// Stop bridge (camera_speed_chain.cpp): when no track continues the chain at a joint where it
  /// is slower than this (m/s), the track that next resumes within the pass, its first
  /// measurement also slower, continues it across the gap, the vehicle taken to have stood in
  /// between (ramping to and from 0 m/s at stop_bridge_accel_mps2): a vehicle's track often ends
  /// when it stops (blob absorbed, features lost) and a new one starts when it pulls away, and a
  /// vehicle moving through the view for seconds would have been tracked. The bridged time counts
  /// in the pass mean, not in speed_quality.coverage. 0: off.
  float stop_bridge_max_mps = 1.5f;
  float stop_bridge_accel_mps2 = 1.5f;
  /// A track that answered a pass may answer a later one from its measurements taken after it
  /// has travelled this far (its measured ∫v dt, m) since that pass's end (camera_speed_reuse.cpp:
  /// one track following two queued vehicles). The vehicle's back is at x = 0 at its pass's end
  /// and leaves the view after view_x_max_m (3.52 m for the default installation), so what the
  /// track follows beyond that is another vehicle; 0.5 m is the margin for the measurement's
  /// error. <= 0: a track answers one pass only.
  float track_reuse_distance_m = 4.0f;
  /// speed_quality.doubtful (camera_speed_quality.cpp) when the pass's measured coverage is below
  /// doubt_min_coverage, it rests on fewer than doubt_min_samples measurements, or an end of the
  /// pass longer than doubt_slow_hold_s was held from a measurement slower than
  /// stop_bridge_max_mps (the vehicle may have stopped or pulled away unmeasured there).
  float doubt_min_coverage = 0.8f;
  std::uint32_t doubt_min_samples = 10;
  double doubt_slow_hold_s = 0.25;
  /// ... or the laser's far side (the speed's side plane) lies more than this beyond the mean y
  /// of the vehicle's points (PassQuery::lateral_m): wider than any vehicle, so not its side.
  float doubt_far_side_offset_m = 2.6f;
};

/// How the last pass_speed() was answered.
struct SpeedDecision {
  SpeedSourceKind kind = SpeedSourceKind::None;
  float speed_mps = 0.f;
  std::int64_t track_id = -1;      ///< matched camera track, or -1
  const char* reason = "";         ///< "camera", or why a fallback was used
  double overlap_s = 0.0;          ///< overlap of predicted and laser intervals (s), if matched
  std::uint32_t pass_samples = 0;  ///< measurements averaged over the pass window (0: track mean)
  float plane_scale = 1.f;         ///< laser-lateral rescale factor applied
};

struct CameraSpeedStats {
  std::uint64_t tracks = 0;              ///< tracks added
  std::uint64_t tracks_overwritten = 0;  ///< unmatched tracks pushed out of the ring
  std::uint64_t matched = 0;             ///< passes answered with a camera track
  std::uint64_t fallback_last_good = 0;
  std::uint64_t fallback_configured = 0;
  std::uint64_t not_found = 0;  ///< passes without any answer
};

class CameraSpeedSource final : public SpeedSource {
 public:
  explicit CameraSpeedSource(const CameraSpeedConfig& cfg = {});
  ~CameraSpeedSource() override;
  CameraSpeedSource(const CameraSpeedSource&) = delete;
  CameraSpeedSource& operator=(const CameraSpeedSource&) = delete;

  /// A finished camera track (valid or not) and its per-frame profile (measurements are copied
  /// into the sample ring; may be empty). The oldest entries are overwritten when full.
  void add_track(const SpeedTrack& t, std::span<const TrackSample> samples = {});
  /// One measurement of track `track_id` (for a caller that streams them while the track is
  /// still active; add_track() later, without the samples again). A pass whose window holds at
  /// least min_pass_samples forward measurements of one track is answered from them at once,
  /// before that track has finished.
  void add_sample(std::uint32_t track_id, const TrackSample& s);
  /// The camera thread's health at time t_ns (recording clock).
  void note_camera_state(CameraState s, std::int64_t t_ns);
  /// The camera has processed frames up to t_ns (recording clock).
  void note_frame_time(std::int64_t t_ns) {
    if (t_ns > camera_time_ns_) camera_time_ns_ = t_ns;
  }
  /// True once asking about `q` is final: the camera has processed frames up to
  /// q.t_end_ns + pass_window_pad_s and one track has min_pass_samples forward measurements in
  /// the pass window; or it has processed frames up to q.t_end_ns + clear_view_s; or it is
  /// missing or dark.
  bool ready(const PassQuery& q) const override;

  /// Matches the pass to a track or falls back; fills out->kind and out->mean_speed_mps
  /// (no samples). NotFound only when both fallbacks are disabled. No allocation.
  Status pass_speed(const PassQuery& q, PassSpeed* out) override;

  const SpeedDecision& last_decision() const { return decision_; }
  CameraSpeedStats stats() const { return stats_; }
  CameraState camera_state() const { return state_; }
  const CameraSpeedConfig& config() const { return cfg_; }

 private:
  struct Entry {
    SpeedTrack track;
    bool used = false;
    bool occupied = false;
  };
  struct Sample {
    std::uint32_t track_id = 0;
    std::int64_t t_ns = 0;
    float speed_mps = 0.f;
  };
  /// ∫v dt of one track's measurements (in time order), linear between them, over [t0, t1].
  struct TimeAverage {
    double integral = 0.0;        ///< m/s · ns
    std::int64_t covered_ns = 0;  ///< time inside [t0, t1] between two measurements
    std::int64_t inferred_ns = 0;  ///< time inside [t0, t1] bridged as a stop (no measurement)
    std::int64_t first_t_ns = 0, last_t_ns = 0;
    double first_v = 0.0, last_v = 0.0;
    bool has_last = false;
    void add(std::int64_t t_ns, float v, std::int64_t t0_ns, std::int64_t t1_ns);
    /// The mean over [t0, t1] with the ends held for at most hold_ns each.
    double mean(std::int64_t t0_ns, std::int64_t t1_ns, std::int64_t hold_ns) const;
  };
  struct WindowBest {
    std::uint32_t track_id = 0;
    std::uint32_t forward = 0;  ///< forward measurements in the window
    std::uint32_t all = 0;      ///< all measurements in the window
    double mean = 0.0;          ///< their accumulated mean (time-weighted: see the config)
    double spread_mps = 0.0;    ///< their standard deviation
    double coverage = 0.0;      ///< fraction of the pass spanned by consecutive measurements
    double slow_hold_s = 0.0;   ///< the longer end held from a measurement below stop_bridge_max_mps
    bool found = false;
  };
  WindowBest best_in_window(const PassQuery& q) const;
  // camera_speed_quality.cpp
  /// The held ends of `ta` over [t0, t1] (each at most pass_hold_s): the longer one whose held
  /// measurement is slow (below stop_bridge_max_mps), in s; 0 if none.
  double slow_hold_s(const TimeAverage& ta, std::int64_t t0_ns, std::int64_t t1_ns) const;
  /// speed_quality.doubtful of an answer from the pass window (see the config).
  bool doubtful(const WindowBest& b, const PassQuery& q) const;
  // camera_speed_chain.cpp
  static constexpr std::size_t kMaxChainLinks = 4;
  static constexpr double kNsPerSecond = 1e9;
  struct ChainLink {
    std::uint32_t track_id = 0;
    std::uint32_t forward = 0;  ///< forward measurements beyond the joint, in the window
    std::int64_t end_ns = 0;    ///< its last (tail) / first (head) measurement in the window
    double end_v = 0.0;
    bool found = false;
  };
  /// The measurement of track `id` nearest t_ns (and how far from it), if within max_dt_ns.
  bool value_near(std::uint32_t id, std::int64_t t_ns, std::int64_t max_dt_ns, float* v, std::int64_t* dt_ns) const;
  /// The track among `ids` (not in `in_chain`) that continues the chain at joint_ns (speed
  /// joint_v) after (forward_in_time) or before it.
  ChainLink next_link(const PassQuery& q, std::span<const std::uint32_t> ids, std::span<const std::uint32_t> in_chain,
                      std::int64_t joint_ns, float joint_v, bool forward_in_time) const;
  /// Adds ∫v dt of track `id` after (tail) or before the joint (joint_ns, joint_v), within the
  /// pass, to `into`.
  void add_segment(const PassQuery& q, std::uint32_t id, std::int64_t joint_ns, double joint_v, bool tail,
                   TimeAverage* into) const;
  /// chain_max_jump_mps / _ratio of joint_v, plus chain_max_accel_mps2 over dt_ns.
  float chain_tolerance(float joint_v, std::int64_t dt_ns) const;
  /// The stop bridge (see the config) at a joint without a continuing track: the track that
  /// resumes first after (tail) or last before it; found == false if none qualifies.
  ChainLink resume_link(const PassQuery& q, std::span<const std::uint32_t> ids, std::span<const std::uint32_t> in_chain,
                        std::int64_t joint_ns, float joint_v, bool tail, std::int64_t* resume_ns,
                        float* resume_v) const;
  /// Adds the bridged stop between (a_ns, va) and (b_ns, vb) to `into` (clipped to the pass).
  void add_stop_bridge(const PassQuery& q, std::int64_t a_ns, double va, std::int64_t b_ns, double vb,
                       TimeAverage* into) const;
  /// Whether every measurement of track `id` beyond the joint, in the window, lies within the
  /// chain's tolerance of the joint's speed (chain_speed_envelope).
  bool within_envelope(const PassQuery& q, std::uint32_t id, std::int64_t joint_ns, float joint_v,
                       bool forward_in_time) const;
  /// Extends the best track's time average `ta` over the pass's uncovered ends (see the config).
  void chain_ends(const PassQuery& q, std::span<const std::uint32_t> ids, std::uint32_t best_id, TimeAverage* ta) const;
  bool id_used(std::uint32_t id) const;
  /// Marks track `id` as having answered a pass ending at pass_end_ns (camera_speed_reuse.cpp).
  void mark_used(std::uint32_t id, std::int64_t pass_end_ns);
  /// Whether a measurement of track `id` at t_ns may answer a pass: the track has answered none,
  /// or it had travelled track_reuse_distance_m since the end of the last one it answered.
  bool free_at(std::uint32_t id, std::int64_t t_ns) const;
  /// Adds a streamed measurement to the distance a used track has travelled since its pass.
  void note_used_sample(std::uint32_t id, std::int64_t t_ns, float v);
  const Entry* entry_of(std::uint32_t id) const;
  Status answer(std::uint32_t track_id, float plane_y_m, const PassQuery& q, float speed, std::uint32_t n_pass,
                double overlap, const SpeedQuality& quality, PassSpeed* out);
  CameraSpeedConfig cfg_;
  std::unique_ptr<Entry[]> ring_;
  std::size_t head_ = 0;  ///< next slot to write
  std::unique_ptr<Sample[]> samples_;
  std::size_t sample_head_ = 0, sample_count_ = 0;
  CameraState state_ = CameraState::Unknown;
  std::int64_t state_t_ns_ = 0;
  std::int64_t camera_time_ns_ = std::numeric_limits<std::int64_t>::min();
  SpeedDecision decision_{};
  CameraSpeedStats stats_{};
  static constexpr std::size_t kUsedIds = 64;  ///< tracks that answered a pass (ring)
  struct UsedTrack {
    std::uint32_t id = 0;
    std::int64_t pass_end_ns = 0;  ///< end of the last pass it answered
    std::int64_t last_t_ns = 0;    ///< its last measurement after that (pass_end_ns: none yet)
    float last_v = 0.f;
    double travelled_m = 0.0;  ///< ∫v dt of its measurements since pass_end_ns
    std::int64_t free_from_ns = std::numeric_limits<std::int64_t>::max();  ///< when that reached the reuse distance
  };
  std::array<UsedTrack, kUsedIds> used_ids_{};
  std::size_t used_head_ = 0, used_n_ = 0;
};

/// Fills `out` from a track for registration experiments (the seed's finding): kind Camera and
/// either the accumulated mean (use_kalman = false: mean_speed_mps, no samples) or the per-frame
/// Kalman-filtered speeds (use_kalman = true: samples, mean NaN so the front end integrates them).
void pass_speed_from_profile(const SpeedTrack& t, const TrackSample* samples, std::size_t n, bool use_kalman,
                             PassSpeed* out);

}  // namespace avc::speed
