// The accumulated mean of the measured speed over a vehicle's pass (Gómez et al. 2015 §2.1:
// registering with the per-frame filtered speed "did not get proper results", so the vehicle
// velocity accumulated mean is used; Fig. 2b, triangle marker). Welford's update keeps the
// spread too, for diagnostics.
#pragma once
#include <cmath>
#include <cstdint>

namespace avc::speed {

class AccumulatedMean {
 public:
  void reset() {
    n_ = 0;
    mean_ = 0.0;
    m2_ = 0.0;
  }
  void add(double x) {
    ++n_;
    const double d = x - mean_;
    mean_ += d / static_cast<double>(n_);
    m2_ += d * (x - mean_);
  }
  std::uint32_t count() const { return n_; }
  /// Mean of the values added so far (0 if none).
  double mean() const { return mean_; }
  /// Sample standard deviation (0 with fewer than 2 values).
  double stddev() const { return n_ > 1 ? std::sqrt(m2_ / static_cast<double>(n_ - 1)) : 0.0; }

 private:
  std::uint32_t n_ = 0;
  double mean_ = 0.0;
  double m2_ = 0.0;
};

}  // namespace avc::speed
