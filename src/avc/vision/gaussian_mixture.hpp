// Per-pixel adaptive Gaussian mixture background model for 8-bit grey images: the algorithm
// of OpenCV's BackgroundSubtractorMOG2 (Zivkovic 2004, Zivkovic & van der Heijden 2006), with
// the same parameters, update order, pruning and shadow test, so that its foreground masks
// match OpenCV's (tested against it, gaussian_mixture_test). Written for the board: OpenCV's
// loop is generic over channels and scalar (~190 aarch64 instructions per pixel); this one keeps
// the model per 4 pixels (weights, variances, means of each mode, 48 bytes) and updates 4 pixels
// at a time with portable GCC/Clang vector types (NEON on aarch64, SSE on x86-64), visiting only
// the modes the 4 pixels use. Allocation-free after configure(); no OpenCV.
#pragma once
#include <cstddef>
#include <cstdint>

#include "avc/common/fixed_vector.hpp"
#include "avc/common/status.hpp"
#include "avc/vision/binary_mask.hpp"

namespace avc::vision {

/// The model's parameters; the defaults are OpenCV's (createBackgroundSubtractorMOG2(500, 16,
/// true)).
struct MixtureConfig {
  int history = 500;              ///< frames; the automatic learning rate is 1 / min(2 n, history)
  float var_threshold = 16.f;     ///< Tb: squared Mahalanobis distance below which a pixel is background
  bool detect_shadows = true;     ///< a darker version of a background mode is marked shadow_value
  int mixtures = 5;               ///< Gaussians per pixel, 1..8
  float background_ratio = 0.9f;  ///< TB: the heaviest modes up to this weight are background
  float var_threshold_gen = 9.f;  ///< Tg: distance below which a pixel updates a mode
  float var_init = 15.f;          ///< variance of a new mode
  float var_min = 4.f, var_max = 75.f;
  float complexity_reduction = 0.05f;  ///< CT: prior that prunes weak modes
  float shadow_tau = 0.5f;             ///< a shadow is at most 1 / tau times darker
  std::uint8_t shadow_value = 127;
};

class GaussianMixtureBackground {
 public:
  /// 4 lanes of float / int32 (GCC and Clang vector extensions: NEON on aarch64, SSE on x86-64).
  using v4f = float __attribute__((vector_size(16)));
  using v4i = std::int32_t __attribute__((vector_size(16)));
  /// Allocates the model for width x height images. InvalidArgument for a bad size or config.
  Status configure(int width, int height, const MixtureConfig& cfg);
  /// Forget the model: the next apply() starts a new one. (OpenCV's MOG2 clear() is
  /// Algorithm's no-op; its model restarts only for a learning rate >= 1, as this one's.)
  void restart() { frames_ = 0; }
  /// Updates the model with `image` and writes the mask (0 background, shadow_value, 255
  /// foreground). learning_rate < 0: automatic; 0: classify without learning. Both views must
  /// be the configured size.
  void apply(ConstMaskView image, MaskView mask, double learning_rate);
  /// Writes the mask for `image` as apply() would classify it, without changing the model (for
  /// frames between updates; a frame before the first apply() is all foreground).
  void classify(ConstMaskView image, MaskView mask);
  std::uint64_t frames() const { return frames_; }
  /// Bytes of model state (the budget in docs/avcd.md).
  std::size_t model_bytes() const;

 private:
  struct Rates {
    float alpha, alpha1, prune;
  };
  void reset_model();
  void update_row(int y, const Rates& r, std::uint8_t* out);
  template <int K>
  void update_row_k(int y, const Rates& r, std::uint8_t* out);
  void load_row(ConstMaskView image, int y);
  void classify_row(int y, std::uint8_t* out);
  void write_mask(const float* b, v4f x, v4i nm, v4i bg, std::uint8_t* out) const;

  MixtureConfig cfg_{};
  int width_ = 0, height_ = 0, stride_ = 0;  ///< stride: width rounded up to the vector width
  std::size_t plane_size_ = 0;               ///< stride * height
  /// Per block of 4 pixels of a row, per mode: 4 weights, 4 variances, 4 means.
  FixedVector<float> model_;
  FixedVector<std::uint8_t> modes_;          ///< modes used per pixel
  FixedVector<float> row_;                   ///< one input row as float (padded with 0)
  FixedVector<std::uint8_t> row_mask_;       ///< one mask row (padded; used when width % 4 != 0)
  std::uint64_t frames_ = 0;
};

}  // namespace avc::vision
