// The per-frame stages of SpeedEstimator::process (speed_estimator.hpp; docs/camera.md), in the
// order process_frame() runs them. Each is one Impl member so that its cost can be measured on
// its own (Stage, set_stage_hook; tools/bench_camera_arm.sh).
#include <algorithm>
#include <cmath>
#include <cstring>

#include <opencv2/imgproc.hpp>

#include "avc/vision/speed_estimator_impl.hpp"

namespace avc::vision {
namespace {

using detail::kNaN;
using detail::kNsPerS;

/// Median of v[0..n) (reorders v). n > 0.
float median_inplace(float* v, std::size_t n) {
  float* mid = v + n / 2;
  std::nth_element(v, mid, v + n);
  float m = *mid;
  if (n % 2 == 0) {
    const float lo = *std::max_element(v, mid);
    m = 0.5f * (m + lo);
  }
  return m;
}

}  // namespace

Status SpeedEstimator::Impl::process_frame(const GrayFrame& f, FrameResult& r) {
  if (const Status s = check_frame(f); s != Status::Ok) return s;
  FrameContext x = start_frame(f);
  r.mean_luma = mean_luma(x.raw);
  if (r.mean_luma < cfg.dark_luma) {
    coast_dark(x, r);
    return Status::Ok;
  }
  enter(Stage::Exposure);
  x.roi = compensate_exposure(x.raw, cfg, &r);
  pyr_curr_built = false;
  if (cfg.foreground_decimation > 1 && !cfg.foreground_subsample) {  // MOG2 runs on a level of it
    enter(Stage::Pyramid);
    build_pyramid(x.roi);
  }
  enter(Stage::Background);
  subtract_background(foreground_input(x.roi), r);
  if (frames_seen <= static_cast<std::uint64_t>(cfg.warmup_frames)) {
    r.state = FrameState::Warmup;
    end_warmup_frame();
    return Status::Ok;
  }
  enter(Stage::Blobs);
  x.blobs = extract_blobs(r);
  enter(Stage::Motion);
  update_motion_mask(x);
  enter(Stage::Track);
  track_features(x, r);
  enter(Stage::Measure);
  measure_tracks(x, r);
  enter(Stage::Associate);
  associate(x);
  enter(Stage::Update);
  update_tracks(x, r);
  start_new_tracks(x, r);
  end_frame(x, r);
  return Status::Ok;
}

Status SpeedEstimator::Impl::check_frame(const GrayFrame& f) {
  if (!configured) return fail(Status::InvalidArgument, "vision: process() before configure()");
  const VisionConfig& c = cfg;
  if (!f.data) return fail(Status::InvalidArgument, "vision: frame %u has no pixels", f.index);
  if (f.width != c.frame_width || f.height != c.frame_height || f.stride < f.width) {
    return fail(Status::Mismatch, "vision: frame %u is %ux%u (stride %zu), configured for %ux%u", f.index, f.width,
                f.height, f.stride, c.frame_width, c.frame_height);
  }
  if (have_prev_t && f.t_ns < prev_t_ns) {
    return fail(Status::InvalidArgument, "vision: frame %u at t = %lld ns is older than the previous one (%lld ns)",
                f.index, static_cast<long long>(f.t_ns), static_cast<long long>(prev_t_ns));
  }
  return Status::Ok;
}

SpeedEstimator::Impl::FrameContext SpeedEstimator::Impl::start_frame(const GrayFrame& f) {
  const VisionConfig& c = cfg;
  FrameContext x;
  ++stats.frames;
  x.t_ns = f.t_ns;
  x.dt = have_prev_t ? static_cast<double>(f.t_ns - prev_t_ns) / kNsPerS : 0.0;
  x.gap = !have_prev_t || !(x.dt > 0.0) || x.dt > c.max_frame_gap_s;
  x.can_track = prev_valid && !x.gap;
  measured_t_ns = have_prev_t ? f.t_ns - (f.t_ns - prev_t_ns) / 2 : f.t_ns;
  prev_t_ns = f.t_ns;
  have_prev_t = true;
  // The ROI is a header on the caller's pixels: no copy.
  x.raw = cv::Mat(c.roi.height, c.roi.width, CV_8UC1,
                  const_cast<std::uint8_t*>(f.data) + static_cast<std::size_t>(c.roi.y) * f.stride + c.roi.x, f.stride);
  return x;
}

void SpeedEstimator::Impl::coast_dark(const FrameContext& x, FrameResult& r) {
  // Dark: nothing is measured; tracks coast and end after max_missed_frames.
  ++stats.dark_frames;
  r.state = FrameState::Dark;
  prev_valid = false;
  for (std::size_t i = 0; i < cfg.max_tracks; ++i) {
    Track& t = tracks[i];
    if (!t.active) continue;
    t.dark = true;
    if (t.kf.initialized()) t.kf.predict(x.dt);
    if (++t.missed > cfg.max_missed_frames) {
      finish(t);
      ++r.finished;
    }
  }
  for (std::size_t i = 0; i < cfg.max_tracks; ++i) r.tracks = static_cast<std::uint16_t>(r.tracks + tracks[i].active);
}

// 0. Exposure compensation (compensate_exposure, below): a camera's auto-exposure reacts within
//    frames when a large dark or bright vehicle enters, which MOG2 would take for foreground
//    everywhere. The ROI is scaled so that the pixels that were background in the last frame
//    keep the brightness they had on average over the last exposure_time_constant_s (slow light
//    changes pass to MOG2).

// 1. Background subtraction; shadows (127) are not foreground. While a tracked vehicle stands
//    still the model does not learn (it would absorb the vehicle within a few seconds). `img` is
//    the ROI or, decimated, a level of its pyramid (foreground_input).
void SpeedEstimator::Impl::subtract_background(const cv::Mat& img, FrameResult& r) {
  const VisionConfig& c = cfg;
  bool stopped = false;
  for (std::size_t i = 0; i < c.max_tracks; ++i) {
    const Track& t = tracks[i];
    // a vehicle that came to a stop: it moved before (a ghost or a parked object never did)
    stopped = stopped || (t.active && t.kf.initialized() && t.measurements >= 3 && t.peak_mps > 1.0 &&
                          std::fabs(t.kf.speed_mps()) < c.stopped_speed_mps);
  }
  freeze_run = stopped ? freeze_run + 1 : 0;
  r.background_frozen = stopped && freeze_run <= c.max_freeze_frames;
  if (r.background_frozen) ++stats.frozen_frames;
  const double rate = r.background_frozen ? 0.0 : c.mog2_learning_rate;
  const auto interval = static_cast<std::uint64_t>(c.background_update_interval);
  ++frames_seen;
  const cv::Mat in = img.rowRange(band_y0, band_y1);  // lane_band: the rows that see the lane
  cv::Mat fg_band = fg_raw.rowRange(band_y0, band_y1);
  if (!mog2) {  // ours marks shadows 0 (configure): its mask is the foreground
    if (interval <= 1 || (frames_seen - 1) % interval == 0) {
      mixture.apply(cview(in), view(fg_band), rate);
    } else {
      mixture.classify(cview(in), view(fg_band));
    }
    return;
  }
  cv::Mat mog_band = mog_out.rowRange(band_y0, band_y1);  // a header of the right size: no allocation
  mog2->apply(in, mog_band, rate);
  for (int y = band_y0; y < band_y1; ++y) {
    const std::uint8_t* s = mog_out.ptr<std::uint8_t>(y);
    std::uint8_t* d = fg_raw.ptr<std::uint8_t>(y);
    for (int x = 0; x < mog_out.cols; ++x) d[x] = s[x] == 255 ? 255 : 0;
  }
}

// 2. Pyramid of this frame, made only when a frame needs it (docs/camera.md "Cost on the board"):
//    as LK's next image when a track has features to follow in this frame (track_features), or
//    as the next frame's previous image when a track ends this frame with features (end_frame).
//    A frame without either (no vehicle in view: about half the frames) makes none; the results
//    are the same as building it every frame. With MOG2 on a smoothed level (foreground_decimation
//    > 1 without foreground_subsample) it is made before MOG2, every frame.
void SpeedEstimator::Impl::build_pyramid(const cv::Mat& roi) {
  const VisionConfig& c = cfg;
  cv::buildOpticalFlowPyramid(roi, pyr_curr, cv::Size(c.lk_window_px, c.lk_window_px), c.lk_max_level,
                              detail::kPyramidDerivatives, cv::BORDER_REFLECT_101, cv::BORDER_CONSTANT, true);
  pyr_curr_built = true;
}

void SpeedEstimator::Impl::ensure_pyramid(const cv::Mat& roi, Stage resume) {
  if (pyr_curr_built) return;
  enter(Stage::Pyramid);
  build_pyramid(roi);
  enter(resume);
}

const cv::Mat& SpeedEstimator::Impl::foreground_input(const cv::Mat& roi) {
  const int d = cfg.foreground_decimation;
  if (d > 1 && cfg.foreground_subsample) {
    for (int y = 0; y < subsampled.rows; ++y) {
      const std::uint8_t* s = roi.ptr<std::uint8_t>(y * d);
      std::uint8_t* o = subsampled.ptr<std::uint8_t>(y);
      for (int x = 0; x < subsampled.cols; ++x) o[x] = s[x * d];
    }
    return subsampled;
  }
  // pyramid level 1 or 2 (levels and derivatives alternate if it is built with derivatives)
  constexpr int step = detail::kPyramidDerivatives ? 2 : 1;
  switch (d) {
    case 2: return pyr_curr[1 * step];
    case 4: return pyr_curr[2 * step];
    default: return roi;
  }
}

void SpeedEstimator::Impl::end_warmup_frame() {
  std::swap(pyr_prev, pyr_curr);
  prev_valid = true;
}

// 3. Clean mask and blobs. Decimated, the kernels shrink with the mask and the cleaned mask is
//    scaled back up to the ROI (nearest: each pixel to a d x d block).
std::span<const Blob> SpeedEstimator::Impl::extract_blobs(FrameResult& r) {
  const VisionConfig& c = cfg;
  const int d = c.foreground_decimation;
  const auto kernel = [d](int k) { return d == 1 ? k : std::max(1, (k / d) | 1); };
  morph.open(cview(fg_raw), view(fg_open), kernel(c.open_kernel_px));
  if (d == 1) {
    morph.close(cview(fg_open), view(fg), kernel(c.close_kernel_px));
  } else {
    morph.close(cview(fg_open), view(fg_small), kernel(c.close_kernel_px));
    upsample_mask();
  }
  labeler.label(cview(fg), c.min_blob_area_px);
  stats.blobs_dropped = labeler.dropped();
  const std::span<const Blob> blobs = labeler.blobs();
  r.blobs = static_cast<std::uint16_t>(blobs.size());
  return blobs;
}

void SpeedEstimator::Impl::upsample_mask() {
  const int w = fg.cols, h = fg.rows, d = cfg.foreground_decimation;
  for (int y = 0; y < h; y += d) {
    const std::uint8_t* s = fg_small.ptr<std::uint8_t>(y / d);
    std::uint8_t* o = fg.ptr<std::uint8_t>(y);
    if (d == 2) {
      for (int x = 0; x + 1 < w; x += 2) o[x] = o[x + 1] = s[x / 2];
    } else {
      for (int x = 0; x + 3 < w; x += 4) o[x] = o[x + 1] = o[x + 2] = o[x + 3] = s[x / 4];
    }
    for (int x = w - w % d; x < w; ++x) o[x] = s[x / d];
    for (int k = 1; k < d && y + k < h; ++k) std::memcpy(fg.ptr<std::uint8_t>(y + k), o, static_cast<std::size_t>(w));
  }
}

// 3b. Motion mask for feature detection: |this frame - last frame| > motion_threshold, dilated.
//     Made only where a detection needs it (motion_in, from detect(), speed_estimator_pixels.cpp);
//     here only whether it can be (a last frame and no gap).
void SpeedEstimator::Impl::update_motion_mask(const FrameContext& x) {
  motion_valid = cfg.detect_on_motion && last_roi_valid && !x.gap;
}

// 4. Lucas-Kanade on every active track's features, in one call.
void SpeedEstimator::Impl::track_features(const FrameContext& x, FrameResult& r) {
  const VisionConfig& c = cfg;
  if (x.gap && have_prev_t && stats.frames > 1) ++stats.gap_frames;
  r.state = x.gap ? FrameState::Gap : FrameState::Ok;
  lk_prev.clear();
  lk_next.clear();
  for (std::size_t i = 0; i < c.max_tracks; ++i) {
    Track& t = tracks[i];
    t.lk_offset = lk_prev.size();
    t.lk_count = 0;
    if (!t.active || !x.can_track) continue;
    // initial guess: the last displacement scaled to this frame interval
    const float k = (t.has_disp && t.disp_dt > 0.0) ? static_cast<float>(x.dt / t.disp_dt) : 0.f;
    for (const PointF& p : t.pts) {
      lk_prev.emplace_back(p.x, p.y);
      lk_next.emplace_back(p.x + k * t.disp_u, p.y + k * t.disp_v);
    }
    t.lk_count = t.pts.size();
  }
  if (!lk_prev.empty()) {
    ensure_pyramid(x.roi, Stage::Track);
    lk->calc(pyr_prev, pyr_curr, lk_prev, lk_next, lk_status, lk_err);
  }
  r.features = static_cast<std::uint16_t>(std::min<std::size_t>(lk_prev.size(), 65535));
}

// 5. Per track: inliers, measurement, blob votes.
void SpeedEstimator::Impl::measure_tracks(const FrameContext& x, FrameResult& r) {
  const VisionConfig& c = cfg;
  for (std::size_t i = 0; i < c.max_tracks * c.max_blobs; ++i) votes[i] = 0;
  for (std::size_t i = 0; i < c.max_tracks; ++i) {
    Track& t = tracks[i];
    t.last_measured = kNaN;
    if (!t.active) continue;
    if (t.lk_count == 0) {
      t.prev.clear();
      if (!x.can_track) t.pts.clear();  // positions are stale after a gap or a dark spell
      continue;
    }
    float med_u = 0.f, med_v = 0.f;
    const std::size_t n_in = select_inliers(t, i, x.dt, &med_u, &med_v);
    if (n_in > 0) {
      t.disp_u = med_u;
      t.disp_v = med_v;
      t.disp_dt = x.dt;
      t.has_disp = true;
    }
    t.predicted = false;
    if (n_in >= static_cast<std::size_t>(c.min_measure_features)) apply_measurement(t, n_in, x.dt, r);
  }
}

std::size_t SpeedEstimator::Impl::select_inliers(Track& t, std::size_t track_index, double dt, float* med_u,
                                                 float* med_v) {
  const VisionConfig& c = cfg;
  // candidates: found, small error, inside the ROI
  speeds.clear();
  along.clear();
  dist.clear();
  keep.clear();
  disp_du.clear();
  disp_dv.clear();
  std::size_t nc = 0;
  for (std::size_t j = 0; j < t.lk_count; ++j) {
    const std::size_t q = t.lk_offset + j;
    const cv::Point2f& p1 = lk_next[q];
    const bool ok = lk_status[q] != 0 && lk_err[q] <= c.lk_max_error && p1.x >= 0.f && p1.y >= 0.f &&
                    p1.x < static_cast<float>(c.roi.width) && p1.y < static_cast<float>(c.roi.height);
    (void)keep.push_back(ok ? 1 : 0);
    if (!ok) continue;
    (void)disp_du.push_back(p1.x - lk_prev[q].x);
    (void)disp_dv.push_back(p1.y - lk_prev[q].y);
    ++nc;
  }
  {  // ghost_filter.hpp: drop features that stay put while the track's prediction moves
    const float kp = (t.has_disp && t.disp_dt > 0.0) ? static_cast<float>(dt / t.disp_dt) : 0.f;
    nc = drop_static_features(c.ghost, kp * t.disp_u, kp * t.disp_v, static_cast<std::size_t>(c.min_measure_features),
                              keep, disp_du, disp_dv);
  }
  if (nc == 0) {
    t.pts.clear();
    t.prev.clear();
    return 0;
  }
  // robust centre of the displacements: component-wise median, then the median distance
  for (std::size_t j = 0; j < nc; ++j) (void)dist.push_back(disp_du[j]);
  *med_u = median_inplace(dist.data(), nc);
  dist.clear();
  for (std::size_t j = 0; j < nc; ++j) (void)dist.push_back(disp_dv[j]);
  *med_v = median_inplace(dist.data(), nc);
  dist.clear();
  for (std::size_t j = 0; j < nc; ++j) (void)dist.push_back(std::hypot(disp_du[j] - *med_u, disp_dv[j] - *med_v));
  along.clear();
  for (std::size_t j = 0; j < nc; ++j) (void)along.push_back(dist[j]);
  const float mad = median_inplace(along.data(), nc);
  const float tol = std::max(c.outlier_k * 1.4826f * mad, c.outlier_min_px);
  // apply: keep inliers (and their speeds)
  t.prev.clear();
  std::size_t cidx = 0;
  FixedVector<PointF>& out = t.pts;
  std::size_t w = 0;
  along.clear();
  for (std::size_t j = 0; j < t.lk_count; ++j) {
    if (!keep[j]) continue;
    const std::size_t q = t.lk_offset + j;
    const bool inlier = dist[cidx] <= tol;
    ++cidx;
    if (!inlier) continue;
    const cv::Point2f& p0 = lk_prev[q];
    const cv::Point2f& p1 = lk_next[q];
    double metres = 0.0, along_px = 0.0;
    if (!metres_of(0.5f * (p0.x + p1.x), 0.5f * (p0.y + p1.y), p1.x - p0.x, p1.y - p0.y, &metres, &along_px)) {
      continue;
    }
    out[w] = PointF{p1.x, p1.y};  // w <= j: compacting in place is safe
    (void)t.prev.push_back(PointF{p0.x, p0.y});
    ++w;
    (void)speeds.push_back(static_cast<float>(metres / dt));
    (void)along.push_back(static_cast<float>(along_px / dt));
    const int b = labeler.blob_at(static_cast<int>(p1.x), static_cast<int>(p1.y));
    if (b >= 0) ++votes[track_index * c.max_blobs + static_cast<std::size_t>(b)];
  }
  (void)out.resize(w);
  return w;
}

void SpeedEstimator::Impl::apply_measurement(Track& t, std::size_t n_in, double dt, FrameResult& r) {
  const VisionConfig& c = cfg;
  const float v = median_inplace(speeds.data(), n_in);
  const float pxps = median_inplace(along.data(), n_in);
  bool accept = true;
  if (t.kf.initialized()) {
    // eq. 1's time update, then an innovation gate: a vehicle cannot change its speed by
    // more than this between frames (features left on the road when it drove off, or taken
    // from another object, would otherwise be averaged in).
    t.kf.predict(dt);
    t.predicted = true;
    const double sz = c.kalman.measurement_sigma_mps;
    const double s_innov = std::sqrt(t.kf.covariance()[3] + sz * sz);
    const double gate =
        std::max({c.gate_sigma * s_innov, c.gate_min_mps, c.gate_relative * std::fabs(t.kf.speed_mps())});
    accept = std::fabs(v - t.kf.speed_mps()) <= gate;
  }
  if (accept) {
    t.gated = 0;
    t.last_measured = v;
    t.kf.update(v);  // measurement update (initializes the filter on the first one)
    t.peak_mps = std::max(t.peak_mps, std::fabs(t.kf.speed_mps()));
    t.mean.add(v);
    t.px_mean.add(pxps);
    ++t.measurements;
    ++r.measured;
  } else if (++t.gated > c.max_gated_frames) {
    // the features no longer follow one vehicle: drop them (re-detected on the track's
    // blob) and restart the filter
    ++stats.gate_resets;
    t.gated = 0;
    t.pts.clear();
    t.prev.clear();
    t.has_disp = false;
    t.kf = speed::ConstantVelocityKalman(c.kalman);
    t.predicted = false;
  } else {
    ++stats.gated;
  }
}

// 6. Association. A blob belongs to the track most of whose inliers lie on it; a track without
//    features takes the unowned blob overlapping its predicted box most; an unowned blob within
//    merge_margin_px of a track's predicted box is a fragment of that vehicle.
void SpeedEstimator::Impl::associate(const FrameContext& x) {
  const VisionConfig& c = cfg;
  const std::size_t nb = x.blobs.size();
  blob_owner.clear();
  for (std::size_t b = 0; b < nb; ++b) {
    std::int32_t owner = -1;
    int best_votes = 0;
    for (std::size_t i = 0; i < c.max_tracks; ++i) {
      const int v = tracks[i].active ? votes[i * c.max_blobs + b] : 0;
      if (v > best_votes) {
        best_votes = v;
        owner = static_cast<std::int32_t>(i);
      }
    }
    (void)blob_owner.push_back(owner);
  }
  // predicted boxes: last box moved by the last displacement scaled to this interval
  for (std::size_t i = 0; i < c.max_tracks; ++i) {
    Track& t = tracks[i];
    if (!t.active) continue;
    const float k = (t.has_disp && t.disp_dt > 0.0 && x.dt > 0.0) ? static_cast<float>(x.dt / t.disp_dt) : 0.f;
    const int sx = static_cast<int>(std::lround(k * t.disp_u)), sy = static_cast<int>(std::lround(k * t.disp_v));
    t.px0 = t.x0 + sx;
    t.px1 = t.x1 + sx;
    t.py0 = t.y0 + sy;
    t.py1 = t.y1 + sy;
  }
  claim_by_overlap(x);
  merge_fragments(x);
}

void SpeedEstimator::Impl::claim_by_overlap(const FrameContext& x) {
  const std::size_t nb = x.blobs.size();
  for (std::size_t i = 0; i < cfg.max_tracks; ++i) {
    Track& t = tracks[i];
    if (!t.active || !t.pts.empty()) continue;
    bool owns = false;
    for (std::size_t b = 0; b < nb; ++b) owns = owns || blob_owner[b] == static_cast<std::int32_t>(i);
    if (owns) continue;
    int best = -1;
    double best_iou = 0.1;
    for (std::size_t b = 0; b < nb; ++b) {
      if (blob_owner[b] >= 0) continue;
      const Blob& bl = x.blobs[b];
      const int ix = std::min(t.px1, bl.x1) - std::max(t.px0, bl.x0),
                iy = std::min(t.py1, bl.y1) - std::max(t.py0, bl.y0);
      if (ix <= 0 || iy <= 0) continue;
      const double inter = static_cast<double>(ix) * iy;
      const double uni = static_cast<double>(t.px1 - t.px0) * (t.py1 - t.py0) +
                         static_cast<double>(bl.x1 - bl.x0) * (bl.y1 - bl.y0) - inter;
      const double iou = inter / uni;
      if (iou > best_iou) {
        best_iou = iou;
        best = static_cast<int>(b);
      }
    }
    if (best >= 0) blob_owner[static_cast<std::size_t>(best)] = static_cast<std::int32_t>(i);
  }
}

void SpeedEstimator::Impl::merge_fragments(const FrameContext& x) {
  const std::size_t nb = x.blobs.size();
  for (std::size_t b = 0; b < nb; ++b) {
    if (blob_owner[b] >= 0) continue;
    const Blob& bl = x.blobs[b];
    const int g = cfg.merge_margin_px;
    long best_inter = 0;
    for (std::size_t i = 0; i < cfg.max_tracks; ++i) {
      const Track& t = tracks[i];
      if (!t.active) continue;
      const int ix = std::min(t.px1 + g, bl.x1) - std::max(t.px0 - g, bl.x0);
      const int iy = std::min(t.py1 + g, bl.y1) - std::max(t.py0 - g, bl.y0);
      if (ix <= 0 || iy <= 0) continue;
      const long inter = static_cast<long>(ix) * iy;
      if (inter > best_inter) {
        best_inter = inter;
        blob_owner[b] = static_cast<std::int32_t>(i);
      }
    }
  }
}

// 7. Track updates, ends and feature (re-)detection.
void SpeedEstimator::Impl::update_tracks(const FrameContext& x, FrameResult& r) {
  const VisionConfig& c = cfg;
  const std::size_t nb = x.blobs.size();
  for (std::size_t i = 0; i < c.max_tracks; ++i) {
    Track& t = tracks[i];
    if (!t.active) continue;
    if (t.kf.initialized() && !t.predicted) t.kf.predict(x.dt);
    // the union of the owned blobs
    bool owns = false;
    int x0 = 0, y0 = 0, x1 = 0, y1 = 0;
    float area = 0.f;
    for (std::size_t b = 0; b < nb; ++b) {
      if (blob_owner[b] != static_cast<std::int32_t>(i)) continue;
      const Blob& bl = x.blobs[b];
      x0 = owns ? std::min(x0, bl.x0) : bl.x0;
      y0 = owns ? std::min(y0, bl.y0) : bl.y0;
      x1 = owns ? std::max(x1, bl.x1) : bl.x1;
      y1 = owns ? std::max(y1, bl.y1) : bl.y1;
      area += static_cast<float>(bl.area);
      owns = true;
    }
    if (owns) {
      ++t.frames;
      t.missed = 0;
      t.coast = 0;
      t.t_last_ns = x.t_ns;
      t.x0 = x0;
      t.y0 = y0;
      t.x1 = x1;
      t.y1 = y1;
      t.max_area = std::max(t.max_area, area);
    } else if (t.pts.size() >= static_cast<std::size_t>(c.min_measure_features) && t.coast < c.max_coast_frames) {
      // no blob, but the features still follow the vehicle (stopped and absorbed by the background)
      ++t.coast;
      ++t.frames;
      t.t_last_ns = x.t_ns;
    } else {
      ++t.missed;
    }
    if (!owns && t.missed > c.max_missed_frames) {
      finish(t);
      ++r.finished;
      continue;
    }
    // the profile has one sample per frame in which the vehicle was seen (not the missed ones)
    if (t.missed == 0 && t.kf.initialized()) push_sample(t, measured_t_ns, t.last_measured);
    ++t.frames_since_detect;
    // Periodic re-detection follows the vehicle's newly visible parts; not while it stands still:
    // the features it had when it stopped are on it, new ones could land on ghosts of the frozen
    // background and outvote it when it drives off.
    // A standing track whose blob moves again (a fifth of it changed) re-detects on the moving
    // part: its features may all lie on static background (seen through a bus's windows), and
    // would hold it at 0 m/s while the vehicle pulls away (issue 15, docs/camera.md "Speed tail").
    const bool standing = t.kf.initialized() && t.peak_mps > 1.0 && std::fabs(t.kf.speed_mps()) < c.stopped_speed_mps;
    const bool due = c.redetect_interval_frames > 0 && t.frames_since_detect >= c.redetect_interval_frames;
    const bool too_few = t.pts.size() < static_cast<std::size_t>(c.min_features);
    if (owns && (too_few || due)) {
      enter(Stage::Detect);
      r.detections = static_cast<std::uint16_t>(r.detections + detect(t, i, x.roi, standing && !too_few));
      enter(Stage::Update);
    }
  }
}

// 8. New tracks for blobs nobody owns.
void SpeedEstimator::Impl::start_new_tracks(const FrameContext& x, FrameResult& r) {
  const VisionConfig& c = cfg;
  for (std::size_t b = 0; b < x.blobs.size(); ++b) {
    if (blob_owner[b] >= 0) continue;
    std::size_t slot = c.max_tracks;
    for (std::size_t i = 0; i < c.max_tracks; ++i) {
      if (!tracks[i].active) {
        slot = i;
        break;
      }
    }
    if (slot == c.max_tracks) {
      ++stats.tracks_refused;
      continue;
    }
    start_track(slot, x.blobs[b], x.t_ns);
    blob_owner[b] = static_cast<std::int32_t>(slot);
    enter(Stage::Detect);
    detect(tracks[slot], slot, x.roi);
    enter(Stage::Update);
    ++r.detections;
    ++r.started;
  }
}

void SpeedEstimator::Impl::end_frame(const FrameContext& x, FrameResult& r) {
  bool follow = false;  // a track with features: the next frame's LK needs this frame's pyramid
  for (std::size_t i = 0; i < cfg.max_tracks; ++i) follow = follow || (tracks[i].active && !tracks[i].pts.empty());
  if (follow) ensure_pyramid(x.roi, Stage::Update);
  std::swap(pyr_prev, pyr_curr);
  prev_valid = true;
  if (cfg.detect_on_motion) {
    x.roi.copyTo(last_roi);  // same size and type: no allocation
    last_roi_valid = true;
  }
  for (std::size_t i = 0; i < cfg.max_tracks; ++i) r.tracks = static_cast<std::uint16_t>(r.tracks + tracks[i].active);
}

}  // namespace avc::vision
