// The worst case avcd's buffers are sized from (docs/avcd.md, "Memory budget"; the defaults in
// src/avc/cloud/front_end_config.hpp, FrontEndCapacity): a 13.5 m bus at walking pace. Through
// the whole daemon (avcd's run_pipeline in replay, default capacities, true speeds):
//   - the longest bus the simulator draws (avc-sim session --seed 16 --classes bus: 13.35 m, the
//     EU limit is 13.5 m) at walking pace (3-3.6 km/h: 0.87 m/s, ~580 scans) is taken whole: no
//     point or scan lost to a capacity, its length within 5 % of the truth;
//   - so is the same bus at 2 km/h (0.56 m/s, the simulator's slowest: 905 of the 1024 rows a
//     vehicle may have, ~113 k lane-crop points; the former 81920-point cloud cut it to 8.84 m);
//   - a vehicle beyond a capacity (here that bus with the rows or the points capped below it)
//     loses its rear and says so: the event has "truncated": true, the status counts it, avcd
//     runs on and exits 0 (never a crash, never a silent cut).
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "inproc_replay.hpp"
#include "runtime.hpp"
#include "test_support.hpp"

namespace {

using namespace avcd_test;
using nlohmann::json;

struct BusRun {
  json truth;    ///< the bus in truth.json
  json event;    ///< its event
  avcd::RunResult res;
  std::string error;
};

BusRun replay_bus(const fs::path& dir, const std::string& kmh_min, const std::string& kmh_max,
                  void (*tweak)(avcd::AvcdConfig&) = nullptr) {
  BusRun r;
  const std::string bin = AVC_BIN_DIR;
  fs::remove_all(dir);
  fs::create_directories(dir);
  const fs::path s = dir / "session";
  const int rc = run({bin + "/avc-sim", "session", "--vehicles", "1", "--seed", "16", "--classes", "bus",
                      "--min-speed-kmh", kmh_min, "--max-speed-kmh", kmh_max, "--no-stops", "--no-frames",
                      "--no-pedestrians", "--lead-in-s", "1", "--out", s.string(), "--quiet"},
                     dir / "sim.err");
  if (rc != 0) {
    r.error = "avc-sim session failed: " + read_file(dir / "sim.err");
    return r;
  }
  r.truth = json::parse(read_file(s / "truth.json"))["vehicles"][0];
  const fs::path model = dir / "model.avcm";
  write_bytes(model, synthetic_model_blob(7, [](avc::model::ModelData&) {}));
  auto [cfg, mode] = in_process_replay(model, dir / "events.jsonl", s, "truth");
  if (tweak) tweak(cfg);
  if (avcd::run_pipeline(cfg, mode, nullptr, &r.res) != 0) {
    r.error = "run_pipeline: " + r.res.error;
    return r;
  }
  const auto lines = lines_of(read_file(dir / "events.jsonl"));
  if (lines.size() != 1) {
    r.error = std::to_string(lines.size()) + " events for one bus";
    return r;
  }
  r.event = json::parse(lines[0]);
  std::printf("bus %.2f m at %.2f m/s: event length %.3f m, %d scans, %d points, truncated %s\n",
              r.truth["length_m"].get<double>(), r.event["speed_mps"].get<double>(),
              r.event["length_m"].get<double>(), r.event["scans"].get<int>(), r.event["points"].get<int>(),
              r.event["truncated"].get<bool>() ? "yes" : "no");
  return r;
}

TEST(AvcdWorstCase, LongestBusAtWalkingPaceFitsTheBuffersWhole) {
  const fs::path dir = fs::path(::testing::TempDir()) / ("avcd_worst_walk_" + std::to_string(::getpid()));
  const BusRun r = replay_bus(dir, "3", "3.6");
  ASSERT_TRUE(r.error.empty()) << r.error;
  const double L = r.truth["length_m"].get<double>();
  ASSERT_GT(L, 13.3) << "the simulator's draw changed: pick the seed of its longest bus again";
  EXPECT_LT(r.event["speed_mps"].get<double>(), 1.0) << "walking pace";
  EXPECT_GT(r.event["scans"].get<int>(), 500);
  EXPECT_FALSE(r.event["truncated"].get<bool>());
  EXPECT_EQ(r.res.counters.truncated, 0u);
  EXPECT_NEAR(r.event["length_m"].get<double>(), L, 0.05 * L);
  if (!std::getenv("AVCD_TEST_KEEP")) fs::remove_all(dir);
}

TEST(AvcdWorstCase, LongestBusAtTheSlowestSimulatedPaceFitsTheBuffersWhole) {
  const fs::path dir = fs::path(::testing::TempDir()) / ("avcd_worst_slow_" + std::to_string(::getpid()));
  const BusRun r = replay_bus(dir, "2", "2");
  ASSERT_TRUE(r.error.empty()) << r.error;
  const double L = r.truth["length_m"].get<double>();
  EXPECT_GT(r.event["scans"].get<int>(), 850);
  EXPECT_FALSE(r.event["truncated"].get<bool>());
  EXPECT_EQ(r.res.counters.truncated, 0u);
  EXPECT_NEAR(r.event["length_m"].get<double>(), L, 0.05 * L);
  if (!std::getenv("AVCD_TEST_KEEP")) fs::remove_all(dir);
}

void expect_reported_truncated(const BusRun& r, const char* what) {
  ASSERT_TRUE(r.error.empty()) << what << ": " << r.error;
  EXPECT_TRUE(r.event["truncated"].get<bool>()) << what << " beyond the capacity must be reported";
  EXPECT_EQ(r.res.counters.truncated, 1u) << what;
  EXPECT_LT(r.event["length_m"].get<double>(), 0.95 * r.truth["length_m"].get<double>()) << what << ": its rear is cut";
  EXPECT_TRUE(r.event["class"].is_string()) << what;
}

TEST(AvcdWorstCase, BeyondACapacityIsReportedTruncatedNeverACrash) {
  const fs::path dir = fs::path(::testing::TempDir()) / ("avcd_worst_cut_" + std::to_string(::getpid()));
  expect_reported_truncated(replay_bus(dir, "2", "2",
                                       [](avcd::AvcdConfig& c) { c.front_end.capacity.max_scans_per_vehicle = 600; }),
                            "rows");
  expect_reported_truncated(replay_bus(dir, "2", "2",
                                       [](avcd::AvcdConfig& c) { c.front_end.capacity.max_points_per_vehicle = 60000; }),
                            "points");
  if (!std::getenv("AVCD_TEST_KEEP")) fs::remove_all(dir);
}

}  // namespace
