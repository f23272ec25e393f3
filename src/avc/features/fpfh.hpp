// FPFH (33 bins) at query points with neighbours from the whole surface, as PCL 1.13's
// FPFHEstimation computes it (pcl_parity.md §2.3; fpfh.hpp:64-303):
//  - SPFH(p): for every neighbour q != p (by index) of p within r (p itself counts in k),
//    the pair feature (p as source argument) binned 11/11/11, each sub-histogram += 100/(k-1);
//    degenerate pairs (duplicates, dp parallel to the normal) are binned as f = 0 (bins 5/16/27);
//  - FPFH(p) = per-block 100-normalisation of sum_{j in N(p), d2 != 0} SPFH(j) / d2(p, j):
//    no self term, 1/squared-distance weights, duplicates of p skipped, float products and
//    float accumulation, double block sums and double scale, then cast to float;
//  - no neighbour at d2 > 0: all zeros.
// SPFHs are computed only for points within r of some query (PCL's subset mode); an SPFH uses
// its own full neighbourhood, so FPFH at a subset equals the all-points FPFH there.
//
// How we do it (same result, different schedule): points are visited once in grid order and
// each unordered neighbour pair {p, q} is found once (a forward half-neighbourhood search) and
// evaluated once for both SPFH(p) and SPFH(q) (computePairFeatures is symmetric under argument
// exchange except on an exact swap-rule tie, which is re-evaluated). When point j's turn comes,
// every pair involving j has been seen, so SPFH(j) is complete: it is scattered, weighted, into
// the accumulators of the queries within r of j (found in a small grid of the queries). So no
// SPFH is stored beyond its integer counts, and no neighbour list is ever materialised (no
// max-neighbour limit on this path).
//  - float (S = float): SPFH values by repeated float addition (bit-exact with PCL) or count *
//    incr; weighting exactly as PCL; only the accumulation order differs from PCL's (FLANN's),
//    measured effect <= 1.7e-4 per bin (pcl_parity.md §3.3 b).
//  - fixed (S = Q2_29): pair features in Q2.29, counts uint16, weights
//    W = floor(2^62 / (max(1, d2_q) * (k - 1))) with d2_q the exact integer squared distance in
//    (r / 2^16)^2 units, 128-bit accumulators, integer normalisation to Q16.16.
#pragma once
#include <array>
#include <cstdint>
#include <span>

#include "avc/common/fixed_vector.hpp"
#include "avc/common/status.hpp"
#include "avc/features/config.hpp"
#include "avc/features/pair_features.hpp"
#include "avc/features/radius_grid.hpp"

namespace avc::features {

__extension__ typedef unsigned __int128 U128;

/// Inputs of one FPFH run; everything indexed by the grid's sorted position.
template <class S>
struct FpfhInputs {
  const RadiusGrid* grid = nullptr;        ///< built over the surface at the FPFH radius
  std::span<const Vec3<S>> pos;            ///< positions (S units), grid order
  std::span<const Vec3<S>> nrm;            ///< unit normals, grid order (all finite)
  int shift = 0;                           ///< pair pre-scale 2^shift (fixed point)
  double unit_m = 1.0;                     ///< metres per S unit (fixed point weighting scale)
  std::span<const std::uint32_t> queries;  ///< query positions (grid order), may repeat
};

class FpfhEstimator {
 public:
  /// Start-up: buffers for max_points surface points and max_queries queries.
  void reserve(std::uint32_t max_points, std::uint32_t max_queries, std::uint32_t max_near, ScalarMode mode);

  /// FPFH of every query into out[i] (out.size() == queries.size()).
  template <class S>
  [[nodiscard]] Status compute(const FpfhInputs<S>& in, const FpfhConfig& cfg, std::span<Fpfh> out,
                               DescriptorStats& stats);

 private:
  struct Near {
    std::uint32_t slot;  ///< accumulator slot of the query
    std::uint32_t pos;   ///< its grid position
    float d2;
  };
  using Counts = std::array<std::uint16_t, kFpfhSize>;

  FixedVector<Counts> counts_;
  FixedVector<std::uint32_t> pairs_;  // neighbour pairs per point (k - 1)
  FixedVector<std::uint8_t> needed_;
  RadiusGrid key_grid_;  // the query points, for the scatter of finished SPFHs
  FixedVector<PointXYZ> key_pts_;
  FixedVector<std::int32_t> slot_of_;      // grid position -> accumulator slot, -1 if not a query
  FixedVector<std::uint32_t> slot_pos_;    // accumulator slot -> grid position
  FixedVector<std::uint32_t> query_slot_;  // query i -> slot
  FixedVector<Fpfh> acc_f_;
  FixedVector<std::array<double, 3>> sum_d_;
  FixedVector<std::array<U128, kFpfhSize>> acc_q_;
  FixedVector<Near> near_;
  // Float path: pairs of one point, evaluated in batches by a branch-free (vectorisable) kernel.
  struct Batch {
    static constexpr std::uint32_t kSize = 256;
    std::uint32_t n = 0;
    std::uint32_t t[kSize];
    std::uint8_t need_j = 0;     // SPFH(j) wants the pair
    std::uint8_t need_t[kSize];  // SPFH(t) wants it too
    float qx[kSize], qy[kSize], qz[kSize], nx[kSize], ny[kSize], nz[kSize];
    std::int32_t b1[kSize], b2[kSize], b3[kSize], slow[kSize];
  };
  Batch batch_;
  FixedVector<float> prefix_;  // repeated-addition values 0, incr, incr+incr, ...
  void flush_batch(std::uint32_t j, const Vec3<float>* P, const Vec3<float>* N);
  // The steps of compute():
  /// Checks the inputs against the reserved sizes; one accumulator slot per distinct query.
  template <class S>
  Status prepare(const FpfhInputs<S>& in, std::size_t n_out);
  /// Marks the points within r of a query (their SPFH is needed), zeroes their counts; returns how many.
  std::uint32_t mark_needed(const RadiusGrid& grid);
  /// Pairs {j, t > j}: counted for both ends, binned into the SPFH of each end that needs it.
  template <class S>
  void count_pairs(std::uint32_t j, const FpfhInputs<S>& in);
  /// SPFH(j) (counts cj over k points) added to each query in near_, weighted by 1/d2.
  void spread_float(const Counts& cj, std::uint32_t k, const FpfhConfig& cfg);
  void spread_fixed(const Counts& cj, std::uint32_t k, const Vec3<Q2_29>& a, const Vec3<Q2_29>* P, int wshift);
  /// Each block normalised to 100, copied out per query.
  template <class S>
  void normalise_out(std::span<Fpfh> out) const;
  PairTables<float, kFpfhBins> tab_f_;
  PairTables<Q2_29, kFpfhBins> tab_q_;
  bool tables_ready_ = false;
};

}  // namespace avc::features
