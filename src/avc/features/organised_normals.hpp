// Normals on an organised cloud (rows = scans, columns = beams, row-major, NaN where a beam
// has no return).
//
// IntegralImageNormals reproduces PCL 1.13's IntegralImageNormalEstimation with its defaults:
// AVERAGE_3D_GRADIENT, BORDER_POLICY_IGNORE, max_depth_change_factor 0.02, normal smoothing
// size 10, no depth-dependent smoothing, viewpoint flip (integral_image_normal.hpp:62-281,
// 700-940; Holzer et al. 2012):
//  - a depth-change map (|z - z_right| or |z - z_down| > 2 * factor * (|z| + 1) marks both
//    pixels), a two-pass chamfer distance map to those pixels (1.0 / 1.4 steps, PCL's exact
//    flat-array traversal), smoothing = min(distance, smoothing size), rectangle = int(smoothing);
//  - horizontal / vertical central differences (right - left, down - up) in float, summed
//    over the rectangle with double integral images (identical recurrence, kept as a ring of
//    rows so memory is O(width)); normal = normalise(sum_dy x sum_dx) in double, cast to float;
//  - pixels within `smoothing size` of the border, with non-finite z, smoothing <= 2, an empty
//    rectangle or a zero cross product get NaN. Curvature is always NaN (as PCL).
// "Depth" is the point's z as in PCL (a camera frame) unless IntegralDepth::RangeFromViewpoint.
//
// organised_pca_normals: the PCA of pca_normals.hpp over neighbours found in a window of the grid
// (PCL's radius membership rule, restricted to the window).
#pragma once
#include <cstdint>
#include <span>

#include "avc/common/fixed_vector.hpp"
#include "avc/common/geometry.hpp"
#include "avc/common/status.hpp"
#include "avc/features/config.hpp"
#include "avc/features/radius_grid.hpp"

namespace avc::features {

/// A borrowed organised cloud: width * height points, row-major (row = scan, column = beam).
struct OrganisedView {
  const PointXYZ* points = nullptr;
  std::uint32_t width = 0;   ///< columns (beams)
  std::uint32_t height = 0;  ///< rows (scans)
  std::size_t size() const { return std::size_t{width} * height; }
  const PointXYZ& at(std::uint32_t row, std::uint32_t col) const { return points[std::size_t{row} * width + col]; }
};

class IntegralImageNormals {
 public:
  /// Start-up: buffers for images up to max_width x max_height and rectangles up to max_rect.
  void reserve(std::uint32_t max_width, std::uint32_t max_height, std::uint32_t max_rect = 64);

  /// Normals of every pixel into out (size width*height). InvalidArgument if the view is empty
  /// or out has the wrong size, Overflow if larger than reserved or the smoothing size exceeds
  /// max_rect.
  [[nodiscard]] Status compute(const OrganisedView& view, const NormalConfig& cfg, std::span<Normal> out);

 private:
  FixedVector<std::uint8_t> depth_change_;
  FixedVector<float> distance_;
  FixedVector<double> ring_dx_, ring_dy_;         // (max_rect + 2) rows x (W + 1) x 3
  FixedVector<std::uint32_t> ring_cx_, ring_cy_;  // finite counts, same layout
  std::uint32_t max_w_ = 0, max_h_ = 0, max_rect_ = 0;
  std::uint32_t ring_rows_ = 1, ring_w1_ = 1;  // this image's ring: max_rect + 2 rows of W + 1

  void build_depth_change(const OrganisedView& view, const NormalConfig& cfg);  // 0 where depth jumps
  void build_distance_map(std::uint32_t W, std::uint32_t H);                    // chamfer distance to a depth change
  /// Integral row y of the x (is_x) or y differences, from row y - 1 of the ring.
  void add_integral_row(const OrganisedView& view, std::uint32_t y, bool is_x);
  std::size_t ring_slot(std::uint32_t y) const { return std::size_t{y % ring_rows_} * ring_w1_; }
};

/// Neighbours of pixel (row, col) within `radius_m` (PCL membership rule) among the window
/// rows row±half_rows, cols col±half_cols, into caller buffers as flat pixel indices.
SearchResult organised_radius_search(const OrganisedView& view, std::uint32_t row, std::uint32_t col, float radius_m,
                                     int half_rows, int half_cols, std::span<std::uint32_t> idx, std::span<float> d2);

/// PCA normals (pcl_parity.md §2.5 with the query as shift) over window neighbours, for every
/// pixel; non-finite pixels and pixels with < 3 neighbours get NaN.
void organised_pca_normals(const OrganisedView& view, const NormalConfig& cfg, std::span<Normal> out);

}  // namespace avc::features
