// The laser front end: LMS200 scans in, segmented and registered vehicle clouds out.
//
//   scan --decode, calibrate, distance filter--> ranges --background model--> foreground beams
//        --segmenter (hysteresis, tailgating split, minimum size)--> vehicle range image
//   pop_vehicle: speed source --registration--> cloud --lane crop, RANSAC road removal-->
//        vehicle points + (scan, beam) grid + measurements
//
// Every buffer is allocated in the constructor from FrontEndConfig::capacity; push_scan() and
// pop_vehicle() make no heap allocation (tests/cloud, AllocScope). Usage (avcd, the model
// compiler, avc-features cloud):
//
//   cloud::VehicleFrontEnd fe(cfg);            // cfg.validate() == nullptr
//   cloud::Vehicle v(cfg.capacity);            // caller-owned output, reused
//   for each scan:  fe.push_scan(scan, t_ns);  // Ok, or a Status naming why it was skipped
//                   while (fe.pop_vehicle(speed_source, &v) == Status::Ok) use(v);
//   at the end:     fe.flush(); while (fe.pop_vehicle(...) == Status::Ok) use(v);
//
// Details, conventions and defaults: docs/cloud.md.
#pragma once
#include <cstddef>
#include <cstdint>
#include <span>

#include "avc/cloud/axle_detector.hpp"
#include "avc/cloud/background_model.hpp"
#include "avc/cloud/far_side.hpp"
#include "avc/cloud/front_end_config.hpp"
#include "avc/cloud/road_plane.hpp"
#include "avc/cloud/stationary.hpp"
#include "avc/cloud/vehicle.hpp"
#include "avc/cloud/weather_repair.hpp"
#include "avc/common/fixed_vector.hpp"
#include "avc/common/status.hpp"
#include "avc/lms200/telegram.hpp"
#include "avc/speed/speed_source.hpp"

namespace avc::cloud {

/// Counters since construction (never reset); docs/cloud.md lists them.
struct FrontEndStats {
  std::uint64_t scans = 0;                    ///< push_scan calls
  std::uint64_t scans_learning = 0;           ///< scans used to learn the background
  std::uint64_t scans_rejected = 0;           ///< partial (interlaced) or wrong value count: skipped
  std::uint64_t time_regressions = 0;         ///< t_ns earlier than the previous scan's (clamped)
  std::uint64_t beams_special = 0;            ///< overflow / error codes and zeros
  std::uint64_t beams_too_near = 0;           ///< below min_range_m
  std::uint64_t beams_too_far = 0;            ///< beyond the distance filter
  std::uint64_t occupied_scans = 0;           ///< scans with >= min_foreground_beams foreground beams
  std::uint64_t beams_isolated = 0;           ///< foreground beams without a neighbour: ignored (rain)
  std::uint64_t vehicles_reversed = 0;        ///< vehicles that backed out of the plane (reversal.hpp)
  std::uint64_t vehicles_with_companion = 0;  ///< vehicles a pedestrian's points were removed from
  std::uint64_t scans_stationary = 0;         ///< scans of a standing vehicle not stored (stationary.hpp)
  std::uint64_t candidates_discarded = 0;     ///< starts that did not last start_scans (noise)
  std::uint64_t vehicles_started = 0;
  std::uint64_t vehicles_split = 0;           ///< started fewer than end_scans unoccupied scans after
                                              ///< one that the clear-scan rule ended (tailgating)
  std::uint64_t vehicles_rejected_small = 0;  ///< below min_scans / min_points / min_height
  std::uint64_t vehicles_dropped_busy = 0;    ///< no free buffer: pending queue full (not popped)
  std::uint64_t vehicles_truncated = 0;       ///< longer than max_scans_per_vehicle
  std::uint64_t scans_truncated = 0;          ///< scans of those not stored
  std::uint64_t vehicles_queued = 0;          ///< completed and waiting for pop_vehicle
  std::uint64_t vehicles_no_speed = 0;        ///< dropped: no usable speed and no fallback
  std::uint64_t speed_fallbacks = 0;          ///< fallback_speed_mps used
  std::uint64_t registration_fallbacks = 0;   ///< IntegrateSamples without samples: mean used
  std::uint64_t vehicles_rejected_short = 0;  ///< shorter than min_length_m
  std::uint64_t vehicles_respeeded = 0;       ///< too short but wide: registered again at fallback_speed_mps
  std::uint64_t vehicles_out = 0;             ///< vehicles delivered by pop_vehicle
  std::uint64_t points_dropped = 0;           ///< beyond max_points_per_vehicle
  std::uint64_t points_static = 0;            ///< removed as static scene (kerb, barrier in the crop)
  std::uint64_t road_fallbacks = 0;           ///< no RANSAC plane: z = 0 used
  std::uint64_t background_adopted = 0;       ///< background readings adopted (relearn rule)
  std::uint64_t background_absorbed = 0;      ///< static objects absorbed into the background
};

/// The state of the scan-by-scan segmenter.
enum class SegmenterState : std::uint8_t { Learning, Idle, Candidate, Active };

class VehicleFrontEnd {
 public:
  /// Allocates every buffer. `cfg` must be valid (cfg.validate() == nullptr; asserted).
  explicit VehicleFrontEnd(const FrontEndConfig& cfg);

  /// Processes one full scan received at t_ns (recording / monotonic clock). `rx_ns` is the
  /// caller's receive time of the scan (any clock; 0 if none): a vehicle this scan closes keeps
  /// it (closed_rx_ns()), so that the caller can measure its latency.
  /// @return Ok; Unsupported for a partial (interlaced) scan; Mismatch when n_values differs from
  /// the configured layout. Skipped scans are counted and change nothing.
  Status push_scan(const lms200::Scan& scan, std::int64_t t_ns, std::int64_t rx_ns = 0);

  /// End of input at `rx_ns` (the caller's clock): a vehicle still in the scan plane is closed as
  /// if it had left.
  void flush(std::int64_t rx_ns = 0);

  /// Completed vehicles waiting to be popped.
  std::size_t pending() const { return n_pending_; }
  /// The pass of the oldest pending vehicle (e.g. to wait for the camera), or nullptr.
  const speed::PassQuery* peek_pending() const;
  /// The rx_ns of the scan (or flush) that closed the oldest pending vehicle; 0 if none pending.
  std::int64_t closed_rx_ns() const;

  /// Registers and measures pending vehicles with speeds from `source` until one is accepted.
  /// @return Ok (`*out` filled); NotFound when no pending vehicle is left. Vehicles without a
  /// usable speed (and no fallback) or shorter than min_length_m are dropped and counted.
  Status pop_vehicle(speed::SpeedSource& source, Vehicle* out);
  /// Registers and measures the oldest pending vehicle with `answer`, the speed source's answer
  /// for peek_pending() (nullptr: the source had none). An unusable speed is replaced by
  /// registration.fallback_speed_mps when one is configured, and a vehicle too short for its
  /// width is measured again at the fallback speed (measure.respeed_min_width_m), exactly as the
  /// SpeedSource overload does. Always consumes the vehicle.
  /// @return Ok; NotFound (none pending); InvalidArgument (no usable speed: dropped, counted in
  /// vehicles_no_speed); Mismatch (shorter than min_length_m: `*out` holds it, rejected).
  Status pop_vehicle(const speed::PassSpeed* answer, Vehicle* out);

  /// Forget the background and learn it again from the next scans (drops an open vehicle).
  void reset_background();

  /// A vehicle dropped when it ended, before it was pending: too small to be one (below
  /// min_scans / min_points / min_height_m; stats().vehicles_rejected_small) or no free buffer
  /// (stats().vehicles_dropped_busy). At most one per push_scan() or flush().
  struct RejectedPass {
    enum class Why : std::uint8_t { TooSmall, NoBuffer };
    Why why = Why::TooSmall;
    std::int64_t t_start_ns = 0, t_end_ns = 0;  ///< 0, 0 when no buffer held it
    std::uint32_t occupied_scans = 0;
    std::uint64_t fg_points = 0;
    float max_height_m = 0.f;
  };
  /// The vehicle the last push_scan() or flush() dropped, once: true and *out filled the first
  /// time it is asked, false otherwise (the caller logs each drop; the counts are in stats()).
  bool take_rejected(RejectedPass* out) {
    if (!rejected_unread_) return false;
    *out = last_rejected_;
    rejected_unread_ = false;
    return true;
  }

  SegmenterState state() const { return state_; }
  const FrontEndStats& stats() const { return stats_; }
  const FrontEndConfig& config() const { return cfg_; }
  const BackgroundModel& background() const { return background_; }
  /// The axle detector's records of the last vehicle built (tests, diagnostics).
  const AxleDetector& axle_detector() const { return axle_detector_; }
  std::size_t n_beams() const { return n_beams_; }
  /// Lane-frame unit direction of beam b (from the mount pose).
  const PointXYZ& beam_direction(std::size_t b) const { return dir_[b]; }
  /// Calibrated ranges of the last accepted scan (m, NaN = invalid).
  std::span<const float> last_ranges_m() const { return ranges_.span(); }

 private:
  struct Slot {
    /// max_scans × n_beams, row-major: the telegrams' value words as received (2 bytes a beam
    /// instead of a 4-byte range); build() decodes them again with the row's units, which gives
    /// exactly the ranges the scan was classified with (decode_range_m is a pure function).
    FixedVector<std::uint16_t> raw;
    FixedVector<lms200::Units> units;   ///< per stored row
    FixedVector<std::int64_t> t_ns;     ///< per stored row
    FixedVector<float> background_m;    ///< per beam: the background when the vehicle opened
    FixedVector<std::int64_t> skip_ns;  ///< per stored row: stationary time skipped before it
    std::uint32_t seq = 0;
    std::int64_t closed_rx_ns = 0;        ///< rx_ns of the scan (or flush) that closed it
    std::uint32_t last_occupied_row = 0;  ///< rows stored beyond it are trimmed at close
    std::uint32_t occupied_rows = 0;
    std::uint32_t scans_truncated = 0;
    std::uint32_t rows_seen = 0;                   ///< scans appended, stored or not
    std::uint32_t rows_seen_at_last_occupied = 0;  ///< rows_seen after the last occupied scan
    std::int64_t t_start_ns = 0, t_end_ns = 0;
    std::uint64_t fg_points = 0;
    float max_height_m = 0.f;
    double sum_y = 0.0;
    double sum_max_y = 0.0;       ///< sum over occupied scans of the scan's largest foreground y
    FarSideHistogram far_side;    ///< the scans' largest foreground y (far_side.hpp)
    std::int64_t skipped_ns = 0;  ///< stationary scans' time not stored (stationary.hpp)
    std::int64_t last_t_ns = 0;   ///< the previous scan appended
    bool compressing = false;     ///< inside a long stop whose scans are skipped
    bool weather = false;         ///< rain or snow when it started: drop isolated returns (scan_robustness.hpp)
  };

  void classify_scan();
  void step(bool occupied, bool clear, std::int64_t t_ns);
  void open_vehicle(std::int64_t t_ns);
  void append_row(bool occupied, std::int64_t t_ns);
  void count_occupied(Slot& s, std::int64_t t_ns) const;
  void skip_stationary_row(Slot& s, std::int64_t t_ns, std::int64_t dt_ns);
  void start_vehicle();
  void close_vehicle(bool by_clear);
  void note_rejected(const RejectedPass& r) {
    last_rejected_ = r;
    rejected_unread_ = true;
  }
  void release_front();
  bool usable_speed(const speed::PassSpeed& s, const Slot& slot, double* mean_mps) const;
  Status build(const Slot& slot, const speed::PassSpeed& speed, double mean_mps, bool fallback, Vehicle* out);

  FrontEndConfig cfg_;
  std::size_t n_beams_;
  PointXYZ origin_;
  FixedVector<PointXYZ> dir_;
  FixedVector<float> beam_dt_s_;  ///< per beam: measuring time after the scan's first beam (s)
  BackgroundModel background_;
  RoadVisibility visibility_;
  StationaryTracker stationary_;
  bool skip_row_ = false;            ///< this scan is a long stop's: not stored
  FixedVector<std::int64_t> tc_ns_;  ///< build(): row times without the skipped stationary time
  FixedVector<float> ranges_;
  FixedVector<std::uint8_t> fg_;
  const std::uint16_t* scan_raw_ = nullptr;  ///< the scan being pushed (push_scan only)
  std::int64_t scan_rx_ns_ = 0;              ///< its rx_ns (push_scan, flush)
  lms200::Units scan_units_ = lms200::Units::Mm;
  // Per-scan classification results.
  std::uint32_t scan_fg_ = 0;
  float scan_max_z_ = 0.f;
  double scan_sum_y_ = 0.0;
  float scan_max_y_ = 0.f;
  ScanFarEdge scan_far_edge_;  ///< this scan's supported largest y (far_side.hpp)

  SegmenterState state_ = SegmenterState::Learning;
  std::uint32_t run_ = 0;        ///< consecutive occupied scans (Candidate)
  std::uint32_t empty_run_ = 0;  ///< consecutive unoccupied scans (Active)
  std::uint32_t clear_run_ = 0;  ///< consecutive clear scans (Active)
  std::uint32_t gap_scans_ = 0;  ///< unoccupied scans since the last vehicle ended
  bool last_end_clear_ = false;  ///< the last vehicle ended by the clear-scan rule
  int active_ = -1;              ///< slot of the open vehicle, -1 = none / no buffer
  std::uint32_t next_seq_ = 0;
  std::int64_t last_t_ns_ = 0;
  bool have_t_ = false;

  FixedVector<Slot> slots_;
  FixedVector<std::uint8_t> slot_busy_;
  FixedVector<int> pending_;  ///< ring of slot indices
  std::size_t pending_head_ = 0, n_pending_ = 0;
  mutable speed::PassQuery peek_query_;

  speed::PassSpeed pass_;
  FixedVector<float> offsets_;
  FixedVector<float> row_speed_;
  FixedVector<std::uint32_t> index_scratch_;
  FixedVector<float> value_scratch_;
  FixedVector<float> row_x_, row_top_, row_width_, row_mid_;
  FixedVector<float> row_ranges_;  ///< build(): one row's decoded ranges
  FixedVector<float> beam_first_, beam_last_;
  FixedVector<std::uint32_t> beam_count_;
  AxleDetector axle_detector_;
  WeatherRowRepair weather_repair_;   ///< build(): rain and snow (weather_repair.hpp)
  FixedVector<float> reversal_rows_;  ///< build(): two decoded rows (reversal.hpp)

  FrontEndStats stats_;
  RejectedPass last_rejected_;
  bool rejected_unread_ = false;  ///< last_rejected_ not taken yet
};

}  // namespace avc::cloud
