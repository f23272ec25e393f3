// The estimator's per-pixel helpers (speed_estimator_stages.cpp runs them): the ROI's mean
// luma, exposure compensation, the motion mask inside a box, feature detection, and the
// conversion of an image displacement to metres along the motion.
#include <algorithm>
#include <cmath>

#include <opencv2/imgproc.hpp>

#include "avc/vision/speed_estimator_impl.hpp"

namespace avc::vision {

/// 3b. |this frame - last frame| > motion_threshold, dilated by motion_dilate_px, inside r.
void SpeedEstimator::Impl::motion_in(const cv::Mat& roi, const cv::Rect& r) {
  const VisionConfig& c = cfg;
  // r grown by the dilation's radius: inside r the result equals the whole-ROI mask's
  const int rad = c.motion_dilate_px / 2;
  const int x0 = std::max(0, r.x - rad), y0 = std::max(0, r.y - rad);
  const int x1 = std::min(c.roi.width, r.x + r.width + rad), y1 = std::min(c.roi.height, r.y + r.height + rad);
  for (int y = y0; y < y1; ++y) {
    const std::uint8_t* a = roi.ptr<std::uint8_t>(y);
    const std::uint8_t* b = last_roi.ptr<std::uint8_t>(y);
    std::uint8_t* o = motion_raw.ptr<std::uint8_t>(y);
    for (int xx = x0; xx < x1; ++xx) {
      const int d = static_cast<int>(a[xx]) - static_cast<int>(b[xx]);
      o[xx] = (d > c.motion_threshold || d < -c.motion_threshold) ? 255 : 0;
    }
  }
  morph.dilate(view(motion_raw).sub(x0, y0, x1 - x0, y1 - y0), view(motion).sub(x0, y0, x1 - x0, y1 - y0),
               c.motion_dilate_px);
}

float SpeedEstimator::Impl::mean_luma(const cv::Mat& roi) const {
  std::uint64_t sum = 0, n = 0;
  for (int y = 0; y < roi.rows; y += 4) {
    const std::uint8_t* r = roi.ptr<std::uint8_t>(y);
    for (int x = 0; x < roi.cols; x += 4) {
      sum += r[x];
      ++n;
    }
  }
  return n ? static_cast<float>(static_cast<double>(sum) / static_cast<double>(n)) : 0.f;
}

/// Returns the ROI to process: `raw`, or `norm` holding raw * gain (see process(), step 0).
cv::Mat SpeedEstimator::Impl::compensate_exposure(const cv::Mat& raw, const VisionConfig& c, FrameResult* r) {
  r->exposure_gain = 1.f;
  if (c.exposure_time_constant_s <= 0.0) return raw;
  // mean of last frame's background pixels, on a 4-px grid, over the rows MOG2 covers (lane_band:
  // the rows outside are never foreground, so they would count as background even when a vehicle
  // fills the band)
  std::uint64_t sum = 0, n = 0, rows = 0;
  const int d = c.foreground_decimation;
  const int y_end = std::min(band_y1 * d, raw.rows);
  for (int y = (band_y0 * d + 3) / 4 * 4; y < y_end; y += 4, ++rows) {
    const std::uint8_t* p = raw.ptr<std::uint8_t>(y);
    const std::uint8_t* q = fg.ptr<std::uint8_t>(y);
    for (int x = 0; x < raw.cols; x += 4) {
      if (q[x] == 0) {
        sum += p[x];
        ++n;
      }
    }
  }
  const std::uint64_t total = rows * static_cast<std::uint64_t>((raw.cols + 3) / 4);
  double gain = exposure_gain;  // hardly any background visible (a vehicle fills the ROI): keep the last gain
  if (n >= total / 10) {
    const double now = static_cast<double>(sum) / static_cast<double>(n);
    if (!(exposure_ref > 0.0)) exposure_ref = now;
    gain = std::clamp(exposure_ref / std::max(now, 1.0), 0.5, 2.0);
    exposure_ref += exposure_alpha * (now - exposure_ref);
  }
  exposure_gain = gain;
  if (std::fabs(gain - 1.0) < 0.01) return raw;
  for (int v = 0; v < 256; ++v)
    lut[static_cast<std::size_t>(v)] = static_cast<std::uint8_t>(std::min(255L, std::lround(v * gain)));
  for (int y = 0; y < raw.rows; ++y) {
    const std::uint8_t* p = raw.ptr<std::uint8_t>(y);
    std::uint8_t* o = norm.ptr<std::uint8_t>(y);
    for (int x = 0; x < raw.cols; ++x) o[x] = lut[p[x]];
  }
  r->exposure_gain = static_cast<float>(gain);
  return norm;
}

/// Replaces the track's features with corners detected inside the blobs it owns (blob_owner).
bool SpeedEstimator::Impl::detect(Track& t, std::size_t track_index, const cv::Mat& roi, bool only_when_moving) {
  const int w = t.x1 - t.x0, h = t.y1 - t.y0;
  if (w < 3 || h < 3) return false;
  const cv::Rect r(t.x0, t.y0, w, h);
  cv::Mat m = detect_mask(r);
  m.setTo(0);
  for (std::size_t b = 0; b < blob_owner.size(); ++b) {
    if (blob_owner[b] == static_cast<std::int32_t>(track_index)) labeler.paint(b, view(detect_mask));
  }
  // Moving vehicles: keep the parts of the blob that changed since the last frame, so that no
  // corner lands on static foreground merged into the blob (ghosts, exposure residue); a
  // vehicle that stands still (little motion in its blob) keeps the whole blob.
  if (cfg.detect_on_motion && motion_valid) {
    motion_in(roi, r);
    std::uint64_t in_blob = 0, moving = 0;
    for (int y = 0; y < h; ++y) {
      const std::uint8_t* a = m.ptr<std::uint8_t>(y);
      const std::uint8_t* b = motion.ptr<std::uint8_t>(t.y0 + y) + t.x0;
      for (int x = 0; x < w; ++x) {
        in_blob += a[x] != 0;
        moving += (a[x] & b[x]) != 0;
      }
    }
    // ghost_filter.hpp: a track known to move keeps only its moving part, however small
    const bool track_moving = t.kf.initialized() && std::fabs(t.kf.speed_mps()) >= cfg.stopped_speed_mps;
    const bool on_moving_part = detect_on_moving_part(cfg.ghost, in_blob, moving, track_moving);
    if (only_when_moving && !on_moving_part) {
      t.frames_since_detect = 0;  // checked again after redetect_interval_frames
      return false;
    }
    if (on_moving_part) {
      for (int y = 0; y < h; ++y) {
        std::uint8_t* a = m.ptr<std::uint8_t>(y);
        const std::uint8_t* b = motion.ptr<std::uint8_t>(t.y0 + y) + t.x0;
        for (int x = 0; x < w; ++x) a[x] &= b[x];
      }
    }
  } else if (only_when_moving) {
    t.frames_since_detect = 0;
    return false;
  }
  cv::Mat me = detect_mask_eroded(r);
  const int k = 2 * cfg.feature_margin_px + 1;
  if (k > 1) {
    morph.erode(cview(m), view(me), k);
  } else {
    m.copyTo(me);
  }
  corners.clear();
  cv::goodFeaturesToTrack(roi(r), corners, cfg.max_features, cfg.feature_quality, cfg.feature_min_distance_px, me,
                          cfg.feature_block_size, false, 0.04);
  ++stats.detections;
  t.pts.clear();
  t.prev.clear();
  for (const cv::Point2f& c : corners) {
    (void)t.pts.push_back(PointF{c.x + static_cast<float>(t.x0), c.y + static_cast<float>(t.y0)});
  }
  t.frames_since_detect = 0;
  return true;
}

/// Metres along the motion of an image displacement (du_px, dv_px) at ROI pixel (x, y).
bool SpeedEstimator::Impl::metres_of(float x, float y, float du_px, float dv_px, double* metres,
                                     double* along_px) const {
  double ju = 0.0, jv = 0.0;
  if (!motion_jacobian(cfg.camera, static_cast<double>(x) + cfg.roi.x, static_cast<double>(y) + cfg.roi.y, &ju, &jv)) {
    return false;
  }
  const double jj = ju * ju + jv * jv;
  if (!(jj > 1e-12)) return false;
  const double dot = ju * du_px + jv * dv_px;
  *metres = dot / jj;               // least-squares ds with J ds = d
  *along_px = dot / std::sqrt(jj);  // displacement along the motion's image direction
  return true;
}

}  // namespace avc::vision
