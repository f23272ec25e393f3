// The weather repair of a vehicle's range image and the reversal detector (issue 12 §3;
// src/avc/cloud/weather_repair.hpp, reversal.hpp) on synthetic range images whose answers
// follow from their construction: a smooth surface with one raindrop, one dropout and one
// particle seen in a single scan; a pass that stops and retraces itself versus one that stops
// and drives on.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <span>
#include <vector>

#include "avc/cloud/companion_filter.hpp"
#include "avc/cloud/reversal.hpp"
#include "avc/cloud/vehicle.hpp"
#include "avc/cloud/scan_robustness.hpp"
#include "avc/cloud/weather_repair.hpp"

namespace avc::cloud {
namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();
constexpr std::size_t kBeams = 40;

// A tilted plane seen by 40 beams: range grows 2 cm a beam and 1 cm a scan (one smooth surface).
std::vector<float> surface_row(std::size_t s) {
  std::vector<float> r(kBeams);
  for (std::size_t b = 0; b < kBeams; ++b) r[b] = 3.0f + 0.02f * static_cast<float>(b) + 0.01f * static_cast<float>(s);
  return r;
}

TEST(WeatherRepair, ParticleOnASurfaceTakesTheSurfaceRange) {
  WeatherRepairConfig cfg;
  const auto prev = surface_row(0), next = surface_row(2);
  auto cur = surface_row(1);
  const float truth = cur[10];
  cur[10] = 1.2f;  // a raindrop 1.2 m from the scanner in front of the surface
  std::vector<float> out(kBeams);
  const WeatherRepairCounts c = repair_weather_row(cfg, prev, cur, next, out);
  EXPECT_EQ(c.particles, 1u);
  EXPECT_NEAR(out[10], truth, 0.005f);
  for (std::size_t b = 0; b < kBeams; ++b)
    if (b != 10) {
      EXPECT_FLOAT_EQ(out[b], cur[b]) << "beam " << b << " is surface: unchanged";
    }
  cfg.outlier_m = 2.5f;    // the particle is nearer by 2.0 m: no longer an outlier, and it is
  cfg.temporal_beams = 0;  // not dropped either without the temporal rule
  (void)repair_weather_row(cfg, prev, cur, next, out);
  EXPECT_FLOAT_EQ(out[10], 1.2f);
}

TEST(WeatherRepair, DropoutIsFilledOnlyWhenAsked) {
  WeatherRepairConfig cfg;
  const auto prev = surface_row(0), next = surface_row(2);
  auto cur = surface_row(1);
  const float truth = cur[20];
  cur[20] = kNaN;
  std::vector<float> out(kBeams);
  EXPECT_EQ(repair_weather_row(cfg, prev, cur, next, out).dropouts, 0u);  // default: off
  EXPECT_TRUE(std::isnan(out[20]));
  cfg.fill_dropouts = true;
  EXPECT_EQ(repair_weather_row(cfg, prev, cur, next, out).dropouts, 1u);
  EXPECT_NEAR(out[20], truth, 0.005f);
}

TEST(WeatherRepair, ReturnSeenInOneScanOnlyIsDropped) {
  WeatherRepairConfig cfg;
  std::vector<float> prev(kBeams, kNaN), cur(kBeams, kNaN), next(kBeams, kNaN);
  // Two flakes side by side (they support each other in the scan) in front of nothing.
  cur[5] = 1.00f;
  cur[6] = 1.02f;
  // A surface patch present in all three scans.
  for (std::size_t b = 20; b < 30; ++b) prev[b] = cur[b] = next[b] = 4.0f;
  std::vector<float> out(kBeams);
  const WeatherRepairCounts c = repair_weather_row(cfg, prev, cur, next, out);
  EXPECT_EQ(c.transient, 2u);
  EXPECT_TRUE(std::isnan(out[5]) && std::isnan(out[6]));
  for (std::size_t b = 20; b < 30; ++b) EXPECT_FLOAT_EQ(out[b], 4.0f);
  cfg.temporal_beams = 0;
  EXPECT_EQ(repair_weather_row(cfg, prev, cur, next, out).transient, 0u);
}

// A vehicle's front row: its face reads 0.2 m nearer one scan later on every beam (it moves
// along the beams), so no return of the row is seen again within temporal_gap_m; it is a run
// of 12 beams 2 cm apart, so the temporal rule keeps it (surface_run_beams). Three flakes side
// by side in the same row (the most a particle covers) are still dropped. Without the run rule
// the whole row goes (what cost vehicles their front rows in rain before session 7).
TEST(WeatherRepair, MovingFaceIsKeptThreeBeamParticleIsNot) {
  WeatherRepairConfig cfg;
  std::vector<float> prev(kBeams, kNaN), cur(kBeams, kNaN), next(kBeams, kNaN);
  for (std::size_t b = 20; b < 32; ++b) {
    cur[b] = 4.0f + 0.02f * static_cast<float>(b - 20);
    next[b] = cur[b] - 0.2f;
  }
  cur[5] = 1.00f;
  cur[6] = 1.03f;
  cur[7] = 1.06f;
  std::vector<float> out(kBeams);
  const WeatherRepairCounts c = repair_weather_row(cfg, std::span<const float>(), cur, next, out);
  EXPECT_EQ(c.transient, 3u);
  EXPECT_TRUE(std::isnan(out[5]) && std::isnan(out[6]) && std::isnan(out[7]));
  for (std::size_t b = 20; b < 32; ++b) EXPECT_FLOAT_EQ(out[b], cur[b]) << "beam " << b;
  cfg.surface_run_beams = 0;
  EXPECT_EQ(repair_weather_row(cfg, std::span<const float>(), cur, next, out).transient, 15u);
}

// In weather a cloud point near the screen needs cloud_min_neighbours (2: a drop can cover two
// beams), a farther one cloud_min_neighbours_far (1: a silhouette edge beside a dropout).
TEST(WeatherRepair, CloudFilterAsksFewerNeighboursFarFromTheScreen) {
  ScanRobustnessConfig cfg;
  EXPECT_EQ(cloud_min_neighbours_at(cfg, 1.0f), 2u);
  EXPECT_EQ(cloud_min_neighbours_at(cfg, 4.0f), 1u);
  std::vector<float> row(kBeams, kNaN);
  row[10] = 1.00f;  // a two-beam drop at 1 m
  row[11] = 1.01f;
  row[30] = 4.50f;  // a far edge: beam 31 dropped out, beam 29 is beyond the silhouette
  row[32] = 4.52f;
  EXPECT_TRUE(isolated_return(cfg, row, 10, cloud_min_neighbours_at(cfg, row[10])));
  EXPECT_FALSE(isolated_return(cfg, row, 30, cloud_min_neighbours_at(cfg, row[30])));
  EXPECT_TRUE(isolated_return(cfg, row, 30, cfg.cloud_min_neighbours));  // the old rule: eroded
}

// The companion filter's bottom rule (companion_filter.hpp, max_bottom_m): a car's near side
// (y 3.0-3.3, 40 scans, low) and, apart across its side windows, its far roof over the far
// edge (y 4.1-4.6, z 1.4, 15 of the 40 scans): at the default the roof run is a companion
// (narrow, beside the far edge, a short part of the scans) and goes; with max_bottom_m = 0.6
// it stays, and a pedestrian (z from 0.1, 10 scans) beside the near edge still goes.
TEST(Companion, HighRunIsTheVehiclesOwnWithTheBottomRule) {
  FixedVector<PointXYZ> pts(4000);
  FixedVector<GridIndex> grid(4000);
  const auto fill = [&]() {
    pts.clear();
    grid.clear();
    for (std::uint16_t s = 0; s < 40; ++s) {
      for (int k = 0; k < 30; ++k) {  // near side
        (void)pts.push_back({-0.1f * s, 3.0f + 0.01f * static_cast<float>(k), 0.3f + 0.03f * static_cast<float>(k)});
        (void)grid.push_back({s, static_cast<std::uint16_t>(k)});
      }
      if (s >= 10 && s < 25)
        for (int k = 0; k < 10; ++k) {  // far roof
          (void)pts.push_back({-0.1f * s, 4.1f + 0.05f * static_cast<float>(k), 1.4f});
          (void)grid.push_back({s, static_cast<std::uint16_t>(40 + k)});
        }
      if (s < 10)
        for (int k = 0; k < 8; ++k) {  // pedestrian beside the near edge
          (void)pts.push_back({-0.1f * s, 1.1f + 0.02f * static_cast<float>(k), 0.1f + 0.2f * static_cast<float>(k)});
          (void)grid.push_back({s, static_cast<std::uint16_t>(60 + k)});
        }
    }
  };
  CompanionConfig cfg;
  fill();
  EXPECT_EQ(drop_companions(cfg, 0.7f, 4.8f, 1.0f, 4.5f, 40, &pts, &grid), 150u + 80u);  // roof and pedestrian
  cfg.max_bottom_m = 0.6f;
  fill();
  EXPECT_EQ(drop_companions(cfg, 0.7f, 4.8f, 1.0f, 4.5f, 40, &pts, &grid), 80u);  // the pedestrian only
  for (const PointXYZ& p : pts.span()) EXPECT_GT(p.y, 2.0f);
}

TEST(WeatherRepair, StreamingRepairDecodesEachRowOnce) {
  const std::size_t rows = 5;
  WeatherRowRepair rep(kBeams);
  rep.start(rows);
  std::vector<int> decoded(rows, 0);
  const WeatherRepairConfig cfg;
  for (std::size_t s = 0; s < rows; ++s) {
    const auto out = rep.row(cfg, s, [&](std::size_t r, std::span<float> dst) {
      ++decoded[r];
      const auto v = surface_row(r);
      std::copy(v.begin(), v.end(), dst.begin());
    });
    ASSERT_EQ(out.size(), kBeams);
    EXPECT_NEAR(out[7], surface_row(s)[7], 1e-6f);
  }
  for (std::size_t s = 0; s < rows; ++s) EXPECT_EQ(decoded[s], 1) << "row " << s;
}

// A profile moving through the plane: row s sees the body cross-section at position x(s); the
// cross-section at x is a height h(x) read as a range (a body that is not prismatic).
struct Pass {
  std::vector<std::vector<float>> rows;
  std::vector<float> background = std::vector<float>(kBeams, 8.f);
  std::span<const float> operator()(std::size_t s) const { return rows[s]; }
};

std::vector<float> section(double x) {
  std::vector<float> r(kBeams, 8.f);                                              // road
  const std::size_t n = static_cast<std::size_t>(std::min(35.0, 5.0 + 6.0 * x));  // taller further back
  for (std::size_t b = 0; b < n; ++b) r[b] = static_cast<float>(5.0 - 0.3 * x - 0.01 * static_cast<double>(b));
  return r;
}

Pass make_pass(bool back_out) {
  Pass p;
  for (int i = 0; i < 40; ++i) p.rows.push_back(section(0.05 * i));  // in: 0 .. 2 m
  for (int i = 0; i < 40; ++i) p.rows.push_back(section(2.0));       // stopped ~1 s
  for (int i = 1; i <= 40; ++i) p.rows.push_back(section(back_out ? 2.0 - 0.05 * i : 2.0 + 0.05 * i));
  return p;
}

TEST(Reversal, RetracingPassIsReversedDrivingOnIsNot) {
  const ReversalConfig cfg;
  const Pass back = make_pass(true), on = make_pass(false);
  const ReversalResult rb = detect_reversal(cfg, back.rows.size(), back.background, 0.15f, back);
  const ReversalResult ro = detect_reversal(cfg, on.rows.size(), on.background, 0.15f, on);
  std::printf("back out: stop %u-%u match %.3f m corr %.2f; drive on: match %.3f m corr %.2f\n", rb.stop_first,
              rb.stop_last, rb.match_m, rb.rank_correlation, ro.match_m, ro.rank_correlation);
  EXPECT_TRUE(rb.stopped);
  EXPECT_TRUE(rb.reversed);
  EXPECT_TRUE(ro.stopped);
  EXPECT_FALSE(ro.reversed);
  ReversalConfig off = cfg;
  off.enabled = false;
  EXPECT_FALSE(detect_reversal(off, back.rows.size(), back.background, 0.15f, back).reversed);
}

TEST(Reversal, NoStopNoVerdict) {
  Pass p;
  for (int i = 0; i < 120; ++i) p.rows.push_back(section(0.05 * i));
  const ReversalResult r = detect_reversal(ReversalConfig{}, p.rows.size(), p.background, 0.15f, p);
  EXPECT_FALSE(r.stopped);
  EXPECT_FALSE(r.reversed);
}

}  // namespace
}  // namespace avc::cloud
