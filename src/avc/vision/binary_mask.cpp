#include "avc/vision/binary_mask.hpp"

#include <algorithm>
#include <cstring>

namespace avc::vision {

// ---------------------------------------------------------------------------------------------
// Morphology

void BinaryMorphology::configure(int max_width, int max_height) {
  max_width_ = max_width;
  max_height_ = max_height;
  const auto n = static_cast<std::size_t>(max_width) * static_cast<std::size_t>(max_height);
  a_.reserve_exact(n);
  b_.reserve_exact(n);
  (void)a_.resize(n);
  (void)b_.resize(n);
  const auto line = static_cast<std::size_t>(max_width + 2 * kMaxRadius);
  const std::size_t tall = static_cast<std::size_t>(max_width) * static_cast<std::size_t>(max_height + 2 * kMaxRadius);
  for (FixedVector<std::uint8_t>* v : {&line_a_, &line_b_}) {
    v->reserve_exact(line);
    (void)v->resize(line);
  }
  for (FixedVector<std::uint8_t>* v : {&tall_a_, &tall_b_}) {
    v->reserve_exact(tall);
    (void)v->resize(tall);
  }
  for (FixedVector<bool>* v : {&clear_a_, &clear_b_}) {
    v->reserve_exact(static_cast<std::size_t>(max_height + 2 * kMaxRadius));
    (void)v->resize(static_cast<std::size_t>(max_height + 2 * kMaxRadius));
  }
}

// Both passes take the min (erosion) or max (dilation) of 0/255 bytes over a 1-D window of
// L = 2r + 1 as AND or OR. The line is padded with r bytes of the operation's identity at both
// ends (so windows clipped at the border come out as if clipped), then combined by doubling:
// t_2c[i] = t_c[i] op t_c[i + c] until 2c > L, and out[i] = t_c[i] op t_c[i + L - c] (the two
// windows of c overlap and cover L; op is idempotent). log2(L) + 1 byte passes instead of L - 1
// (9 x 9: 4 instead of 8), each a byte loop the compiler vectorizes; exact.
// Clear rows (all 0: most rows of a foreground mask) are skipped: a clear row stays clear in the
// horizontal pass, and the vertical pass keeps a flag per (partial) row so that a window over a
// clear row is not combined (erosion: clear; dilation: the other operand). Exact as well.
namespace {
void combine(const std::uint8_t* __restrict a, const std::uint8_t* __restrict b, std::uint8_t* __restrict out,
             std::size_t n, bool erode) {
  if (erode) {
    for (std::size_t i = 0; i < n; ++i) out[i] = a[i] & b[i];
  } else {
    for (std::size_t i = 0; i < n; ++i) out[i] = a[i] | b[i];
  }
}

bool row_clear(const std::uint8_t* p, std::size_t n) {
  std::uint8_t acc = 0;
  for (std::size_t i = 0; i < n; ++i) acc |= p[i];  // vectorized: OR of 16 bytes a step
  return acc == 0;
}

// One step of the vertical doubling with clear flags: out = a op b, clear(out) set.
void combine_rows(const std::uint8_t* a, bool ca, const std::uint8_t* b, bool cb, std::uint8_t* out, bool* cout,
                  std::size_t n, bool erode) {
  if (erode ? (ca || cb) : (ca && cb)) {
    *cout = true;  // out's bytes are not written: readers look at the flag first
    return;
  }
  *cout = false;
  if (!erode && (ca || cb)) {
    std::memcpy(out, ca ? b : a, n);
    return;
  }
  combine(a, b, out, n, erode);
}
}  // namespace

void BinaryMorphology::pass_h(ConstMaskView in, MaskView out, int r, bool erode) {
  const int w = in.width, L = 2 * r + 1;
  const std::uint8_t ident = erode ? 255 : 0;
  const auto padded = static_cast<std::size_t>(w + 2 * r), uw = static_cast<std::size_t>(w);
  std::uint8_t* t0 = line_a_.data();
  std::uint8_t* t1 = line_b_.data();
  for (int y = 0; y < in.height; ++y) {
    if (row_clear(in.row(y), uw)) {  // clear in, clear out (erosion and dilation)
      std::memset(out.row(y), 0, uw);
      continue;
    }
    std::memset(t0, ident, static_cast<std::size_t>(r));
    std::memcpy(t0 + r, in.row(y), uw);
    std::memset(t0 + r + w, ident, static_cast<std::size_t>(r));
    std::uint8_t* cur = t0;
    std::uint8_t* next = t1;
    std::size_t c = 1;
    for (; 2 * c <= static_cast<std::size_t>(L); c *= 2) {
      combine(cur, cur + c, next, padded - 2 * c + 1, erode);
      std::swap(cur, next);
    }
    combine(cur, cur + (static_cast<std::size_t>(L) - c), out.row(y), uw, erode);
  }
}

void BinaryMorphology::pass_v(ConstMaskView in, MaskView out, int r, bool erode) {
  const int w = in.width, h = in.height, L = 2 * r + 1;
  const std::uint8_t ident = erode ? 255 : 0;
  const auto stride = static_cast<std::size_t>(max_width_), uw = static_cast<std::size_t>(w);
  const int rows = h + 2 * r;
  std::uint8_t* cur = tall_a_.data();
  std::uint8_t* next = tall_b_.data();
  bool* ccur = clear_a_.data();
  bool* cnext = clear_b_.data();
  for (int i = 0; i < r; ++i) {  // padding: the identity (clear for dilation)
    for (const int row : {i, r + h + i}) {
      ccur[row] = !erode;
      if (erode) std::memset(cur + static_cast<std::size_t>(row) * stride, ident, uw);
    }
  }
  for (int y = 0; y < h; ++y) {
    ccur[r + y] = row_clear(in.row(y), uw);
    if (!ccur[r + y]) std::memcpy(cur + static_cast<std::size_t>(r + y) * stride, in.row(y), uw);
  }
  int c = 1;
  for (; 2 * c <= L; c *= 2) {
    for (int i = 0; i + 2 * c <= rows; ++i) {
      combine_rows(cur + static_cast<std::size_t>(i) * stride, ccur[i], cur + static_cast<std::size_t>(i + c) * stride,
                   ccur[i + c], next + static_cast<std::size_t>(i) * stride, &cnext[i], uw, erode);
    }
    std::swap(cur, next);
    std::swap(ccur, cnext);
  }
  for (int y = 0; y < h; ++y) {
    bool clear = false;
    combine_rows(cur + static_cast<std::size_t>(y) * stride, ccur[y], cur + static_cast<std::size_t>(y + L - c) * stride,
                 ccur[y + L - c], out.row(y), &clear, uw, erode);
    if (clear) std::memset(out.row(y), 0, uw);
  }
}

void BinaryMorphology::erode(ConstMaskView in, MaskView out, int k) {
  const MaskView a = scratch(a_, in.width, in.height);
  pass_h(in, a, std::min(k / 2, kMaxRadius), true);
  pass_v(a, out, std::min(k / 2, kMaxRadius), true);
}

void BinaryMorphology::dilate(ConstMaskView in, MaskView out, int k) {
  const MaskView a = scratch(a_, in.width, in.height);
  pass_h(in, a, std::min(k / 2, kMaxRadius), false);
  pass_v(a, out, std::min(k / 2, kMaxRadius), false);
}

void BinaryMorphology::open(ConstMaskView in, MaskView out, int k) {
  const MaskView b = scratch(b_, in.width, in.height);
  erode(in, b, k);
  dilate(b, out, k);
}

void BinaryMorphology::close(ConstMaskView in, MaskView out, int k) {
  const MaskView b = scratch(b_, in.width, in.height);
  dilate(in, b, k);
  erode(b, out, k);
}

// ---------------------------------------------------------------------------------------------
// Labelling

void BlobLabeler::configure(int max_width, int max_height, std::size_t max_blobs) {
  width_ = max_width;
  height_ = max_height;
  // At most ceil(w / 2) runs per row (runs are separated by at least one clear pixel).
  const std::size_t max_runs = static_cast<std::size_t>(max_height) * static_cast<std::size_t>((max_width + 1) / 2);
  runs_.reserve_exact(max_runs);
  row_first_.reserve_exact(static_cast<std::size_t>(max_height) + 1);
  for (auto* v : {&area_, &bx0_, &by0_, &bx1_, &by1_}) {
    v->reserve_exact(max_runs);
    (void)v->resize(max_runs);
  }
  sx_.reserve_exact(max_runs);
  sy_.reserve_exact(max_runs);
  (void)sx_.resize(max_runs);
  (void)sy_.resize(max_runs);
  blobs_.reserve_exact(max_blobs);
}

namespace {
// From x, skips whole 8-byte words of `value` (0 or 255): most of a mask row is clear, and a
// set run of a 0/255 mask is all 255 (any other non-zero byte ends the skip, the byte loop
// after it decides).
int skip_words(const std::uint8_t* s, int x, int w, std::uint8_t value) {
  const std::uint64_t all = value ? ~std::uint64_t{0} : 0;
  while (x + 8 <= w) {
    std::uint64_t v;
    std::memcpy(&v, s + x, sizeof v);
    if (v != all) break;
    x += 8;
  }
  return x;
}
}  // namespace

std::uint32_t BlobLabeler::find(std::uint32_t i) {
  while (runs_[i].parent != i) {
    runs_[i].parent = runs_[runs_[i].parent].parent;  // path halving
    i = runs_[i].parent;
  }
  return i;
}

void BlobLabeler::label(ConstMaskView mask, int min_area_px) {
  runs_.clear();
  row_first_.clear();
  blobs_.clear();
  components_ = 0;
  const int w = std::min(mask.width, width_), h = std::min(mask.height, height_);
  std::uint32_t prev_begin = 0, prev_end = 0;
  for (int y = 0; y < h; ++y) {
    (void)row_first_.push_back(static_cast<std::uint32_t>(runs_.size()));
    const std::uint8_t* s = mask.row(y);
    const auto cur_begin = static_cast<std::uint32_t>(runs_.size());
    int x = 0;
    std::uint32_t p = prev_begin;
    while (x < w) {
      x = skip_words(s, x, w, 0);
      while (x < w && s[x] == 0) ++x;
      if (x >= w) break;
      const int x0 = x;
      x = skip_words(s, x, w, 255);
      while (x < w && s[x] != 0) ++x;
      const auto idx = static_cast<std::uint32_t>(runs_.size());
      (void)runs_.push_back(
          Run{static_cast<std::uint16_t>(y), static_cast<std::uint16_t>(x0), static_cast<std::uint16_t>(x), idx});
      // 8-connected with a run of the row above when x0 <= p.x1 and p.x0 <= x1 (x1 exclusive).
      while (p < prev_end && runs_[p].x1 < x0) ++p;
      for (std::uint32_t q = p; q < prev_end && runs_[q].x0 <= x; ++q) {
        const std::uint32_t a = find(q), b = find(idx);
        if (a != b) runs_[std::max(a, b)].parent = std::min(a, b);
      }
    }
    prev_begin = cur_begin;
    prev_end = static_cast<std::uint32_t>(runs_.size());
  }
  (void)row_first_.push_back(static_cast<std::uint32_t>(runs_.size()));

  // Statistics per root (roots have parent == self; unions always point to the smaller index,
  // so a root comes before every run of its component).
  const auto n = static_cast<std::uint32_t>(runs_.size());
  for (std::uint32_t i = 0; i < n; ++i) {
    const std::uint32_t r = find(i);
    runs_[i].parent = r;  // flatten: every run points at its root from here on
    const Run& run = runs_[i];
    const int len = run.x1 - run.x0;
    if (r == i) {
      ++components_;
      area_[r] = 0;
      bx0_[r] = run.x0;
      bx1_[r] = run.x1;
      by0_[r] = run.y;
      by1_[r] = run.y + 1;
      sx_[r] = 0;
      sy_[r] = 0;
    }
    area_[r] += len;
    bx0_[r] = std::min<std::int32_t>(bx0_[r], run.x0);
    bx1_[r] = std::max<std::int32_t>(bx1_[r], run.x1);
    by1_[r] = std::max<std::int32_t>(by1_[r], run.y + 1);
    // sum of x over [x0, x1) = len * (x0 + x1 - 1) / 2, kept doubled to stay integral
    sx_[r] += static_cast<std::int64_t>(len) * (run.x0 + run.x1 - 1);
    sy_[r] += static_cast<std::int64_t>(len) * 2 * run.y;
  }
  // Keep the largest max_blobs components with area >= min_area, sorted by area (descending).
  for (std::uint32_t i = 0; i < n; ++i) {
    if (runs_[i].parent != i || area_[i] < min_area_px) continue;
    Blob b;
    b.x0 = bx0_[i];
    b.y0 = by0_[i];
    b.x1 = bx1_[i];
    b.y1 = by1_[i];
    b.area = area_[i];
    b.cx = static_cast<float>(static_cast<double>(sx_[i]) / (2.0 * area_[i]));
    b.cy = static_cast<float>(static_cast<double>(sy_[i]) / (2.0 * area_[i]));
    b.root = i;
    if (blobs_.full()) {
      ++dropped_;
      if (blobs_.empty() || blobs_.back().area >= b.area) continue;
      blobs_.pop_back();
    }
    (void)blobs_.push_back(b);
    for (std::size_t k = blobs_.size() - 1; k > 0 && blobs_[k - 1].area < blobs_[k].area; --k) {
      std::swap(blobs_[k - 1], blobs_[k]);
    }
  }
}

int BlobLabeler::blob_at(int x, int y) const {
  if (y < 0 || x < 0 || static_cast<std::size_t>(y) + 1 >= row_first_.size()) return -1;
  std::uint32_t lo = row_first_[static_cast<std::size_t>(y)], hi = row_first_[static_cast<std::size_t>(y) + 1];
  while (lo < hi) {  // first run with x1 > x
    const std::uint32_t mid = (lo + hi) / 2;
    if (runs_[mid].x1 <= x)
      lo = mid + 1;
    else
      hi = mid;
  }
  if (lo >= row_first_[static_cast<std::size_t>(y) + 1] || runs_[lo].x0 > x) return -1;
  // The root of a run: follow parents (const; the tree was flattened by label()'s find pass).
  std::uint32_t r = lo;
  while (runs_[r].parent != r) r = runs_[r].parent;
  for (std::size_t i = 0; i < blobs_.size(); ++i) {
    if (blobs_[i].root == r) return static_cast<int>(i);
  }
  return -1;
}

void BlobLabeler::paint(std::size_t i, MaskView out) const {
  const Blob& b = blobs_[i];
  for (int y = b.y0; y < b.y1; ++y) {
    for (std::uint32_t k = row_first_[static_cast<std::size_t>(y)]; k < row_first_[static_cast<std::size_t>(y) + 1];
         ++k) {
      const Run& run = runs_[k];
      std::uint32_t r = k;
      while (runs_[r].parent != r) r = runs_[r].parent;
      if (r == b.root) std::memset(out.row(y) + run.x0, 255, static_cast<std::size_t>(run.x1 - run.x0));
    }
  }
}

}  // namespace avc::vision
