// The vehicle's camera-facing (far) side as the laser sees it, for the camera speed's side
// plane (CameraSpeedSource rescales the camera's speed to this plane, docs/camera.md "Side
// plane and the laser").
//
// Per scan the front end takes the largest lane-frame y of the vehicle's foreground points.
// That is the far side only in scans where the scanner (on the near side) sees the far edge of
// the top: a box body as tall as the scanner's mount or taller hides it (the scan's largest y is
// the near wall's, about the near side), a tank's rounded top hides it (the largest y is where
// the beams graze the tank, about its centre line), and a roof just below the mount is seen at
// grazing angles where the beams land up to ~0.8 m apart. The mean over scans therefore put the
// far side of box trucks and tankers 0.7-1.9 m too near the scanner, and the speed, scaled with
// the camera's distance to that plane, 7-22 % too fast (docs/camera.md "Speed tail").
// Scans that do see the far edge (the cab in front of a tall box, the tank's cab, a roof well
// below the mount) give the largest values, so the far side comes from the top of the per-scan
// values (far_side_m), each scan's value being its largest y with a neighbouring beam's point
// close by (ScanFarEdge): mixed pixels at the far edge (ranges between the vehicle's and the
// road's, so points beyond the side) put 5-10 % of the scans' plain largest y 0.4-1.1 m beyond
// the side. Not the maximum: a car's mirror reaches 0.1-0.2 m beyond its side in ~5 % of the
// scans (the maximum made cars 1.5-2.7 % slow), so the value below the top 6 % of the scans;
// but when the maximum lies more than kLoneEdgeM beyond that, and the vehicle is tall, the far
// side was seen in only a scan or two (a short cab in front of a tall box at speed) and the
// maximum is taken, unless it is one scan among hundreds (a standing vehicle: kLoneEdgeMinShare).
// Measured on avc-sim sessions (seeds 1 and 2: trucks and buses; seed 1 laser only: cars), the
// error against the true side is -0.14 .. +0.02 m for 16 of 18 trucks and buses and 15 of 16
// cars (docs/camera.md "Speed tail"), where the mean was 0.6-1.9 m short for every box truck and
// tanker.
// A fixed histogram (no allocation): bins of (y_hi - y_lo) / kBins over the lane and its margins.
#pragma once
#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>

namespace avc::cloud {

/// One scan's largest foreground y among points that have a foreground neighbour beam within
/// support_m (in y-z): a mixed pixel at a depth edge (a range between the vehicle's and the
/// background's, so a point beyond the vehicle's far edge) is a lone beam and does not count.
class ScanFarEdge {
 public:
  static constexpr float kSupportM = 0.25f;
  void reset() {
    max_y_m_ = -std::numeric_limits<float>::infinity();
    have_last_ = false;
  }
  /// A foreground point of beam `beam` (beams in increasing order).
  void add(std::size_t beam, float y_m, float z_m) {
    if (have_last_ && beam == last_beam_ + 1 && std::hypot(y_m - last_y_m_, z_m - last_z_m_) <= kSupportM) {
      max_y_m_ = std::max(max_y_m_, std::max(y_m, last_y_m_));
    }
    have_last_ = true;
    last_beam_ = beam;
    last_y_m_ = y_m;
    last_z_m_ = z_m;
  }
  /// -inf when no point had a neighbour.
  float max_y_m() const { return max_y_m_; }

 private:
  float max_y_m_ = -std::numeric_limits<float>::infinity();
  bool have_last_ = false;
  std::size_t last_beam_ = 0;
  float last_y_m_ = 0.f, last_z_m_ = 0.f;
};

class FarSideHistogram {
 public:
  static constexpr std::size_t kBins = 192;  ///< ~2.6 cm for a 3.5 m lane with 0.75 m margins

  /// Empties the histogram for a new vehicle whose points lie in [y_lo_m, y_hi_m].
  void reset(float y_lo_m, float y_hi_m) {
    counts_.fill(0);
    n_ = 0;
    lo_m_ = y_lo_m;
    bin_m_ = y_hi_m > y_lo_m ? (y_hi_m - y_lo_m) / static_cast<float>(kBins) : 1.f;
  }

  /// One scan's largest foreground y (m); non-finite values are ignored.
  void add(float y_m) {
    if (!std::isfinite(y_m)) return;
    const float k = std::floor((y_m - lo_m_) / bin_m_);
    const std::size_t b = static_cast<std::size_t>(std::clamp(k, 0.f, static_cast<float>(kBins - 1)));
    if (counts_[b] < std::numeric_limits<std::uint16_t>::max()) ++counts_[b];
    ++n_;
  }

  std::uint32_t count() const { return n_; }

  static constexpr float kTopFraction = 0.06f;  ///< above the mirrors' share of the scans
  static constexpr float kLoneEdgeM = 0.35f;    ///< beyond a mirror's reach
  /// Only a body this tall (m) hides its far side from the scanner (issue 15): in lower
  /// vehicles a lone far edge is an outlier scan (a slow or standing car or bike is seen in
  /// 40-300 scans, one of which may hold points 1-2 m beyond its side: a bike's far side 4.79 m
  /// for 2.78, a jeep's 4.45 for 3.19, each speed 15-20 % slow).
  static constexpr float kLoneEdgeMinHeightM = 2.6f;
  /// ... and the lone edge counts only when at least this share of the scans (at least one) lies
  /// within kLoneEdgeBandM of it: a cab passing the plane is seen in its share of the scans, a
  /// stray edge in one scan whatever their number (a white bus that stood 5 s in the plane:
  /// 428 scans, one at 4.38 m, the next 3.85 m, its side 3.67 m: -9.8 %; issue 15 third round).
  static constexpr float kLoneEdgeMinShare = 0.01f;
  static constexpr float kLoneEdgeBandM = 0.15f;

  /// The far side (m) of a vehicle whose highest point is height_m, see above; NaN when empty.
  float far_side_m(float height_m = std::numeric_limits<float>::infinity()) const {
    const float top = kth_largest(1);
    const auto k = 1u + static_cast<std::uint32_t>(kTopFraction * static_cast<float>(n_));
    const float below = kth_largest(std::min(k, n_));
    if (!(top - below > kLoneEdgeM) || !(height_m >= kLoneEdgeMinHeightM)) return below;
    const float need = std::max(1.f, kLoneEdgeMinShare * static_cast<float>(n_));
    return static_cast<float>(count_from(top - kLoneEdgeBandM)) >= need ? top : below;
  }

  /// The number of values added at or above y_m (by bin).
  std::uint32_t count_from(float y_m) const {
    const float k = std::floor((y_m - lo_m_) / bin_m_);
    const auto b0 = static_cast<std::size_t>(std::clamp(k, 0.f, static_cast<float>(kBins - 1)));
    std::uint32_t n = 0;
    for (std::size_t b = b0; b < kBins; ++b) n += counts_[b];
    return n;
  }

  /// The k-th largest value added (k >= 1), at its bin's centre (m); NaN with fewer than k.
  float kth_largest(std::uint32_t k) const {
    if (k == 0 || n_ < k) return std::numeric_limits<float>::quiet_NaN();
    std::uint32_t seen = 0;
    for (std::size_t b = kBins; b-- > 0;) {
      seen += counts_[b];
      if (seen >= k) return lo_m_ + (static_cast<float>(b) + 0.5f) * bin_m_;
    }
    return lo_m_ + 0.5f * bin_m_;
  }

 private:
  std::array<std::uint16_t, kBins> counts_{};
  std::uint32_t n_ = 0;
  float lo_m_ = 0.f, bin_m_ = 1.f;
};

}  // namespace avc::cloud
