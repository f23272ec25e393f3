// Binary-mask stages against brute-force oracles: square morphology against the per-pixel
// definition, run-based 8-connected labelling against a flood fill.
#include <gtest/gtest.h>

#include <algorithm>
#include <random>
#include <vector>

#include "avc/vision/binary_mask.hpp"
#include "support/alloc_counter.hpp"

namespace {

using namespace avc::vision;

std::vector<std::uint8_t> random_mask(int w, int h, double p, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::bernoulli_distribution on(p);
  std::vector<std::uint8_t> m(static_cast<std::size_t>(w) * h);
  for (auto& v : m) v = on(rng) ? 255 : 0;
  return m;
}

/// Oracle: out(x, y) = max (dilate) / min (erode) over the k x k window clipped to the image.
std::vector<std::uint8_t> brute(const std::vector<std::uint8_t>& in, int w, int h, int k, bool erode) {
  std::vector<std::uint8_t> out(in.size());
  const int r = k / 2;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      bool any = false, all = true;
      for (int dy = -r; dy <= r; ++dy)
        for (int dx = -r; dx <= r; ++dx) {
          const int xx = x + dx, yy = y + dy;
          if (xx < 0 || yy < 0 || xx >= w || yy >= h) continue;
          const bool v = in[static_cast<std::size_t>(yy) * w + xx] != 0;
          any = any || v;
          all = all && v;
        }
      out[static_cast<std::size_t>(y) * w + x] = (erode ? all : any) ? 255 : 0;
    }
  return out;
}

/// Dilation, erosion, opening and closing of `in` (w x h, k) against the oracle.
void expect_morphology_matches(BinaryMorphology& morph, const std::vector<std::uint8_t>& in, int w, int h, int k,
                               std::uint32_t seed) {
  std::vector<std::uint8_t> out(in.size(), 77);
  const ConstMaskView iv(in.data(), w, h, static_cast<std::size_t>(w));
  const MaskView ov{out.data(), w, h, static_cast<std::size_t>(w)};
  morph.dilate(iv, ov, k);
  EXPECT_EQ(out, brute(in, w, h, k, false)) << "dilate k=" << k << " seed=" << seed;
  morph.erode(iv, ov, k);
  EXPECT_EQ(out, brute(in, w, h, k, true)) << "erode k=" << k << " seed=" << seed;
  morph.open(iv, ov, k);
  EXPECT_EQ(out, brute(brute(in, w, h, k, true), w, h, k, false)) << "open k=" << k << " seed=" << seed;
  morph.close(iv, ov, k);
  EXPECT_EQ(out, brute(brute(in, w, h, k, false), w, h, k, true)) << "close k=" << k << " seed=" << seed;
}

TEST(BinaryMorphology, MatchesTheDefinition) {
  BinaryMorphology morph;
  morph.configure(80, 60);
  for (int k : {1, 3, 5, 7, 9, 13, 21, 65}) {  // 65 (the largest): wider than the 69-70 px images
    for (std::uint32_t seed : {1u, 2u, 3u}) {
      const int w = 67 + static_cast<int>(seed), h = 41 + static_cast<int>(seed);  // odd sizes, inside the maximum
      const auto in = random_mask(w, h, 0.3 + 0.2 * seed, seed * 11 + static_cast<std::uint32_t>(k));
      expect_morphology_matches(morph, in, w, h, k, seed);
    }
  }
}

// Foreground masks are mostly clear rows (the passes skip them): sparse specks, clear bands
// between filled ones, a full row, the first and last rows; every operation against the oracle.
TEST(BinaryMorphology, MasksWithClearRowsMatchTheDefinition) {
  BinaryMorphology morph;
  morph.configure(80, 60);
  for (int k : {1, 3, 5, 9, 13, 21}) {
    for (std::uint32_t seed : {4u, 5u, 6u, 7u}) {
      const int w = 64 + static_cast<int>(seed), h = 50 + static_cast<int>(seed);
      auto in = random_mask(w, h, seed % 2 ? 0.002 : 0.6, seed * 13 + static_cast<std::uint32_t>(k));
      for (int y = 0; y < h; ++y) {
        const bool clear = seed % 2 ? false : (y / (3 + static_cast<int>(seed))) % 2 == 1;  // bands of rows
        const bool full = y == static_cast<int>(seed) * 3;
        for (int x = 0; x < w; ++x) {
          std::uint8_t& v = in[static_cast<std::size_t>(y) * w + x];
          if (clear) v = 0;
          if (full) v = 255;
        }
      }
      expect_morphology_matches(morph, in, w, h, k, seed);
    }
  }
}

TEST(BinaryMorphology, WorksOnSubRectanglesWithAStride) {
  BinaryMorphology morph;
  morph.configure(50, 50);
  const auto big = random_mask(50, 50, 0.5, 9);
  std::vector<std::uint8_t> out(50 * 50, 77);
  const ConstMaskView sub(big.data() + 10 * 50 + 5, 20, 15, 50);
  morph.erode(sub, MaskView{out.data(), 50, 50, 50}.sub(5, 10, 20, 15), 3);
  std::vector<std::uint8_t> crop(20 * 15);
  for (int y = 0; y < 15; ++y)
    for (int x = 0; x < 20; ++x)
      crop[static_cast<std::size_t>(y) * 20 + x] = big[static_cast<std::size_t>(y + 10) * 50 + x + 5];
  const auto ref = brute(crop, 20, 15, 3, true);
  for (int y = 0; y < 50; ++y)
    for (int x = 0; x < 50; ++x) {
      const bool inside = x >= 5 && x < 25 && y >= 10 && y < 25;
      const std::uint8_t want = inside ? ref[static_cast<std::size_t>(y - 10) * 20 + x - 5] : 77;
      ASSERT_EQ(out[static_cast<std::size_t>(y) * 50 + x], want) << x << "," << y;
    }
}

/// Oracle: 8-connected flood fill; returns per-pixel component id (-1 background) and count.
int flood(const std::vector<std::uint8_t>& m, int w, int h, std::vector<int>* id) {
  id->assign(m.size(), -1);
  int n = 0;
  std::vector<int> stack;
  for (int s = 0; s < w * h; ++s) {
    if (!m[static_cast<std::size_t>(s)] || (*id)[static_cast<std::size_t>(s)] >= 0) continue;
    stack.push_back(s);
    (*id)[static_cast<std::size_t>(s)] = n;
    while (!stack.empty()) {
      const int p = stack.back();
      stack.pop_back();
      const int x = p % w, y = p / w;
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          const int xx = x + dx, yy = y + dy;
          if (xx < 0 || yy < 0 || xx >= w || yy >= h) continue;
          const int q = yy * w + xx;
          if (m[static_cast<std::size_t>(q)] && (*id)[static_cast<std::size_t>(q)] < 0) {
            (*id)[static_cast<std::size_t>(q)] = n;
            stack.push_back(q);
          }
        }
    }
    ++n;
  }
  return n;
}

TEST(BlobLabeler, MatchesAFloodFill) {
  const int w = 120, h = 90;
  BlobLabeler lab;
  lab.configure(w, h, 1000);
  for (std::uint32_t seed = 1; seed <= 6; ++seed) {
    const auto m = random_mask(w, h, 0.1 * seed, seed);  // from specks to one big blob
    std::vector<int> id;
    const int n = flood(m, w, h, &id);
    std::vector<int> area(static_cast<std::size_t>(n), 0);
    std::vector<std::array<int, 4>> box(static_cast<std::size_t>(n), {w, h, -1, -1});
    std::vector<double> sx(static_cast<std::size_t>(n), 0), sy(static_cast<std::size_t>(n), 0);
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) {
        const int c = id[static_cast<std::size_t>(y) * w + x];
        if (c < 0) continue;
        auto& b = box[static_cast<std::size_t>(c)];
        ++area[static_cast<std::size_t>(c)];
        b = {std::min(b[0], x), std::min(b[1], y), std::max(b[2], x + 1), std::max(b[3], y + 1)};
        sx[static_cast<std::size_t>(c)] += x;
        sy[static_cast<std::size_t>(c)] += y;
      }
    lab.label(ConstMaskView(m.data(), w, h, static_cast<std::size_t>(w)), 1);
    ASSERT_EQ(lab.components(), static_cast<std::size_t>(n)) << "seed " << seed;
    ASSERT_EQ(lab.blobs().size(), static_cast<std::size_t>(n));
    // every blob equals the flood-fill component under its pixels
    for (std::size_t i = 0; i < lab.blobs().size(); ++i) {
      const Blob& b = lab.blobs()[i];
      if (i > 0) {
        EXPECT_GE(lab.blobs()[i - 1].area, b.area);  // sorted by area
      }
      // find a pixel of this blob through blob_at
      int c = -1;
      for (int y = b.y0; y < b.y1 && c < 0; ++y) {
        for (int x = b.x0; x < b.x1 && c < 0; ++x) {
          if (lab.blob_at(x, y) == static_cast<int>(i)) c = id[static_cast<std::size_t>(y) * w + x];
        }
      }
      ASSERT_GE(c, 0);
      EXPECT_EQ(b.area, area[static_cast<std::size_t>(c)]);
      const auto& bb = box[static_cast<std::size_t>(c)];
      EXPECT_EQ(b.x0, bb[0]);
      EXPECT_EQ(b.y0, bb[1]);
      EXPECT_EQ(b.x1, bb[2]);
      EXPECT_EQ(b.y1, bb[3]);
      EXPECT_NEAR(b.cx, sx[static_cast<std::size_t>(c)] / area[static_cast<std::size_t>(c)], 1e-3);
      EXPECT_NEAR(b.cy, sy[static_cast<std::size_t>(c)] / area[static_cast<std::size_t>(c)], 1e-3);
    }
    // blob_at agrees with the flood fill everywhere (same partition)
    std::vector<int> map(static_cast<std::size_t>(n), -2);
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) {
        const int c = id[static_cast<std::size_t>(y) * w + x];
        const int b = lab.blob_at(x, y);
        if (c < 0) {
          ASSERT_EQ(b, -1);
          continue;
        }
        ASSERT_GE(b, 0);
        if (map[static_cast<std::size_t>(c)] == -2) map[static_cast<std::size_t>(c)] = b;
        ASSERT_EQ(map[static_cast<std::size_t>(c)], b) << x << "," << y;
      }
    // paint() reproduces the blob's pixels exactly
    std::vector<std::uint8_t> painted(m.size(), 0);
    lab.paint(0, MaskView{painted.data(), w, h, static_cast<std::size_t>(w)});
    for (int p = 0; p < w * h; ++p) {
      const bool in0 = lab.blob_at(p % w, p / w) == 0;
      ASSERT_EQ(painted[static_cast<std::size_t>(p)] != 0, in0) << p;
    }
  }
}

TEST(BlobLabeler, KeepsTheLargestAndCountsTheRestWithoutAllocating) {
  const int w = 64, h = 64;
  std::vector<std::uint8_t> m(static_cast<std::size_t>(w) * h, 0);
  // squares of side 2, 4, 6, 8 (areas 4, 16, 36, 64), far apart; a diagonal pair is one blob
  const int sides[] = {2, 4, 6, 8};
  for (int i = 0; i < 4; ++i)
    for (int y = 0; y < sides[i]; ++y)
      for (int x = 0; x < sides[i]; ++x) m[static_cast<std::size_t>(y + 2) * w + x + 2 + i * 15] = 255;
  m[static_cast<std::size_t>(40) * w + 40] = 255;
  m[static_cast<std::size_t>(41) * w + 41] = 255;  // 8-connected diagonal
  BlobLabeler lab;
  lab.configure(w, h, 2);
  std::uint64_t allocs;
  {
    avc::test::AllocScope scope;
    lab.label(ConstMaskView(m.data(), w, h, static_cast<std::size_t>(w)), 2);
    allocs = scope.count();
  }
  EXPECT_EQ(allocs, 0u);
  EXPECT_EQ(lab.components(), 5u);
  ASSERT_EQ(lab.blobs().size(), 2u);
  EXPECT_EQ(lab.blobs()[0].area, 64);
  EXPECT_EQ(lab.blobs()[1].area, 36);
  EXPECT_EQ(lab.dropped(), 3u);  // areas 16, 4 and the diagonal pair (2)
  lab.label(ConstMaskView(m.data(), w, h, static_cast<std::size_t>(w)), 30);
  EXPECT_EQ(lab.blobs().size(), 2u);
}

}  // namespace
