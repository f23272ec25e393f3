// Deterministic k-means for the visual vocabulary (Lloyd's algorithm with k-means++ seeding,
// Arthur & Vassilvitskii 2007; several seeded restarts, the lowest inertia wins).
// Same inputs + seed -> bit-identical centres: one thread, a fixed evaluation order, our own
// PRNG-to-number mapping (no std:: distributions, whose output is library-defined).
#pragma once
#include <cstddef>
#include <cstdint>
#include <functional>
#include <vector>

namespace avc::tools {

struct KMeansOptions {
  std::size_t k = 64;
  std::size_t dims = 33;
  std::uint64_t seed = 1;
  int restarts = 3;
  int max_iterations = 50;
  double tolerance = 1e-6;  ///< stop when the relative inertia improvement is below this
};

struct KMeansResult {
  std::vector<float> centres;  ///< k x dims
  double inertia = 0.0;        ///< sum of squared distances to the nearest centre
  int best_restart = 0;
  int iterations = 0;
};

/// splitmix64 (Steele, Lea & Flood 2014): the PRNG of the model compiler.
struct SplitMix64 {
  std::uint64_t state;
  explicit SplitMix64(std::uint64_t seed) : state(seed) {}
  std::uint64_t next() {
    std::uint64_t z = (state += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  /// Uniform in [0, 1) with 53 bits.
  double uniform() { return static_cast<double>(next() >> 11) * (1.0 / 9007199254740992.0); }
  /// Uniform integer in [0, n) (n > 0), by rejection (no modulo bias).
  std::uint64_t below(std::uint64_t n) {
    const std::uint64_t limit = ~0ull - (~0ull % n);
    std::uint64_t v;
    do {
      v = next();
    } while (v >= limit);
    return v % n;
  }
};

/// @param data n x dims, row-major. Requires n >= k.
/// @param progress called as progress(restart, iteration, inertia) (may be empty).
KMeansResult kmeans(const std::vector<float>& data, const KMeansOptions& opt,
                    const std::function<void(int, int, double)>& progress = {});

}  // namespace avc::tools
