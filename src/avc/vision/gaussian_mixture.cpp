#include "avc/vision/gaussian_mixture.hpp"

#include <algorithm>
#include <cfloat>
#include <cmath>
#include <cstring>

#if defined(__aarch64__) && defined(__ARM_NEON)
#include <arm_neon.h>  // horizontal max only (any, max_lane); the rest is portable vector code
#endif

namespace avc::vision {

namespace {

// 4 lanes of float / int32 (GCC and Clang vector extensions: NEON on aarch64, SSE on x86-64).
using v4f = GaussianMixtureBackground::v4f;
using v4i = GaussianMixtureBackground::v4i;
using v4u8 = std::uint8_t __attribute__((vector_size(4)));
using v2u64 = std::uint64_t __attribute__((vector_size(16)));
constexpr int kLanes = 4;

inline v4f load(const float* p) {
  v4f v;
  std::memcpy(&v, p, sizeof v);
  return v;
}
inline void store(float* p, v4f v) { std::memcpy(p, &v, sizeof v); }
inline v4f splat(float f) { return v4f{f, f, f, f}; }
inline v4i splat(std::int32_t i) { return v4i{i, i, i, i}; }
#if defined(__aarch64__) && defined(__ARM_NEON)
// One horizontal instruction on NEON (umaxv / smaxv) instead of lane moves.
inline bool any(v4i m) {
  uint32x4_t u;
  std::memcpy(&u, &m, sizeof u);
  return vmaxvq_u32(u) != 0;
}
inline std::int32_t max_lane(v4i v) {
  int32x4_t s;
  std::memcpy(&s, &v, sizeof s);
  return vmaxvq_s32(s);
}
#else
inline bool any(v4i m) {
  const v2u64 u = reinterpret_cast<v2u64>(m);
  return (u[0] | u[1]) != 0;
}
inline std::int32_t max_lane(v4i v) { return std::max(std::max(v[0], v[1]), std::max(v[2], v[3])); }
#endif
inline v4f select(v4i m, v4f a, v4f b) { return m ? a : b; }
inline v4i select(v4i m, v4i a, v4i b) { return m ? a : b; }

// One mode of 4 pixels (the three planes at one offset).
struct Mode4 {
  v4f w, var, mean;
};

}  // namespace

Status GaussianMixtureBackground::configure(int width, int height, const MixtureConfig& cfg) {
  if (width < 1 || height < 1 || width > 8192 || height > 8192) return Status::InvalidArgument;
  if (cfg.mixtures < 1 || cfg.mixtures > 8 || cfg.history < 1 || !(cfg.var_threshold > 0.f)) {
    return Status::InvalidArgument;
  }
  cfg_ = cfg;
  width_ = width;
  height_ = height;
  stride_ = (width + kLanes - 1) / kLanes * kLanes;
  plane_size_ = static_cast<std::size_t>(stride_) * static_cast<std::size_t>(height);
  const std::size_t n = 3 * plane_size_ * static_cast<std::size_t>(cfg.mixtures);
  model_.reserve_exact(n);
  (void)model_.resize(n);
  modes_.reserve_exact(plane_size_);
  (void)modes_.resize(plane_size_);
  row_.reserve_exact(static_cast<std::size_t>(stride_));
  (void)row_.resize(static_cast<std::size_t>(stride_));
  row_mask_.reserve_exact(static_cast<std::size_t>(stride_));
  (void)row_mask_.resize(static_cast<std::size_t>(stride_));
  frames_ = 0;
  return Status::Ok;
}

std::size_t GaussianMixtureBackground::model_bytes() const {
  return 3 * plane_size_ * static_cast<std::size_t>(cfg_.mixtures) * sizeof(float) + plane_size_;
}

void GaussianMixtureBackground::reset_model() {
  std::memset(modes_.data(), 0, plane_size_);
  std::memset(model_.data(), 0, model_.size() * sizeof(float));
}

void GaussianMixtureBackground::apply(ConstMaskView image, MaskView mask, double learning_rate) {
  // OpenCV's rule: a new model on the first frame or for a learning rate >= 1; automatic rate
  // 1 / min(2 n, history) with n counting this frame (also for the first frame of a model).
  if (frames_ == 0 || learning_rate >= 1.0) {
    reset_model();
    frames_ = 0;
  }
  ++frames_;
  const double lr = learning_rate >= 0.0 && frames_ > 1
                        ? learning_rate
                        : 1.0 / static_cast<double>(std::min<std::uint64_t>(2 * frames_, static_cast<std::uint64_t>(cfg_.history)));
  const Rates r{static_cast<float>(lr), 1.f - static_cast<float>(lr), static_cast<float>(-lr * cfg_.complexity_reduction)};
  for (int y = 0; y < height_; ++y) {
    load_row(image, y);
    // straight into the mask row when it needs no padding (a width divisible by 4)
    std::uint8_t* out = width_ == stride_ ? mask.row(y) : row_mask_.data();
    update_row(y, r, out);
    if (out != mask.row(y)) std::memcpy(mask.row(y), out, static_cast<std::size_t>(width_));
  }
}

void GaussianMixtureBackground::classify(ConstMaskView image, MaskView mask) {
  for (int y = 0; y < height_; ++y) {
    if (frames_ == 0) {
      std::memset(mask.row(y), 255, static_cast<std::size_t>(width_));
      continue;
    }
    load_row(image, y);
    std::uint8_t* out = width_ == stride_ ? mask.row(y) : row_mask_.data();
    classify_row(y, out);
    if (out != mask.row(y)) std::memcpy(mask.row(y), out, static_cast<std::size_t>(width_));
  }
}

void GaussianMixtureBackground::load_row(ConstMaskView image, int y) {
  const std::uint8_t* s = image.row(y);
  float* f = row_.data();
  for (int x = 0; x < width_; ++x) f[x] = static_cast<float>(s[x]);
  for (int x = width_; x < stride_; ++x) f[x] = 0.f;
}

// One row, 4 pixels at a time. Per pixel, as OpenCV's MOG2Invoker: the modes in order of
// weight; each weight decays (w = (1 - a) w - a CT); the first mode within Tg variances takes
// the sample (weight + a, mean and variance updated) and moves up to keep the order; a pixel
// within Tb variances of a mode while the heavier modes weigh less than TB is background; a
// mode whose weight falls below a CT is pruned; weights are renormalized; a sample no mode
// takes starts a new mode (replacing the weakest when all are used). The move of the mode that
// took the sample is made after all modes are updated: the modes after it are not affected by
// it, and those before it are final by then, so the result is the same.
void GaussianMixtureBackground::update_row(int y, const Rates& r, std::uint8_t* out) {
  switch (cfg_.mixtures) {
    case 1: return update_row_k<1>(y, r, out);
    case 2: return update_row_k<2>(y, r, out);
    case 3: return update_row_k<3>(y, r, out);
    case 4: return update_row_k<4>(y, r, out);
    case 5: return update_row_k<5>(y, r, out);
    case 6: return update_row_k<6>(y, r, out);
    case 7: return update_row_k<7>(y, r, out);
    default: return update_row_k<8>(y, r, out);
  }
}

namespace {

// The model of 4 pixels: K modes of (weight, variance, mean) x 4 lanes, 48 bytes per mode.
// (Accessed as vectors with the alignment of a float: FixedVector's storage promises no more.)
using v4f_u = float __attribute__((vector_size(16), aligned(4)));
constexpr int kModeFloats = 3 * kLanes;
inline v4f_u& W(float* b, int k) { return *reinterpret_cast<v4f_u*>(b + k * kModeFloats); }
inline v4f_u& V(float* b, int k) { return *reinterpret_cast<v4f_u*>(b + k * kModeFloats + kLanes); }
inline v4f_u& M(float* b, int k) { return *reinterpret_cast<v4f_u*>(b + k * kModeFloats + 2 * kLanes); }

// Moves the carried mode of each lane whose `start` is j (-1: none) up to its place: past
// every mode above it that is not heavier than `key` (OpenCV's "while !(key < weight above)").
template <int K>
inline void move_up(float* b, v4i start, int j_max, const Mode4& carry, v4f key) {
  v4i moving = splat(0);
  for (int j = K - 1; j >= 1; --j) {
    if (j > j_max) continue;
    moving |= start == splat(j);
    const v4f wa = W(b, j - 1);
    const v4i step = moving & ~(key < wa);
    const v4i place = moving & ~step;
    W(b, j) = select(step, wa, select(place, carry.w, W(b, j)));
    V(b, j) = select(step, V(b, j - 1), select(place, carry.var, V(b, j)));
    M(b, j) = select(step, M(b, j - 1), select(place, carry.mean, M(b, j)));
    moving = step;
  }
  moving |= start == splat(0);
  W(b, 0) = select(moving, carry.w, W(b, 0));
  V(b, 0) = select(moving, carry.var, V(b, 0));
  M(b, 0) = select(moving, carry.mean, M(b, 0));
}

// OpenCV's detectShadowGMM for one channel: a background mode (in order, while the heavier
// ones weigh at most TB) of which the pixel is a darker version, tau <= x / mean <= 1. The
// colour distortion test it then makes, |a mean - x|^2 < Tb var a^2, holds for one channel
// (a mean = x up to rounding, against at least Tb var_min tau^2).
bool shadow(const MixtureConfig& c, const float* b, int lane, float x, int nmodes) {
  float t_weight = 0.f;
  for (int k = 0; k < nmodes; ++k) {
    const float* mode = b + k * kModeFloats;
    const float mean = mode[2 * kLanes + lane];
    const float num = x * mean, den = mean * mean;
    if (den == 0.f) return false;
    if (num <= den && num >= c.shadow_tau * den) return true;
    t_weight += mode[lane];
    if (t_weight > c.background_ratio) return false;
  }
  return false;
}

}  // namespace

// The 4 mask bytes of a block with a pixel that is not background: 0 background, else
// shadow_value or 255.
void GaussianMixtureBackground::write_mask(const float* b, v4f x, v4i nm, v4i bg, std::uint8_t* out) const {
  for (int l = 0; l < kLanes; ++l) {
    std::uint8_t m = 0;
    if (!bg[l]) m = cfg_.detect_shadows && shadow(cfg_, b, l, x[l], nm[l]) ? cfg_.shadow_value : 255;
    out[l] = m;
  }
}

// One row, 4 pixels at a time. Per pixel, as OpenCV's MOG2Invoker: the modes in order of
// weight; each weight decays (w = (1 - a) w - a CT); the first mode within Tg variances takes
// the sample (weight + a, mean and variance updated) and moves up to keep the order; a pixel
// within Tb variances of a mode while the heavier modes weigh less than TB is background; a
// mode whose weight falls below a CT is pruned; weights are renormalized; a sample no mode
// takes starts a new mode (replacing the weakest when all are used). The move of the mode that
// took the sample is made after all modes are updated: the modes after it are not affected by
// it, and those before it are final by then, so the result is the same.
template <int K>
void GaussianMixtureBackground::update_row_k(int y, const Rates& r, std::uint8_t* out) {
  const v4f alpha = splat(r.alpha), alpha1 = splat(r.alpha1), prune = splat(r.prune);
  const v4f neg_prune = splat(-r.prune);
  const v4f Tb = splat(cfg_.var_threshold), TB = splat(cfg_.background_ratio), Tg = splat(cfg_.var_threshold_gen);
  const v4f vmin = splat(std::min(cfg_.var_min, cfg_.var_max)), vmax = splat(std::max(cfg_.var_min, cfg_.var_max));
  const v4f zero = splat(0.f), one = splat(1.f), var_init = splat(cfg_.var_init);
  const v4i learns = splat(r.alpha > 0.f ? -1 : 0);
  const std::size_t row0 = static_cast<std::size_t>(y) * static_cast<std::size_t>(stride_);
  std::uint8_t* modes = modes_.data() + row0;
  float* b = model_.data() + row0 / kLanes * K * kModeFloats;
  for (int x0 = 0; x0 < stride_; x0 += kLanes, b += K * kModeFloats) {
    const v4f x = load(row_.data() + x0);
    v4u8 n8;
    std::memcpy(&n8, modes + x0, sizeof n8);
    v4i nm = __builtin_convertvector(n8, v4i);
    const int n_max = max_lane(nm);
    v4i fits = splat(0), bg = splat(0), match_at = splat(-1);
    v4f total = zero;
    for (int k = 0; k < K; ++k) {
      if (k >= n_max) break;
      const v4i active = splat(k) < nm;
      const v4f wk = W(b, k);
      v4f w = alpha1 * wk + prune;
      const v4i check = active & ~fits;
      if (any(check)) {
        const v4f vk = V(b, k), mk = M(b, k);
        const v4f d = mk - x;
        const v4f dist2 = d * d;
        bg |= check & (total < TB) & (dist2 < Tb * vk);
        const v4i match = check & (dist2 < Tg * vk);
        if (any(match)) {
          const v4f wfit = w + alpha;
          const v4f kk = alpha / wfit;
          M(b, k) = select(match, mk - kk * d, mk);
          v4f vnew = vk + kk * (dist2 - vk);
          vnew = select(vnew < vmin, vmin, vnew);  // MAX(varnew, varMin), then MIN(varnew, varMax)
          vnew = select(vmax < vnew, vmax, vnew);
          V(b, k) = select(match, vnew, vk);
          w = select(match, wfit, w);
          fits |= match;
          match_at = select(match, splat(k), match_at);
        }
      }
      const v4i pruned = active & (w < neg_prune);
      w = select(pruned, zero, w);
      nm += pruned;  // -1 where pruned
      W(b, k) = select(active, w, wk);
      total += select(active, w, zero);
    }
    // The mode that took the sample moves up past lighter modes before it.
    const int move_max = max_lane(match_at);
    if (move_max > 0) {
      Mode4 carry{zero, zero, zero};
      for (int k = 0; k < K; ++k) {  // the matched mode of each lane
        if (k > move_max) break;
        const v4i here = match_at == splat(k);
        carry = {select(here, W(b, k), carry.w), select(here, V(b, k), carry.var), select(here, M(b, k), carry.mean)};
      }
      move_up<K>(b, select(match_at > splat(0), match_at, splat(-1)), move_max, carry, carry.w);
    }
    // Renormalize (weights of 0 when nothing is left: the new mode below takes the sample).
    const v4f magnitude = select(total < zero, -total, total);
    const v4f inv = select(magnitude > splat(FLT_EPSILON), one / total, zero);
    const int n_after = max_lane(nm);
    for (int k = 0; k < K; ++k) {
      if (k >= n_after) break;
      W(b, k) = select(splat(k) < nm, W(b, k) * inv, W(b, k));
    }
    // A sample no mode took: a new mode (replacing the weakest if all are used), weight a (1
    // when it is the only one), the others scaled by 1 - a; it moves up past weights <= a.
    const v4i fresh = ~fits & learns;
    if (any(fresh)) {
      const v4i full = nm == splat(K);
      const v4i slot = select(full, splat(K - 1), nm);
      nm = select(fresh & ~full, nm + 1, nm);
      const Mode4 carry{select(nm == splat(1), one, alpha), var_init, x};
      for (int k = 0; k < K - 1; ++k) W(b, k) = select(fresh & (splat(k) < nm - 1), W(b, k) * alpha1, W(b, k));
      const v4i start = select(fresh, slot, splat(-1));
      move_up<K>(b, start, max_lane(start), carry, alpha);
    }
    const v4u8 n_out = __builtin_convertvector(nm, v4u8);
    std::memcpy(modes + x0, &n_out, sizeof n_out);
    if (any(~bg)) {
      write_mask(b, x, nm, bg, out + x0);
    } else {
      std::memset(out + x0, 0, kLanes);  // all 4 background (most blocks): no call
    }
  }
}

// The classification of update_row without the update: background when a mode within Tb
// variances comes before the heavier modes weigh TB, looking up to the first mode within Tg
// variances (the one an update would take the sample into); shadows as there.
void GaussianMixtureBackground::classify_row(int y, std::uint8_t* out) {
  const int K = cfg_.mixtures;
  const v4f Tb = splat(cfg_.var_threshold), TB = splat(cfg_.background_ratio), Tg = splat(cfg_.var_threshold_gen);
  const std::size_t row0 = static_cast<std::size_t>(y) * static_cast<std::size_t>(stride_);
  const std::uint8_t* modes = modes_.data() + row0;
  float* b = model_.data() + row0 / kLanes * static_cast<std::size_t>(K) * kModeFloats;
  for (int x0 = 0; x0 < stride_; x0 += kLanes, b += K * kModeFloats) {
    const v4f x = load(row_.data() + x0);
    v4u8 n8;
    std::memcpy(&n8, modes + x0, sizeof n8);
    const v4i nm = __builtin_convertvector(n8, v4i);
    v4i open = splat(0) < nm, bg = splat(0);
    v4f total = splat(0.f);
    for (int k = 0; k < K && any(open); ++k) {
      const v4f d = M(b, k) - x, vk = V(b, k);
      const v4f dist2 = d * d;
      bg |= open & (total < TB) & (dist2 < Tb * vk);
      open &= ~(dist2 < Tg * vk) & (splat(k + 1) < nm);
      total += W(b, k);
    }
    if (any(~bg)) {
      write_mask(b, x, nm, bg, out + x0);
    } else {
      std::memset(out + x0, 0, kLanes);  // all 4 background (most blocks): no call
    }
  }
}

}  // namespace avc::vision
