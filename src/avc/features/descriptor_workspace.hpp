// The descriptor stage for one vehicle: normals -> keypoints -> FPFH at the keypoints (neighbours
// from the whole cloud) -> VFH of the whole cloud, in buffers allocated once by reserve().
//
// Pipeline (docs/features.md):
//  1. points beyond max_points are dropped (counted); non-finite points are dropped before they
//     reach anything (PCL would abort in FPFH, pcl_parity.md Q4);
//  2. normals: given ones are used as given, else computed by cfg.normals.method (flipped toward
//     cfg.normals.viewpoint_m);
//  3. points whose normal is undefined (NaN, e.g. < 3 neighbours) are dropped (Q5/Q10: PCL would
//     bin them in 0/11/22 or platform-dependently); the rest is "the surface";
//  4. keypoints = PCL UniformSampling of the surface (or caller-given query indices);
//  5. FPFH at the keypoints over the surface; 6. VFH of the surface.
// After reserve() and one warm-up call, compute() makes no heap allocation.
#pragma once
#include <cstdint>
#include <span>

#include "avc/common/fixed_vector.hpp"
#include "avc/common/geometry.hpp"
#include "avc/common/status.hpp"
#include "avc/features/config.hpp"
#include "avc/features/flann_kdtree.hpp"
#include "avc/features/fpfh.hpp"
#include "avc/features/organised_normals.hpp"
#include "avc/features/radius_grid.hpp"
#include "avc/features/uniform_sampling.hpp"
#include "avc/features/vfh.hpp"

namespace avc::features {

/// Stages of compute(), reported to an optional observer (benchmarks time them; src/ has no
/// clock).
enum class Stage : std::uint8_t { Filter, Normals, Keypoints, FpfhRows, VfhHistogram };
inline const char* to_string(Stage s) {
  constexpr const char* kNames[] = {"filter", "normals", "keypoints", "fpfh", "vfh"};
  return kNames[static_cast<int>(s)];
}
class StageObserver {
 public:
  virtual ~StageObserver() = default;
  virtual void begin(Stage) {}
  virtual void end(Stage) {}
};

class DescriptorWorkspace {
 public:
  /// Start-up: validates cfg and allocates every buffer from cfg.capacity.
  /// @return InvalidArgument for a non-positive radius/leaf or an FPFH radius <= 0.
  [[nodiscard]] Status reserve(const DescriptorConfig& cfg);
  const DescriptorConfig& config() const { return cfg_; }

  /// Unorganised cloud. given_normals: empty = compute them; otherwise one per point.
  [[nodiscard]] Status compute(std::span<const PointXYZ> points, std::span<const Normal> given_normals = {});
  /// Same, with FPFH at the given input indices instead of at the uniform-sampling keypoints.
  /// Queries that were dropped (non-finite point, undefined normal) get an all-NaN FPFH, as PCL
  /// gives a non-finite query.
  [[nodiscard]] Status compute_at(std::span<const PointXYZ> points, std::span<const Normal> given_normals,
                                  std::span<const std::uint32_t> queries);
  /// Organised cloud (row = scan, column = beam); normals by cfg.normals.method.
  [[nodiscard]] Status compute_organised(const OrganisedView& view);

  /// Normal of every input point (NaN where undefined or dropped); organised: per pixel.
  std::span<const Normal> normals() const { return normals_.span(); }
  /// Input indices of the FPFH descriptors (keypoints or the given queries), same order as fpfh().
  std::span<const std::uint32_t> keypoints() const { return key_input_.span(); }
  std::span<const Fpfh> fpfh() const { return fpfh_.span(); }
  const Vfh& vfh() const { return vfh_; }
  bool vfh_valid() const { return vfh_valid_; }
  /// Input indices of the surface (points used for keypoints, FPFH and VFH), increasing.
  std::span<const std::uint32_t> surface() const { return surf_idx_.span(); }
  const DescriptorStats& stats() const { return stats_; }
  /// Optional stage observer (not owned; nullptr to remove).
  void set_observer(StageObserver* o) { observer_ = o; }

 private:
  Status run(std::span<const PointXYZ> points, std::span<const Normal> given_normals, const std::uint32_t* queries,
             std::size_t n_queries, bool organised_normals_ready);
  template <class S>
  Status run_fpfh();
  // The steps of run():
  void filter_surface(std::span<const PointXYZ> points);  // finite points -> surf_pts_ / surf_idx_
  Status surface_normals(bool normals_ready);             // copied from normals_, or PCA
  void drop_undefined_normals();                          // keeps the order; sets points_used
  Status pick_keypoints(const std::uint32_t* queries, std::size_t n_queries, std::size_t n_use);
  Status fpfh_rows(bool given_queries, std::size_t n_queries);  // one row per keypoint or query

  DescriptorConfig cfg_;
  RadiusGrid grid_;
  FlannKdTree flann_;
  UniformSampler sampler_;
  FpfhEstimator fpfh_est_;
  VfhEstimator vfh_est_;
  IntegralImageNormals integral_;

  FixedVector<PointXYZ> surf_pts_;
  FixedVector<Normal> surf_nrm_;
  FixedVector<std::uint32_t> surf_idx_;
  FixedVector<Normal> normals_;            // per input point / pixel
  FixedVector<std::uint32_t> key_surf_;    // keypoints as surface indices
  FixedVector<std::uint32_t> key_input_;   // ... as input indices
  FixedVector<std::uint32_t> key_sorted_;  // ... as grid positions
  FixedVector<std::uint8_t> key_valid_;
  FixedVector<std::int32_t> input_to_surf_;
  FixedVector<Vec3<float>> pos_sorted_f_, nrm_sorted_f_;
  FixedVector<Vec3<Q2_29>> pos_sorted_q_, nrm_sorted_q_;
  FixedVector<Fpfh> fpfh_;
  FixedVector<PointXYZ> organised_flat_;
  Vfh vfh_{};
  bool vfh_valid_ = false;
  bool reserved_ = false;
  DescriptorStats stats_;
  StageObserver* observer_ = nullptr;
  void begin(Stage s) {
    if (observer_) observer_->begin(s);
  }
  void end(Stage s) {
    if (observer_) observer_->end(s);
  }
};

}  // namespace avc::features
