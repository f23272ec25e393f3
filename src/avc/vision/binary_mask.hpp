// Allocation-free binary-mask stages of the speed estimator: square-kernel morphology (open,
// close) and 8-connected blob labelling with area, bounding box and centroid. OpenCV's
// morphologyEx and connectedComponentsWithStats allocate their working buffers on every call;
// these use buffers sized at configure() (style G7). Masks hold 0 or 255 (the morphology takes
// AND / OR of the bytes; the labeller accepts any non-zero byte as set).
#pragma once
#include <cstddef>
#include <cstdint>
#include <span>

#include "avc/common/fixed_vector.hpp"
#include "avc/common/status.hpp"

namespace avc::vision {

/// A view of an 8-bit mask (not owning).
struct MaskView {
  std::uint8_t* data = nullptr;
  int width = 0;
  int height = 0;
  std::size_t stride = 0;  ///< bytes per row
  std::uint8_t* row(int y) const { return data + static_cast<std::size_t>(y) * stride; }
  /// The sub-rectangle [x, x+w) x [y, y+h) (caller keeps it inside).
  MaskView sub(int x, int y, int w, int h) const { return {row(y) + x, w, h, stride}; }
};
struct ConstMaskView {
  const std::uint8_t* data = nullptr;
  int width = 0;
  int height = 0;
  std::size_t stride = 0;
  ConstMaskView() = default;
  ConstMaskView(const std::uint8_t* d, int w, int h, std::size_t s) : data(d), width(w), height(h), stride(s) {}
  ConstMaskView(const MaskView& m) : data(m.data), width(m.width), height(m.height), stride(m.stride) {}  // NOLINT
  const std::uint8_t* row(int y) const { return data + static_cast<std::size_t>(y) * stride; }
};

/// Binary erosion / dilation of a 0/255 mask with a k x k square (k odd), separable: a
/// horizontal and a vertical pass of AND (erosion) or OR (dilation) over the window. Pixels
/// outside the image neither set (dilation) nor clear (erosion) anything.
class BinaryMorphology {
 public:
  /// Allocates scratch for images up to width x height.
  void configure(int max_width, int max_height);
  static constexpr int kMaxRadius = 32;  ///< k <= 2 kMaxRadius + 1
  /// out may not alias in. k = 1 copies. Views must fit the configured size; k is clamped to
  /// 2 kMaxRadius + 1.
  void erode(ConstMaskView in, MaskView out, int k);
  void dilate(ConstMaskView in, MaskView out, int k);
  /// Opening (erode, dilate) removes specks smaller than k; closing (dilate, erode) fills gaps.
  void open(ConstMaskView in, MaskView out, int k);
  void close(ConstMaskView in, MaskView out, int k);

 private:
  void pass_h(ConstMaskView in, MaskView out, int r, bool erode);
  void pass_v(ConstMaskView in, MaskView out, int r, bool erode);
  MaskView scratch(FixedVector<std::uint8_t>& buf, int w, int h) {
    return {buf.data(), w, h, static_cast<std::size_t>(max_width_)};
  }
  int max_width_ = 0, max_height_ = 0;
  FixedVector<std::uint8_t> a_, b_;
  FixedVector<std::uint8_t> line_a_, line_b_, tall_a_, tall_b_;  ///< padded lines for the passes
  FixedVector<bool> clear_a_, clear_b_;                           ///< per row of tall_*: all 0 (not stored)
};

struct Blob {
  int x0 = 0, y0 = 0, x1 = 0, y1 = 0;  ///< bounding box [x0, x1) x [y0, y1) (px)
  int area = 0;                        ///< pixels
  float cx = 0.f, cy = 0.f;            ///< centroid (px)
  std::uint32_t root = 0;              ///< internal component id
};

/// 8-connected components of a mask by run-length union-find (Rosenfeld & Pfaltz's two-pass
/// labelling on runs). Keeps the `max_blobs` largest components with area >= min_area.
class BlobLabeler {
 public:
  void configure(int max_width, int max_height, std::size_t max_blobs);
  /// Labels `mask`. Blobs beyond max_blobs (the smallest ones) are counted in dropped().
  void label(ConstMaskView mask, int min_area_px);
  std::span<const Blob> blobs() const { return blobs_.span(); }
  /// Index in blobs() of the kept blob containing pixel (x, y), or -1.
  int blob_at(int x, int y) const;
  /// Sets the pixels of blob `i` to 255 in `out` (same geometry as the labelled mask).
  void paint(std::size_t i, MaskView out) const;
  /// Components found in the last label() (any area).
  std::size_t components() const { return components_; }
  std::uint64_t dropped() const { return dropped_; }

 private:
  struct Run {
    std::uint16_t y, x0, x1;  ///< [x0, x1) on row y
    std::uint32_t parent;
  };
  std::uint32_t find(std::uint32_t i);
  int width_ = 0, height_ = 0;
  FixedVector<Run> runs_;
  FixedVector<std::uint32_t> row_first_;  ///< first run of each row; [height] = end
  FixedVector<std::int32_t> area_, bx0_, by0_, bx1_, by1_;
  FixedVector<std::int64_t> sx_, sy_;
  FixedVector<Blob> blobs_;
  std::size_t components_ = 0;
  std::uint64_t dropped_ = 0;
};

}  // namespace avc::vision
