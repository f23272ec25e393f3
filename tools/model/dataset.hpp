// Labelled datasets for avc-model and avc-eval (host only).
//   simulator layout: DIR/index.json {"vehicles": [{"id", "class", "dir"}], "seed"}, one session
//     directory per vehicle (serial.avcrec, scene.json, truth.json, cloud.pcd);
//   PCD layout: DIR/labels.csv "file,class" (header line optional), file relative to DIR.
// Vehicle clouds come either from the project's own front end (avc::cloud::VehicleFrontEnd) run
// on serial.avcrec with the truth speed profile, or from a PCD file directly.
#pragma once
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "avc/cloud/front_end_config.hpp"
#include "avc/cloud/vehicle.hpp"
#include "avc/common/geometry.hpp"

namespace avc::tools {

struct DatasetEntry {
  std::string name;      ///< "v00017" or the PCD file name
  std::string path;      ///< session directory or PCD file
  int class_id = -1;     ///< avc::kClassNames index
  bool is_session = false;
  std::string subtype;   ///< index.json's "subtype" ("" if none, and for PCD datasets)
};

struct Dataset {
  std::string dir;
  std::vector<DatasetEntry> entries;
  std::int64_t seed = -1;  ///< index.json's seed, -1 if none
  bool sessions = false;   ///< simulator layout (else PCD + labels.csv)
};

/// @return "" on success, else the error (naming the file).
std::string read_dataset(const std::string& dir, Dataset* out);

/// One vehicle's cloud (vehicle frame) and, from the front end, its measurements.
struct VehicleCloud {
  std::vector<PointXYZ> points;
  bool has_measurements = false;
  cloud::VehicleMeasurements measurements;
  std::uint32_t vehicles_found = 0;  ///< vehicles the front end delivered for this session
};

/// Front-end configuration for a session directory: the defaults, with the scanner and lane of
/// its scene.json (mount pose, field of view, resolution, range calibration, lane).
std::string front_end_config_for(const std::string& session_dir, cloud::FrontEndConfig* cfg);

/// Runs the front end on session_dir/serial.avcrec with the truth speed profiles of truth.json;
/// keeps the delivered vehicle whose pass overlaps the truth vehicle's window most.
/// @return "" on success, else the error.
std::string front_end_vehicle(const std::string& session_dir, VehicleCloud* out);

/// Reads a PCD file (x y z float fields, ascii or binary) with the project's PCD reader.
std::string read_pcd_cloud(const std::string& path, VehicleCloud* out);

/// Reads a whole file. @return "" or the error.
std::string read_file(const std::string& path, std::vector<std::uint8_t>* out);

}  // namespace avc::tools
