// SpeedEstimator: configuration, the public calls and track bookkeeping. The per-frame stages
// are in speed_estimator_stages.cpp, the shared state in speed_estimator_impl.hpp.
#include "avc/vision/speed_estimator.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <limits>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/video.hpp>

#include "avc/vision/speed_estimator_impl.hpp"

namespace avc::vision {
namespace {

using detail::Finished;
using detail::kNaN;
using detail::Track;

__attribute__((format(printf, 2, 3))) void put(std::span<char> out, const char* fmt, ...) {
  if (out.empty()) return;
  va_list ap;
  va_start(ap, fmt);
  std::vsnprintf(out.data(), out.size(), fmt, ap);
  va_end(ap);
}

}  // namespace

Status validate(const VisionConfig& c, std::span<char> why) {
  const auto bad = [&](const char* key, const char* reason) {
    put(why, "vision.%s: %s", key, reason);
    return Status::InvalidArgument;
  };
  if (c.frame_width == 0 || c.frame_height == 0) return bad("frame_width", "frame size must be > 0");
  if (c.roi.width < 32 || c.roi.height < 32) return bad("roi", "ROI must be at least 32 x 32 px");
  if (c.roi.x < 0 || c.roi.y < 0 || c.roi.x + c.roi.width > c.frame_width || c.roi.y + c.roi.height > c.frame_height) {
    put(why, "vision.roi: %dx%d at (%d, %d) is not inside the %ux%u frame", c.roi.width, c.roi.height, c.roi.x, c.roi.y,
        c.frame_width, c.frame_height);
    return Status::InvalidArgument;
  }
  if (c.roi.width > 65535 || c.roi.height > 65535) return bad("roi", "too large");
  if (c.mog2_history < 1) return bad("mog2_history", "must be >= 1");
  if (!(c.mog2_var_threshold > 0.0)) return bad("mog2_var_threshold", "must be > 0");
  if (c.mog2_mixtures < 1 || c.mog2_mixtures > 8) return bad("mog2_mixtures", "must be 1..8");
  if (c.background_update_interval < 1 || c.background_update_interval > 8 ||
      (c.mog2_opencv && c.background_update_interval != 1)) {
    return bad("background_update_interval", "must be 1..8 (1 with mog2_opencv)");
  }
  if (c.open_kernel_px < 1 || c.open_kernel_px % 2 == 0 || c.open_kernel_px > 31)
    return bad("open_kernel_px", "must be odd, 1..31");
  if (c.close_kernel_px < 1 || c.close_kernel_px % 2 == 0 || c.close_kernel_px > 31)
    return bad("close_kernel_px", "must be odd, 1..31");
  if (c.foreground_decimation != 1 && c.foreground_decimation != 2 && c.foreground_decimation != 4) {
    return bad("foreground_decimation", "must be 1, 2 or 4");
  }
  if ((c.foreground_decimation == 2 && c.lk_max_level < 1) || (c.foreground_decimation == 4 && c.lk_max_level < 2)) {
    return bad("foreground_decimation", "2 needs lk_max_level >= 1, 4 needs >= 2 (the pyramid level MOG2 runs on)");
  }
  if (c.min_blob_area_px < 1) return bad("min_blob_area_px", "must be >= 1");
  if (c.max_blobs < 1 || c.max_blobs > 256) return bad("max_blobs", "must be 1..256");
  if (c.max_tracks < 1 || c.max_tracks > 64) return bad("max_tracks", "must be 1..64");
  if (c.max_features < 4 || c.max_features > 2000) return bad("max_features", "must be 4..2000");
  if (c.min_features < 1 || c.min_features > c.max_features) return bad("min_features", "must be 1..max_features");
  if (c.redetect_interval_frames < 0) return bad("redetect_interval_frames", "must be >= 0");
  if (!(c.feature_quality > 0.0 && c.feature_quality < 1.0)) return bad("feature_quality", "must be in (0, 1)");
  if (!(c.feature_min_distance_px >= 0.0)) return bad("feature_min_distance_px", "must be >= 0");
  if (c.feature_block_size < 3 || c.feature_block_size % 2 == 0) return bad("feature_block_size", "must be odd, >= 3");
  if (c.feature_margin_px < 0 || c.feature_margin_px > 15) return bad("feature_margin_px", "must be 0..15");
  if (c.motion_threshold < 1 || c.motion_threshold > 255) return bad("motion_threshold", "must be 1..255");
  if (c.motion_dilate_px < 1 || c.motion_dilate_px % 2 == 0 || c.motion_dilate_px > 31)
    return bad("motion_dilate_px", "must be odd, 1..31");
  if (c.lk_window_px < 5 || c.lk_window_px % 2 == 0 || c.lk_window_px > 63)
    return bad("lk_window_px", "must be odd, 5..63");
  if (c.lk_max_level < 0 || c.lk_max_level > 6) return bad("lk_max_level", "must be 0..6");
  if (c.lk_max_iterations < 1) return bad("lk_max_iterations", "must be >= 1");
  if (!(c.lk_epsilon > 0.0)) return bad("lk_epsilon", "must be > 0");
  if (!(c.lk_max_error > 0.f)) return bad("lk_max_error", "must be > 0");
  if (c.min_measure_features < 1) return bad("min_measure_features", "must be >= 1");
  if (!(c.outlier_k > 0.f) || !(c.outlier_min_px >= 0.f)) return bad("outlier_k", "must be > 0");
  if (!(c.max_frame_gap_s > 0.0)) return bad("max_frame_gap_s", "must be > 0");
  if (c.max_missed_frames < 0) return bad("max_missed_frames", "must be >= 0");
  if (c.merge_margin_px < 0) return bad("merge_margin_px", "must be >= 0");
  if (c.max_coast_frames < 0) return bad("max_coast_frames", "must be >= 0");
  if (!(c.stopped_speed_mps >= 0.0)) return bad("stopped_speed_mps", "must be >= 0");
  if (!(c.exposure_time_constant_s >= 0.0)) return bad("exposure_time_constant_s", "must be >= 0 (0: off)");
  if (!(c.gate_sigma > 0.0) || !(c.gate_min_mps >= 0.0) || !(c.gate_relative >= 0.0)) {
    return bad("gate_sigma", "gate_sigma must be > 0, gate_min_mps and gate_relative >= 0");
  }
  if (c.max_gated_frames < 0) return bad("max_gated_frames", "must be >= 0");
  if (c.ghost.min_motion_px < 0 || !(c.ghost.static_feature_ratio >= 0.f && c.ghost.static_feature_ratio <= 1.f) ||
      !(c.ghost.static_feature_min_px >= 0.f)) {
    return bad("ghost", "min_motion_px and static_feature_min_px must be >= 0, static_feature_ratio in [0, 1]");
  }
  if (c.max_freeze_frames < 0) return bad("max_freeze_frames", "must be >= 0");
  if (c.lane_band_margin_px < 0 || c.lane_band_margin_px > 4096) return bad("lane_band_margin_px", "must be 0..4096");
  if (c.lane_band && c.lane.set() && !(c.lane.z_max_m > 0.0)) return bad("lane", "z_max_m must be > 0");
  if (c.min_measurements < 1) return bad("min_measurements", "must be >= 1");
  if (c.max_track_samples < 1 || c.finished_capacity < 1) return bad("max_track_samples", "capacities must be >= 1");
  if (validate(c.camera) != Status::Ok) {
    return bad("camera",
               "invalid camera model (focal lengths > 0, rotation orthonormal, motion parallel to the plane)");
  }
  if (!(c.kalman.measurement_sigma_mps > 0.0) || !(c.kalman.process_noise_q >= 0.0)) {
    return bad("kalman", "measurement_sigma_mps must be > 0 and process_noise_q >= 0");
  }
  if (!why.empty()) why[0] = '\0';
  return Status::Ok;
}

// The rows of the foreground (fh rows, at its resolution) that MOG2 covers: those that see into
// cfg.lane (lane_band.hpp) plus the margin, or all.
Status SpeedEstimator::Impl::choose_band(int fh) {
  band_y0 = 0;
  band_y1 = fh;
  if (!cfg.lane_band || !cfg.lane.set()) return Status::Ok;
  const RoiRect& r = cfg.roi;
  int a = 0, b = 0;
  if (!rows_seeing(cfg.camera, cfg.lane, r.x, r.x + r.width, r.y, r.y + r.height, &a, &b)) {
    return fail(Status::InvalidArgument,
                "vision.lane: no ROI row sees the lane's space (y %.2f..%.2f m, up to %.2f m high): check the camera "
                "pose, or set lane_band off",
                cfg.lane.y_min_m, cfg.lane.y_max_m, cfg.lane.z_max_m);
  }
  a = std::max(a - r.y - cfg.lane_band_margin_px, 0);
  b = std::min(b - r.y + cfg.lane_band_margin_px, r.height);
  const int d = cfg.foreground_decimation;
  band_y0 = a / d;
  band_y1 = std::min((b + d - 1) / d, fh);
  return Status::Ok;
}

SpeedEstimator::SpeedEstimator() : impl_(std::make_unique<Impl>()) {}
SpeedEstimator::~SpeedEstimator() = default;

Status SpeedEstimator::configure(const VisionConfig& cfg) {
  Impl& m = *impl_;
  m.configured = false;
  if (validate(cfg, m.error) != Status::Ok) return Status::InvalidArgument;
  m.cfg = cfg;
  if (cfg.opencv_threads >= 0) cv::setNumThreads(cfg.opencv_threads);

  const int w = cfg.roi.width, h = cfg.roi.height;
  m.mog2.reset();
  if (cfg.mog2_opencv) {
    m.mog2 = cv::createBackgroundSubtractorMOG2(cfg.mog2_history, cfg.mog2_var_threshold, cfg.mog2_detect_shadows);
    m.mog2->setNMixtures(cfg.mog2_mixtures);
  }
  const cv::Size win(cfg.lk_window_px, cfg.lk_window_px);
  m.lk = cv::SparsePyrLKOpticalFlow::create(
      win, cfg.lk_max_level,
      cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, cfg.lk_max_iterations, cfg.lk_epsilon),
      cfg.lk_initial_flow ? cv::OPTFLOW_USE_INITIAL_FLOW : 0, 1e-4);
  // the foreground's resolution: the ROI's, or pyrDown's size of it once or twice
  int fw = w, fh = h;
  for (int dec = cfg.foreground_decimation; dec > 1; dec /= 2) {
    fw = (fw + 1) / 2;
    fh = (fh + 1) / 2;
  }
  m.mog_out.create(cfg.mog2_opencv ? fh : 1, cfg.mog2_opencv ? fw : 1, CV_8UC1);  // OpenCV's 0/127/255 mask
  if (const Status s = m.choose_band(fh); s != Status::Ok) return s;
  if (!cfg.mog2_opencv) {
    MixtureConfig mc;
    mc.history = std::max(1, cfg.mog2_history / cfg.background_update_interval);
    mc.var_threshold = static_cast<float>(cfg.mog2_var_threshold);
    mc.detect_shadows = cfg.mog2_detect_shadows;
    mc.mixtures = cfg.mog2_mixtures;
    mc.shadow_value = 0;  // shadows are not foreground: the model writes fg_raw (0/255) itself
    if (m.mixture.configure(fw, m.band_y1 - m.band_y0, mc) != Status::Ok)
      return m.fail(Status::InvalidArgument, "background model: bad size");
  }
  m.fg_raw.create(fh, fw, CV_8UC1);
  m.fg_raw.setTo(0);  // rows outside the band are never written
  m.fg_open.create(fh, fw, CV_8UC1);
  const bool decimated = cfg.foreground_decimation > 1;  // else these two are not used
  m.fg_small.create(decimated ? fh : 1, decimated ? fw : 1, CV_8UC1);
  m.subsampled.create(decimated ? fh : 1, decimated ? fw : 1, CV_8UC1);
  m.fg.create(h, w, CV_8UC1);
  m.detect_mask.create(h, w, CV_8UC1);
  m.detect_mask_eroded.create(h, w, CV_8UC1);
  m.norm.create(h, w, CV_8UC1);
  m.last_roi.create(h, w, CV_8UC1);
  m.motion_raw.create(h, w, CV_8UC1);
  m.motion.create(h, w, CV_8UC1);
  // reference update per frame at 25 fps for the configured time constant
  m.exposure_alpha = cfg.exposure_time_constant_s > 0.0 ? 1.0 - std::exp(-0.04 / cfg.exposure_time_constant_s) : 0.0;
  m.fg.setTo(0);
  m.morph.configure(w, h);
  m.labeler.configure(w, h, cfg.max_blobs);

  // Pyramids: build once on a blank image so every level exists at its final size; later
  // builds into the same vectors reuse the buffers (detail::kPyramidDerivatives: why no derivatives).
  const cv::Mat blank(h, w, CV_8UC1, cv::Scalar(0));
  m.pyr_prev.clear();
  m.pyr_curr.clear();
  cv::buildOpticalFlowPyramid(blank, m.pyr_prev, win, cfg.lk_max_level, detail::kPyramidDerivatives,
                              cv::BORDER_REFLECT_101, cv::BORDER_CONSTANT, true);
  cv::buildOpticalFlowPyramid(blank, m.pyr_curr, win, cfg.lk_max_level, detail::kPyramidDerivatives,
                              cv::BORDER_REFLECT_101, cv::BORDER_CONSTANT, true);

  const std::size_t max_pts = cfg.max_tracks * static_cast<std::size_t>(cfg.max_features);
  m.lk_prev.clear();
  m.lk_next.clear();
  m.lk_prev.reserve(max_pts);
  m.lk_next.reserve(max_pts);
  m.lk_status.clear();
  m.lk_err.clear();
  m.lk_status.reserve(max_pts);
  m.lk_err.reserve(max_pts);
  m.corners.clear();
  m.corners.reserve(static_cast<std::size_t>(cfg.max_features));

  m.tracks = std::make_unique<Track[]>(cfg.max_tracks);
  for (std::size_t i = 0; i < cfg.max_tracks; ++i) {
    m.tracks[i].pts.reserve_exact(static_cast<std::size_t>(cfg.max_features));
    m.tracks[i].prev.reserve_exact(static_cast<std::size_t>(cfg.max_features));
    m.tracks[i].samples.reserve_exact(cfg.max_track_samples);
  }
  m.finished = std::make_unique<Finished[]>(cfg.finished_capacity);
  for (std::size_t i = 0; i < cfg.finished_capacity; ++i) m.finished[i].samples.reserve_exact(cfg.max_track_samples);
  m.fin_head = m.fin_count = 0;

  const auto max_feat = static_cast<std::size_t>(cfg.max_features);
  m.speeds.reserve_exact(max_feat);
  m.dist.reserve_exact(max_feat);
  m.along.reserve_exact(max_feat);
  m.keep.reserve_exact(max_feat);
  m.disp_du.reserve_exact(max_feat);
  m.disp_dv.reserve_exact(max_feat);
  m.blob_owner.reserve_exact(cfg.max_blobs);
  m.votes.reserve_exact(cfg.max_tracks * cfg.max_blobs);
  (void)m.votes.resize(cfg.max_tracks * cfg.max_blobs);

  // The ROI's along-lane extent on the motion plane, at its centre row.
  m.view_x_min = m.view_x_max = std::numeric_limits<double>::quiet_NaN();
  std::array<double, 3> pa{}, pb{};
  const double vc = cfg.roi.y + 0.5 * cfg.roi.height;
  if (pixel_on_plane(cfg.camera, cfg.roi.x, vc, &pa) &&
      pixel_on_plane(cfg.camera, cfg.roi.x + cfg.roi.width, vc, &pb)) {
    const auto& d = cfg.camera.motion_dir;
    const double dn = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
    const double xa = (pa[0] * d[0] + pa[1] * d[1] + pa[2] * d[2]) / dn;
    const double xb = (pb[0] * d[0] + pb[1] * d[1] + pb[2] * d[2]) / dn;
    m.view_x_min = std::min(xa, xb);
    m.view_x_max = std::max(xa, xb);
  }

  m.next_id = 1;
  m.stats = {};
  m.configured = true;
  reset();
  m.error[0] = '\0';
  return Status::Ok;
}

void SpeedEstimator::reset() {
  Impl& m = *impl_;
  if (!m.configured) return;
  for (std::size_t i = 0; i < m.cfg.max_tracks; ++i) m.tracks[i].active = false;
  if (m.mog2) m.mog2->clear();  // OpenCV's is a no-op: the background model is kept, as ours
  m.prev_valid = false;
  m.have_prev_t = false;
  m.frames_seen = 0;
  m.freeze_run = 0;
  m.exposure_ref = 0.0;
  m.exposure_gain = 1.0;
  m.last_roi_valid = m.motion_valid = false;
  m.fg.setTo(0);
}

void SpeedEstimator::flush() {
  Impl& m = *impl_;
  if (!m.configured) return;
  for (std::size_t i = 0; i < m.cfg.max_tracks; ++i) {
    if (m.tracks[i].active) m.finish(m.tracks[i]);
  }
}

Status SpeedEstimator::process(const GrayFrame& f, FrameResult* result) {
  Impl& m = *impl_;
  m.enter(Stage::Frame);
  FrameResult r;
  const Status s = m.process_frame(f, r);
  if (s == Status::Ok && result) *result = r;
  m.enter(Stage::Outside);
  return s;
}

void SpeedEstimator::set_stage_hook(StageHook hook, void* ctx) {
  impl_->stage_hook = hook;
  impl_->stage_ctx = ctx;
}

// ---------------------------------------------------------------------------------------------
// Track bookkeeping

void SpeedEstimator::Impl::start_track(std::size_t slot, const Blob& b, std::int64_t t_ns) {
  Track& t = tracks[slot];
  t.active = true;
  t.id = next_id++;
  t.t_start_ns = t.t_last_ns = t_ns;
  t.frames = 1;
  t.measurements = 0;
  t.missed = t.coast = 0;
  t.x0 = b.x0;
  t.y0 = b.y0;
  t.x1 = b.x1;
  t.y1 = b.y1;
  t.max_area = static_cast<float>(b.area);
  t.frames_since_detect = 0;
  t.disp_u = t.disp_v = 0.f;
  t.disp_dt = 0.0;
  t.has_disp = false;
  t.dark = false;
  t.last_measured = kNaN;
  t.peak_mps = 0.0;
  t.gated = 0;
  t.predicted = false;
  t.pts.clear();
  t.prev.clear();
  t.samples.clear();
  t.kf = speed::ConstantVelocityKalman(cfg.kalman);
  t.mean.reset();
  t.px_mean.reset();
  ++stats.tracks_started;
}

void SpeedEstimator::Impl::finish(Track& t) {
  t.active = false;
  ++stats.tracks_finished;
  if (fin_count == cfg.finished_capacity) {  // overwrite the oldest
    fin_head = (fin_head + 1) % cfg.finished_capacity;
    --fin_count;
    ++stats.finished_dropped;
  }
  Finished& f = finished[(fin_head + fin_count) % cfg.finished_capacity];
  ++fin_count;
  speed::SpeedTrack& s = f.track;
  s = {};
  s.id = t.id;
  s.t_start_ns = t.t_start_ns;
  s.t_end_ns = t.t_last_ns;
  s.frames = t.frames;
  s.measurements = t.measurements;
  s.mean_speed_mps = static_cast<float>(t.mean.mean());
  s.kalman_speed_mps = t.kf.initialized() ? static_cast<float>(t.kf.speed_mps()) : kNaN;
  s.kalman_sigma_mps = t.kf.initialized() ? static_cast<float>(t.kf.speed_sigma_mps()) : kNaN;
  s.measured_sigma_mps = static_cast<float>(t.mean.stddev());
  s.mean_image_speed_pxps = static_cast<float>(t.px_mean.mean());
  s.plane_distance_m = static_cast<float>(plane_distance_m(cfg.camera));
  const auto& n = cfg.camera.plane_normal;
  s.plane_y_m = (cfg.camera.nominal_m_per_px <= 0.0 && std::fabs(n[1]) > 0.999)
                    ? static_cast<float>(cfg.camera.plane_offset_m / n[1])
                    : kNaN;
  s.view_x_min_m = static_cast<float>(view_x_min);
  s.view_x_max_m = static_cast<float>(view_x_max);
  s.max_blob_area_px = t.max_area;
  s.valid = t.measurements >= static_cast<std::uint32_t>(cfg.min_measurements) && t.measurements > 0;
  s.issue =
      s.valid ? speed::TrackIssue::None : (t.dark ? speed::TrackIssue::Dark : speed::TrackIssue::TooFewMeasurements);
  if (s.valid) ++stats.tracks_valid;
  std::swap(f.samples, t.samples);  // no allocation: both were sized at configure()
  t.samples.clear();
}

void SpeedEstimator::Impl::push_sample(Track& t, std::int64_t t_ns, float measured) {
  speed::TrackSample smp;
  smp.t_ns = t_ns;
  smp.measured_mps = measured;
  smp.kalman_mps = t.kf.initialized() ? static_cast<float>(t.kf.speed_mps()) : kNaN;
  smp.mean_mps = t.mean.count() ? static_cast<float>(t.mean.mean()) : kNaN;
  smp.features = static_cast<std::uint16_t>(std::min<std::size_t>(t.pts.size(), 65535));
  if (!t.samples.push_back(smp)) ++stats.samples_dropped;
}

std::size_t SpeedEstimator::finished_count() const { return impl_->fin_count; }

const speed::SpeedTrack& SpeedEstimator::finished(std::size_t i) const {
  AVC_ASSERT(i < impl_->fin_count);
  return impl_->finished[(impl_->fin_head + i) % impl_->cfg.finished_capacity].track;
}

std::span<const speed::TrackSample> SpeedEstimator::finished_samples(std::size_t i) const {
  AVC_ASSERT(i < impl_->fin_count);
  return impl_->finished[(impl_->fin_head + i) % impl_->cfg.finished_capacity].samples.span();
}

void SpeedEstimator::pop_finished() {
  Impl& m = *impl_;
  if (m.fin_count == 0) return;
  m.finished[m.fin_head].samples.clear();
  m.fin_head = (m.fin_head + 1) % m.cfg.finished_capacity;
  --m.fin_count;
}

std::size_t SpeedEstimator::active_tracks() const {
  std::size_t n = 0;
  if (!impl_->configured) return 0;
  for (std::size_t i = 0; i < impl_->cfg.max_tracks; ++i) n += impl_->tracks[i].active;
  return n;
}

TrackView SpeedEstimator::track(std::size_t k) const {
  TrackView v;
  std::size_t n = 0;
  for (std::size_t i = 0; i < impl_->cfg.max_tracks; ++i) {
    const Track& t = impl_->tracks[i];
    if (!t.active) continue;
    if (n++ != k) continue;
    v.id = t.id;
    v.x0 = t.x0;
    v.y0 = t.y0;
    v.x1 = t.x1;
    v.y1 = t.y1;
    v.features = t.pts.span();
    v.previous = t.prev.span();
    v.measured_mps = t.last_measured;
    v.kalman_mps = t.kf.initialized() ? static_cast<float>(t.kf.speed_mps()) : kNaN;
    v.mean_mps = t.mean.count() ? static_cast<float>(t.mean.mean()) : kNaN;
    v.measurements = t.measurements;
    break;
  }
  return v;
}

const std::uint8_t* SpeedEstimator::foreground() const { return impl_->fg.data; }
std::size_t SpeedEstimator::foreground_stride() const { return impl_->fg.step[0]; }
void SpeedEstimator::foreground_rows(int* first, int* end) const {
  const int d = impl_->cfg.foreground_decimation;
  *first = impl_->band_y0 * d;
  *end = std::min(impl_->band_y1 * d, impl_->cfg.roi.height);
}
double SpeedEstimator::view_x_min_m() const { return impl_->view_x_min; }
double SpeedEstimator::view_x_max_m() const { return impl_->view_x_max; }
std::int64_t SpeedEstimator::measurement_t_ns() const { return impl_->measured_t_ns; }
EstimatorStats SpeedEstimator::stats() const { return impl_->stats; }
const VisionConfig& SpeedEstimator::config() const { return impl_->cfg; }
const char* SpeedEstimator::last_error() const { return impl_->error.data(); }

}  // namespace avc::vision
