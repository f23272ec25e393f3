// The constant-velocity Kalman filter of Gómez et al. 2015 §2.1, eq. (1):
//   x_k = F x_{k-1} + w,  z_k = H x_k + v,  x = [pos, vel]
//   F = [[1, dt], [0, 1]],  H = [0 1]  (the measurement is the velocity),
//   Q = q · [[dt³/3, dt²/2], [dt²/2, dt]]  (continuous white-noise acceleration of intensity q,
//   Reid & Term 2001; the seed gives the matrix, q scales it),  R = sigma_z².
// Fixed size, plain doubles, no allocation.
#pragma once
#include <cstdint>

namespace avc::speed {

struct KalmanConfig {
  double process_noise_q = 0.5;          ///< q, intensity of the acceleration noise (m²/s³)
  double measurement_sigma_mps = 0.5;    ///< sigma_z of one per-frame speed measurement (m/s)
  double initial_speed_sigma_mps = 0.0;  ///< prior sigma of the first speed; 0: use sigma_z
  double initial_pos_sigma_m = 1.0;      ///< prior sigma of the position (m); unobserved
};

class ConstantVelocityKalman {
 public:
  explicit ConstantVelocityKalman(const KalmanConfig& cfg = {}) : cfg_(cfg) {}

  /// Starts the filter at speed `v0_mps` (position 0).
  void reset(double v0_mps);
  bool initialized() const { return initialized_; }

  /// Time update over `dt_s` (> 0; <= 0 is a no-op): x = F x, P = F P F' + Q(dt).
  void predict(double dt_s);
  /// Measurement update with a measured speed `z_mps`: K = P H' / (H P H' + R).
  void update(double z_mps);
  /// predict(dt) then update(z); initializes with z if not yet initialized.
  void step(double dt_s, double z_mps);

  double position_m() const { return x_[0]; }
  double speed_mps() const { return x_[1]; }
  /// Standard deviation of the speed estimate (m/s).
  double speed_sigma_mps() const;
  /// Covariance P (row-major 2x2).
  const double* covariance() const { return p_; }
  const KalmanConfig& config() const { return cfg_; }

 private:
  KalmanConfig cfg_;
  bool initialized_ = false;
  double x_[2] = {0.0, 0.0};
  double p_[4] = {0.0, 0.0, 0.0, 0.0};
};

}  // namespace avc::speed
