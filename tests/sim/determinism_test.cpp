// The same seed gives the same bytes on every platform: the serial stream of a short session and
// its first camera frames, hashed (FNV-1a 64), against values produced on x86-64.
//
// Golden values: produced by this test on x86-64 (Debian 12, GCC 12.2, Release and Debug builds
// agree) with AVC_SIM_PRINT_HASHES=1, which prints the hashes it computes. They change whenever
// the simulator's output changes on purpose; regenerate them then. The aarch64 build runs the same
// test under qemu: equal hashes there are the cross-architecture check.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <vector>

#include "recording.hpp"
#include "session.hpp"
#include "vehicle_factory.hpp"

namespace avc::sim {
namespace {

// Produced on x86-64 as described above.
constexpr std::size_t kGoldenSerialSize = 622566;
constexpr std::uint64_t kGoldenSerialHash = 0x97b5d684452cd84bull;
constexpr std::size_t kGoldenFramesSize = 12493808;
constexpr std::uint64_t kGoldenFramesHash = 0x441840587f3b6669ull;
constexpr std::uint64_t kGoldenGeometryHash = 0x8b27845d5ef190f4ull;
constexpr std::uint64_t kGoldenWideGeometryHash = 0x06ce344b9610e0caull;  // --variety wide

std::uint64_t fnv1a(const std::vector<std::uint8_t>& b) {
  std::uint64_t h = 0xcbf29ce484222325ull;
  for (std::uint8_t x : b) {
    h ^= x;
    h *= 0x100000001b3ull;
  }
  return h;
}

SessionConfig config() {
  SessionConfig cfg;
  cfg.vehicles = 3;
  cfg.seed = 4242;
  cfg.frames = false;
  cfg.pedestrians = true;
  cfg.pedestrian_rate_per_min = 12.0;
  cfg.lead_in_s = 0.5;
  cfg.tail_s = 0.2;
  cfg.p_long_gap = 0.0;
  cfg.motion.min_speed_kmh = 25.0;
  cfg.quiet = true;
  return cfg;
}

bool print_hashes() { return std::getenv("AVC_SIM_PRINT_HASHES") != nullptr; }

// Every class's shape generator: all part parameters of 20 vehicles per class.
std::uint64_t geometry_hash(Variety variety) {
  std::vector<std::uint8_t> bytes;
  auto put = [&](double x) {
    const auto* p = reinterpret_cast<const std::uint8_t*>(&x);
    bytes.insert(bytes.end(), p, p + sizeof x);
  };
  for (int c = 0; c < 9; ++c) {
    for (int i = 0; i < 20; ++i) {
      Rng r(derive_seed(77, static_cast<std::uint64_t>(c), static_cast<std::uint64_t>(i)));
      const Vehicle v = make_vehicle(c, r, nullptr, variety);
      put(v.body.length_m);
      put(v.body.clearance_m);
      for (const Part& p : v.body.parts) {
        for (double x : {p.u0, p.u1, p.v0, p.v1, p.w0, p.w1, p.cu, p.cv, p.cw, p.ru, p.rv, p.rw}) put(x);
        for (double x : p.shell.top.z) put(x);
        for (double x : p.shell.top.u) put(x);
      }
      for (const Surface& s : v.body.surfaces) put(s.rho);
      if (variety != Variety::Default) put(v.body.glass_reflect_scale);
    }
  }
  return fnv1a(bytes);
}

TEST(Determinism, VehicleGeometryMatchesGolden) {
  const std::uint64_t h = geometry_hash(Variety::Default);
  if (print_hashes()) std::printf("geometry: hash 0x%016llxull\n", static_cast<unsigned long long>(h));
  EXPECT_EQ(h, kGoldenGeometryHash);
}

// The wide variety draws from its own streams: as deterministic, on both architectures.
TEST(Determinism, WideVarietyGeometryMatchesGolden) {
  const std::uint64_t h = geometry_hash(Variety::Wide);
  if (print_hashes()) std::printf("wide geometry: hash 0x%016llxull\n", static_cast<unsigned long long>(h));
  EXPECT_EQ(h, kGoldenWideGeometryHash);
  EXPECT_NE(h, geometry_hash(Variety::Default));
}

// The broad variety (docs/simulator.md, "Broad variety"): deterministic, and other shapes than
// the wide variety it extends (its own third stream; the wide golden above is unchanged).
TEST(Determinism, BroadVarietyIsDeterministicAndNotTheWideVariety) {
  const std::uint64_t h = geometry_hash(Variety::Broad);
  EXPECT_EQ(h, geometry_hash(Variety::Broad));
  EXPECT_NE(h, geometry_hash(Variety::Wide));
  EXPECT_NE(h, geometry_hash(Variety::Default));
}

TEST(Determinism, SerialBytesMatchGolden) {
  SessionConfig cfg = config();
  SessionPlan plan = plan_session(cfg);
  MemorySink serial;
  run_session(cfg, plan, &serial, nullptr, nullptr);
  const std::uint64_t h = fnv1a(serial.data);
  if (print_hashes())
    std::printf("serial: size %zu hash 0x%016llxull\n", serial.data.size(), static_cast<unsigned long long>(h));
  EXPECT_EQ(serial.data.size(), kGoldenSerialSize);
  EXPECT_EQ(h, kGoldenSerialHash);
}

TEST(Determinism, FramesMatchGolden) {
  SessionConfig cfg = config();
  cfg.vehicles = 1;
  cfg.pedestrians = false;
  cfg.frames = true;
  cfg.seed = 4343;
  SessionPlan plan = plan_session(cfg);
  plan.duration_s = std::min(plan.duration_s, plan.vehicles[0]->object.t_enter + 0.4);  // ~ 2 s of frames
  MemorySink serial, frames;
  run_session(cfg, plan, &serial, &frames, nullptr);
  const std::uint64_t h = fnv1a(frames.data);
  if (print_hashes())
    std::printf("frames: size %zu hash 0x%016llxull\n", frames.data.size(), static_cast<unsigned long long>(h));
  EXPECT_EQ(frames.data.size(), kGoldenFramesSize);
  EXPECT_EQ(h, kGoldenFramesHash);
}

}  // namespace
}  // namespace avc::sim
