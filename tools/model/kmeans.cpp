#include "kmeans.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace avc::tools {
namespace {

float dist2(const float* a, const float* b, std::size_t d) {
  float s = 0.f;
  for (std::size_t i = 0; i < d; ++i) {
    const float e = a[i] - b[i];
    s += e * e;
  }
  return s;
}

/// Nearest centre (lowest index on ties) of every point; returns the inertia.
double assign(const std::vector<float>& data, const std::vector<float>& centres, std::size_t n, std::size_t k,
              std::size_t d, std::vector<std::uint32_t>& label, std::vector<float>& best) {
  double inertia = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    const float* p = &data[i * d];
    float bd = std::numeric_limits<float>::infinity();
    std::uint32_t bl = 0;
    for (std::size_t c = 0; c < k; ++c) {
      const float e = dist2(p, &centres[c * d], d);
      if (e < bd) {
        bd = e;
        bl = static_cast<std::uint32_t>(c);
      }
    }
    label[i] = bl;
    best[i] = bd;
    inertia += bd;
  }
  return inertia;
}

/// k-means++ seeding: the first centre uniformly, each next with probability proportional to
/// the squared distance to the nearest centre chosen so far.
std::vector<float> seed_plus_plus(const std::vector<float>& data, std::size_t n, std::size_t k, std::size_t d,
                                  SplitMix64& rng) {
  std::vector<float> centres(k * d);
  std::vector<double> d2(n, std::numeric_limits<double>::infinity());
  std::size_t pick = static_cast<std::size_t>(rng.below(n));
  for (std::size_t c = 0; c < k; ++c) {
    std::copy(&data[pick * d], &data[pick * d] + d, &centres[c * d]);
    double total = 0.0;
    for (std::size_t i = 0; i < n; ++i) {
      d2[i] = std::min(d2[i], static_cast<double>(dist2(&data[i * d], &centres[c * d], d)));
      total += d2[i];
    }
    if (c + 1 == k) break;
    if (total <= 0.0) {  // fewer distinct points than k: take the next index
      pick = (pick + 1) % n;
      continue;
    }
    const double r = rng.uniform() * total;
    double acc = 0.0;
    pick = n - 1;
    for (std::size_t i = 0; i < n; ++i) {
      acc += d2[i];
      if (acc > r && d2[i] > 0.0) {
        pick = i;
        break;
      }
    }
  }
  return centres;
}

}  // namespace

KMeansResult kmeans(const std::vector<float>& data, const KMeansOptions& opt,
                    const std::function<void(int, int, double)>& progress) {
  const std::size_t d = opt.dims, k = opt.k, n = data.size() / d;
  KMeansResult best;
  best.inertia = std::numeric_limits<double>::infinity();
  if (n < k || k == 0) return best;
  SplitMix64 rng(opt.seed);
  std::vector<std::uint32_t> label(n);
  std::vector<float> bestd(n);
  std::vector<double> sums(k * d);
  std::vector<std::size_t> counts(k);
  for (int r = 0; r < std::max(1, opt.restarts); ++r) {
    std::vector<float> centres = seed_plus_plus(data, n, k, d, rng);
    double inertia = assign(data, centres, n, k, d, label, bestd);
    int it = 0;
    for (; it < opt.max_iterations; ++it) {
      std::fill(sums.begin(), sums.end(), 0.0);
      std::fill(counts.begin(), counts.end(), 0);
      for (std::size_t i = 0; i < n; ++i) {
        ++counts[label[i]];
        for (std::size_t j = 0; j < d; ++j) sums[label[i] * d + j] += data[i * d + j];
      }
      for (std::size_t c = 0; c < k; ++c) {
        if (counts[c] == 0) {
          // Empty cluster: move it to the point farthest from its centre (lowest index on ties).
          std::size_t far = 0;
          for (std::size_t i = 1; i < n; ++i) {
            if (bestd[i] > bestd[far]) far = i;
          }
          std::copy(&data[far * d], &data[far * d] + d, &centres[c * d]);
          bestd[far] = 0.f;
          continue;
        }
        for (std::size_t j = 0; j < d; ++j) {
          centres[c * d + j] = static_cast<float>(sums[c * d + j] / static_cast<double>(counts[c]));
        }
      }
      const double next = assign(data, centres, n, k, d, label, bestd);
      if (progress) progress(r, it + 1, next);
      const bool converged = inertia - next <= opt.tolerance * std::max(1e-30, inertia);
      inertia = next;
      if (converged) {
        ++it;
        break;
      }
    }
    if (inertia < best.inertia) {
      best.inertia = inertia;
      best.centres = centres;
      best.best_restart = r;
      best.iterations = it;
    }
  }
  return best;
}

}  // namespace avc::tools
