// A deliberately naive transcription of PCL 1.13's FPFH and VFH (fpfh.hpp, vfh.hpp, pfh.cpp;
// pcl_parity.md §2), used as an oracle for our optimised schedule: brute-force neighbours,
// one computePairFeatures call per ordered pair with std::acos / std::atan2 exactly as PCL,
// SPFH per point, weighting loop per query in neighbour (index) order.
// Quirk switches exist only to show that the tests fail when a definition drifts.
#pragma once
#include <algorithm>
#include <cmath>
#include <vector>

#include "avc/common/geometry.hpp"
#include "avc/features/config.hpp"

namespace avc::test::naive {

struct Quirks {
  bool include_self = false;        ///< paper-style FPFH: add the query's own SPFH (PCL does not),
                                    ///< weighted like an average neighbour
  bool inverse_distance = false;    ///< weight 1/d instead of PCL's 1/d2
  bool skip_degenerate = false;     ///< drop degenerate pairs in the SPFH (PCL bins them as 0)
  bool vfh_cosine_f2f3 = false;     ///< pre-1.10.1 VFH f2/f3 binning
  bool vfh_unit_viewpoint = false;  ///< unit viewpoint direction instead of the 4-vector
};

struct V4 {
  float x, y, z, w;
};
inline float dot4(const V4& a, const V4& b) { return (a.x * b.x + a.z * b.z) + (a.y * b.y + a.w * b.w); }
inline V4 cross3(const V4& a, const V4& b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x, 0.f};
}

/// pcl::computePairFeatures (src: features/src/pfh.cpp:44-100), verbatim in structure.
inline bool pair_features(const V4& p1, const V4& n1, const V4& p2, const V4& n2, float& f1, float& f2, float& f3,
                          float& f4) {
  V4 dp{p2.x - p1.x, p2.y - p1.y, p2.z - p1.z, 0.f};
  f4 = std::sqrt(dot4(dp, dp));
  if (f4 == 0.0f) {
    f1 = f2 = f3 = f4 = 0.0f;
    return false;
  }
  V4 n1c{n1.x, n1.y, n1.z, 0.f}, n2c{n2.x, n2.y, n2.z, 0.f};
  const float angle1 = dot4(n1c, dp) / f4;
  const float angle2 = dot4(n2c, dp) / f4;
  if (std::acos(std::fabs(angle1)) > std::acos(std::fabs(angle2))) {
    n1c = {n2.x, n2.y, n2.z, 0.f};
    n2c = {n1.x, n1.y, n1.z, 0.f};
    dp = {-dp.x, -dp.y, -dp.z, 0.f};
    f3 = -angle2;
  } else {
    f3 = angle1;
  }
  V4 v = cross3(dp, n1c);
  const float v_norm = std::sqrt(dot4(v, v));
  if (v_norm == 0.0f) {
    f1 = f2 = f3 = f4 = 0.0f;
    return false;
  }
  v = {v.x / v_norm, v.y / v_norm, v.z / v_norm, 0.f};
  const V4 w = cross3(n1c, v);
  f2 = dot4(v, n2c);
  f1 = std::atan2(dot4(w, n2c), dot4(n1c, n2c));
  return true;
}

inline int clampi(int v, int n) { return v < 0 ? 0 : (v >= n ? n - 1 : v); }
inline const float kDPi = 1.0f / (2.0f * static_cast<float>(M_PI));

inline V4 p4(const PointXYZ& p) { return {p.x, p.y, p.z, 1.f}; }
inline V4 n4(const Normal& n) { return {n.nx, n.ny, n.nz, 0.f}; }

inline std::vector<std::size_t> neighbours(const std::vector<PointXYZ>& pts, std::size_t q, float r,
                                           std::vector<float>* d2s = nullptr) {
  const float r2 = static_cast<float>(static_cast<double>(r) * r);
  std::vector<std::size_t> out;
  if (d2s) d2s->clear();
  for (std::size_t i = 0; i < pts.size(); ++i) {
    const float dx = pts[q].x - pts[i].x, dy = pts[q].y - pts[i].y, dz = pts[q].z - pts[i].z;
    const float d2 = (dx * dx + dy * dy) + dz * dz;
    if (d2 < r2) {
      out.push_back(i);
      if (d2s) d2s->push_back(d2);
    }
  }
  return out;
}

/// FPFHEstimation::computeFeature at `queries` (surface = pts).
inline std::vector<features::Fpfh> fpfh(const std::vector<PointXYZ>& pts, const std::vector<Normal>& nrm,
                                        const std::vector<std::uint32_t>& queries, float r, Quirks qk = {}) {
  std::vector<std::vector<float>> spfh(pts.size());
  const auto spfh_of = [&](std::size_t p) -> const std::vector<float>& {
    if (!spfh[p].empty()) return spfh[p];
    std::vector<float> h(33, 0.f);
    const auto nn = neighbours(pts, p, r);
    const float incr = 100.0f / static_cast<float>(nn.size() - 1);
    for (std::size_t q : nn) {
      if (q == p) continue;
      float f1, f2, f3, f4;
      const bool ok = pair_features(p4(pts[p]), n4(nrm[p]), p4(pts[q]), n4(nrm[q]), f1, f2, f3, f4);
      if (!ok && qk.skip_degenerate) continue;
      h[static_cast<std::size_t>(clampi(static_cast<int>(std::floor(11 * ((f1 + M_PI) * kDPi))), 11))] += incr;
      h[11 + static_cast<std::size_t>(clampi(static_cast<int>(std::floor(11 * ((f2 + 1.0) * 0.5))), 11))] += incr;
      h[22 + static_cast<std::size_t>(clampi(static_cast<int>(std::floor(11 * ((f3 + 1.0) * 0.5))), 11))] += incr;
    }
    spfh[p] = h;
    return spfh[p];
  };
  std::vector<features::Fpfh> out;
  std::vector<float> d2;
  for (std::uint32_t q : queries) {
    const auto nn = neighbours(pts, q, r, &d2);
    features::Fpfh o{};
    double sum[3] = {0, 0, 0};
    float mean_w = 0.f;
    int n_w = 0;
    for (std::size_t k = 0; k < nn.size(); ++k)
      if (d2[k] != 0) mean_w += 1.0f / d2[k], ++n_w;
    if (n_w) mean_w /= static_cast<float>(n_w);
    for (std::size_t k = 0; k < nn.size(); ++k) {
      float w;
      if (d2[k] == 0) {
        if (!(qk.include_self && nn[k] == q)) continue;
        w = mean_w;
      } else {
        w = qk.inverse_distance ? 1.0f / std::sqrt(d2[k]) : 1.0f / d2[k];
      }
      const auto& h = spfh_of(nn[k]);
      for (std::size_t b = 0; b < 33; ++b) {
        const float val = h[b] * w;
        sum[b / 11] += val;
        o[b] += val;
      }
    }
    for (std::size_t b = 0; b < 33; ++b) {
      const double f = sum[b / 11] != 0 ? 100.0 / sum[b / 11] : 0.0;
      o[b] = static_cast<float>(static_cast<double>(o[b]) * f);
    }
    out.push_back(o);
  }
  return out;
}

/// VFHEstimation::computeFeature with PCL's defaults (vfh.hpp).
inline features::Vfh vfh(const std::vector<PointXYZ>& pts, const std::vector<Normal>& nrm, PointXYZ vp,
                         Quirks qk = {}) {
  V4 c{0, 0, 0, 0}, nc{0, 0, 0, 0};
  for (const PointXYZ& p : pts) c.x += p.x, c.y += p.y, c.z += p.z;
  for (const Normal& n : nrm) nc.x += n.nx, nc.y += n.ny, nc.z += n.nz;
  const float fn = static_cast<float>(pts.size());
  c = {c.x / fn, c.y / fn, c.z / fn, 1.f};
  nc = {nc.x / fn, nc.y / fn, nc.z / fn, 0.f};
  V4 d{vp.x - c.x, vp.y - c.y, vp.z - c.z, qk.vfh_unit_viewpoint ? 0.f : -1.f};
  const float dn = std::sqrt(dot4(d, d));
  d = {d.x / dn, d.y / dn, d.z / dn, d.w / dn};
  features::Vfh h{};
  const float incr = 100.0f / static_cast<float>(pts.size() - 1);
  for (std::size_t i = 0; i < pts.size(); ++i) {
    float f[4];
    if (!pair_features(c, nc, p4(pts[i]), n4(nrm[i]), f[0], f[1], f[2], f[3])) continue;
    for (int k = 0; k < 3; ++k) {
      const double x = (k > 0 && qk.vfh_cosine_f2f3) ? 45 * ((f[k] + 1.0) * 0.5) : 45 * ((f[k] + M_PI) * kDPi);
      h[static_cast<std::size_t>(45 * k + clampi(static_cast<int>(std::floor(x)), 45))] += incr;
    }
  }
  const float incr_vp = static_cast<float>(100.0 / static_cast<double>(pts.size()));
  for (std::size_t i = 0; i < pts.size(); ++i) {
    const V4 n{nrm[i].nx, nrm[i].ny, nrm[i].nz, 0.f};
    const double alpha = (dot4(n, d) + 1.0) * 0.5;
    h[180 + static_cast<std::size_t>(std::min(127.0, std::max(0.0, std::floor(alpha * 128))))] += incr_vp;
  }
  return h;
}

}  // namespace avc::test::naive

namespace avc::test {
inline double max_abs_vfh(const features::Vfh& a, const features::Vfh& b) {
  double m = 0;
  for (std::size_t i = 0; i < a.size(); ++i) m = std::max(m, std::fabs(static_cast<double>(a[i]) - b[i]));
  return m;
}
}  // namespace avc::test
