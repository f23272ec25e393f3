// Private to the speed estimator (speed_estimator.cpp: configuration and the public calls;
// speed_estimator_stages.cpp: the per-frame stages). Not installed, not included elsewhere.
#pragma once
#include <array>
#include <cstdarg>
#include <cstdio>
#include <limits>
#include <memory>
#include <span>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/video.hpp>

#include "avc/common/fixed_vector.hpp"
#include "avc/speed/accumulated_mean.hpp"
#include "avc/vision/binary_mask.hpp"
#include "avc/vision/gaussian_mixture.hpp"
#include "avc/vision/speed_estimator.hpp"

namespace avc::vision {
namespace detail {

inline constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();
inline constexpr double kNsPerS = 1e9;
/// The LK pyramids keep image levels only: cv::SparsePyrLKOpticalFlow::calc() then computes the
/// previous pyramid's Scharr derivatives itself, level by level into one scratch buffer (the same
/// calcSharrDeriv + constant border as buildOpticalFlowPyramid's, so the same flow, and once per
/// frame either way: calc() runs once per frame). Stored, the derivatives (2 x 16 bit per pixel,
/// every level, both pyramids) took 2.6 MiB at 640 x 320 (docs/avcd.md, "Memory budget").
inline constexpr bool kPyramidDerivatives = false;

struct Track {
  bool active = false;
  std::uint32_t id = 0;
  std::int64_t t_start_ns = 0, t_last_ns = 0;
  std::uint32_t frames = 0, measurements = 0;
  int missed = 0, coast = 0;
  int x0 = 0, y0 = 0, x1 = 0, y1 = 0;
  float max_area = 0.f;
  int frames_since_detect = 0;
  float disp_u = 0.f, disp_v = 0.f;  ///< last median displacement (px per frame)
  double disp_dt = 0.0;              ///< frame interval of that displacement (s)
  bool has_disp = false;
  bool dark = false;
  float last_measured = kNaN;
  double peak_mps = 0.0;                    ///< largest |Kalman speed| so far
  int gated = 0;                            ///< consecutive measurements refused by the gate
  bool predicted = false;                   ///< the filter's time update was done this frame
  int px0 = 0, py0 = 0, px1 = 0, py1 = 0;   ///< box predicted for this frame
  std::size_t lk_offset = 0, lk_count = 0;  ///< this frame's slice of the LK arrays
  FixedVector<PointF> pts, prev;
  FixedVector<speed::TrackSample> samples;
  speed::ConstantVelocityKalman kf;
  speed::AccumulatedMean mean, px_mean;
};

struct Finished {
  speed::SpeedTrack track;
  FixedVector<speed::TrackSample> samples;
};

/// What the stages of one frame share (set by process() before the stage that first needs it).
struct FrameContext {
  std::int64_t t_ns = 0;
  double dt = 0.0;              ///< since the previous frame (s); 0 on the first
  bool gap = false;             ///< first frame or too long since the last: no measurement
  bool can_track = false;       ///< the previous pyramid is valid and there is no gap
  cv::Mat raw;                  ///< the ROI of the caller's frame (a header, no copy)
  cv::Mat roi;                  ///< the ROI to process (raw, or exposure-compensated)
  std::span<const Blob> blobs;  ///< this frame's kept blobs
};

}  // namespace detail

struct SpeedEstimator::Impl {
  using Track = detail::Track;
  using Finished = detail::Finished;
  using FrameContext = detail::FrameContext;

  VisionConfig cfg{};
  bool configured = false;
  std::array<char, 256> error{};

  // OpenCV state
  cv::Ptr<cv::BackgroundSubtractorMOG2> mog2;  ///< only with cfg.mog2_opencv
  GaussianMixtureBackground mixture;           ///< otherwise
  cv::Ptr<cv::SparsePyrLKOpticalFlow> lk;
  cv::Mat mog_out;                    ///< OpenCV's MOG2 mask: 0, 127 (shadow), 255 (only with mog2_opencv)
  cv::Mat fg_raw, fg_open, fg_small;  ///< foreground (0/255) at its resolution: raw, opened, closed
  cv::Mat fg;                         ///< the cleaned foreground at the ROI's resolution
  int band_y0 = 0, band_y1 = 0;       ///< rows of fg_raw that MOG2 covers (lane_band); the rest stay 0
  cv::Mat subsampled;                 ///< the ROI's every d-th pixel (foreground_subsample)
  cv::Mat detect_mask, detect_mask_eroded;
  cv::Mat norm;                          ///< exposure-compensated ROI
  cv::Mat last_roi, motion_raw, motion;  ///< last frame's ROI; |change| mask, dilated
  bool last_roi_valid = false, motion_valid = false;
  std::array<std::uint8_t, 256> lut{};
  double exposure_ref = 0.0;    ///< reference background brightness (grey levels)
  double exposure_alpha = 0.0;  ///< per-frame update weight of the reference
  double exposure_gain = 1.0;   ///< gain applied to the last frame
  std::vector<cv::Mat> pyr_prev, pyr_curr;  ///< image levels only (kPyramidDerivatives)
  std::vector<cv::Point2f> lk_prev, lk_next, corners;
  std::vector<unsigned char> lk_status;
  std::vector<float> lk_err;
  bool prev_valid = false;
  bool pyr_curr_built = false;  ///< pyr_curr holds this frame's pyramid (made only when needed)

  BinaryMorphology morph;
  BlobLabeler labeler;

  // Tracks
  std::unique_ptr<Track[]> tracks;
  std::uint32_t next_id = 1;
  std::unique_ptr<Finished[]> finished;
  std::size_t fin_head = 0, fin_count = 0;

  // Scratch per frame
  FixedVector<float> speeds, dist, along, disp_du, disp_dv;
  FixedVector<std::uint8_t> keep;
  FixedVector<std::int32_t> blob_owner;  ///< per blob: owning track or -1
  FixedVector<std::int32_t> votes;       ///< [track * max_blobs + blob]

  std::int64_t prev_t_ns = 0;
  /// The time this frame's measurements stand for: the middle of the interval from the previous
  /// frame (a displacement over it is the mean speed over it; stamped at the frame's own time it
  /// lagged half a frame: 2-6 % slow for a car pulling away from a stop, issue 15).
  std::int64_t measured_t_ns = 0;
  bool have_prev_t = false;
  std::uint64_t frames_seen = 0;
  int freeze_run = 0;  ///< consecutive frames with a stopped vehicle
  double view_x_min = std::numeric_limits<double>::quiet_NaN();
  double view_x_max = std::numeric_limits<double>::quiet_NaN();
  EstimatorStats stats{};

  // Cost measurement (set_stage_hook): called on entering each stage.
  StageHook stage_hook = nullptr;
  void* stage_ctx = nullptr;
  void enter(Stage s) {
    if (stage_hook) stage_hook(stage_ctx, s);
  }

  __attribute__((format(printf, 3, 4))) Status fail(Status s, const char* fmt, ...) {
    va_list ap;
    va_start(ap, fmt);
    std::vsnprintf(error.data(), error.size(), fmt, ap);
    va_end(ap);
    return s;
  }

  MaskView view(cv::Mat& m) { return {m.data, m.cols, m.rows, m.step[0]}; }
  ConstMaskView cview(const cv::Mat& m) const { return {m.data, m.cols, m.rows, m.step[0]}; }

  Status choose_band(int fh);  ///< configure(): band_y0, band_y1 from cfg.lane

  // One frame, in order (speed_estimator_stages.cpp). process_frame() is the sequence.
  Status process_frame(const GrayFrame& f, FrameResult& r);
  Status check_frame(const GrayFrame& f);
  FrameContext start_frame(const GrayFrame& f);
  void coast_dark(const FrameContext& x, FrameResult& r);        ///< a dark frame: tracks coast
  void subtract_background(const cv::Mat& img, FrameResult& r);  ///< 1. MOG2 -> fg_raw
  void build_pyramid(const cv::Mat& roi);                        ///< 2. pyr_curr
  void ensure_pyramid(const cv::Mat& roi, Stage resume);         ///< 2. pyr_curr unless made; back to `resume`
  const cv::Mat& foreground_input(const cv::Mat& roi);           ///< 1. the ROI or a pyramid level
  void end_warmup_frame();
  std::span<const Blob> extract_blobs(FrameResult& r);         ///< 3. fg_raw -> fg -> blobs
  void upsample_mask();                                        ///< 3. fg_small -> fg (d x d blocks)
  void update_motion_mask(const FrameContext& x);              ///< 3b. motion_valid
  void motion_in(const cv::Mat& roi, const cv::Rect& r);       ///< 3b. motion inside r (detect())
  void track_features(const FrameContext& x, FrameResult& r);  ///< 4. LK
  void measure_tracks(const FrameContext& x, FrameResult& r);  ///< 5. per track
  /// 5. The track's LK results: outliers removed, inliers kept (and their speeds, blob votes).
  /// @return the number of inliers; (med_u, med_v) their median displacement.
  std::size_t select_inliers(Track& t, std::size_t track_index, double dt, float* med_u, float* med_v);
  /// 5. The frame's speed of a track with enough inliers: innovation gate, Kalman, mean.
  void apply_measurement(Track& t, std::size_t n_in, double dt, FrameResult& r);
  void associate(const FrameContext& x);                         ///< 6. blob_owner
  void claim_by_overlap(const FrameContext& x);                  ///< 6. tracks without features
  void merge_fragments(const FrameContext& x);                   ///< 6. unowned blobs near a track
  void update_tracks(const FrameContext& x, FrameResult& r);     ///< 7. boxes, ends, re-detection
  void start_new_tracks(const FrameContext& x, FrameResult& r);  ///< 8. unowned blobs
  void end_frame(const FrameContext& x, FrameResult& r);

  // Helpers
  float mean_luma(const cv::Mat& roi) const;
  /// Metres along the motion of an image displacement (du_px, dv_px) at ROI pixel (x, y).
  bool metres_of(float x, float y, float du_px, float dv_px, double* metres, double* along_px) const;
  /// Returns the ROI to process: `raw`, or `norm` holding raw * gain (see process(), step 0).
  cv::Mat compensate_exposure(const cv::Mat& raw, const VisionConfig& c, FrameResult* r);
  void start_track(std::size_t slot, const Blob& b, std::int64_t t_ns);
  /// Replaces the track's features with corners detected inside the blobs it owns (blob_owner).
  /// only_when_moving (a standing track, pull_away in update_tracks): only if a fifth of its blob
  /// changed since the last frame (then on that part); else nothing. Returns whether it detected.
  bool detect(Track& t, std::size_t track_index, const cv::Mat& roi, bool only_when_moving = false);
  void finish(Track& t);
  void push_sample(Track& t, std::int64_t t_ns, float measured);
};

}  // namespace avc::vision
