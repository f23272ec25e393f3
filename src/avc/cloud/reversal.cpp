#include "avc/cloud/reversal.hpp"

#include <cmath>

namespace avc::cloud {

RowDistance row_distance(std::span<const float> a, std::span<const float> b, std::span<const float> background,
                         float fg_threshold_m, float change_m) {
  RowDistance d;
  double sum = 0.0;
  std::uint32_t moved = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    const float bg = background[i];
    const bool fa = std::isfinite(a[i]) && a[i] < bg - fg_threshold_m;  // +inf background: any return
    const bool fb = std::isfinite(b[i]) && b[i] < bg - fg_threshold_m;
    if (!fa && !fb) continue;
    ++d.n;
    const float diff = fa && fb ? std::fabs(a[i] - b[i]) : 1.f;
    sum += std::min(diff, 1.f);
    if (diff > change_m) ++moved;
  }
  if (d.n > 0) {
    d.mean_m = static_cast<float>(sum / static_cast<double>(d.n));
    d.moved_fraction = static_cast<float>(moved) / static_cast<float>(d.n);
  }
  return d;
}

ReversalResult judge_reversal(const ReversalConfig& cfg, std::span<const std::uint32_t> match,
                              std::span<const float> dist) {
  ReversalResult r;
  const std::size_t count = match.size();
  if (count < 3) return r;
  const double n = static_cast<double>(count);
  double sd = 0.0, sx = 0.0, sy = 0.0, sxx = 0.0, syy = 0.0, sxy = 0.0;
  for (std::size_t k = 0; k < count; ++k) {
    const double x = static_cast<double>(k), y = static_cast<double>(match[k]);
    sd += dist[k];
    sx += x;
    sy += y;
    sxx += x * x;
    syy += y * y;
    sxy += x * y;
  }
  const double cov = sxy - sx * sy / n, vx = sxx - sx * sx / n, vy = syy - sy * sy / n;
  r.match_m = static_cast<float>(sd / n);
  r.rank_correlation = vx > 0.0 && vy > 0.0 ? static_cast<float>(cov / std::sqrt(vx * vy)) : 0.f;
  r.reversed = r.match_m <= cfg.max_match_m && r.rank_correlation <= cfg.max_rank_correlation;
  return r;
}

}  // namespace avc::cloud
