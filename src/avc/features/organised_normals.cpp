#include "avc/features/organised_normals.hpp"

#include <algorithm>
#include <cmath>

#include "avc/features/pca_normals.hpp"

namespace avc::features {

void IntegralImageNormals::reserve(std::uint32_t max_width, std::uint32_t max_height, std::uint32_t max_rect) {
  max_w_ = max_width;
  max_h_ = max_height;
  max_rect_ = max_rect;
  const std::size_t px = std::size_t{max_width} * max_height;
  depth_change_.reserve_exact(px);
  distance_.reserve_exact(px);
  const std::size_t ring = std::size_t{max_rect + 2} * (max_width + 1);
  ring_dx_.reserve_exact(ring * 3);
  ring_dy_.reserve_exact(ring * 3);
  ring_cx_.reserve_exact(ring);
  ring_cy_.reserve_exact(ring);
}

namespace {

struct Diff {
  float x, y, z;
};

// Differences (initAverage3DGradientMethod, 136-177): zero (finite) outside rows 1..H-2,
// columns 1..W-2.
Diff diff_x(const OrganisedView& view, std::uint32_t y, std::uint32_t c) {
  const std::uint32_t W = view.width, H = view.height;
  if (y < 1 || y + 2 > H || c < 1 || c + 2 > W) return Diff{0.f, 0.f, 0.f};
  const PointXYZ& r = view.points[std::size_t{y} * W + c + 1];
  const PointXYZ& l = view.points[std::size_t{y} * W + c - 1];
  return Diff{r.x - l.x, r.y - l.y, r.z - l.z};
}

Diff diff_y(const OrganisedView& view, std::uint32_t y, std::uint32_t c) {
  const std::uint32_t W = view.width, H = view.height;
  if (y < 1 || y + 2 > H || c < 1 || c + 2 > W) return Diff{0.f, 0.f, 0.f};
  const PointXYZ& d = view.points[std::size_t{y + 1} * W + c];
  const PointXYZ& u = view.points[std::size_t{y - 1} * W + c];
  return Diff{d.x - u.x, d.y - u.y, d.z - u.z};
}

}  // namespace

void IntegralImageNormals::build_depth_change(const OrganisedView& view, const NormalConfig& cfg) {
  // Depth-change map (integral_image_normal.hpp:707-735).
  const std::uint32_t W = view.width, H = view.height;
  const PointXYZ* P = view.points;
  const auto depth_of = [&](const PointXYZ& p) {
    if (cfg.integral_depth == IntegralDepth::PointZ) return p.z;
    const float dx = p.x - cfg.viewpoint_m.x, dy = p.y - cfg.viewpoint_m.y, dz = p.z - cfg.viewpoint_m.z;
    return std::sqrt((dx * dx + dy * dy) + dz * dz);
  };
  depth_change_.resize(view.size());
  std::fill(depth_change_.begin(), depth_change_.end(), std::uint8_t{255});
  std::uint8_t* dc = depth_change_.data();
  for (std::uint32_t ri = 0; ri + 1 < H; ++ri) {
    for (std::uint32_t ci = 0; ci + 1 < W; ++ci) {
      const std::size_t index = std::size_t{ri} * W + ci;
      const float depth = depth_of(P[index]);
      const float depth_r = depth_of(P[index + 1]);
      const float depth_d = depth_of(P[index + W]);
      const float change = cfg.max_depth_change_factor * (std::fabs(depth) + 1.0f) * 2.0f;
      if (std::fabs(depth - depth_r) > change || !std::isfinite(depth) || !std::isfinite(depth_r)) {
        dc[index] = 0;
        dc[index + 1] = 0;
      }
      if (std::fabs(depth - depth_d) > change || !std::isfinite(depth) || !std::isfinite(depth_d)) {
        dc[index] = 0;
        dc[index + W] = 0;
      }
    }
  }
}

void IntegralImageNormals::build_distance_map(std::uint32_t W, std::uint32_t H) {
  // Distance map, two chamfer passes over the flat array exactly as PCL (737-790); the row-end
  // reads wrap into the neighbouring row like PCL's pointer arithmetic. With H == 1, PCL's second
  // pass starts at row H-2 = -1: nothing; same here.
  const std::size_t N = std::size_t{W} * H;
  const std::uint8_t* dc = depth_change_.data();
  distance_.resize(N);
  float* dm = distance_.data();
  for (std::size_t i = 0; i < N; ++i) dm[i] = dc[i] == 0 ? 0.0f : static_cast<float>(W + H);
  for (std::size_t ri = 1; ri < H; ++ri) {
    const float* prev = dm + (ri - 1) * W;
    float* cur = dm + ri * W;
    for (std::size_t ci = 1; ci < W; ++ci) {
      const float up_left = prev[ci - 1] + 1.4f;
      const float up = prev[ci] + 1.0f;
      const float up_right = prev[ci + 1] + 1.4f;  // ci = W-1 reads cur[0], as PCL
      const float left = cur[ci - 1] + 1.0f;
      const float center = cur[ci];
      const float mn = std::min(std::min(up_left, up), std::min(left, up_right));
      if (mn < center) cur[ci] = mn;
    }
  }
  for (int ri = static_cast<int>(H) - 2; ri >= 0; --ri) {
    float* cur = dm + static_cast<std::size_t>(ri) * W;
    const float* next = cur + W;
    for (int ci = static_cast<int>(W) - 2; ci >= 0; --ci) {
      const float lower_left = *(next + ci - 1) + 1.4f;  // ci = 0 reads cur[W-1], as PCL
      const float lower = next[ci] + 1.0f;
      const float lower_right = next[ci + 1] + 1.4f;
      const float right = cur[ci + 1] + 1.0f;
      const float center = cur[ci];
      const float mn = std::min(std::min(lower_left, lower), std::min(right, lower_right));
      if (mn < center) cur[ci] = mn;
    }
  }
}

void IntegralImageNormals::add_integral_row(const OrganisedView& view, std::uint32_t y, bool is_x) {
  // Integral images (integral_image2D.hpp computeIntegralImages), one ring of rows.
  double* img = is_x ? ring_dx_.data() : ring_dy_.data();
  std::uint32_t* cnt = is_x ? ring_cx_.data() : ring_cy_.data();
  const std::size_t cur = ring_slot(y), prev = ring_slot(y - 1);
  for (int k = 0; k < 3; ++k) img[cur * 3 + static_cast<std::size_t>(k)] = 0.0;
  cnt[cur] = 0;
  for (std::uint32_t c = 0; c < view.width; ++c) {
    for (int k = 0; k < 3; ++k) {
      const std::size_t o = static_cast<std::size_t>(k);
      img[(cur + c + 1) * 3 + o] = img[(prev + c + 1) * 3 + o] + img[(cur + c) * 3 + o] - img[(prev + c) * 3 + o];
    }
    cnt[cur + c + 1] = cnt[prev + c + 1] + cnt[cur + c] - cnt[prev + c];
    const Diff d = is_x ? diff_x(view, y - 1, c) : diff_y(view, y - 1, c);
    if (std::isfinite(d.x + (d.y + d.z))) {
      img[(cur + c + 1) * 3 + 0] += static_cast<double>(d.x);
      img[(cur + c + 1) * 3 + 1] += static_cast<double>(d.y);
      img[(cur + c + 1) * 3 + 2] += static_cast<double>(d.z);
      ++cnt[cur + c + 1];
    }
  }
}

Status IntegralImageNormals::compute(const OrganisedView& view, const NormalConfig& cfg, std::span<Normal> out) {
  const std::uint32_t W = view.width, H = view.height;
  if (view.points == nullptr || W == 0 || H == 0 || out.size() != view.size()) return Status::InvalidArgument;
  if (W > max_w_ || H > max_h_) return Status::Overflow;
  if (!(cfg.normal_smoothing_size >= 0.f) || cfg.normal_smoothing_size > static_cast<float>(max_rect_))
    return Status::Overflow;
  const Normal bad = undefined_normal();
  for (Normal& n : out) n = bad;
  build_depth_change(view, cfg);  // 1.
  build_distance_map(W, H);       // 2.
  const auto border = static_cast<std::uint32_t>(static_cast<int>(cfg.normal_smoothing_size));
  if (H <= 2 * border || W <= 2 * border) return Status::Ok;  // every pixel is border: all NaN

  // 3. The integral images of the x and y differences, a ring of max_rect + 2 rows; row 0 = zeros.
  ring_rows_ = max_rect_ + 2;
  ring_w1_ = W + 1;
  const std::uint32_t R = ring_rows_, W1 = ring_w1_;
  ring_dx_.resize(std::size_t{R} * W1 * 3);
  ring_dy_.resize(std::size_t{R} * W1 * 3);
  ring_cx_.resize(std::size_t{R} * W1);
  ring_cy_.resize(std::size_t{R} * W1);
  const double* img_x = ring_dx_.data();
  const double* img_y = ring_dy_.data();
  const std::uint32_t* icx = ring_cx_.data();
  const std::uint32_t* icy = ring_cy_.data();
  std::fill(ring_dx_.data() + ring_slot(0) * 3, ring_dx_.data() + (ring_slot(0) + W1) * 3, 0.0);
  std::fill(ring_dy_.data() + ring_slot(0) * 3, ring_dy_.data() + (ring_slot(0) + W1) * 3, 0.0);
  std::fill(ring_cx_.data() + ring_slot(0), ring_cx_.data() + ring_slot(0) + W1, 0u);
  std::fill(ring_cy_.data() + ring_slot(0), ring_cy_.data() + ring_slot(0) + W1, 0u);
  std::uint32_t computed = 0;  // integral rows 0..computed are available
  const auto box = [&](const double* img, std::uint32_t sx, std::uint32_t sy, std::uint32_t w, std::uint32_t h,
                       double s[3]) {
    const std::size_t ul = ring_slot(sy) + sx, ur = ul + w, ll = ring_slot(sy + h) + sx, lr = ll + w;
    for (std::size_t k = 0; k < 3; ++k) s[k] = img[lr * 3 + k] + img[ul * 3 + k] - img[ur * 3 + k] - img[ll * 3 + k];
  };
  const auto box_count = [&](const std::uint32_t* cnt, std::uint32_t sx, std::uint32_t sy, std::uint32_t w,
                             std::uint32_t h) {
    const std::size_t ul = ring_slot(sy) + sx, ur = ul + w, ll = ring_slot(sy + h) + sx, lr = ll + w;
    return cnt[lr] + cnt[ul] - cnt[ur] - cnt[ll];
  };

  // 4. Per pixel: the mean gradients over a box sized by the distance map, their cross product.
  const PointXYZ* P = view.points;
  const float* dm = distance_.data();
  const auto rmax = static_cast<std::uint32_t>(static_cast<int>(cfg.normal_smoothing_size));
  const float smoothing_constant = cfg.normal_smoothing_size;
  for (std::uint32_t ri = border; ri < H - border; ++ri) {
    const std::uint32_t need = std::min(H, ri + rmax - rmax / 2);
    while (computed < need) {
      ++computed;
      add_integral_row(view, computed, true);
      add_integral_row(view, computed, false);
    }
    for (std::uint32_t ci = border; ci < W - border; ++ci) {
      const std::size_t index = std::size_t{ri} * W + ci;
      const PointXYZ& p = P[index];
      if (!std::isfinite(p.z)) continue;
      const float smoothing = std::min(dm[index], smoothing_constant);
      if (!(smoothing > 2.0f)) continue;
      const auto rect = static_cast<std::uint32_t>(static_cast<int>(smoothing));
      const std::uint32_t sx = ci - rect / 2, sy = ri - rect / 2;
      const std::uint32_t count_x = box_count(icx, sx, sy, rect, rect);
      const std::uint32_t count_y = box_count(icy, sx, sy, rect, rect);
      if (count_x == 0 || count_y == 0) continue;
      double gx[3], gy[3];
      box(img_x, sx, sy, rect, rect, gx);
      box(img_y, sx, sy, rect, rect, gy);
      // normal = gradient_y x gradient_x (Eigen generic cross), normalised in double.
      double n[3] = {gy[1] * gx[2] - gy[2] * gx[1], gy[2] * gx[0] - gy[0] * gx[2], gy[0] * gx[1] - gy[1] * gx[0]};
      const double len2 = (n[0] * n[0] + n[1] * n[1]) + n[2] * n[2];
      if (len2 == 0.0) continue;
      const double len = std::sqrt(len2);
      float nx = static_cast<float>(n[0] / len), ny = static_cast<float>(n[1] / len),
            nz = static_cast<float>(n[2] / len);
      flip_toward_viewpoint(p, cfg.viewpoint_m, nx, ny, nz);
      out[index] = Normal{nx, ny, nz, bad.curvature};
    }
  }
  return Status::Ok;
}

SearchResult organised_radius_search(const OrganisedView& view, std::uint32_t row, std::uint32_t col, float radius_m,
                                     int half_rows, int half_cols, std::span<std::uint32_t> idx, std::span<float> d2) {
  SearchResult res;
  if (row >= view.height || col >= view.width) return res;
  const PointXYZ& q = view.at(row, col);
  if (!is_finite(q)) return res;
  const float r2 = static_cast<float>(static_cast<double>(radius_m) * static_cast<double>(radius_m));
  const std::size_t cap = std::min(idx.size(), d2.size());
  const int r0 = std::max(0, static_cast<int>(row) - half_rows);
  const int r1 = std::min(static_cast<int>(view.height) - 1, static_cast<int>(row) + half_rows);
  const int c0 = std::max(0, static_cast<int>(col) - half_cols);
  const int c1 = std::min(static_cast<int>(view.width) - 1, static_cast<int>(col) + half_cols);
  for (int r = r0; r <= r1; ++r) {
    for (int c = c0; c <= c1; ++c) {
      const std::size_t i = static_cast<std::size_t>(r) * view.width + static_cast<std::size_t>(c);
      const PointXYZ& p = view.points[i];
      const float dx = q.x - p.x, dy = q.y - p.y, dz = q.z - p.z;
      const float dd = (dx * dx + dy * dy) + dz * dz;
      if (!(dd < r2)) continue;  // also rejects NaN points
      if (res.written < cap) {
        idx[res.written] = static_cast<std::uint32_t>(i);
        d2[res.written] = dd;
        ++res.written;
      }
      ++res.found;
    }
  }
  return res;
}

void organised_pca_normals(const OrganisedView& view, const NormalConfig& cfg, std::span<Normal> out) {
  AVC_ASSERT(out.size() == view.size());
  const float r2 = static_cast<float>(static_cast<double>(cfg.radius_m) * static_cast<double>(cfg.radius_m));
  CovarianceSums sums;
  for (std::uint32_t row = 0; row < view.height; ++row) {
    for (std::uint32_t col = 0; col < view.width; ++col) {
      const std::size_t qi = std::size_t{row} * view.width + col;
      const PointXYZ& q = view.points[qi];
      if (!is_finite(q)) {
        out[qi] = undefined_normal();
        continue;
      }
      sums.reset();
      const int r0 = std::max(0, static_cast<int>(row) - cfg.organised_half_rows);
      const int r1 = std::min(static_cast<int>(view.height) - 1, static_cast<int>(row) + cfg.organised_half_rows);
      const int c0 = std::max(0, static_cast<int>(col) - cfg.organised_half_cols);
      const int c1 = std::min(static_cast<int>(view.width) - 1, static_cast<int>(col) + cfg.organised_half_cols);
      for (int r = r0; r <= r1; ++r) {
        for (int c = c0; c <= c1; ++c) {
          const PointXYZ& p = view.points[static_cast<std::size_t>(r) * view.width + static_cast<std::size_t>(c)];
          const float dx = q.x - p.x, dy = q.y - p.y, dz = q.z - p.z;
          if ((dx * dx + dy * dy) + dz * dz < r2) sums.add(p);
        }
      }
      out[qi] = sums.n < 3 ? undefined_normal() : normal_from_covariance(sums.covariance(), q, cfg.viewpoint_m);
    }
  }
}

}  // namespace avc::features
