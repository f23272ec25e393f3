#include "dataset.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <nlohmann/json.hpp>

#include "avc/cloud/speed_sources.hpp"
#include "avc/cloud/vehicle_front_end.hpp"
#include "avc/features/pcd.hpp"
#include "avc/lms200/stream_decoder.hpp"
#include "avc/lms200/telegram.hpp"
#include "avc/rec/formats.hpp"

namespace avc::tools {
namespace {

using nlohmann::json;

std::string read_json(const std::string& path, json* out) {
  std::ifstream f(path);
  if (!f) return "cannot open " + path;
  try {
    *out = json::parse(f);
  } catch (const std::exception& e) {
    return path + ": " + e.what();
  }
  return "";
}

std::string trim(std::string s) {
  while (!s.empty() && (s.back() == '\r' || s.back() == ' ' || s.back() == '\t')) s.pop_back();
  std::size_t i = 0;
  while (i < s.size() && (s[i] == ' ' || s[i] == '\t')) ++i;
  return s.substr(i);
}

}  // namespace

std::string read_file(const std::string& path, std::vector<std::uint8_t>* out) {
  std::ifstream f(path, std::ios::binary);
  if (!f) return "cannot open " + path;
  f.seekg(0, std::ios::end);
  const auto n = static_cast<std::size_t>(f.tellg());
  f.seekg(0);
  out->resize(n);
  if (n > 0 && !f.read(reinterpret_cast<char*>(out->data()), static_cast<std::streamsize>(n))) {
    return "cannot read " + path;
  }
  return "";
}

std::string read_dataset(const std::string& dir, Dataset* out) {
  *out = Dataset{};
  out->dir = dir;
  json index;
  if (std::ifstream(dir + "/index.json")) {
    const std::string err = read_json(dir + "/index.json", &index);
    if (!err.empty()) return err;
    out->sessions = true;
    if (index.contains("seed") && index["seed"].is_number_integer()) out->seed = index["seed"].get<std::int64_t>();
    if (!index.contains("vehicles") || !index["vehicles"].is_array()) return dir + "/index.json: no \"vehicles\" array";
    for (const json& v : index["vehicles"]) {
      DatasetEntry e;
      e.is_session = true;
      e.name = v.value("dir", std::string());
      const std::string cls = v.value("class", std::string());
      e.class_id = class_id(cls.c_str());
      if (e.name.empty() || e.class_id < 0) {
        return dir + "/index.json: vehicle " + v.dump() + " has no dir or an unknown class";
      }
      e.path = dir + "/" + e.name;
      if (v.contains("subtype") && v["subtype"].is_string()) e.subtype = v["subtype"].get<std::string>();
      out->entries.push_back(e);
    }
    return "";
  }
  std::ifstream labels(dir + "/labels.csv");
  if (!labels) return dir + ": neither index.json (simulator dataset) nor labels.csv (PCD clouds)";
  std::string line;
  int n = 0;
  while (std::getline(labels, line)) {
    ++n;
    line = trim(line);
    if (line.empty() || line[0] == '#') continue;
    const auto comma = line.find(',');
    if (comma == std::string::npos) return dir + "/labels.csv:" + std::to_string(n) + ": expected file,class";
    DatasetEntry e;
    e.name = trim(line.substr(0, comma));
    const std::string cls = trim(line.substr(comma + 1));
    if (n == 1 && e.name == "file" && cls == "class") continue;  // header
    e.class_id = class_id(cls.c_str());
    if (e.class_id < 0) return dir + "/labels.csv:" + std::to_string(n) + ": unknown class '" + cls + "'";
    e.path = dir + "/" + e.name;
    out->entries.push_back(e);
  }
  return "";
}

std::string front_end_config_for(const std::string& session_dir, cloud::FrontEndConfig* cfg) {
  *cfg = cloud::FrontEndConfig{};
  json scene;
  const std::string err = read_json(session_dir + "/scene.json", &scene);
  if (!err.empty()) return err;
  try {
    if (scene.contains("scanner")) {
      const json& s = scene["scanner"];
      cfg->mount.height_m = s.value("height_m", cfg->mount.height_m);
      cfg->mount.lateral_m = s.value("lateral_m", cfg->mount.lateral_m);
      cfg->mount.roll_deg = s.value("roll_deg", cfg->mount.roll_deg);
      cfg->mount.pitch_deg = s.value("pitch_deg", cfg->mount.pitch_deg);
      cfg->mount.yaw_deg = s.value("yaw_deg", cfg->mount.yaw_deg);
      cfg->layout.angle_deg = s.value("angle_deg", cfg->layout.angle_deg);
      cfg->layout.resolution_cdeg = s.value("resolution_cdeg", cfg->layout.resolution_cdeg);
      if (s.contains("range_calibration")) {
        cfg->range.calibration.a = s["range_calibration"].value("a", cfg->range.calibration.a);
        cfg->range.calibration.b_mm = s["range_calibration"].value("b_mm", cfg->range.calibration.b_mm);
      }
    }
    if (scene.contains("lane")) {
      cfg->lane.width_m = scene["lane"].value("width_m", cfg->lane.width_m);
      cfg->lane.near_edge_m = scene["lane"].value("near_edge_m", cfg->lane.near_edge_m);
    }
  } catch (const std::exception& e) {
    return session_dir + "/scene.json: " + e.what();
  }
  if (const char* bad = cfg->validate()) return session_dir + "/scene.json: front-end config: " + bad;
  return "";
}

std::string front_end_vehicle(const std::string& session_dir, VehicleCloud* out) {
  *out = VehicleCloud{};
  cloud::FrontEndConfig cfg;
  std::string err = front_end_config_for(session_dir, &cfg);
  if (!err.empty()) return err;
  json truth;
  err = read_json(session_dir + "/truth.json", &truth);
  if (!err.empty()) return err;

  // Truth speed profiles (ProfileSpeedSource); remember the (first) vehicle's window.
  std::int64_t win0 = 0, win1 = 0;
  std::size_t n_samples = 0, n_vehicles = 0;
  for (const json& v : truth.value("vehicles", json::array())) {
    n_samples += v["speed_profile"]["t_s"].size();
    ++n_vehicles;
  }
  if (n_vehicles == 0) return session_dir + "/truth.json: no vehicles";
  cloud::ProfileSpeedSource speeds(n_vehicles, n_samples + 1);
  bool first = true;
  try {
    for (const json& v : truth["vehicles"]) {
      const auto t_enter = std::llround(v["t_enter_s"].get<double>() * 1e9);
      const auto t_exit = std::llround(v["t_exit_s"].get<double>() * 1e9);
      const json& p = v["speed_profile"];
      std::vector<speed::SpeedSample> samples;
      for (std::size_t i = 0; i < p["t_s"].size(); ++i) {
        samples.push_back({std::llround(p["t_s"][i].get<double>() * 1e9), p["speed_mps"][i].get<float>()});
      }
      if (speeds.add(t_enter, t_exit, samples) != Status::Ok) {
        return session_dir + "/truth.json: unusable speed profile for vehicle " + v.value("id", json()).dump();
      }
      if (first) {
        win0 = t_enter;
        win1 = t_exit;
        first = false;
      }
    }
  } catch (const std::exception& e) {
    return session_dir + "/truth.json: " + e.what();
  }

  std::vector<std::uint8_t> rec_bytes;
  err = read_file(session_dir + "/serial.avcrec", &rec_bytes);
  if (!err.empty()) return err;
  rec::RecordingHeader rh;
  if (rec::parse_recording_header(rec_bytes, &rh) != Status::Ok) return session_dir + "/serial.avcrec: bad recording header";

  cloud::VehicleFrontEnd fe(cfg);
  cloud::Vehicle v(cfg.capacity);
  lms200::StreamDecoder dec(lms200::Direction::FromDevice);
  lms200::Scan scan;
  std::int64_t best_overlap = -1;
  const auto take = [&](const cloud::Vehicle& veh) {
    ++out->vehicles_found;
    const std::int64_t a = std::max(win0, veh.t_start_ns), b = std::min(win1, veh.t_end_ns);
    const std::int64_t overlap = b - a;
    if (overlap > best_overlap) {
      best_overlap = overlap;
      out->points.assign(veh.points.begin(), veh.points.end());
      out->measurements = veh.measurements;
      out->has_measurements = true;
    }
  };
  std::size_t pos = rec::kFileHeaderBytes;
  std::int64_t t_ns = 0;
  while (pos < rec_bytes.size()) {
    rec::Chunk chunk;
    std::size_t used = 0;
    const Status s = rec::parse_chunk(std::span<const std::uint8_t>(rec_bytes).subspan(pos), &chunk, &used);
    if (s == Status::NeedMoreData) break;  // truncated last record
    if (s != Status::Ok) return session_dir + "/serial.avcrec: corrupt record at byte " + std::to_string(pos);
    pos += used;
    if (chunk.kind != rec::ChunkKind::DeviceToHost) continue;
    t_ns = static_cast<std::int64_t>(chunk.t_ns);
    dec.push(chunk.payload, [&](const lms200::Event& e) {
      if (e.kind != lms200::EventKind::Telegram) return;
      if (lms200::decode_scan(e.frame, &scan) != Status::Ok) return;
      (void)fe.push_scan(scan, t_ns);
      while (fe.pop_vehicle(speeds, &v) == Status::Ok) take(v);
    });
  }
  fe.flush();
  while (fe.pop_vehicle(speeds, &v) == Status::Ok) take(v);
  if (out->vehicles_found == 0) return session_dir + ": the front end found no vehicle";
  return "";
}

std::string read_pcd_cloud(const std::string& path, VehicleCloud* out) {
  *out = VehicleCloud{};
  std::vector<std::uint8_t> bytes;
  std::string err = read_file(path, &bytes);
  if (!err.empty()) return err;
  pcd::PcdCloud cloud;
  if (pcd::parse_pcd(bytes, cloud, &err) != Status::Ok) return path + ": " + err;
  out->points = std::move(cloud.points);
  return "";
}

}  // namespace avc::tools
