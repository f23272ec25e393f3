// Simulator building blocks against oracles: deterministic math vs libm, the PRNG vs the
// published xoshiro256** / splitmix64 reference values, convex clipping vs brute force, the beam
// convention vs the project's shared header, and the per-class vehicle dimension statistics vs
// the documented ranges (docs/simulator.md).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <set>
#include <string>
#include <tuple>
#include <vector>

#include "avc/cloud/scanner_geometry.hpp"
#include "avc/common/geometry.hpp"
#include "body.hpp"
#include "det_math.hpp"
#include "motion.hpp"
#include "rng.hpp"
#include "scene.hpp"
#include "vehicle_factory.hpp"

namespace avc::sim {
namespace {

TEST(DetMath, AgreesWithLibm) {
  double worst_s = 0, worst_l = 0, worst_e = 0, worst_a = 0;
  for (int i = -20000; i <= 20000; ++i) {
    const double x = i * 0.0037;  // [-74, 74] rad
    worst_s = std::max(worst_s, std::fabs(dm::sin(x) - std::sin(x)));
    worst_s = std::max(worst_s, std::fabs(dm::cos(x) - std::cos(x)));
    const double y = std::exp(i * 0.002);  // [e^-40, e^40]
    worst_l = std::max(worst_l, std::fabs(dm::log(y) - std::log(y)) / std::max(1.0, std::fabs(std::log(y))));
    const double z = i * 0.003;
    worst_e = std::max(worst_e, std::fabs(dm::exp(z) - std::exp(z)) / std::exp(z));
    worst_a = std::max(worst_a, std::fabs(dm::atan2(std::sin(x), std::cos(x)) - std::atan2(std::sin(x), std::cos(x))));
  }
  EXPECT_LT(worst_s, 1e-13);
  EXPECT_LT(worst_l, 1e-14);
  EXPECT_LT(worst_e, 1e-14);
  EXPECT_LT(worst_a, 1e-13);
  EXPECT_EQ(dm::log(0.0), -HUGE_VAL);
  EXPECT_TRUE(std::isnan(dm::log(-1.0)));
}

TEST(Rng, ReferenceVectors) {
  // splitmix64 from state 0: first output 0xE220A8397B1DCDAF (Vigna's reference splitmix64.c).
  std::uint64_t st = 0;
  EXPECT_EQ(splitmix64(&st), 0xE220A8397B1DCDAFull);
  // xoshiro256** from state {1, 2, 3, 4}: 11520, 0, 1509978240 (worked by hand from the
  // reference code: rotl(s1 * 5, 7) * 9 with s1 = 2, then 0, then 262149).
  Rng r;
  r.set_state(1, 2, 3, 4);
  EXPECT_EQ(r.next(), 11520u);
  EXPECT_EQ(r.next(), 0u);
  EXPECT_EQ(r.next(), 1509978240u);
}

TEST(Rng, Distributions) {
  Rng r(42);
  double s = 0, s2 = 0, u = 0;
  const int n = 200000;
  for (int i = 0; i < n; ++i) {
    const double x = r.normal();
    s += x;
    s2 += x * x;
    u += r.uniform();
  }
  EXPECT_NEAR(s / n, 0.0, 0.01);
  EXPECT_NEAR(s2 / n, 1.0, 0.02);
  EXPECT_NEAR(u / n, 0.5, 0.005);
  // Streams derived with different labels differ.
  EXPECT_NE(derive_seed(7, 1), derive_seed(7, 2));
  EXPECT_NE(derive_seed(7, 1, 0), derive_seed(7, 1, 1));
}

TEST(BeamConvention, MatchesSharedHeader) {
  const double poses[][3] = {{0, 0, 0}, {10, -5, 3}, {-30, 2, 45}, {0, 0, -90}};
  for (const auto& p : poses) {
    cloud::MountPose mp;
    mp.yaw_deg = p[0];
    mp.pitch_deg = p[1];
    mp.roll_deg = p[2];
    const cloud::ScannerTransform t = cloud::make_scanner_transform(mp);
    const Mat3 R = rotation_zyx(p[0], p[1], p[2]);
    for (double th = 0; th <= 180.0; th += 7.5) {
      const cloud::LaneVec3 a = cloud::beam_direction_lane(t, th);
      const Vec3d b = mul(R, beam_direction_scanner(th));
      EXPECT_NEAR(a.x, b[0], 1e-12);
      EXPECT_NEAR(a.y, b[1], 1e-12);
      EXPECT_NEAR(a.z, b[2], 1e-12);
    }
  }
}

// Brute-force oracle: the smallest t at which the ray crosses any polygon edge.
double brute_entry(const Poly& p, const Ray2& r) {
  double best = 1e300;
  for (int k = 0; k < p.n; ++k) {
    const int k1 = (k + 1) % p.n;
    const double ex = p.v[k1] - p.v[k], ey = p.w[k1] - p.w[k];
    const double den = r.dv * ey - r.dw * ex;
    if (std::fabs(den) < 1e-14) continue;
    const double qx = p.v[k] - r.v0, qy = p.w[k] - r.w0;
    const double t = (qx * ey - qy * ex) / den;
    const double s = (qx * r.dw - qy * r.dv) / den;
    if (s >= 0 && s <= 1 && t > 0) best = std::min(best, t);
  }
  return best;
}

TEST(ClipConvex, AgreesWithBruteForce) {
  Rng rng(3);
  int hits = 0;
  for (int trial = 0; trial < 3000; ++trial) {
    // Random convex polygon: points on an ellipse at sorted angles.
    Poly p;
    const int n = rng.range(3, 12);
    std::vector<double> ang;
    for (int i = 0; i < n; ++i) ang.push_back(rng.uniform(0, 2 * M_PI));
    std::sort(ang.begin(), ang.end());
    const double cv = rng.uniform(-1, 1), cw = rng.uniform(0, 2), a = rng.uniform(0.1, 1.5), b = rng.uniform(0.1, 1.5);
    for (double t : ang) p.add(cv + a * std::cos(t), cw + b * std::sin(t), 0);
    const double v0 = rng.uniform(-4, 4), w0 = rng.uniform(-2, 4);
    const double th = std::atan2(cw - w0, cv - v0) + rng.uniform(-0.6, 0.6);  // mostly towards it
    const Ray2 r{v0, w0, std::cos(th), std::sin(th)};
    double ti, to;
    int ei, eo;
    const bool ok = clip_convex(p, r, &ti, &ei, &to, &eo);
    const double bf = brute_entry(p, r);
    if (ok && ti > 1e-9) {
      ++hits;
      EXPECT_NEAR(ti, bf, 1e-9) << "trial " << trial;
    } else if (!ok) {
      EXPECT_GT(bf, 1e299) << "trial " << trial;
    }
  }
  EXPECT_GT(hits, 300);  // the oracle was exercised
}

TEST(Profile, TimeAtInvertsDistance) {
  MotionConfig mc;
  for (int i = 0; i < 400; ++i) {
    Rng r(derive_seed(11, static_cast<std::uint64_t>(i)));
    SpeedProfile p = draw_profile(mc, 4.5, 40.0, 40.0, false, r);
    for (double s = 0.0; s < 84.0; s += 3.7) {
      const double t = p.time_at(s);
      EXPECT_NEAR(p.distance(t), s, 1e-6) << p.kind;
    }
    for (double v : p.v_mps) {
      EXPECT_GE(v, 0.0);
      EXPECT_LE(v, mc.max_speed_kmh / 3.6 + 1e-9);
    }
  }
}

TEST(Profile, KindsAndStops) {
  MotionConfig mc;
  std::map<std::string, int> kinds;
  int stops = 0;
  for (int i = 0; i < 500; ++i) {
    Rng r(derive_seed(12, static_cast<std::uint64_t>(i)));
    SpeedProfile p = draw_profile(mc, 4.5, 40.0, 40.0, false, r);
    ++kinds[p.kind];
    if (*std::min_element(p.v_mps.begin(), p.v_mps.end()) == 0.0) ++stops;
  }
  EXPECT_GT(kinds["constant"], 120);
  EXPECT_GT(kinds["accelerating"], 50);
  EXPECT_GT(kinds["braking"], 50);
  EXPECT_GT(kinds["stop_and_go"], 50);
  EXPECT_EQ(stops, kinds["stop_and_go"]);
  mc.allow_stops = false;
  for (int i = 0; i < 200; ++i) {
    Rng r(derive_seed(13, static_cast<std::uint64_t>(i)));
    SpeedProfile p = draw_profile(mc, 4.5, 40.0, 40.0, false, r);
    EXPECT_GT(*std::min_element(p.v_mps.begin(), p.v_mps.end()), 0.0);
  }
}

struct Stats {
  std::vector<double> L, W, H, WB, CL;
  std::set<std::string> subtypes;
  int max_attempts = 0;
  double mean_attempts = 0.0;
};

Stats draw_class_uncached(int cls, int n, std::uint64_t seed, Variety variety) {
  Stats s;
  for (int i = 0; i < n; ++i) {
    Rng r(derive_seed(seed, static_cast<std::uint64_t>(cls), static_cast<std::uint64_t>(i)));
    int attempts = 0;
    const Vehicle v = make_vehicle(cls, r, &attempts, variety);
    s.max_attempts = std::max(s.max_attempts, attempts);
    s.mean_attempts += static_cast<double>(attempts) / n;
    s.L.push_back(v.body.length_m);
    s.W.push_back(v.body.width_m);
    s.H.push_back(v.body.height_m);
    s.WB.push_back(v.body.wheelbase_m);
    s.CL.push_back(v.body.clearance_m);
    s.subtypes.insert(v.subtype);
  }
  return s;
}

// 300 draws per class and variety, shared by the tests below.
const Stats& draw_class(int cls, Variety variety = Variety::Default) {
  static std::map<std::pair<int, Variety>, Stats> cache;
  const auto key = std::make_pair(cls, variety);
  auto it = cache.find(key);
  if (it == cache.end()) it = cache.emplace(key, draw_class_uncached(cls, 300, 99, variety)).first;
  return it->second;
}

double mean(const std::vector<double>& x) {
  double s = 0;
  for (double v : x) s += v;
  return s / static_cast<double>(x.size());
}
double sd(const std::vector<double>& x) {
  const double m = mean(x);
  double s = 0;
  for (double v : x) s += (v - m) * (v - m);
  return std::sqrt(s / static_cast<double>(x.size()));
}

class ClassDims : public ::testing::TestWithParam<std::tuple<int, Variety>> {};

TEST_P(ClassDims, InsideDocumentedRangesAndVaried) {
  const int cls = std::get<0>(GetParam());
  const Variety variety = std::get<1>(GetParam());
  const ClassSpec& spec = class_spec(cls);
  ASSERT_STREQ(spec.name, kClassNames[cls]);
  const Stats& s = draw_class(cls, variety);
  // Redraws outside the ranges are rare: the distributions sit inside them.
  EXPECT_LT(s.max_attempts, 50) << spec.name;
  EXPECT_LT(s.mean_attempts, 1.5) << spec.name;
  auto check = [&](const std::vector<double>& x, const double r[2], const char* what, double min_rel_sd) {
    for (double v : x) {
      EXPECT_GE(v, r[0]) << spec.name << " " << what;
      EXPECT_LE(v, r[1]) << spec.name << " " << what;
    }
    const double m = mean(x);
    // The mean lies well inside the range, and the dimension varies (not one template).
    EXPECT_GT(m, r[0] + 0.1 * (r[1] - r[0])) << spec.name << " " << what;
    EXPECT_LT(m, r[1] - 0.1 * (r[1] - r[0])) << spec.name << " " << what;
    EXPECT_GT(sd(x), min_rel_sd * m) << spec.name << " " << what;
  };
  check(s.L, spec.length, "length", 0.025);
  check(s.W, spec.width, "width", 0.01);
  check(s.H, spec.height, "height", 0.015);
  check(s.WB, spec.wheelbase, "wheelbase", 0.02);
  check(s.CL, spec.clearance, "clearance", 0.03);
  EXPECT_GE(s.subtypes.size(), 2u) << spec.name;
  // Continuous lengths: no single length repeats.
  std::vector<double> L = s.L;
  std::sort(L.begin(), L.end());
  EXPECT_EQ(std::unique(L.begin(), L.end()) - L.begin(), static_cast<long>(L.size()));
}

INSTANTIATE_TEST_SUITE_P(AllClasses, ClassDims,
                         ::testing::Combine(::testing::Range(0, 9), ::testing::Values(Variety::Default, Variety::Wide, Variety::Broad)),
                         [](const ::testing::TestParamInfo<std::tuple<int, Variety>>& i) {
                           return std::string(kClassNames[std::get<0>(i.param)]) + "_" +
                                  variety_name(std::get<1>(i.param));
                         });

// The wide variety adds the documented subtypes (docs/simulator.md, "Shape variety") and keeps
// every default subtype family; the default variety never draws a wide-only subtype.
TEST(ClassDims, WideVarietyAddsSubtypes) {
  const std::map<int, std::vector<std::string>> wide_only = {
      {1, {"intercity_coach", "urban_lowfloor_bus"}},
      {2, {"curtainsider_truck", "tipper_truck", "bonneted_truck"}},
      {3, {"offroad_jeep_softtop"}},
      {4, {"microvan_cargo", "microvan_passenger", "large_van_highroof_cargo", "large_van_lowroof_passenger"}},
      {5, {"hot_hatchback_5door", "city_hatchback_3door", "compact_hatchback_5door"}},
      {6, {"double_cab_pickup_rollbar", "double_cab_pickup_rack"}},
      {7, {"fastback_sedan"}},
      {8, {"coupe_suv", "boxy_suv"}}};
  for (const auto& [cls, names] : wide_only) {
    const Stats& d = draw_class(cls);
    const Stats& w = draw_class(cls, Variety::Wide);
    EXPECT_GT(w.subtypes.size(), d.subtypes.size()) << kClassNames[cls];
    for (const std::string& n : names) {
      EXPECT_TRUE(w.subtypes.count(n)) << kClassNames[cls] << ": no " << n << " in 300 wide draws";
      EXPECT_FALSE(d.subtypes.count(n)) << kClassNames[cls] << ": " << n << " in the default variety";
    }
  }
}

TEST(ClassDims, NeighbouringClassesOverlap) {
  auto range = [](const std::vector<double>& x) {
    return std::make_pair(*std::min_element(x.begin(), x.end()), *std::max_element(x.begin(), x.end()));
  };
  auto overlap = [&](const std::vector<double>& a, const std::vector<double>& b) {
    const auto ra = range(a), rb = range(b);
    return std::min(ra.second, rb.second) - std::max(ra.first, rb.first);
  };
  const Stats &hatch = draw_class(5), &sedan = draw_class(7), &suv = draw_class(8), &jeep = draw_class(3),
              &van = draw_class(4), &truck = draw_class(2), &bus = draw_class(1), &pickup = draw_class(6);
  EXPECT_GT(overlap(hatch.L, sedan.L), 0.3);
  EXPECT_GT(overlap(sedan.L, suv.L), 0.3);
  EXPECT_GT(overlap(suv.L, jeep.L), 0.3);
  EXPECT_GT(overlap(suv.H, jeep.H), 0.1);
  EXPECT_GT(overlap(hatch.H, sedan.H), 0.05);
  EXPECT_GT(overlap(van.L, truck.L), 0.5);
  EXPECT_GT(overlap(van.H, truck.H), 0.3);
  EXPECT_GT(overlap(van.L, bus.L), 0.2);
  EXPECT_GT(overlap(bus.H, truck.H), 0.3);
  EXPECT_GT(overlap(pickup.L, suv.L), 0.3);
}

TEST(ClassDims, ShapesDifferNotJustScaled) {
  // Two vehicles of one class scaled to the same length still differ in their profile:
  // compare the normalised roof-line heights at 10 stations for 40 sedans.
  std::vector<std::vector<double>> lines;
  for (int i = 0; i < 40; ++i) {
    Rng r(derive_seed(5, 7, static_cast<std::uint64_t>(i)));
    const Vehicle v = make_vehicle(7, r);
    Section s;
    std::vector<double> line;
    for (int k = 1; k <= 10; ++k) {
      const double u = v.body.length_m * k / 11.0;
      body_section(v.body, u, false, &s);
      double w = 0;
      Material m;
      top_probe(v.body, s, u, 0.0, &w, &m);
      line.push_back(w / v.body.height_m);
    }
    lines.push_back(line);
  }
  double spread = 0;
  for (int k = 0; k < 10; ++k) {
    std::vector<double> col;
    for (const auto& l : lines) col.push_back(l[static_cast<std::size_t>(k)]);
    spread += sd(col);
  }
  EXPECT_GT(spread / 10.0, 0.02);
}

TEST(Scene, StaticCastHitsRoad) {
  LaneConfig lane;
  lane.pole = false;
  const Vec3d o{0, 0, 2.75};
  for (double th = 20; th <= 89; th += 3) {
    const Vec3d d = beam_direction_scanner(th);
    double t, c;
    Material m;
    ASSERT_TRUE(cast_static(lane, o, d, 60.0, &t, &m, &c));
    const double y = t * d[1], z = 2.75 + t * d[2];
    // On a surface, or on a kerb face between the heights either side of it.
    const double a = ground_height(lane, y - 1e-6), b = ground_height(lane, y + 1e-6);
    EXPECT_GE(z, std::min(a, b) - 1e-9) << th;
    EXPECT_LE(z, std::max(a, b) + 1e-9) << th;
  }
}

}  // namespace
}  // namespace avc::sim
