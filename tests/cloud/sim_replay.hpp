// Shared by the front-end tests on simulated sessions (host only: they run avc-sim): simulate a
// session directory, decode its serial.avcrec as the driver decoded it live, and push it
// through a VehicleFrontEnd configured from scene.json with truth.json's speed profiles.
#pragma once
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "avc/cloud/vehicle_front_end.hpp"
#include "avc/speed/speed_sources.hpp"
#include "hal/recording_decode.hpp"
#include "hal/recording_file.hpp"
#include "support/alloc_counter.hpp"

namespace avc::cloud::simtest {

namespace fs = std::filesystem;
using json = nlohmann::json;

inline json read_json(const fs::path& p) {
  std::ifstream f(p);
  std::stringstream ss;
  ss << f.rdbuf();
  return json::parse(ss.str());
}

struct Found {
  std::int64_t t_start_ns, t_end_ns;
  float length_m, height_m, width_m, speed_mps;
  bool reversed = false;  ///< the front end flagged it as backing out (reversal.hpp)
};

/// Pushes every B0 telegram into the front end and pops vehicles as they complete; counts heap
/// allocations in push_scan / pop_vehicle after the first vehicle (warm-up).
class FrontEndSink final : public hal::RecordingEventSink {
 public:
  FrontEndSink(VehicleFrontEnd& fe, speed::SpeedSource& src) : fe_(fe), src_(src), v_(fe.config().capacity) {
    found.reserve(256);
  }
  void on_event(const lms200::DecoderEvent& e, std::uint64_t t_ns) override {
    if (e.kind != lms200::DecoderEventKind::Telegram || e.frame.command != 0xB0) return;
    if (lms200::decode_scan(e.frame, &scan_) != Status::Ok) return;
    ++scans;
    {
      test::AllocScope scope;
      bad += fe_.push_scan(scan_, static_cast<std::int64_t>(t_ns)) == Status::Ok ? 0 : 1;
      if (!found.empty()) allocs += scope.count();
    }
    drain();
  }
  void drain() {
    for (;;) {
      Status s;
      {
        test::AllocScope scope;
        s = fe_.pop_vehicle(src_, &v_);
        if (!found.empty()) allocs += scope.count();
      }
      if (s != Status::Ok) break;
      const VehicleMeasurements& m = v_.measurements;
      found.push_back(
          {v_.t_start_ns, v_.t_end_ns, m.length_m, m.height_m, m.width_m, m.speed_mps, v_.reversal.reversed});
    }
  }
  std::vector<Found> found;
  std::uint64_t scans = 0, bad = 0, allocs = 0;

 private:
  VehicleFrontEnd& fe_;
  speed::SpeedSource& src_;
  Vehicle v_;
  lms200::Scan scan_;
};

/// Runs `avc-sim session ARGS --no-frames --quiet --out DIR`.
inline void simulate(const fs::path& dir, const std::string& args) {
  fs::remove_all(dir);
  const std::string cmd =
      std::string(AVC_BIN_DIR) + "/avc-sim session " + args + " --no-frames --quiet --out " + dir.string();
  ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
}

/// The front end's configuration for a session (scene.json's scanner and lane).
inline FrontEndConfig config_for(const json& scene) {
  FrontEndConfig cfg;
  const json& s = scene.at("scanner");
  cfg.mount = {s.value("height_m", 2.75), s.value("lateral_m", 0.0), s.value("roll_deg", 0.0),
               s.value("pitch_deg", 0.0), s.value("yaw_deg", 0.0)};
  cfg.layout.angle_deg = s.value("angle_deg", std::uint16_t{180});
  cfg.layout.resolution_cdeg = s.value("resolution_cdeg", std::uint16_t{50});
  cfg.range.calibration.a = s.at("range_calibration").value("a", 0.98453);
  cfg.range.calibration.b_mm = s.at("range_calibration").value("b_mm", 15.233);
  cfg.lane.width_m = scene.at("lane").value("width_m", 3.5f);
  cfg.lane.near_edge_m = scene.at("lane").value("near_edge_m", 1.0f);
  return cfg;
}

/// truth.json's vehicles as speed profiles.
inline void add_truth_profiles(const json& truth, speed::ProfileSpeedSource* src) {
  for (const json& v : truth.at("vehicles")) {
    std::vector<speed::SpeedSample> sm;
    const json& p = v.at("speed_profile");
    for (std::size_t i = 0; i < p.at("t_s").size(); ++i)
      sm.push_back({std::llround(p["t_s"][i].get<double>() * 1e9), p["speed_mps"][i].get<float>()});
    ASSERT_EQ(src->add(std::llround(v.at("t_enter_s").get<double>() * 1e9),
                       std::llround(v.at("t_exit_s").get<double>() * 1e9), sm),
              Status::Ok);
  }
}

/// Replays dir/serial.avcrec through `fe` (the sink pops with its speed source).
inline void replay(const fs::path& dir, VehicleFrontEnd& fe, FrontEndSink& sink) {
  hal::RecordingReader reader;
  ASSERT_EQ(reader.open((dir / "serial.avcrec").string()), Status::Ok);
  lms200::StreamDecoder dec(lms200::Direction::FromDevice);
  ASSERT_EQ(hal::decode_recording(reader, dec, sink), Status::Ok);
  fe.flush();
  sink.drain();
}

/// Index of the found vehicle overlapping truth vehicle `v` most, or -1.
inline int best_match(const json& v, const std::vector<Found>& found) {
  const auto t0 = std::llround(v.at("t_enter_s").get<double>() * 1e9);
  const auto t1 = std::llround(v.at("t_exit_s").get<double>() * 1e9);
  int best = -1;
  std::int64_t best_ov = 0;
  for (std::size_t i = 0; i < found.size(); ++i) {
    const std::int64_t ov =
        std::min<std::int64_t>(t1, found[i].t_end_ns) - std::max<std::int64_t>(t0, found[i].t_start_ns);
    if (ov > best_ov) {
      best_ov = ov;
      best = static_cast<int>(i);
    }
  }
  return best;
}

}  // namespace avc::cloud::simtest
