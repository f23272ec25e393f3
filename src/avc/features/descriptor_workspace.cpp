#include "avc/features/descriptor_workspace.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <type_traits>

#include "avc/features/pca_normals.hpp"

namespace avc::features {

namespace {
bool positive(float v) { return v > 0.f && std::isfinite(v); }
}  // namespace

Status DescriptorWorkspace::reserve(const DescriptorConfig& cfg) {
  if (!positive(cfg.normals.radius_m) || !positive(cfg.fpfh.radius_m) || !positive(cfg.keypoints.leaf_m))
    return Status::InvalidArgument;
  if (cfg.capacity.max_points == 0) return Status::InvalidArgument;
  cfg_ = cfg;
  const DescriptorCapacity& c = cfg.capacity;
  const std::uint32_t M = c.max_points, K = c.max_keypoints;
  const bool organised = cfg.normals.method != NormalMethod::PcaRadius;
  const std::size_t P = organised ? std::size_t{c.max_grid_width} * c.max_grid_height : 0;
  const std::size_t inputs = std::max<std::size_t>(M, P);
  grid_.reserve(M, c.max_grid_cells);
  flann_.reserve(cfg.normals.neighbour_order == NeighbourOrder::Flann ? M : 0);
  sampler_.reserve(c.max_voxels);
  fpfh_est_.reserve(M, K, c.max_keypoints_near_point, cfg.scalar);
  if (organised) {
    const auto rect = static_cast<std::uint32_t>(std::max(64.0f, cfg.normals.normal_smoothing_size + 1.0f));
    integral_.reserve(c.max_grid_width, c.max_grid_height, rect);
  }
  surf_pts_.reserve_exact(M);
  surf_nrm_.reserve_exact(M);
  surf_idx_.reserve_exact(M);
  normals_.reserve_exact(inputs);
  input_to_surf_.reserve_exact(inputs);
  key_surf_.reserve_exact(K);
  key_input_.reserve_exact(K);
  key_sorted_.reserve_exact(K);
  key_valid_.reserve_exact(K);
  fpfh_.reserve_exact(K);
  const bool fixed = cfg.scalar == ScalarMode::FixedQ2_29;
  pos_sorted_f_.reserve_exact(fixed ? 0 : M);
  nrm_sorted_f_.reserve_exact(fixed ? 0 : M);
  pos_sorted_q_.reserve_exact(fixed ? M : 0);
  nrm_sorted_q_.reserve_exact(fixed ? M : 0);
  reserved_ = true;
  return Status::Ok;
}

Status DescriptorWorkspace::compute(std::span<const PointXYZ> points, std::span<const Normal> given_normals) {
  return run(points, given_normals, nullptr, 0, false);
}

Status DescriptorWorkspace::compute_at(std::span<const PointXYZ> points, std::span<const Normal> given_normals,
                                       std::span<const std::uint32_t> queries) {
  return run(points, given_normals, queries.data(), queries.size(), false);
}

Status DescriptorWorkspace::compute_organised(const OrganisedView& view) {
  if (!reserved_) return Status::InvalidArgument;
  if (view.points == nullptr || view.size() == 0) return Status::InvalidArgument;
  const std::span<const PointXYZ> flat(view.points, view.size());
  if (cfg_.normals.method == NormalMethod::PcaRadius) return run(flat, {}, nullptr, 0, false);
  if (view.size() > normals_.capacity()) return Status::Overflow;
  normals_.resize(view.size());
  if (cfg_.normals.method == NormalMethod::IntegralImage) {
    const Status s = integral_.compute(view, cfg_.normals, normals_.span());
    if (s != Status::Ok) return s;
  } else {
    organised_pca_normals(view, cfg_.normals, normals_.span());
  }
  return run(flat, {}, nullptr, 0, true);
}

Status DescriptorWorkspace::run(std::span<const PointXYZ> points, std::span<const Normal> given_normals,
                                const std::uint32_t* queries, std::size_t n_queries, bool organised_normals_ready) {
  if (!reserved_) return Status::InvalidArgument;
  stats_ = DescriptorStats{};
  vfh_valid_ = false;
  vfh_.fill(0.f);
  fpfh_.clear();
  key_surf_.clear();
  key_input_.clear();
  key_sorted_.clear();
  key_valid_.clear();
  surf_pts_.clear();
  surf_nrm_.clear();
  surf_idx_.clear();
  if (!given_normals.empty() && given_normals.size() != points.size()) return Status::InvalidArgument;
  if (n_queries > key_surf_.capacity()) return Status::Overflow;

  stats_.points_in = static_cast<std::uint32_t>(points.size());
  const std::size_t n_use = std::min(points.size(), normals_.capacity());
  stats_.points_over_capacity = static_cast<std::uint32_t>(points.size() - n_use);
  const Normal nan_normal = undefined_normal();
  if (!organised_normals_ready) {
    normals_.resize(n_use);
    if (given_normals.empty()) {
      std::fill(normals_.begin(), normals_.end(), nan_normal);
    } else {
      for (std::size_t i = 0; i < n_use; ++i) normals_[i] = given_normals[i];
    }
  }

  begin(Stage::Filter);  // 1. Finite points (up to max_points) become the candidate surface.
  filter_surface(points.first(n_use));
  end(Stage::Filter);

  begin(Stage::Normals);  // 2. Normals; 3. points with undefined normals dropped.
  if (const Status s = surface_normals(!given_normals.empty() || organised_normals_ready); s != Status::Ok) return s;
  drop_undefined_normals();
  end(Stage::Normals);

  begin(Stage::Keypoints);  // 4. Keypoints (or the given queries).
  if (const Status s = pick_keypoints(queries, n_queries, n_use); s != Status::Ok) return s;
  end(Stage::Keypoints);

  begin(Stage::FpfhRows);  // 5. FPFH.
  if (const Status s = fpfh_rows(queries != nullptr, n_queries); s != Status::Ok) return s;
  end(Stage::FpfhRows);

  begin(Stage::VfhHistogram);  // 6. VFH of the surface.
  if (cfg_.compute_vfh && surf_pts_.size() >= 2) {
    const Status s = vfh_est_.compute(surf_pts_.span(), surf_nrm_.span(), cfg_.vfh, cfg_.scalar, vfh_, &stats_);
    if (s != Status::Ok) return s;
    vfh_valid_ = true;
  }
  end(Stage::VfhHistogram);
  return Status::Ok;
}

void DescriptorWorkspace::filter_surface(std::span<const PointXYZ> points) {
  for (std::size_t i = 0; i < points.size(); ++i) {
    if (!is_finite(points[i])) {
      ++stats_.points_nonfinite;
      continue;
    }
    if (!surf_pts_.push_back(points[i])) {
      ++stats_.points_over_capacity;
      continue;
    }
    (void)surf_idx_.push_back(static_cast<std::uint32_t>(i));
  }
}

Status DescriptorWorkspace::surface_normals(bool normals_ready) {
  const std::size_t n_cand = surf_pts_.size();
  surf_nrm_.resize(n_cand);
  if (normals_ready) {
    for (std::size_t j = 0; j < n_cand; ++j) surf_nrm_[j] = normals_[surf_idx_[j]];
    return Status::Ok;
  }
  if (n_cand == 0) return Status::Ok;
  // Straight into surf_nrm_ (the searches read only the points), then per input point.
  if (cfg_.normals.neighbour_order == NeighbourOrder::Flann) {
    const Status s = flann_.build(surf_pts_.span());
    if (s != Status::Ok) return s;
    pca_normals(flann_, surf_pts_.span(), cfg_.normals.radius_m, cfg_.normals.viewpoint_m, surf_nrm_.span());
  } else {
    const Status s = grid_.build(surf_pts_.span(), cfg_.normals.radius_m);
    if (s != Status::Ok) return s;
    if (grid_.coarsened()) ++stats_.grid_coarsened;
    pca_normals(grid_, cfg_.normals.viewpoint_m, surf_nrm_.span());
  }
  for (std::size_t j = 0; j < n_cand; ++j) normals_[surf_idx_[j]] = surf_nrm_[j];
  return Status::Ok;
}

void DescriptorWorkspace::drop_undefined_normals() {
  // In place, order kept.
  const std::size_t n_cand = surf_pts_.size();
  std::size_t m = 0;
  for (std::size_t j = 0; j < n_cand; ++j) {
    if (!is_defined(surf_nrm_[j])) {
      ++stats_.normals_undefined;
      continue;
    }
    surf_pts_[m] = surf_pts_[j];
    surf_nrm_[m] = surf_nrm_[j];
    surf_idx_[m] = surf_idx_[j];
    ++m;
  }
  surf_pts_.resize(m);
  surf_nrm_.resize(m);
  surf_idx_.resize(m);
  stats_.points_used = static_cast<std::uint32_t>(m);
}

Status DescriptorWorkspace::pick_keypoints(const std::uint32_t* queries, std::size_t n_queries, std::size_t n_use) {
  const std::size_t m = surf_pts_.size();
  if (queries != nullptr) {
    input_to_surf_.resize(n_use);
    std::fill(input_to_surf_.begin(), input_to_surf_.end(), -1);
    for (std::size_t j = 0; j < m; ++j) input_to_surf_[surf_idx_[j]] = static_cast<std::int32_t>(j);
    for (std::size_t i = 0; i < n_queries; ++i) {
      const std::uint32_t q = queries[i];
      const bool ok = q < n_use && input_to_surf_[q] >= 0;
      (void)key_valid_.push_back(ok ? 1 : 0);
      (void)key_input_.push_back(q);
      if (ok) (void)key_surf_.push_back(static_cast<std::uint32_t>(input_to_surf_[q]));
    }
    return Status::Ok;
  }
  if (!cfg_.compute_fpfh || m == 0) return Status::Ok;
  std::uint32_t dropped = 0;
  const Status s = sampler_.sample(surf_pts_.span(), cfg_.keypoints.leaf_m, key_surf_, &dropped);
  if (s == Status::Overflow) {
    stats_.voxel_overflow = 1;
    key_surf_.clear();
  } else if (s != Status::Ok) {
    return s;
  }
  stats_.keypoints_over_capacity = dropped;
  for (std::uint32_t k : key_surf_) {
    (void)key_input_.push_back(surf_idx_[k]);
    (void)key_valid_.push_back(1);
  }
  return Status::Ok;
}

Status DescriptorWorkspace::fpfh_rows(bool given_queries, std::size_t n_queries) {
  if (cfg_.compute_fpfh && !key_surf_.empty()) {
    const Status s = grid_.build(surf_pts_.span(), cfg_.fpfh.radius_m);
    if (s != Status::Ok) return s;
    if (grid_.coarsened()) ++stats_.grid_coarsened;
    for (std::uint32_t k : key_surf_) (void)key_sorted_.push_back(grid_.sorted_index(k));
    const Status f = cfg_.scalar == ScalarMode::Float ? run_fpfh<float>() : run_fpfh<Q2_29>();
    if (f != Status::Ok) return f;
  }
  // Expand to one row per query (NaN for dropped queries), in place from the back.
  if (given_queries && cfg_.compute_fpfh) {
    std::size_t v = fpfh_.size();
    (void)fpfh_.resize(n_queries);
    Fpfh nan_row;
    nan_row.fill(std::numeric_limits<float>::quiet_NaN());
    for (std::size_t i = n_queries; i-- > 0;) fpfh_[i] = key_valid_[i] ? fpfh_[--v] : nan_row;
  }
  stats_.keypoints = static_cast<std::uint32_t>(key_surf_.size());
  return Status::Ok;
}

template <class S>
Status DescriptorWorkspace::run_fpfh() {
  const std::uint32_t n = grid_.size();
  fpfh_.resize(key_sorted_.size());
  if constexpr (std::is_same_v<S, float>) {
    pos_sorted_f_.resize(n);
    nrm_sorted_f_.resize(n);
    for (std::uint32_t s = 0; s < n; ++s) {
      const PointXYZ& p = grid_.sorted_point(s);
      const Normal& nn = surf_nrm_[grid_.original_index(s)];
      pos_sorted_f_[s] = {p.x, p.y, p.z};
      nrm_sorted_f_[s] = {nn.nx, nn.ny, nn.nz};
    }
    FpfhInputs<float> in{&grid_, pos_sorted_f_.span(), nrm_sorted_f_.span(), 0, 1.0, key_sorted_.span()};
    return fpfh_est_.compute(in, cfg_.fpfh, fpfh_.span(), stats_);
  } else {
    // Q2.29 positions around the bounding-box centre in a power-of-two unit >= 2 * half extent;
    // pairs (|dp| < r) pre-scaled by 2^shift <= unit / (2r) so that |dp'| <= 0.5.
    float lo[3] = {grid_.sorted_point(0).x, grid_.sorted_point(0).y, grid_.sorted_point(0).z};
    float hi[3] = {lo[0], lo[1], lo[2]};
    for (const PointXYZ& p : grid_.sorted_points()) {
      lo[0] = std::min(lo[0], p.x), hi[0] = std::max(hi[0], p.x);
      lo[1] = std::min(lo[1], p.y), hi[1] = std::max(hi[1], p.y);
      lo[2] = std::min(lo[2], p.z), hi[2] = std::max(hi[2], p.z);
    }
    double o[3], ext = 1e-3;
    for (int a = 0; a < 3; ++a) {
      o[a] = 0.5 * (static_cast<double>(lo[a]) + hi[a]);
      ext = std::max(ext, static_cast<double>(hi[a]) - o[a]);
    }
    const double unit = std::ldexp(1.0, static_cast<int>(std::ceil(std::log2(2.0 * ext))));
    const double r = static_cast<double>(cfg_.fpfh.radius_m);
    const int shift = std::max(0, static_cast<int>(std::floor(std::log2(unit / (2.0 * r)))));
    pos_sorted_q_.resize(n);
    nrm_sorted_q_.resize(n);
    for (std::uint32_t s = 0; s < n; ++s) {
      const PointXYZ& p = grid_.sorted_point(s);
      const Normal& nn = surf_nrm_[grid_.original_index(s)];
      pos_sorted_q_[s] = {Q2_29::from_float((p.x - o[0]) / unit), Q2_29::from_float((p.y - o[1]) / unit),
                          Q2_29::from_float((p.z - o[2]) / unit)};
      nrm_sorted_q_[s] = {Q2_29::from_float(nn.nx), Q2_29::from_float(nn.ny), Q2_29::from_float(nn.nz)};
    }
    FpfhInputs<Q2_29> in{&grid_, pos_sorted_q_.span(), nrm_sorted_q_.span(), shift, unit, key_sorted_.span()};
    return fpfh_est_.compute(in, cfg_.fpfh, fpfh_.span(), stats_);
  }
}

}  // namespace avc::features
