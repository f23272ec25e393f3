// The lane's hard cases (issue 12 §3, docs/cloud.md "The lane's hard cases"), on simulated
// sessions (host only: runs avc-sim): rain and snow on an empty lane make no vehicle; rain keeps
// every vehicle and its measurements; a blocked front screen neither makes a permanent vehicle
// nor loses vehicles; lane changes, straddling, a long stop in the plane, reversing and
// pedestrians beside a vehicle give one vehicle per simulated vehicle.
#include <unistd.h>

#include "sim_replay.hpp"

namespace avc::cloud {
namespace {

using namespace simtest;

struct Session {
  json truth;
  std::vector<Found> found;
  FrontEndStats stats;
  std::uint64_t allocs = 0;
};

using Tweak = void (*)(FrontEndConfig*);

Session run(const std::string& name, const std::string& args, Tweak tweak = nullptr) {
  Session r;
  // The process id keeps two runs of this test on one machine (two build trees) apart.
  const fs::path dir = fs::path(testing::TempDir()) / ("avc_hard_" + name + "_" + std::to_string(::getpid()));
  simulate(dir, args);
  const json scene = read_json(dir / "scene.json");
  r.truth = read_json(dir / "truth.json");
  FrontEndConfig cfg = config_for(scene);
  if (tweak) tweak(&cfg);
  EXPECT_EQ(cfg.validate(), nullptr);
  speed::ProfileSpeedSource src(r.truth.at("vehicles").size() + 1, 100000);
  add_truth_profiles(r.truth, &src);
  VehicleFrontEnd fe(cfg);
  FrontEndSink sink(fe, src);
  replay(dir, fe, sink);
  r.found = sink.found;
  r.stats = fe.stats();
  r.allocs = sink.allocs;
  fs::remove_all(dir);
  return r;
}

// One found vehicle per simulated vehicle, each matched once; lengths within `len_tol` of truth.
void expect_one_each(const Session& r, const char* what, double len_tol = 0.1) {
  const json& tv = r.truth.at("vehicles");
  std::vector<int> used(r.found.size(), 0);
  for (const json& v : tv) {
    const int k = best_match(v, r.found);
    if (k < 0) {
      ADD_FAILURE() << what << ": vehicle " << v.at("id") << " (" << v.at("class") << ") not found";
      continue;
    }
    ++used[static_cast<std::size_t>(k)];
    const Found& f = r.found[static_cast<std::size_t>(k)];
    const double L = v.at("length_m").get<double>();
    std::printf("  %s: %2d %-9s length %6.3f / %6.3f m  width %5.2f / %5.2f m  height %5.2f / %5.2f m\n", what,
                v.at("id").get<int>(), v.at("class").get<std::string>().c_str(), f.length_m, L, f.width_m,
                v.at("width_m").get<double>(), f.height_m, v.at("height_m").get<double>());
    EXPECT_NEAR(f.length_m, L, std::max(len_tol * L, 0.3)) << what << " vehicle " << v.at("id");
  }
  for (std::size_t i = 0; i < used.size(); ++i)
    EXPECT_EQ(used[i], 1) << what << ": found vehicle " << i << " matches " << used[i] << " simulated vehicles";
  EXPECT_EQ(r.found.size(), tv.size()) << what;
  EXPECT_EQ(r.allocs, 0u) << what << ": heap allocations per scan / vehicle";
}

// Two minutes of heavy rain (50 mm/h) on an empty lane: no vehicle. Without the isolated-beam
// rule the same scans start phantom vehicles (the rule is what keeps the lane empty).
TEST(HardCases, RainOnEmptyLaneMakesNoVehicle) {
  const std::string args = "--vehicles 0 --lead-in-s 120 --no-pedestrians --rain 50 --seed 1201";
  const Session r = run("rain_empty", args);
  std::printf("rain 50 mm/h, 120 s: %llu vehicles started, %llu queued, %llu isolated beams ignored\n",
              static_cast<unsigned long long>(r.stats.vehicles_started),
              static_cast<unsigned long long>(r.stats.vehicles_queued),
              static_cast<unsigned long long>(r.stats.beams_isolated));
  EXPECT_EQ(r.stats.vehicles_queued, 0u);
  EXPECT_GT(r.stats.beams_isolated, 1000u);
  const Session r_off = run("rain_empty_off", args, [](FrontEndConfig* c) { c->robust.drop_isolated = false; });
  std::printf("  without the rule: %llu vehicles queued\n",
              static_cast<unsigned long long>(r_off.stats.vehicles_queued));
  EXPECT_GT(r_off.stats.vehicles_queued, 5u);
}

TEST(HardCases, SnowOnEmptyLaneMakesNoVehicle) {
  const Session r = run("snow_empty", "--vehicles 0 --lead-in-s 120 --no-pedestrians --snow 1 --seed 1203");
  std::printf("snow 1 mm/h, 120 s: %llu started, %llu rejected small, %llu queued\n",
              static_cast<unsigned long long>(r.stats.vehicles_started),
              static_cast<unsigned long long>(r.stats.vehicles_rejected_small),
              static_cast<unsigned long long>(r.stats.vehicles_queued));
  EXPECT_EQ(r.stats.vehicles_queued, 0u);
}

// The same traffic dry and in 25 mm/h rain: every vehicle found once, measurements kept, at the
// defaults (weather.repair on since session 7: with cloud_min_neighbours 2 everywhere and the
// temporal rule without surface_run_beams the van came out 14 cm narrow and the bike 11 cm).
TEST(HardCases, RainKeepsVehiclesAndMeasurements) {
  const std::string traffic = "--vehicles 6 --no-pedestrians --seed 1202";
  const Session dry = run("traffic_dry", traffic);
  const Session wet = run("traffic_rain", traffic + " --rain 25");
  expect_one_each(dry, "dry");
  expect_one_each(wet, "rain");
  for (const json& v : wet.truth.at("vehicles")) {
    const int a = best_match(v, dry.found), b = best_match(v, wet.found);
    if (a < 0 || b < 0) continue;
    const Found& d = dry.found[static_cast<std::size_t>(a)];
    const Found& w = wet.found[static_cast<std::size_t>(b)];
    EXPECT_NEAR(w.length_m, d.length_m, 0.05 * d.length_m + 0.1) << "vehicle " << v.at("id");
    EXPECT_NEAR(w.height_m, d.height_m, 0.05) << "vehicle " << v.at("id");
    EXPECT_NEAR(w.width_m, d.width_m, 0.1) << "vehicle " << v.at("id");
  }
}

// A front screen blocked over 15 degrees of the lane: after the background was learned (road
// beams now dropping out) and from the start (no background on them). No permanent vehicle, no
// vehicle lost, tailgaters still split (the count).
TEST(HardCases, BlockedScreenNeitherInventsNorLosesVehicles) {
  const std::string traffic = "--vehicles 6 --no-pedestrians --seed 1204 --window-block 20,35";
  // Lengths within 40 %: a bike at the far side of the lane is mostly behind the blocked beams.
  expect_one_each(run("block_late", traffic + " --window-block-from-s 15"), "blocked after learning", 0.4);
  expect_one_each(run("block_dirty", traffic + " --window-block-p 0.6"), "dirty (60 % dropouts)", 0.4);
}

// A vehicle changing lanes in the plane (8 deg yaw) and vehicles straddling the far lane edge:
// one vehicle each (lengths grow with the yaw: L + W tan(yaw) at the heading's speed).
TEST(HardCases, LaneChangeAndStraddlingGiveOneVehicleEach) {
  expect_one_each(run("yaw", "--vehicles 4 --no-pedestrians --seed 1205 --yaw-deg 8 --classes sedan,van,truck,suv"),
                  "yaw 8 deg", 0.15);
  expect_one_each(
      run("straddle", "--vehicles 4 --no-pedestrians --seed 1206 --lane-offset-m 1.3 --classes sedan,van,truck,suv"),
      "straddling", 0.15);
}

// Vehicles standing in the plane for 35 s (a toll barrier), with absorption after 20 s instead
// of 2 min (to keep the test short; docs/results.md has 3 min at the defaults): each one vehicle
// of the right length, nothing absorbed into the background. Without the stationary rules the
// same vehicles are absorbed into the background as road.
TEST(HardCases, VehicleStoppedInThePlaneIsOneVehicle) {
  const std::string args =
      "--vehicles 2 --no-pedestrians --seed 1207 --classes sedan,van --motion stop_and_go "
      "--dwell-s 35,35 --stop-at-m 2 --min-speed-kmh 15 --max-speed-kmh 30";
  const Session r = run("stop", args, [](FrontEndConfig* c) { c->background.absorb_scans = 750; });
  std::printf("stopped 35 s: %llu scans not stored, %llu absorbed\n",
              static_cast<unsigned long long>(r.stats.scans_stationary),
              static_cast<unsigned long long>(r.stats.background_absorbed));
  expect_one_each(r, "stopped 35 s", 0.15);  // accumulated-mean registration of a braking vehicle
  EXPECT_EQ(r.stats.background_absorbed, 0u);
  EXPECT_GT(r.stats.scans_stationary, 1000u);
  for (const Found& f : r.found) EXPECT_FALSE(f.reversed) << "stopped and drove on: not reversed";
  const Session off = run("stop_off", args, [](FrontEndConfig* c) {
    c->background.absorb_scans = 750;
    c->stationary.enabled = false;
  });
  std::printf("  without the rules: %zu vehicles, %llu absorbed\n", off.found.size(),
              static_cast<unsigned long long>(off.stats.background_absorbed));
  EXPECT_GT(off.stats.background_absorbed, 0u);  // the vehicles became road
}

// Pedestrians walking through the plane beside every vehicle: no extra vehicle, none merged.
TEST(HardCases, PedestrianBesideAVehicleIsNotAVehicle) {
  expect_one_each(run("beside",
                      "--vehicles 4 --no-pedestrians --pedestrian-beside --seed 1208 "
                      "--classes sedan,van,hatchback,suv"),
                  "pedestrian beside", 0.15);
}

// A vehicle entering the plane by 1.5 m and backing out (every 2nd vehicle): one vehicle for it
// (its front seen twice), flagged `reversed` (reversal.hpp) for at least one of the two; the
// others unchanged and never flagged, no vehicle left open.
TEST(HardCases, ReversingVehicleIsOneShortVehicle) {
  const Session r = run("reverse",
                        "--vehicles 4 --no-pedestrians --seed 1209 --reverse-every 2 --reverse-depth-m 1.5 "
                        "--classes sedan,van,suv");
  const json& tv = r.truth.at("vehicles");
  EXPECT_EQ(r.found.size(), tv.size());
  for (const json& v : tv) {
    const int k = best_match(v, r.found);
    ASSERT_GE(k, 0) << "vehicle " << v.at("id");
    const Found& f = r.found[static_cast<std::size_t>(k)];
    std::printf("  reversing test: %d %s reversing=%d flagged=%d length %.2f m (true %.2f m)\n", v.at("id").get<int>(),
                v.at("class").get<std::string>().c_str(), v.contains("reversing_depth_m") ? 1 : 0, f.reversed ? 1 : 0,
                f.length_m, v.at("length_m").get<double>());
    if (!v.contains("reversing_depth_m")) {
      EXPECT_FALSE(f.reversed) << "drove through: vehicle " << v.at("id");
      EXPECT_NEAR(f.length_m, v.at("length_m").get<double>(), 0.1 * v.at("length_m").get<double>());
    }
  }
  // Recall is not 100 % (docs/results.md: 4 of 5 and 8 of 10 on other seeds): here the van of
  // vehicle 1 is flagged and the van of vehicle 3 is not (not analysed).
  EXPECT_GE(r.stats.vehicles_reversed, 1u);
}

}  // namespace
}  // namespace avc::cloud
