#include "avc/speed/kalman_cv.hpp"

#include <cmath>

namespace avc::speed {

void ConstantVelocityKalman::reset(double v0_mps) {
  const double sv = cfg_.initial_speed_sigma_mps > 0.0 ? cfg_.initial_speed_sigma_mps : cfg_.measurement_sigma_mps;
  x_[0] = 0.0;
  x_[1] = v0_mps;
  p_[0] = cfg_.initial_pos_sigma_m * cfg_.initial_pos_sigma_m;
  p_[1] = 0.0;
  p_[2] = 0.0;
  p_[3] = sv * sv;
  initialized_ = true;
}

void ConstantVelocityKalman::predict(double dt) {
  if (!initialized_ || !(dt > 0.0)) return;
  // x = F x (eq. 1)
  x_[0] += dt * x_[1];
  // P = F P F' + Q with F = [[1, dt], [0, 1]]
  const double p00 = p_[0], p01 = p_[1], p10 = p_[2], p11 = p_[3];
  const double fp00 = p00 + dt * p10, fp01 = p01 + dt * p11;  // (F P) row 0
  const double q = cfg_.process_noise_q;
  const double dt2 = dt * dt, dt3 = dt2 * dt;
  p_[0] = fp00 + fp01 * dt + q * dt3 / 3.0;
  p_[1] = fp01 + q * dt2 / 2.0;
  p_[2] = p10 + dt * p11 + q * dt2 / 2.0;
  p_[3] = p11 + q * dt;
}

void ConstantVelocityKalman::update(double z) {
  if (!initialized_) {
    reset(z);
    return;
  }
  // H = [0 1]: innovation on the speed only.
  const double r = cfg_.measurement_sigma_mps * cfg_.measurement_sigma_mps;
  const double s = p_[3] + r;
  if (!(s > 0.0)) return;
  const double k0 = p_[1] / s, k1 = p_[3] / s;
  const double y = z - x_[1];
  x_[0] += k0 * y;
  x_[1] += k1 * y;
  // P = (I - K H) P
  const double p10 = p_[2], p11 = p_[3];
  p_[0] -= k0 * p10;
  p_[1] -= k0 * p11;
  p_[2] -= k1 * p10;
  p_[3] -= k1 * p11;
  // keep P symmetric against rounding
  const double sym = 0.5 * (p_[1] + p_[2]);
  p_[1] = sym;
  p_[2] = sym;
}

void ConstantVelocityKalman::step(double dt, double z) {
  if (!initialized_) {
    reset(z);
    return;
  }
  predict(dt);
  update(z);
}

double ConstantVelocityKalman::speed_sigma_mps() const { return p_[3] > 0.0 ? std::sqrt(p_[3]) : 0.0; }

}  // namespace avc::speed
