// One test per cause of a wrong axle count or a missed trailer found on the design seeds of
// session 7 (9451 default traffic, 9452 with the combinations, 9453 40 trucks, 9454 bikes, 9455
// every vehicle towing; docs/results.md "Axles, trailers and toll classes"). Each test also runs
// the detector as it was before (the new key off) and asserts the old, wrong answer, so that it
// shows the cause, not just the fix.
#include <gtest/gtest.h>

#include <vector>

#include "avc/cloud/axle_detector.hpp"
#include "avc/cloud/trailer_detector.hpp"

namespace avc::cloud {
namespace {

const PointXYZ kOrigin{0.f, 0.f, 2.75f};  // the scanner's optical centre (mount height 2.75 m)

// One mirror turn of a motorcycle's cross-section 0.04 m behind its rear axle (seed 9454, vehicle
// 3, 48 km/h: avcd replay's points, y and height rounded to mm): the rear tyre's face at y 2.53
// from 0.555 m down to 0.029 m (in the road band), the exhaust 0.14 m nearer the scanner at
// 0.363 m, then the road. The tyre's lowest return above the road band (0.129 m) has the exhaust
// and a return in the road band as its neighbours in the turn: it was never confirmed, the
// wall's lowest point became the tyre at 0.305 m and the rear axle was lost (10 of the 14 wrong
// counts on 9451-9455 were motorcycles seen with one axle).
TEST(AxleCauses, RearTyreBelowAnExhaustIsConfirmedByItsFoot) {
  const std::vector<PointXYZ> p = {{0.f, 3.764f, -0.001f},  // the road beyond the bike
                                   {0.f, 2.527f, 0.555f},  {0.f, 2.532f, 0.472f},
                                   {0.f, 2.535f, 0.388f},  {0.f, 2.534f, 0.305f},  // tyre
                                   {0.f, 2.392f, 0.363f},                          // exhaust
                                   {0.f, 2.534f, 0.129f},                          // tyre
                                   {0.f, 2.539f, 0.029f},                          // the tyre's foot, in the road band
                                   {0.f, 2.482f, -0.004f}, {0.f, 2.395f, -0.001f}};  // the road in front of it
  std::vector<GridIndex> g;
  for (std::uint16_t b = 0; b < p.size(); ++b) g.push_back({0, b});
  AxleDetector det(16);
  AxleMeasurements m;
  det.detect(AxleConfig{}, p, g, 1, RoadPlane{}, kOrigin, &m);
  ASSERT_EQ(det.sections().size(), 1u);
  EXPECT_NEAR(det.sections()[0].low_m, 0.129f, 1e-4f);  // a contact (<= contact_max_height_m)
  EXPECT_LT(det.sections()[0].gap_m, 0.f);              // and no beam passed under it
  AxleConfig before;
  before.foot_max_dy_m = 0.f;  // the rule off: as before
  det.detect(before, p, g, 1, RoadPlane{}, kOrigin, &m);
  EXPECT_NEAR(det.sections()[0].low_m, 0.305f, 1e-4f);
  // A return in the road band 0.04 m across (a sill's mixed pixel and the road beyond it) is
  // no foot: the face must go on straight down (within foot_max_dy_m, steeper than 5:1).
  std::vector<PointXYZ> q = p;
  q[7].y = 2.574f;
  det.detect(AxleConfig{}, q, g, 1, RoadPlane{}, kOrigin, &m);
  EXPECT_NEAR(det.sections()[0].low_m, 0.305f, 1e-4f);
}

/// Sections every step_m from the front (x = 0) back to length_m: the underside at 0.45 m with
/// beams under it at 0.4 m, wheels (low 0.08 m, no beam under) within half_m of the given
/// distances.
std::vector<AxleSection> underside(double length_m, double step_m, const std::vector<double>& wheels,
                                   double half_m = 0.2) {
  std::vector<AxleSection> s;
  for (double d = 0.0; d <= length_m; d += step_m) {
    AxleSection a{static_cast<float>(-d), 0.45f, 0.4f};
    for (double w : wheels)
      if (d >= w - half_m && d <= w + half_m) a = {static_cast<float>(-d), 0.08f, -1.f};
    s.push_back(a);
  }
  return s;
}

AxleMeasurements axles_of(const std::vector<AxleSection>& s, const AxleConfig& cfg = AxleConfig{}) {
  AxleDetector det(4096);
  det.set_sections(s);
  AxleMeasurements m;
  det.find_axles(cfg, 0.f, &m);
  return m;
}

// A low front bumper or step that reaches the road band in the first cross-section (seeds 9451,
// 9452: an off-road jeep and a city hatchback at 30-37 km/h got a phantom axle at 0.00 m). A
// wheel's centre lies at least its radius behind the front; a scooter's front tyre, the
// vehicle's front, still counts.
TEST(AxleCauses, GroundedRecordAtTheVeryFrontIsABumper) {
  std::vector<AxleSection> s = underside(4.2, 0.14, {0.8, 3.3});
  s[0] = {0.f, 0.12f, -1.f};  // the bumper's record
  EXPECT_EQ(axles_of(s).axles, 2);
  AxleConfig before;
  before.min_from_front_m = 0.f;
  EXPECT_EQ(axles_of(s, before).axles, 3);
  // The scooter: its front tyre is the front, the run from 0.0 to 0.29 m.
  const AxleMeasurements scooter = axles_of(underside(1.8, 0.144, {0.15, 1.4}, 0.15));
  ASSERT_EQ(scooter.axles, 2);
  EXPECT_NEAR(scooter.positions_m[0], 0.15, 0.08);
}

// One record inside a wheel where a beam passed under at 0.03 m (noise at the tyre's foot: the
// drawbar trailer's rear wheel at 40 km/h, `Trailer.TruckWithDrawbarTrailerTailgatersNeverJoined`)
// split the wheel's run in two pieces 0.6 m apart: one phantom axle. Tandem wheels, whose runs
// are separated by records of the underside, stay two axles.
TEST(AxleCauses, OneLowRecordWithABeamJustUnderItDoesNotSplitAWheel) {
  std::vector<AxleSection> s = underside(15.0, 0.148, {1.3, 13.2}, 0.45);
  for (AxleSection& a : s)
    if (a.x_m < -13.3f && a.x_m > -13.45f) a.gap_m = 0.03f, a.low_m = 0.129f;
  const AxleMeasurements m = axles_of(s);
  ASSERT_EQ(m.axles, 2);
  EXPECT_NEAR(m.positions_m[1], 13.2, 0.1);
  AxleConfig before;
  before.bridge_max_gap_m = -2.f;  // no record bridged: as before
  EXPECT_EQ(axles_of(s, before).axles, 3);
  EXPECT_EQ(axles_of(underside(15.0, 0.22, {1.3, 12.0, 13.3}, 0.4)).axles, 3);  // a tandem at 60 km/h
}

}  // namespace
}  // namespace avc::cloud

// -------------------------------------------------------------------------------------------
// The tow-bar search on hand-made rows (one scan row = one cross-section, turns = 1).

namespace avc::cloud {
namespace {

struct Rows {
  std::vector<PointXYZ> p;
  std::vector<GridIndex> g;
  std::uint16_t scan = 0;
  void point(float x, float y, float z) {
    p.push_back({x, y, z});
    g.push_back({scan, static_cast<std::uint16_t>(g.empty() || g.back().scan != scan ? 0 : g.back().beam + 1)});
  }
  void body(float x) {  // 20 returns over a box's side and top
    for (int i = 0; i < 20; ++i)
      point(x, 1.9f + 0.05f * static_cast<float>(i % 10), 0.5f + 0.1f * static_cast<float>(i / 2));
    ++scan;
  }
  void bar(float x, bool stray, bool upright = false) {  // two returns on the bar (0.5 m up) or
    point(x, 2.9f, 0.48f);                               // seven on a narrow upright part, and a
    point(x, 2.92f, 0.5f);                               // stray one 0.6 m across
    if (upright)
      for (int i = 0; i < 5; ++i) point(x, 2.91f, 0.6f + 0.1f * static_cast<float>(i));
    if (stray) point(x, 3.5f, 0.3f);
    ++scan;
  }
};

/// A 4.2 m car, a 1.0 m bar gap (10 rows) whose odd rows are bar + a stray return when
/// `alternate` (every row when all_stray), then a 2.5 m trailer; rows every 0.1 m.
Rows towing(bool alternate, bool all_stray = false, bool upright = false) {
  Rows r;
  int row = 0;
  const auto x = [&] { return -0.1f * static_cast<float>(row++); };
  for (int i = 0; i < 42; ++i) r.body(x());
  for (int k = 0; k < 10; ++k) r.bar(x(), all_stray || (alternate && k % 2 == 1), upright);
  for (int i = 0; i < 25; ++i) r.body(x());
  return r;
}

// Seeds 9452, 9453, 9455: 17 of 97 towed trailers were missed; in every one the bar's rows were
// interrupted by a sparse row that is no bar: a stray return beside the bar (0.3-0.8 m across),
// in one mirror turn of every scan at 45 km/h, now and then at 5 km/h, or the trailer's front
// edge. Such rows no longer end the bar run (at most trailer.max_stray_rows in a row, no more
// of them than bar rows).
TEST(TrailerCauses, StrayReturnBesideTheBarDoesNotHideTheTrailer) {
  const RoadPlane road{};
  TrailerConfig cfg;
  for (bool alternate : {false, true}) {
    const Rows r = towing(alternate);
    const TrailerFound t = find_trailer(cfg, r.p, r.g, road, 1);
    EXPECT_TRUE(t.present) << alternate;
    EXPECT_FALSE(t.semitrailer) << alternate;
    EXPECT_NEAR(t.trailer_length_m, 2.5f, 0.15f) << alternate;
    EXPECT_NEAR(t.gap_front_m, 4.2f, 0.15f) << alternate;
  }
  TrailerConfig before;
  before.max_stray_rows = 0;  // a stray row ends the run: as before
  const Rows r = towing(true);
  EXPECT_FALSE(find_trailer(before, r.p, r.g, road, 1).present);
  // Only stray rows (no bar row: a wide sparse object between two vehicles) join nothing.
  const Rows s = towing(false, true);
  EXPECT_FALSE(find_trailer(cfg, s.p, s.g, road, 1).present);
}

// Held-out seed 9441 at the mean speed (found after the freeze of the figures in
// docs/results.md): an off-road jeep's rows over 1 m were a narrow upright part, 5-8 returns
// each, with stray rows between; with the stray rows allowed it became a 2.1 m "car" towing a
// 2.3 m "trailer", its cloud cut (a clean vehicle's cloud changed). A tow bar is 2-3 returns
// high: with stray rows in the run, most bar rows must be thin (trailer.thin_bar_points = 4).
TEST(TrailerCauses, NarrowUprightPartWithStrayRowsIsNoTowBar) {
  const RoadPlane road{};
  const Rows r = towing(true, false, true);
  EXPECT_FALSE(find_trailer(TrailerConfig{}, r.p, r.g, road, 1).present);
  TrailerConfig before;
  before.thin_bar_points = 8;  // every bar row thin enough: the cut
  EXPECT_TRUE(find_trailer(before, r.p, r.g, road, 1).present);
  const Rows clean = towing(false, false, true);  // without stray rows the rule is as it was (a limit)
  EXPECT_TRUE(find_trailer(TrailerConfig{}, clean.p, clean.g, road, 1).present);
}

}  // namespace
}  // namespace avc::cloud
