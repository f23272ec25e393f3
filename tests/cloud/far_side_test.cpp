// The far side for the camera's side plane (src/avc/cloud/far_side.hpp): mixed pixels rejected
// per scan, a car's mirror left out, a short cab's far edge in front of a tall box kept.
#include <gtest/gtest.h>

#include <cmath>

#include "avc/cloud/far_side.hpp"

namespace {

using avc::cloud::FarSideHistogram;
using avc::cloud::ScanFarEdge;

TEST(ScanFarEdge, ALoneMixedPixelBeyondTheEdgeDoesNotCount) {
  ScanFarEdge e;
  e.reset();
  EXPECT_TRUE(std::isinf(e.max_y_m()));
  // a roof at z = 1.5 m from y = 2.0 to 3.6 m, 5 cm apart, then a mixed pixel on the next beam
  std::size_t b = 10;
  for (float y = 2.0f; y <= 3.6f + 1e-4f; y += 0.05f) e.add(b++, y, 1.5f);
  e.add(b++, 4.3f, 0.6f);
  EXPECT_NEAR(e.max_y_m(), 3.6f, 1e-3f);
  // a lone point on a non-adjacent beam, close in space: not support either
  e.add(b + 5, 4.31f, 0.6f);
  EXPECT_NEAR(e.max_y_m(), 3.6f, 1e-3f);
}

TEST(FarSideHistogram, LeavesAMirrorOutAndKeepsALoneFarEdge) {
  FarSideHistogram h;
  h.reset(0.7f, 4.8f);
  EXPECT_TRUE(std::isnan(h.far_side_m()));
  // a car: 100 scans at its side (3.60 m), 5 at its mirror 0.15 m beyond
  for (int i = 0; i < 100; ++i) h.add(3.60f);
  for (int i = 0; i < 5; ++i) h.add(3.75f);
  const float bin = 4.1f / static_cast<float>(FarSideHistogram::kBins);
  EXPECT_NEAR(h.far_side_m(), 3.60f, bin);
  EXPECT_NEAR(h.kth_largest(1), 3.75f, bin);
  // a box truck: 20 scans see only its near wall (1.7 m), one its cab's far side (3.55 m)
  h.reset(0.7f, 4.8f);
  for (int i = 0; i < 20; ++i) h.add(1.7f);
  h.add(3.55f);
  EXPECT_NEAR(h.far_side_m(), 3.55f, bin);
  EXPECT_NEAR(h.far_side_m(3.4f), 3.55f, bin);
  // non-finite values (a scan without a supported point) are ignored
  h.add(-INFINITY);
  EXPECT_EQ(h.count(), 21u);
  // a bike standing in the scan plane (avc-sim --vehicles 8 --classes bike,suv --motion
  // stop_and_go --seed 1, its 6th vehicle, 1.76 m high): 41 scans at its side (2.70 m), one with
  // points 2 m beyond it: an outlier, not a far side the scanner rarely sees (-20 % before)
  h.reset(0.7f, 4.8f);
  for (int i = 0; i < 41; ++i) h.add(2.70f);
  h.add(4.79f);
  EXPECT_NEAR(h.far_side_m(1.76f), 2.70f, bin);
  EXPECT_NEAR(h.far_side_m(), 4.79f, bin);  // without the height: the lone edge, as for the truck
}

TEST(FarSideHistogram, OneStrayScanOfAStandingTallVehicleIsNotItsFarSide) {
  // A white bus (3.57 m high) that stood 5 s in the scan plane (avc-sim session --vehicles 16
  // --classes truck,van,bus,suv --motion stop_and_go --max-speed-kmh 12 --seed 9701, its 4th
  // vehicle; the front end's per-scan supported far edges): 428 scans, its side at 3.67 m, the
  // largest 4.38 m in one scan, the next 3.85 m. The lone-edge rule took 4.38 m (speed -9.8 %).
  FarSideHistogram h;
  h.reset(0.7f, 4.8f);
  const float bin = 4.1f / static_cast<float>(FarSideHistogram::kBins);
  for (int i = 0; i < 400; ++i) h.add(3.40f + 0.28f * static_cast<float>(i % 8) / 7.f);  // 3.40 .. 3.68 m
  for (int i = 0; i < 27; ++i) h.add(3.70f + 0.15f * static_cast<float>(i) / 26.f);      // mirrors, noise
  h.add(4.38f);
  ASSERT_EQ(h.count(), 428u);
  EXPECT_LT(h.far_side_m(3.57f), 3.9f);  // not the stray scan
  EXPECT_GT(h.far_side_m(3.57f), 3.6f);
  // the same vehicle with its cab's far side seen in 5 of the 428 scans (above 1 %): taken
  h.reset(0.7f, 4.8f);
  for (int i = 0; i < 396; ++i) h.add(3.40f + 0.28f * static_cast<float>(i % 8) / 7.f);
  for (int i = 0; i < 27; ++i) h.add(3.70f + 0.15f * static_cast<float>(i) / 26.f);
  for (int i = 0; i < 5; ++i) h.add(4.38f);
  EXPECT_NEAR(h.far_side_m(3.57f), 4.38f, bin);
}

}  // namespace
