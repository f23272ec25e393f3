// The axle detector (src/avc/cloud/axle_detector.hpp): its run logic on synthetic cross-section
// profiles, then whole front-end passes of box vehicles with box wheels (tests/cloud
// synthetic_scene.hpp) at walking to motorway speeds. Truth: the wheel boxes' stations.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <vector>

#include "avc/cloud/axle_detector.hpp"
#include "avc/cloud/vehicle_front_end.hpp"
#include "avc/speed/speed_sources.hpp"
#include "cloud/harness.hpp"

namespace avc::cloud {
namespace {

using test::kPeriod;
using test::kPhase;

/// Sections every `step_m` from the front (x = 0) to -length; wheels (grounded: low 0.08, no beam
/// under, ±half_m; raised: a tyre whose bottom is `raised_low` up, beams under) at the given
/// distances; the underside
/// elsewhere at `under_m`.
std::vector<AxleSection> profile(double length, double step_m, const std::vector<double>& wheels,
                                 const std::vector<double>& raised, double under_m = 0.45, double half_m = 0.2,
                                 double raised_low = 0.2) {
  std::vector<AxleSection> s;
  for (double d = 0.0; d <= length; d += step_m) {
    AxleSection a{static_cast<float>(-d), static_cast<float>(under_m), static_cast<float>(under_m - 0.05)};
    for (double w : wheels)
      if (std::fabs(d - w) <= half_m) a = {static_cast<float>(-d), 0.08f, -1.f};
    for (double w : raised) {  // a tyre of radius 0.5 m whose bottom is raised_low up
      const double du = std::fabs(d - w);
      const double low = raised_low + 0.5 - std::sqrt(0.25 - std::min(du * du, 0.25));
      if (du <= 0.45 && low < under_m) a = {static_cast<float>(-d), static_cast<float>(low), 0.1f};
    }
    s.push_back(a);
  }
  return s;
}

AxleMeasurements run_profile(const std::vector<AxleSection>& s) {
  AxleDetector det(4096);
  det.set_sections(s);
  AxleMeasurements m;
  det.find_axles(AxleConfig{}, 0.f, &m);
  return m;
}

TEST(AxleProfile, TwoAxlesAtEveryScanSpacing) {
  for (double step : {0.01, 0.05, 0.11, 0.22}) {  // ~1 .. 60 km/h at 75 cross-sections a second
    const AxleMeasurements m = run_profile(profile(4.4, step, {0.9, 3.5}, {}));
    ASSERT_EQ(m.axles, 2) << step;
    EXPECT_NEAR(m.positions_m[0], 0.9, 0.5 * step + 0.01) << step;
    EXPECT_NEAR(m.positions_m[1], 3.5, 0.5 * step + 0.01) << step;
    EXPECT_EQ(m.raised_axles, 0) << step;
  }
}

TEST(AxleProfile, TandemAndTridemAxlesAreSeparate) {
  const AxleMeasurements m = run_profile(profile(12.0, 0.05, {1.4, 6.0, 7.3, 8.6, 9.9}, {}));
  ASSERT_EQ(m.axles, 5);
  EXPECT_NEAR(m.positions_m[2], 7.3, 0.03);
  EXPECT_FALSE(m.truncated);
}

TEST(AxleProfile, RaisedAxleIsReportedNotCounted) {
  const AxleMeasurements m = run_profile(profile(10.0, 0.05, {1.4, 6.0}, {7.3}));
  EXPECT_EQ(m.axles, 2);
  ASSERT_EQ(m.raised_axles, 1);
  EXPECT_NEAR(m.raised_positions_m[0], 7.3, 0.05);
  // A flat low part (a fuel tank: the same low everywhere) is not a lifted wheel.
  std::vector<AxleSection> tank = profile(10.0, 0.05, {1.4, 6.0}, {});
  for (AxleSection& a : tank)
    if (a.x_m < -3.0f && a.x_m > -3.8f) a = {a.x_m, 0.25f, 0.2f};
  EXPECT_EQ(run_profile(tank).raised_axles, 0);
}

TEST(AxleProfile, IsolatedSectionsWithoutBeamsUnderAreNoAxle) {
  // A slow pass: every 7th cross-section of the underside misses the gap under the sill.
  std::vector<AxleSection> s = profile(4.4, 0.01, {0.9, 3.5}, {}, 0.2);
  for (std::size_t i = 0; i < s.size(); i += 7)
    if (s[i].gap_m >= 0.f) s[i] = {s[i].x_m, 0.09f, -1.f};
  EXPECT_EQ(run_profile(s).axles, 2);
}

TEST(AxleProfile, WheelsWithNoCrossSectionBetweenAreTwoAxles) {
  // Under a semitrailer's high floor nothing returns below side_max_height_m between the wheels:
  // no record there. The two wheels' runs were joined into one axle across the 8 m.
  std::vector<AxleSection> s;
  for (const AxleSection& a : profile(16.0, 0.05, {5.0, 13.3}, {}))
    if (a.gap_m < 0.f) s.push_back(a);  // only the wheels' records
  const AxleMeasurements m = run_profile(s);
  ASSERT_EQ(m.axles, 2);
  EXPECT_NEAR(m.positions_m[1], 13.3, 0.03);
}

TEST(AxleProfile, MoreThanTwelveAxlesAreCountedAndFlagged) {
  std::vector<double> w;
  for (int i = 0; i < 14; ++i) w.push_back(1.0 + 1.3 * i);
  const AxleMeasurements m = run_profile(profile(20.0, 0.05, w, {}));
  EXPECT_EQ(m.axles, 14);
  EXPECT_TRUE(m.truncated);
  EXPECT_NEAR(m.positions_m[kMaxAxles - 1], w[kMaxAxles - 1], 0.03);
}

// One cross-section of a low car between its wheels, as the scanner (y = 0, z = 2.75) sees it:
// the sill's face at y = 1.9 from 0.15 m up, a mixed pixel 0.065 m beyond the sill's edge at
// 0.07 m (the footprint half on the edge, half on the road), and the road behind. Cause of the
// phantom axles between the wheels of low cars at 20-55 km/h (design seeds 9431-9432, 17 of 25
// wrong counts): with a 0.1 m confirmation band the mixed pixel, "confirmed" by the sill's
// return, was the wall's lowest point, and no beam could pass under it.
TEST(AxleSectionRecord, SillEdgeMixedPixelIsNotTheWallsLowestPoint) {
  const std::vector<PointXYZ> p = {
      {0.f, 2.03f, 0.0f},    // beam 0: road, passed under the sill (crossing its plane 0.18 m up...
      {0.f, 2.005f, 0.0f},   // beam 1: road (... and 0.07 m up)
      {0.f, 1.965f, 0.07f},  // beam 2: the mixed pixel
      {0.f, 1.90f, 0.16f},   // beam 3: the sill's face
      {0.f, 1.90f, 0.26f},   // beam 4
      {0.f, 1.90f, 0.36f}};  // beam 5
  std::vector<GridIndex> g;
  for (std::uint16_t b = 0; b < p.size(); ++b) g.push_back({0, b});
  AxleDetector det(16);
  AxleMeasurements m;
  det.detect(AxleConfig{}, p, g, 1, RoadPlane{}, PointXYZ{0.f, 0.f, 2.75f}, &m);
  ASSERT_EQ(det.sections().size(), 1u);
  EXPECT_NEAR(det.sections()[0].low_m, 0.16f, 1e-4f);  // the sill, not the mixed pixel (0.07)
  EXPECT_GE(det.sections()[0].gap_m, 0.f);             // beams passed under it
  // The old band (0.1 m) takes the mixed pixel: this is what the test guards against.
  AxleConfig wide;
  wide.confirm_max_dy_m = 0.1f;
  det.detect(wide, p, g, 1, RoadPlane{}, PointXYZ{0.f, 0.f, 2.75f}, &m);
  EXPECT_NEAR(det.sections()[0].low_m, 0.07f, 1e-4f);
}

// -------------------------------------------------------------------------------------------
// Front end passes.

/// Drives one object made of `parts` (length_m long) through the plane at v_mps, the front end
/// at its defaults and a constant speed source; on_vehicle(v) for every vehicle it puts out.
template <class F>
void pass(const std::vector<test::Box>& parts, double v_mps, double length_m, F on_vehicle,
          const FrontEndConfig& cfg = FrontEndConfig{}) {
  const double te = 1.0;
  test::SceneConfig sc;
  sc.noise_sigma_m = 0.01;
  test::SyntheticScene scene(sc);
  scene.objects.push_back({parts, test::motion(te, v_mps)});
  const double t_end = te + (length_m + 2.0) / v_mps + 1.0;
  const test::ScanStream st =
      test::make_stream(scene, kPhase, kPeriod, static_cast<std::size_t>(std::ceil((t_end - kPhase) / kPeriod)));
  VehicleFrontEnd fe(cfg);
  speed::ConstantSpeedSource src(static_cast<float>(v_mps));
  Vehicle v(fe.config().capacity);
  for (std::size_t k = 0; k < st.scans.size(); ++k) {
    EXPECT_EQ(fe.push_scan(st.scans[k], st.t_ns[k]), Status::Ok);
    while (fe.pop_vehicle(src, &v) == Status::Ok) on_vehicle(v);
  }
  fe.flush();
  while (fe.pop_vehicle(src, &v) == Status::Ok) on_vehicle(v);
}

struct Pass {
  AxleMeasurements axles;
  float length_m = 0.f;
};

/// A box vehicle 1.9 m from the scanner: body from `clearance` to 2.2 m, near-side wheels
/// (0.6 m long, 0.2 m wide, from the road to 0.65 m; raised ones from `lift` up).
std::vector<Pass> drive(double v_mps, double L, double clearance, const std::vector<double>& axles,
                        const std::vector<double>& raised = {}, double lift = 0.15) {
  const double y0 = 1.9;
  std::vector<test::Box> parts = {{-L, 0.0, y0, y0 + 2.0, clearance, 2.2}};
  for (double a : axles) parts.push_back({-a - 0.3, -a + 0.3, y0 + 0.02, y0 + 0.22, 0.0, 0.65});
  for (double a : raised) parts.push_back({-a - 0.3, -a + 0.3, y0 + 0.02, y0 + 0.22, lift, 0.65 + lift});
  std::vector<Pass> out;
  pass(parts, v_mps, L, [&](const Vehicle& v) { out.push_back({v.axles, v.measurements.length_m}); });
  return out;
}

TEST(AxleFrontEnd, BoxVehicleAxlesAt5To60KmH) {
  for (double kmh : {5.0, 20.0, 40.0, 60.0}) {
    const std::vector<Pass> p = drive(kmh / 3.6, 8.0, 0.35, {1.3, 5.2, 6.5});
    ASSERT_EQ(p.size(), 1u) << kmh;
    const AxleMeasurements& a = p[0].axles;
    std::printf("%.0f km/h: %d axles at", kmh, a.axles);
    for (int i = 0; i < a.axles; ++i) std::printf(" %.3f", a.positions_m[static_cast<std::size_t>(i)]);
    std::printf(" m, height over the first %.3f m, %u sections\n", a.height_over_first_axle_m, a.sections);
    ASSERT_EQ(a.axles, 3) << kmh;
    EXPECT_NEAR(a.positions_m[0], 1.3, 0.15) << kmh;
    EXPECT_NEAR(a.positions_m[1], 5.2, 0.15) << kmh;
    EXPECT_NEAR(a.positions_m[2], 6.5, 0.15) << kmh;
    EXPECT_EQ(a.raised_axles, 0) << kmh;
    EXPECT_NEAR(a.height_over_first_axle_m, 2.2, 0.05) << kmh;
  }
}

TEST(AxleFrontEnd, RaisedWheelIsNotCounted) {
  for (double kmh : {10.0, 30.0}) {
    const std::vector<Pass> p = drive(kmh / 3.6, 9.0, 0.7, {1.3, 5.2}, {6.6}, 0.15);
    ASSERT_EQ(p.size(), 1u) << kmh;
    EXPECT_EQ(p[0].axles.axles, 2) << kmh;
    EXPECT_EQ(p[0].axles.raised_axles, 1) << kmh;
  }
}

TEST(AxleFrontEnd, DisabledDetectorReportsNothing) {
  FrontEndConfig cfg;
  cfg.axles.enabled = false;
  AxleDetector det(16);
  AxleMeasurements m;
  m.axles = 7;
  const PointXYZ p{0.f, 2.f, 0.5f};
  const GridIndex g{0, 10};
  det.detect(cfg.axles, std::span<const PointXYZ>(&p, 1), std::span<const GridIndex>(&g, 1), 2, RoadPlane{},
             PointXYZ{0.f, 0.f, 2.75f}, &m);
  EXPECT_EQ(m.axles, 0);
  EXPECT_TRUE(std::isnan(m.height_over_first_axle_m));
}

}  // namespace
}  // namespace avc::cloud

// -------------------------------------------------------------------------------------------
// Trailers (trailer_detector.hpp): a car towing a trailer at a 0.3-1.5 m gap is one vehicle with
// a trailer; two cars tailgating at the same gap are never reported as a car with a trailer
// (and are two vehicles when the gap lasts 1.5 scan periods or more).

namespace avc::cloud {
namespace {

struct TowResult {
  std::size_t vehicles = 0;
  std::size_t with_trailer = 0;
  float first_length_m = 0.f;
  float trailer_length_m = 0.f;
  int trailer_axles = 0;
  int axles = 0;
};

/// A 4.2 m car (body 0.3-1.5 m, two near-side wheels) and, `gap` behind it, either a 2.5 m
/// trailer on one axle joined by a tow bar at 0.45 m, or a second car (tailgating). truck: a
/// 7 m rigid truck (body 0.9-3.2 m, wheels at 1.3 and 5.5 m) towing a 6 m drawbar trailer on two
/// axles by a bar at 0.85 m, or tailgated by a second truck.
TowResult tow(double v_mps, double gap, bool trailer, bool truck = false) {
  const double y0 = 1.9, L = truck ? 7.0 : 4.2;
  std::vector<test::Box> parts;
  if (truck)
    parts = {{-L, 0.0, y0, y0 + 2.4, 0.9, 3.2},
             {-1.3 - 0.45, -1.3 + 0.45, y0 + 0.02, y0 + 0.3, 0.0, 0.95},
             {-5.5 - 0.45, -5.5 + 0.45, y0 + 0.02, y0 + 0.3, 0.0, 0.95}};
  else
    parts = {{-L, 0.0, y0, y0 + 1.8, 0.3, 1.5},
             {-0.9 - 0.3, -0.9 + 0.3, y0 + 0.02, y0 + 0.2, 0.0, 0.6},
             {-3.4 - 0.3, -3.4 + 0.3, y0 + 0.02, y0 + 0.2, 0.0, 0.6}};
  const double t0 = -L - gap;  // the second object's front
  if (trailer && truck) {
    parts.push_back({t0 - 0.2, -L + 0.2, y0 + 1.15, y0 + 1.25, 0.80, 0.89});  // drawbar
    parts.push_back({t0 - 6.0, t0, y0, y0 + 2.4, 1.2, 3.0});
    for (double a : {1.3, 4.7}) parts.push_back({t0 - a - 0.45, t0 - a + 0.45, y0 + 0.02, y0 + 0.3, 0.0, 0.95});
  } else if (trailer) {
    parts.push_back({t0 - 0.2, -L + 0.2, y0 + 0.85, y0 + 0.95, 0.40, 0.49});  // tow bar
    parts.push_back({t0 - 2.5, t0, y0 + 0.2, y0 + 1.6, 0.55, 1.3});
    parts.push_back({t0 - 1.25 - 0.28, t0 - 1.25 + 0.28, y0 + 0.02, y0 + 0.18, 0.0, 0.56});
  } else {
    for (const test::Box& b : std::vector<test::Box>(parts))
      parts.push_back({b.x0 + t0, b.x1 + t0, b.y0, b.y1, b.z0, b.z1});
  }
  TowResult r;
  pass(parts, v_mps, 2 * L + gap, [&](const Vehicle& v) {
    if (r.vehicles++ == 0) {
      r.first_length_m = v.measurements.length_m;
      r.axles = v.axles.axles;
    }
    if (v.trailer.present) {
      ++r.with_trailer;
      r.trailer_length_m = v.trailer.length_m;
      r.trailer_axles = v.trailer.axles;
    }
  });
  return r;
}

/// What a towing pass must give: the trailer's length and axles, the towing vehicle's length
/// and the combination's axles.
struct TowWant {
  bool truck = false;
  float trailer_length_m = 0.f, first_length_m = 0.f;
  int trailer_axles = 0, axles = 0;
};

/// Trailer and tailgating passes at 0.3-1.5 m gaps and 5-60 km/h.
void tow_cases(const TowWant& w) {
  for (double kmh : {5.0, 20.0, 40.0, 60.0}) {
    for (double gap : {0.3, 0.8, 1.5}) {
      const TowResult t = tow(kmh / 3.6, gap, true, w.truck);
      const TowResult g = tow(kmh / 3.6, gap, false, w.truck);
      std::printf(
          "%2.0f km/h gap %.1f m: trailer -> %zu vehicle(s), trailer %zu (%.2f m, %d axles), "
          "towing %.2f m, %d axles; tailgating -> %zu vehicle(s), %zu with a trailer\n",
          kmh, gap, t.vehicles, t.with_trailer, t.trailer_length_m, t.trailer_axles, t.first_length_m, t.axles,
          g.vehicles, g.with_trailer);
      EXPECT_EQ(g.with_trailer, 0u) << kmh << " " << gap;
      // The segmenter splits tailgaters on a clear scan: it needs the gap to last about 1.5 scan
      // periods (0.3 m at 40 km/h and faster is one vehicle: a known limit, docs/cloud.md).
      if (gap / (kmh / 3.6) >= 1.5 * kPeriod) {
        EXPECT_EQ(g.vehicles, 2u) << kmh << " " << gap;
      }
      EXPECT_EQ(t.vehicles, 1u) << kmh << " " << gap;
      EXPECT_EQ(t.with_trailer, 1u) << kmh << " " << gap;
      if (t.with_trailer == 1) {
        EXPECT_NEAR(t.trailer_length_m, w.trailer_length_m, 0.6) << kmh << " " << gap;
        EXPECT_EQ(t.trailer_axles, w.trailer_axles) << kmh << " " << gap;
        EXPECT_NEAR(t.first_length_m, w.first_length_m, 0.5) << kmh << " " << gap;  // not with the trailer
        EXPECT_EQ(t.axles, w.axles) << kmh << " " << gap;
      }
    }
  }
}

TEST(Trailer, OneEventWithItsTrailerTailgatersNeverJoined) { tow_cases({false, 2.5f, 4.2f, 1, 3}); }

// A rigid truck with a drawbar trailer and two tailgating trucks. Before the semitrailer search
// required chassis rows behind the cab, a high floor right behind it (this truck's body, 0.9 m
// up) was taken for a semitrailer: at 5 km/h / 1.5 m the unrecognised drawbar combination, and at
// 60 km/h / 0.3 m the two tailgaters (one segment: the segmenter's limit) got a trailer flag.
// The two cases once skipped as known misses are checked since session 7: at 5 km/h with 1.5 m a
// stray return beside the drawbar ended the bar run (no trailer flag; AxleCauses /
// TrailerCauses in axle_causes_test.cpp), and at 40 km/h with 1.5 m one record under the trailer's
// rear wheel split it into two axles.
TEST(Trailer, TruckWithDrawbarTrailerTailgatersNeverJoined) { tow_cases({true, 6.0f, 7.0f, 2, 4}); }

}  // namespace
}  // namespace avc::cloud

// -------------------------------------------------------------------------------------------
// Tractor + semitrailer (trailer_detector.cpp find_semitrailer): no tow bar, the semitrailer's
// floor rides on the fifth wheel behind a tall cab. Before it, such a combination never got the
// trailer flag (issue 12 §2; docs/results.md, 9401-9403: "a tractor+semitrailer never gets the
// trailer flag"). A rigid truck whose box rides as high behind its cab is no semitrailer.

namespace avc::cloud {
namespace {

struct SemiResult {
  std::size_t vehicles = 0;
  bool trailer = false, semitrailer = false;
  float trailer_length_m = 0.f, length_m = 0.f;
  int trailer_axles = 0, axles = 0;
};

/// A tractor (cab 0-2.2 m, 0.55-3.2 m up; chassis rails 0.85-1.1 m up to 6.4 m) with a 13 m
/// semitrailer from `s0` (floor 1.25 m, top 3.9 m) and near-side wheels at 1.4 and 5.0 m
/// (tractor) and 13.3, 14.6 m (semitrailer); or (semi = false) a rigid truck: the same cab and a
/// box from 2.5 m to rigid_end_m, floor 1.1 m, wheels at 1.4 m and 2.4 m before its end.
SemiResult drive_semi(double v_mps, bool semi, double s0 = 3.1, double rigid_end_m = 9.0,
                      const FrontEndConfig& cfg = FrontEndConfig{}) {
  const double y0 = 1.9;
  std::vector<test::Box> parts = {{-2.2, 0.0, y0, y0 + 2.4, 0.55, 3.2},  // cab, two chassis rails
                                  {-6.4, -2.2, y0 + 0.7, y0 + 0.78, 0.85, 1.1},
                                  {-6.4, -2.2, y0 + 1.62, y0 + 1.7, 0.85, 1.1}};
  std::vector<double> wheels;
  double L = 0.0;
  if (semi) {
    parts.push_back({-s0 - 13.0, -s0, y0 - 0.05, y0 + 2.45, 1.25, 3.9});
    wheels = {1.4, 5.0, 13.3, 14.6};
    L = s0 + 13.0;
  } else {
    parts.push_back({-rigid_end_m, -2.5, y0 - 0.05, y0 + 2.45, 1.1, 3.6});
    wheels = {1.4, rigid_end_m - 2.4};
    L = rigid_end_m;
  }
  for (double a : wheels) parts.push_back({-a - 0.3, -a + 0.3, y0 + 0.02, y0 + 0.3, 0.0, 0.65});
  SemiResult r;
  pass(
      parts, v_mps, L,
      [&](const Vehicle& v) {
        ++r.vehicles;
        r.trailer = v.trailer.present;
        r.semitrailer = v.trailer.semitrailer;
        r.trailer_length_m = v.trailer.length_m;
        r.trailer_axles = v.trailer.axles;
        r.axles = v.axles.axles;
        r.length_m = v.measurements.length_m;
      },
      cfg);
  return r;
}

TEST(Trailer, TractorSemitrailerIsOneEventWithItsTrailer) {
  for (double kmh : {5.0, 20.0, 40.0, 60.0}) {
    for (double s0 : {2.4, 3.1}) {  // a 0.2 m and a 0.9 m gap behind the cab
      const SemiResult r = drive_semi(kmh / 3.6, true, s0);
      std::printf("%2.0f km/h, semitrailer from %.1f m: %zu vehicle(s), trailer %d (semi %d), %.2f m, %d of %d axles\n",
                  kmh, s0, r.vehicles, r.trailer, r.semitrailer, r.trailer_length_m, r.trailer_axles, r.axles);
      ASSERT_EQ(r.vehicles, 1u) << kmh << " " << s0;
      EXPECT_TRUE(r.trailer) << kmh << " " << s0;
      EXPECT_TRUE(r.semitrailer) << kmh << " " << s0;
      EXPECT_NEAR(r.trailer_length_m, 13.0, 0.6) << kmh << " " << s0;
      EXPECT_EQ(r.axles, 4) << kmh << " " << s0;
      EXPECT_EQ(r.trailer_axles, 2) << kmh << " " << s0;
      EXPECT_NEAR(r.length_m, s0 + 13.0, 0.6) << kmh << " " << s0;  // the whole combination
    }
  }
}

// A 6.5 m box and, since session 7, a 9.0 m one (an 11.5 m rigid truck: two dump / box trucks
// of 10.3-10.6 m on seed 9451, 8.2-9.0 m of body behind a visible chassis gap, and two on the
// held-out 9421-9424 were flagged with semi_min_trailer_m = 8 m; now 10 m, the simulator's
// semitrailers measure 11.8-13.4 m).
TEST(Trailer, RigidTruckBoxIsNoSemitrailer) {
  for (double kmh : {5.0, 30.0, 60.0}) {
    for (double end_m : {9.0, 11.5}) {
      const SemiResult r = drive_semi(kmh / 3.6, false, 3.1, end_m);
      ASSERT_EQ(r.vehicles, 1u) << kmh << " " << end_m;
      EXPECT_FALSE(r.trailer) << kmh << " " << end_m;
      EXPECT_EQ(r.axles, 2) << kmh << " " << end_m;
    }
  }
  FrontEndConfig before;  // the old length: the long box is a "semitrailer"
  before.trailer.semi_min_trailer_m = 8.f;
  EXPECT_TRUE(drive_semi(30.0 / 3.6, false, 3.1, 11.5, before).semitrailer);
}

}  // namespace
}  // namespace avc::cloud
