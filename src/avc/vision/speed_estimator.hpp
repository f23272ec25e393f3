// Camera speed estimation after Gómez et al. 2015 §2.1 (docs/camera.md):
//   1. the region of interest (640 x 320 in the seed) of each 8-bit luma frame, its brightness
//      held steady against the camera's auto-exposure;
//   2. background subtraction with an adaptive Gaussian mixture (KaewTraKulPong & Bowden 2002;
//      MOG2, Zivkovic 2004: our implementation of OpenCV's, gaussian_mixture.hpp, the same
//      masks at a third of the cost on the board), shadow detection on and shadows left out of the
//      foreground; the mask is opened and closed and split into 8-connected blobs with a
//      minimum area (binary_mask.hpp);
//   3. KLT features (Shi-Tomasi corners, cv::goodFeaturesToTrack, on the blob's mask, on its
//      moving part when it moves) tracked
//      frame to frame with pyramidal Lucas-Kanade (cv::SparsePyrLKOpticalFlow on pyramids built
//      by cv::buildOpticalFlowPyramid into preallocated vectors);
//   4. per frame, the median feature displacement, with outliers removed, turned into metres per
//      second through the camera model (camera_model.hpp: du·Z/fx for a camera whose rows are
//      parallel to the lane);
//   5. per track, the constant-velocity Kalman filter of eq. 1 (with an innovation gate against
//      gross failures) and the accumulated mean of the measured speed (avc/speed); the
//      accumulated mean is the track's speed, and CameraSpeedSource averages the measurements
//      taken during the laser pass.
// A track starts when a blob appears that no track owns and ends when its blob has been gone
// for max_missed_frames frames; finished tracks carry t_start/t_end on the recording clock so
// the laser's vehicle can be matched to them (avc/speed/camera_speed_source.hpp).
//
// Memory: every cv::Mat, pyramid, point vector and track buffer is allocated in configure().
// Per frame our own code allocates nothing (our MOG2 included); what OpenCV still allocates in the
// pyramid, LK and the corner detector (and in its MOG2 with mog2_opencv) is measured by tests/camera and listed in docs/camera.md.
// OpenCV's thread count is process-wide: configure() sets it to opencv_threads (default 1: the
// calls run on the camera thread, without the thread pool's per-call jobs).
//
// Not thread-safe; one estimator per camera thread. src/ neither throws nor catches: OpenCV is
// only handed validated sizes and types, so its assertions (cv::Exception) cannot fire unless
// there is a bug; a caller in tools/ (avcd's camera thread) may still guard the call.
#pragma once
#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>

#include "avc/common/status.hpp"
#include "avc/speed/kalman_cv.hpp"
#include "avc/speed/speed_track.hpp"
#include "avc/vision/camera_model.hpp"
#include "avc/vision/ghost_filter.hpp"
#include "avc/vision/lane_band.hpp"

namespace avc::vision {

/// One 8-bit luma frame (not owned).
struct GrayFrame {
  const std::uint8_t* data = nullptr;
  std::uint16_t width = 0;
  std::uint16_t height = 0;
  std::size_t stride = 0;   ///< bytes per row
  std::int64_t t_ns = 0;    ///< capture time on the recording clock (ns)
  std::uint32_t index = 0;  ///< frame number (gaps = drops)
};

/// A rectangle in full-frame pixels.
struct RoiRect {
  int x = 0, y = 0;
  int width = 640, height = 320;  ///< the seed's 640 x 320 crop
};

struct VisionConfig {
  // Input
  std::uint16_t frame_width = 640;  ///< frames must have this size (px)
  std::uint16_t frame_height = 320;
  RoiRect roi{};           ///< region of interest, inside the frame (px)
  float dark_luma = 20.f;  ///< ROI mean luma below this: a dark frame (0..255)
  /// Exposure compensation: the ROI is scaled so that background pixels keep their average
  /// brightness over this time constant (s); faster changes (auto-exposure reacting to a large
  /// vehicle) are taken out before MOG2. 0: off.
  double exposure_time_constant_s = 2.0;

  // Background subtraction (cv::createBackgroundSubtractorMOG2)
  int mog2_history = 500;            ///< frames of history (OpenCV's default)
  double mog2_var_threshold = 16.0;  ///< squared Mahalanobis threshold (OpenCV's default)
  bool mog2_detect_shadows = true;   ///< shadows are marked (127) and left out of the foreground
  double mog2_learning_rate = -1.0;  ///< -1: automatic (1 / min(frames, history))
  int mog2_mixtures = 5;             ///< Gaussians per pixel (OpenCV's default 5; 3 costs ~10 % less)
  /// false: our own implementation of MOG2's algorithm (gaussian_mixture.hpp: the same masks,
  /// tested against OpenCV's, at a fraction of the cost on the board); true: OpenCV's
  /// BackgroundSubtractorMOG2 itself.
  bool mog2_opencv = false;
  /// Our model (not OpenCV's) learns on every n-th frame only, with history / n (so the same
  /// time constants); the frames between are classified by the model as it stands (cost on the
  /// board, docs/camera.md). 1: every frame (OpenCV's behaviour).
  int background_update_interval = 1;
  int warmup_frames = 25;            ///< frames that only train the background (no tracks)
  /// MOG2 and the opening and closing run on the ROI decimated by this in both axes: 1 (full
  /// resolution), 2 or 4 (the LK pyramid's level 1 or 2: a 5 x 5 Gaussian then every second
  /// pixel, once or twice, at no extra cost; needs lk_max_level >= 1 or 2). The cleaned mask is
  /// scaled back up to the ROI (each pixel to a d x d block) for the blobs and the detection
  /// masks; open_kernel_px and close_kernel_px stay in ROI pixels (a kernel k runs as the odd
  /// size nearest k / d, at least 1).
  /// With OpenCV's MOG2, 4 brought the path from 50.8 to 12.7 M aarch64 instructions per frame
  /// but lost vehicles in the demo session, and 2 fails the synthetic tests (docs/camera.md
  /// "Cost on the board"), so the default stays 1 (session 7: 18.1 M at full resolution).
  int foreground_decimation = 1;
  /// Decimate by taking every d-th pixel of every d-th row instead (no smoothing: MOG2 sees the
  /// pixels' own noise, as at full resolution; the smoothed pyramid level left ghosts that lasted
  /// longer and cost the simulated sessions' accuracy, docs/camera.md).
  bool foreground_subsample = true;  ///< (only used when foreground_decimation > 1)
  /// While a tracked vehicle that had moved (faster than 1 m/s) stands still (|Kalman speed|
  /// below this, m/s) the background model stops learning, so that the stopped vehicle stays
  /// foreground (toll booths, queues) ...
  double stopped_speed_mps = 0.3;
  int max_freeze_frames = 1500;  ///< ... for at most this many frames in a row (60 s)
  /// The lane's space (lane_band.hpp; avcd sets it from [lane]: the edges +- margin_m, up to
  /// max_height_m). With lane_band on, MOG2 runs only on the ROI rows that see into it, widened by
  /// lane_band_margin_px on both sides; the other rows (road nearer to the camera than the lane,
  /// sky above the tallest vehicle) are never foreground, and the model holds only the band's
  /// rows (docs/camera.md "Cost on the board"). Off by default: on the simulated long buses in
  /// stop and go it lost a bus (-18.7 %, vision_bus_stop_go_test), for 10 % of the cost.
  LaneVolume lane{};
  bool lane_band = false;
  int lane_band_margin_px = 8;

  // Foreground blobs
  int open_kernel_px = 3;       ///< opening (speck removal) kernel, odd (1 = off)
  int close_kernel_px = 9;      ///< closing (gap filling) kernel, odd (1 = off)
  int min_blob_area_px = 1500;  ///< smaller blobs are ignored (px)
  std::size_t max_blobs = 16;   ///< largest blobs kept per frame

  // Features (Shi & Tomasi via cv::goodFeaturesToTrack)
  std::size_t max_tracks = 8;         ///< simultaneous tracks
  int max_features = 120;             ///< per track
  int min_features = 15;              ///< re-detect when a track has fewer
  int redetect_interval_frames = 10;  ///< and every this many frames (0: only when too few)
  double feature_quality = 0.01;      ///< qualityLevel
  double feature_min_distance_px = 5.0;
  int feature_block_size = 5;
  int feature_margin_px = 2;  ///< detect this far inside the blob's edge (px; 4 with a
                              ///< 4 x decimated foreground, whose edge is 4 px coarse)
  /// Detect on the moving part of a blob (pixels that changed by more than motion_threshold
  /// grey levels since the last frame, dilated by motion_dilate_px) when at least a fifth of the
  /// blob moves, so that no feature starts on static foreground merged into the blob.
  bool detect_on_motion = true;
  int motion_threshold = 10;
  int motion_dilate_px = 9;

  // Pyramidal Lucas-Kanade (cv::SparsePyrLKOpticalFlow)
  int lk_window_px = 21;  ///< window side (px), odd
  int lk_max_level = 3;   ///< pyramid levels above the base
  int lk_max_iterations = 20;
  double lk_epsilon = 0.03;
  float lk_max_error = 40.f;    ///< LK's mean absolute window error above this: lost
  bool lk_initial_flow = true;  ///< start each feature at the track's last displacement

  // Per-frame measurement
  int min_measure_features = 5;   ///< fewer inliers: no measurement this frame
  float outlier_k = 3.f;          ///< inliers within max(k · 1.4826 · MAD, outlier_min_px)
  float outlier_min_px = 1.0f;    ///<   of the median displacement (px)
  double max_frame_gap_s = 0.25;  ///< a longer gap between frames breaks the measurement
  /// Innovation gate against gross failures (features left on the road, another object): a
  /// measurement is refused when it is further from the filter's prediction than the largest of
  /// gate_sigma * sqrt(P_vv + R), gate_min_mps and gate_relative * |prediction|.
  double gate_sigma = 6.0;
  double gate_min_mps = 2.5;
  double gate_relative = 0.6;
  int max_gated_frames = 5;  ///< more refusals in a row: features dropped, filter restarted

  // Tracks
  int merge_margin_px = 16;              ///< a blob this close to a track's box is part of it (px)
  int max_missed_frames = 3;             ///< a track ends after this many frames without its blob
  int max_coast_frames = 250;            ///< a stopped vehicle (blob absorbed) is followed on its
                                         ///< features for at most this many frames
  int min_measurements = 5;              ///< a track needs this many measured frames to be valid
  std::size_t max_track_samples = 1500;  ///< per-frame profile kept per track (60 s at 25 fps)
  std::size_t finished_capacity = 16;    ///< finished tracks kept until popped

  /// Static foreground merged into a slow or standing vehicle's blob (ghost_filter.hpp).
  GhostFilterConfig ghost{};
  CameraModel camera{};          ///< pixels -> metres (camera_model.hpp)
  speed::KalmanConfig kalman{};  ///< eq. 1's q and R
  int opencv_threads = 1;        ///< cv::setNumThreads(n) at configure (-1: leave as is)
};

/// Validates a configuration; on failure writes the key and the reason into `why`.
Status validate(const VisionConfig& cfg, std::span<char> why);

enum class FrameState : std::uint8_t {
  Ok = 0,
  Warmup,  ///< training the background
  Dark,    ///< mean luma below dark_luma: no processing, tracks coast
  Gap,     ///< first frame, or too long since the last one: no measurement this frame
};
constexpr const char* to_string(FrameState s) {
  switch (s) {
    case FrameState::Ok: return "ok";
    case FrameState::Warmup: return "warmup";
    case FrameState::Dark: return "dark";
    case FrameState::Gap: return "gap";
  }
  return "unknown";
}

/// What one frame did.
struct FrameResult {
  FrameState state = FrameState::Ok;
  float mean_luma = 0.f;
  std::uint16_t blobs = 0;         ///< blobs kept this frame
  std::uint16_t tracks = 0;        ///< active tracks after this frame
  std::uint16_t features = 0;      ///< features tracked this frame
  std::uint16_t measured = 0;      ///< tracks with a measurement this frame
  std::uint16_t started = 0;       ///< tracks started this frame
  std::uint16_t finished = 0;      ///< tracks finished this frame
  std::uint16_t detections = 0;    ///< goodFeaturesToTrack calls this frame
  bool background_frozen = false;  ///< the background model did not learn this frame
  float exposure_gain = 1.f;       ///< exposure compensation applied (1: none)
};

/// The stages of process(), in order, for measuring their cost on their own (bench-camera
/// --stage-marks, tools/bench_camera_arm.sh). A stage hook is told on entering each one.
enum class Stage : std::uint8_t {
  Outside = 0,  ///< not in process()
  Frame,        ///< checks, frame clock, mean luma; a dark frame's coasting
  Exposure,     ///< 0. exposure compensation
  Pyramid,      ///< 2. this frame's LK pyramid (made before MOG2, which may use its level 1)
  Background,   ///< 1. MOG2 and its foreground mask
  Blobs,        ///< 3. opening, closing, blob labelling
  Motion,       ///< 3b. the frame-difference mask that detection uses
  Track,        ///< 4. pyramidal Lucas-Kanade of every track's features
  Measure,      ///< 5. inliers, speed, innovation gate, Kalman, blob votes
  Associate,    ///< 6. which track owns which blob
  Update,       ///< 7, 8. track boxes, ends, samples, new tracks, without detection
  Detect,       ///< 7, 8. feature detection (detect mask, goodFeaturesToTrack)
};
inline constexpr std::size_t kStageCount = 12;
constexpr const char* to_string(Stage s) {
  switch (s) {
    case Stage::Outside: return "outside";
    case Stage::Frame: return "frame";
    case Stage::Exposure: return "exposure";
    case Stage::Pyramid: return "pyramid";
    case Stage::Background: return "background";
    case Stage::Blobs: return "blobs";
    case Stage::Motion: return "motion";
    case Stage::Track: return "track";
    case Stage::Measure: return "measure";
    case Stage::Associate: return "associate";
    case Stage::Update: return "update";
    case Stage::Detect: return "detect";
  }
  return "unknown";
}
/// Called on entering each stage (and with Stage::Outside when process() returns).
using StageHook = void (*)(void* ctx, Stage stage);

struct EstimatorStats {
  std::uint64_t frames = 0, dark_frames = 0, gap_frames = 0;
  std::uint64_t tracks_started = 0, tracks_finished = 0, tracks_valid = 0;
  std::uint64_t finished_dropped = 0;  ///< finished tracks overwritten before being popped
  std::uint64_t tracks_refused = 0;    ///< new blobs not tracked: all track slots busy
  std::uint64_t samples_dropped = 0;   ///< per-frame samples beyond max_track_samples
  std::uint64_t blobs_dropped = 0;     ///< blobs beyond max_blobs
  std::uint64_t detections = 0;        ///< goodFeaturesToTrack calls
  std::uint64_t frozen_frames = 0;     ///< frames with background learning stopped (a vehicle stood still)
  std::uint64_t gated = 0;             ///< measurements refused by the innovation gate
  std::uint64_t gate_resets = 0;       ///< tracks whose features were dropped after repeated refusals
};

struct PointF {
  float x = 0.f, y = 0.f;
};

/// A view of an active track, for pictures and diagnostics (valid until the next process()).
struct TrackView {
  std::uint32_t id = 0;
  int x0 = 0, y0 = 0, x1 = 0, y1 = 0;  ///< blob bounding box, ROI pixels
  std::span<const PointF> features;    ///< current positions (ROI pixels)
  std::span<const PointF> previous;    ///< the same features one frame earlier
  float measured_mps = 0.f;            ///< this frame's measurement (NaN if none)
  float kalman_mps = 0.f;
  float mean_mps = 0.f;
  std::uint32_t measurements = 0;
};

class SpeedEstimator {
 public:
  SpeedEstimator();
  ~SpeedEstimator();
  SpeedEstimator(const SpeedEstimator&) = delete;
  SpeedEstimator& operator=(const SpeedEstimator&) = delete;

  /// Validates `cfg` and allocates everything (OpenCV objects, images, pyramids, tracks).
  /// InvalidArgument (last_error() names the key).
  Status configure(const VisionConfig& cfg);

  /// Processes one frame. Mismatch: wrong frame size; InvalidArgument: not configured, null
  /// data, or a frame older than the previous one (last_error() says which).
  Status process(const GrayFrame& frame, FrameResult* result = nullptr);

  /// Cost measurement: `hook(ctx, stage)` on entering each stage of process(); null: none.
  void set_stage_hook(StageHook hook, void* ctx);

  /// Ends every active track (end of a replay, camera lost).
  void flush();
  /// Clears tracks and the background model (after the camera was lost).
  void reset();

  /// Finished tracks not yet popped, oldest first.
  std::size_t finished_count() const;
  const speed::SpeedTrack& finished(std::size_t i) const;
  std::span<const speed::TrackSample> finished_samples(std::size_t i) const;
  /// Drops the oldest finished track.
  void pop_finished();

  std::size_t active_tracks() const;
  TrackView track(std::size_t i) const;
  /// The time the last frame's measurements (track(i).measured_mps) stand for: the middle of the
  /// interval from the frame before (ns, the frames' clock). Stamp streamed samples with it.
  std::int64_t measurement_t_ns() const;
  /// The cleaned foreground mask of the last processed frame (ROI size, 0/255), and its stride.
  const std::uint8_t* foreground() const;
  std::size_t foreground_stride() const;
  /// ROI rows [*first, *end) the background model covers (all rows unless lane_band cut them).
  void foreground_rows(int* first, int* end) const;
  /// Along-lane extent [min, max] of the ROI on the motion plane (m); NaN for nominal models.
  double view_x_min_m() const;
  double view_x_max_m() const;

  EstimatorStats stats() const;
  const VisionConfig& config() const;
  const char* last_error() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace avc::vision
