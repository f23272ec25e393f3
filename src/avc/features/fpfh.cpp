#include "avc/features/fpfh.hpp"

#include <algorithm>
#include <cmath>
#include <type_traits>

namespace avc::features {

void FpfhEstimator::reserve(std::uint32_t max_points, std::uint32_t max_queries, std::uint32_t max_near,
                            ScalarMode mode) {
  counts_.reserve_exact(max_points);
  pairs_.reserve_exact(max_points);
  needed_.reserve_exact(max_points);
  key_grid_.reserve(max_queries, std::max<std::uint32_t>(1024, 4 * max_queries));
  key_pts_.reserve_exact(max_queries);
  slot_of_.reserve_exact(max_points);
  slot_pos_.reserve_exact(max_queries);
  query_slot_.reserve_exact(max_queries);
  near_.reserve_exact(max_near);
  prefix_.reserve_exact(mode == ScalarMode::Float ? 65536 : 0);
  if (mode == ScalarMode::Float) {
    acc_f_.reserve_exact(max_queries);
    sum_d_.reserve_exact(max_queries);
    acc_q_.reserve_exact(0);
  } else {
    acc_f_.reserve_exact(0);
    sum_d_.reserve_exact(0);
    acc_q_.reserve_exact(max_queries);
  }
  if (!tables_ready_) {
    make_pair_tables(tab_f_, BinFormula::Cosine);
    make_pair_tables(tab_q_, BinFormula::Cosine);
    tables_ready_ = true;
  }
}

namespace {

// No saturation: a bin of SPFH(p) gets at most k_p - 1 increments, and neighbourhoods with
// more than 65536 points are counted in stats.spfh_count_saturated (their counts wrap).
inline void add_bins(std::array<std::uint16_t, kFpfhSize>& c, const PairBins& b) {
  ++c[b.b1];
  ++c[kFpfhBins + b.b2];
  ++c[2 * kFpfhBins + b.b3];
}

inline int floor_log2(std::uint64_t v) { return v == 0 ? -1 : 63 - __builtin_clzll(v); }

}  // namespace

// The float pair kernel over a batch, without branches so that the compiler vectorises it. Every
// lane performs exactly the IEEE operations of pair_bins<float> (so the bins are identical);
// lanes in a rounding band (swap-rule near-tie, f1 near a boundary), degenerate lanes and any
// NaN are flagged `slow` and redone by the scalar pair_bins, which evaluates PCL's acosf/atan2f.
void FpfhEstimator::flush_batch(std::uint32_t j, const Vec3<float>* P, const Vec3<float>* N) {
  Batch& b = batch_;
  const std::uint32_t m = b.n;
  if (m == 0) return;
  for (std::uint32_t i = 0; i < m; ++i) {
    const Vec3<float>& q = P[b.t[i]];
    const Vec3<float>& n = N[b.t[i]];
    b.qx[i] = q.x, b.qy[i] = q.y, b.qz[i] = q.z;
    b.nx[i] = n.x, b.ny[i] = n.y, b.nz[i] = n.z;
  }
  const float px = P[j].x, py = P[j].y, pz = P[j].z;
  const float n1x = N[j].x, n1y = N[j].y, n1z = N[j].z;
  constexpr int K = kFpfhBins - 1;
  float t2[K], t3[K];
  for (int k = 0; k < K; ++k) t2[k] = tab_f_.f2.thr[k], t3[k] = tab_f_.f3.thr[k];
  const int n_neg = tab_f_.f1.n_neg;
  // f1 boundaries per half-plane: lower half k = i (i < n_neg), upper half k = n_neg + i.
  constexpr int H = K;  // upper bound of the per-half count
  float lc[H], ls[H], uc[H], us[H];
  std::int32_t lv[H], uv[H];
  const int halves = std::max(n_neg, K - n_neg);
  for (int i = 0; i < H; ++i) {
    lv[i] = i < n_neg ? 1 : 0;
    uv[i] = i < K - n_neg ? 1 : 0;
    lc[i] = lv[i] ? tab_f_.f1.c[i] : 0.f, ls[i] = lv[i] ? tab_f_.f1.s[i] : 0.f;
    uc[i] = uv[i] ? tab_f_.f1.c[n_neg + i] : 0.f, us[i] = uv[i] ? tab_f_.f1.s[n_neg + i] : 0.f;
  }
  AVC_ASSERT(halves == 5);  // 11 bins: 5 boundaries per half-plane (the unrolled loop below)
  constexpr float kBand = detail::kTieBand, kAngBand = 4.0f * detail::kTieBand;
  const float* __restrict qx = b.qx;
  const float* __restrict qy = b.qy;
  const float* __restrict qz = b.qz;
  const float* __restrict qnx = b.nx;
  const float* __restrict qny = b.ny;
  const float* __restrict qnz = b.nz;
  std::int32_t* __restrict o1 = b.b1;
  std::int32_t* __restrict o2 = b.b2;
  std::int32_t* __restrict o3 = b.b3;
  std::int32_t* __restrict slow = b.slow;
  // Conditions are kept as 0/1 integers (not bools) so that no control flow appears.
  for (std::uint32_t i = 0; i < m; ++i) {
    const float dx = qx[i] - px, dy = qy[i] - py, dz = qz[i] - pz;
    const float n2x = qnx[i], n2y = qny[i], n2z = qnz[i];
    const float f4 = std::sqrt((dx * dx + dz * dz) + (dy * dy + 0.0f));
    const float a1 = ((n1x * dx + n1z * dz) + (n1y * dy + 0.0f)) / f4;
    const float a2 = ((n2x * dx + n2z * dz) + (n2y * dy + 0.0f)) / f4;
    const float fa1 = std::fabs(a1), fa2 = std::fabs(a2);
    const std::int32_t swap = (fa2 - fa1 > kBand ? 1 : 0) & (fa2 <= 1.0f ? 1 : 0);
    const std::int32_t sure = swap | (fa1 - fa2 > kBand ? 1 : 0);
    const float ux = swap ? n2x : n1x, uy = swap ? n2y : n1y, uz = swap ? n2z : n1z;
    const float mx = swap ? n1x : n2x, my = swap ? n1y : n2y, mz = swap ? n1z : n2z;
    const float ex = swap ? -dx : dx, ey = swap ? -dy : dy, ez = swap ? -dz : dz;
    const float f3 = swap ? -a2 : a1;
    float vx = ey * uz - ez * uy, vy = ez * ux - ex * uz, vz = ex * uy - ey * ux;
    const float vn = std::sqrt((vx * vx + vz * vz) + (vy * vy + 0.0f));
    vx = vx / vn, vy = vy / vn, vz = vz / vn;
    const float wx = uy * vz - uz * vy, wy = uz * vx - ux * vz, wz = ux * vy - uy * vx;
    const float f2 = (vx * mx + vz * mz) + (vy * my + 0.0f);
    const float x = (ux * mx + uz * mz) + (uy * my + 0.0f);
    const float y = (wx * mx + wz * mz) + (wy * my + 0.0f);
    std::int32_t c2 = 0, c3 = 0;
#pragma GCC unroll 16
    for (int k = 0; k < K; ++k) {
      c2 += f2 >= t2[k] ? 1 : 0;
      c3 += f3 >= t3[k] ? 1 : 0;
    }
    const std::int32_t upper = y < 0.0f ? 0 : 1;
    const float band = kAngBand * (std::fabs(x) + std::fabs(y));
    std::int32_t c1 = upper * n_neg, near = 0;
#pragma GCC unroll 8
    for (int k = 0; k < 5; ++k) {
      const float c = upper ? uc[k] : lc[k], sn = upper ? us[k] : ls[k];
      const std::int32_t in = upper ? uv[k] : lv[k];
      const float cr = c * y - sn * x;
      c1 += in & (cr > 0.0f ? 1 : 0);
      near |= in & (std::fabs(cr) <= band ? 1 : 0);
    }
    // f4 == 0, vn == 0 or NaN leave `ok` 0: such lanes are redone by the scalar path.
    const std::int32_t ok =
        sure & (vn > 0.0f ? 1 : 0) & (f4 > 0.0f ? 1 : 0) & (near ^ 1) & (f2 == f2 ? 1 : 0) & (f3 == f3 ? 1 : 0);
    o1[i] = c1;
    o2[i] = c2;
    o3[i] = c3;
    slow[i] = ok ^ 1;
  }
  auto& cj = counts_.data()[j];
  auto* counts = counts_.data();
  for (std::uint32_t i = 0; i < m; ++i) {
    const std::uint32_t t = b.t[i];
    PairBins pb;
    if (b.slow[i]) {
      pb = pair_bins(P[j], N[j], P[t], N[t], 0, tab_f_);
    } else {
      pb.b1 = static_cast<std::uint8_t>(b.b1[i]), pb.b2 = static_cast<std::uint8_t>(b.b2[i]),
      pb.b3 = static_cast<std::uint8_t>(b.b3[i]);
    }
    if (b.need_j) add_bins(cj, pb);
    if (b.need_t[i]) {
      if (pb.tie) pb = pair_bins(P[t], N[t], P[j], N[j], 0, tab_f_);
      add_bins(counts[t], pb);
    }
  }
  b.n = 0;
}

template <class S>
Status FpfhEstimator::prepare(const FpfhInputs<S>& in, std::size_t n_out) {
  constexpr bool kFloat = std::is_same_v<S, float>;
  if (in.grid == nullptr || n_out != in.queries.size()) return Status::InvalidArgument;
  const RadiusGrid& grid = *in.grid;
  const std::uint32_t n = grid.size();
  if (in.pos.size() != n || in.nrm.size() != n) return Status::InvalidArgument;
  if (n > counts_.capacity()) return Status::Overflow;
  if (in.queries.size() > query_slot_.capacity()) return Status::Overflow;
  if constexpr (kFloat) {
    if (acc_f_.capacity() < in.queries.size()) return Status::Overflow;
  } else {
    if (acc_q_.capacity() < in.queries.size()) return Status::Overflow;
  }
  counts_.resize(n);
  needed_.resize(n);
  slot_of_.resize(n);
  std::fill(needed_.begin(), needed_.end(), std::uint8_t{0});
  std::fill(slot_of_.begin(), slot_of_.end(), -1);

  // Accumulator slots: one per distinct query point.
  slot_pos_.clear();
  query_slot_.clear();
  for (std::uint32_t qp : in.queries) {
    if (qp >= n) return Status::InvalidArgument;
    if (slot_of_[qp] < 0) {
      slot_of_[qp] = static_cast<std::int32_t>(slot_pos_.size());
      (void)slot_pos_.push_back(qp);
    }
    (void)query_slot_.push_back(static_cast<std::uint32_t>(slot_of_[qp]));
  }
  const auto n_slots = static_cast<std::uint32_t>(slot_pos_.size());
  if constexpr (kFloat) {
    acc_f_.resize(n_slots);
    sum_d_.resize(n_slots);
    for (std::uint32_t s = 0; s < n_slots; ++s) {
      acc_f_[s].fill(0.f);
      sum_d_[s].fill(0.0);
    }
  } else {
    acc_q_.resize(n_slots);
    for (std::uint32_t s = 0; s < n_slots; ++s) acc_q_[s].fill(U128{0});
  }
  return Status::Ok;
}

std::uint32_t FpfhEstimator::mark_needed(const RadiusGrid& grid) {
  // SPFHs are needed for every point within r of a query (computeSPFHSignatures, 198-204).
  const std::uint32_t n = grid.size();
  const auto pts = grid.sorted_points();
  for (std::uint32_t s = 0; s < slot_pos_.size(); ++s)
    grid.for_each_neighbour(pts[slot_pos_[s]], [&](std::uint32_t t, float) { needed_[t] = 1; });
  std::uint32_t n_needed = 0;
  for (std::uint32_t j = 0; j < n; ++j) {
    if (needed_[j]) {
      counts_[j].fill(0);
      ++n_needed;
    }
  }
  pairs_.resize(n);
  std::fill(pairs_.begin(), pairs_.end(), 0u);
  return n_needed;
}

template <class S>
void FpfhEstimator::count_pairs(std::uint32_t j, const FpfhInputs<S>& in) {
  // Pairs {j, t}, t > j: counted for both ends, evaluated for the ends that need an SPFH.
  const RadiusGrid& grid = *in.grid;
  const Vec3<S>* P = in.pos.data();
  const Vec3<S>* Nn = in.nrm.data();
  const std::uint8_t* need = needed_.data();
  std::uint32_t* npairs = pairs_.data();
  const std::uint8_t need_j = need[j];
  if constexpr (std::is_same_v<S, float>) {
    batch_.n = 0;
    batch_.need_j = need_j;
    grid.for_each_forward_neighbour(j, [&](std::uint32_t t, float) {
      const std::uint8_t need_t = need[t];
      if (!(need_j | need_t)) return;
      ++npairs[j];
      ++npairs[t];
      batch_.t[batch_.n] = t;
      batch_.need_t[batch_.n] = need_t;
      if (++batch_.n == Batch::kSize) flush_batch(j, P, Nn);
    });
    flush_batch(j, P, Nn);
  } else {
    const auto& tab = tab_q_;
    const int shift = in.shift;
    Counts* counts = counts_.data();
    grid.for_each_forward_neighbour(j, [&](std::uint32_t t, float) {
      const std::uint8_t need_t = need[t];
      if (!(need_j | need_t)) return;
      ++npairs[j];
      ++npairs[t];
      PairBins b = pair_bins(P[j], Nn[j], P[t], Nn[t], shift, tab);
      if (need_j) add_bins(counts[j], b);
      if (need_t) {
        if (b.tie) b = pair_bins(P[t], Nn[t], P[j], Nn[j], shift, tab);
        add_bins(counts[t], b);
      }
    });
  }
}

void FpfhEstimator::spread_float(const Counts& cj, std::uint32_t k, const FpfhConfig& cfg) {
  // SPFH values (fpfh.hpp:77, 94-104): hist_incr = 100 / (k - 1), added count times.
  const float incr = 100.0f / static_cast<float>(k - 1);
  float spfh[kFpfhSize];
  if (cfg.spfh_repeated_addition) {
    // prefix[c] = incr added c times (PCL's hist += hist_incr, bit-exact); one chain of
    // max-count additions instead of one per bin.
    std::uint16_t cmax = 0;
    for (std::uint16_t c : cj) cmax = std::max(cmax, c);
    prefix_.resize(std::size_t{cmax} + 1);
    float v = 0.f;
    prefix_[0] = 0.f;
    for (std::uint16_t i = 1; i <= cmax; ++i) prefix_[i] = (v += incr);
    for (int b = 0; b < kFpfhSize; ++b) spfh[b] = prefix_[cj[static_cast<std::size_t>(b)]];
  } else {
    for (int b = 0; b < kFpfhSize; ++b) spfh[b] = static_cast<float>(cj[static_cast<std::size_t>(b)]) * incr;
  }
  // Weighting (fpfh.hpp:129-158): w = 1/d2, float products and sums, double block sums.
  for (const Near& q : near_) {
    const float w = 1.0f / q.d2;
    Fpfh& acc = acc_f_[q.slot];
    std::array<double, 3>& sum = sum_d_[q.slot];
    for (int blk = 0; blk < 3; ++blk) {
      double sm = sum[static_cast<std::size_t>(blk)];
      for (int b = blk * kFpfhBins; b < (blk + 1) * kFpfhBins; ++b) {
        const float val = spfh[b] * w;
        sm += static_cast<double>(val);
        acc[static_cast<std::size_t>(b)] += val;
      }
      sum[static_cast<std::size_t>(blk)] = sm;
    }
  }
}

void FpfhEstimator::spread_fixed(const Counts& cj, std::uint32_t k, const Vec3<Q2_29>& a, const Vec3<Q2_29>* P,
                                 int wshift) {
  for (const Near& q : near_) {
    const Vec3<Q2_29>& c = P[q.pos];
    const std::int64_t dx = std::int64_t{a.x.raw} - c.x.raw, dy = std::int64_t{a.y.raw} - c.y.raw,
                       dz = std::int64_t{a.z.raw} - c.z.raw;
    const auto d2_raw = static_cast<std::uint64_t>(dx * dx + dy * dy + dz * dz);
    const std::uint64_t d2q = std::max<std::uint64_t>(1, d2_raw >> wshift);
    const std::uint64_t w = (std::uint64_t{1} << 62) / (d2q * (k - 1));
    auto& acc = acc_q_[q.slot];
    for (int b = 0; b < kFpfhSize; ++b) acc[static_cast<std::size_t>(b)] += U128{cj[static_cast<std::size_t>(b)]} * w;
  }
}

template <class S>
void FpfhEstimator::normalise_out(std::span<Fpfh> out) const {
  // Normalise each block to 100 (fpfh.hpp:161-177) and copy out per query.
  for (std::size_t i = 0; i < out.size(); ++i) {
    const std::uint32_t s = query_slot_[i];
    Fpfh& o = out[i];
    if constexpr (std::is_same_v<S, float>) {
      const Fpfh& acc = acc_f_[s];
      for (int blk = 0; blk < 3; ++blk) {
        const double sum = sum_d_[s][static_cast<std::size_t>(blk)];
        const double factor = sum != 0.0 ? 100.0 / sum : 0.0;
        for (int b = blk * kFpfhBins; b < (blk + 1) * kFpfhBins; ++b)
          o[static_cast<std::size_t>(b)] =
              static_cast<float>(static_cast<double>(acc[static_cast<std::size_t>(b)]) * factor);
      }
    } else {
      const auto& acc = acc_q_[s];
      for (int blk = 0; blk < 3; ++blk) {
        U128 sum = 0;
        for (int b = blk * kFpfhBins; b < (blk + 1) * kFpfhBins; ++b) sum += acc[static_cast<std::size_t>(b)];
        for (int b = blk * kFpfhBins; b < (blk + 1) * kFpfhBins; ++b) {
          if (sum == 0) {
            o[static_cast<std::size_t>(b)] = 0.f;
            continue;
          }
          const U128 q16 = (acc[static_cast<std::size_t>(b)] * U128{100u << 16} + sum / 2) / sum;  // Q16.16
          o[static_cast<std::size_t>(b)] = static_cast<float>(static_cast<std::uint32_t>(q16)) / 65536.0f;
        }
      }
    }
  }
}

template <class S>
Status FpfhEstimator::compute(const FpfhInputs<S>& in, const FpfhConfig& cfg, std::span<Fpfh> out,
                              DescriptorStats& stats) {
  constexpr bool kFloat = std::is_same_v<S, float>;
  if (const Status ps = prepare(in, out.size()); ps != Status::Ok) return ps;
  const RadiusGrid& grid = *in.grid;
  const std::uint32_t n = grid.size();
  const auto n_slots = static_cast<std::uint32_t>(slot_pos_.size());
  stats.spfh_points += mark_needed(grid);
  // The queries, for the scatter (their grid index = accumulator slot).
  const auto pts = grid.sorted_points();
  key_pts_.resize(n_slots);
  for (std::uint32_t s = 0; s < n_slots; ++s) key_pts_[s] = pts[slot_pos_[s]];
  if (const Status ks = key_grid_.build(key_pts_.span(), grid.radius(), 1); ks != Status::Ok) return ks;

  // Fixed-point weighting scale: d2 in units of (r / 2^16)^2 (about 2^32 at the radius).
  int wshift = 0;
  if constexpr (!kFloat) {
    const double r_raw = static_cast<double>(grid.radius()) / in.unit_m * static_cast<double>(Q2_29::kOne);
    const auto r2_raw = static_cast<std::uint64_t>(r_raw * r_raw);
    wshift = std::max(0, floor_log2(r2_raw) - 32);
  }
  for (std::uint32_t j = 0; j < n; ++j) {
    // 1. The pairs of j with the points after it.
    count_pairs(j, in);
    if (!needed_[j]) continue;
    // 2. SPFH(j) is complete (pairs with t < j were seen at t's turn). k includes j itself.
    const std::uint32_t k = pairs_[j] + 1;
    if (k > 65536) ++stats.spfh_count_saturated;
    if (k <= 1) continue;  // an isolated point's SPFH is all zeros
    near_.clear();
    key_grid_.for_each_neighbour(pts[j], [&](std::uint32_t s, float d2) {
      // d2 is the same float as PCL's query-to-neighbour distance (squares of negated
      // differences); d2 == 0 is the query itself or a duplicate of it: skipped (fpfh.hpp:132).
      if (d2 == 0.0f) return;
      const std::uint32_t slot = key_grid_.original_index(s);
      if (!near_.push_back(Near{slot, slot_pos_[slot], d2})) ++stats.keypoint_neighbour_overflow;
    });
    if (near_.empty()) continue;
    // 3. Its weighted share into the FPFH of every query within r.
    if constexpr (kFloat)
      spread_float(counts_[j], k, cfg);
    else
      spread_fixed(counts_[j], k, in.pos[j], in.pos.data(), wshift);
  }
  normalise_out<S>(out);
  return Status::Ok;
}

template Status FpfhEstimator::compute<float>(const FpfhInputs<float>&, const FpfhConfig&, std::span<Fpfh>,
                                              DescriptorStats&);
template Status FpfhEstimator::compute<Q2_29>(const FpfhInputs<Q2_29>&, const FpfhConfig&, std::span<Fpfh>,
                                              DescriptorStats&);

}  // namespace avc::features
