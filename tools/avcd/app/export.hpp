// avcd run|replay --export-dir DIR (docs/avcd.md, "Exporting vehicle clouds"): each event's
// registered vehicle cloud as a binary PCD, DIR/event_<id>.pcd, and a row in DIR/vehicles.csv
//   event_id,t_start_s,t_end_s,class,confidence,speed_mps,speed_source,n_scans,
//   length_m,width_m,height_m,height_profile_m,pcd,label
// with the front end's measurements (floats as %.9g: they read back bit-identical; the 16
// profile bins space-separated in one field) and `label` empty, for an operator to fill in
// (avc-model build --data DIR then trains on the labelled rows as front-end clouds;
// docs/formats.md). DIR/avcd.conf is the configuration avcd ran (print_config, scene.json
// applied in replay): the front end a model trained on the export binds. vehicles.csv is started
// afresh at each run (event ids restart at 1). A write error is logged and counted, never stops avcd.
#pragma once
#include <cstdint>
#include <cstdio>
#include <string>
#include <vector>

#include "config.hpp"
#include "vehicle_sink.hpp"

namespace avcd {

/// vehicles.csv's header line (without the newline); the model tools read this format
/// (tools/model/dataset.cpp). Exports before the measurement columns had
/// "event_id,t_start_s,t_end_s,class,confidence,pcd,label".
inline constexpr const char* kVehiclesCsvHeader =
    "event_id,t_start_s,t_end_s,class,confidence,speed_mps,speed_source,n_scans,length_m,width_m,height_m,"
    "height_profile_m,pcd,label";

class ExportSink final : public VehicleSink {
 public:
  ExportSink() = default;
  ~ExportSink() override;
  ExportSink(const ExportSink&) = delete;
  ExportSink& operator=(const ExportSink&) = delete;

  /// Creates DIR if needed, writes DIR/avcd.conf (`ran`: the configuration the front end runs)
  /// and vehicles.csv's header. @return "" or why not.
  std::string open(const std::string& dir, const AvcdConfig& ran);
  void on_vehicle(const avc::cloud::Vehicle& v, const avc::pipeline::Event& e) override;
  void close();

  std::uint64_t written() const { return written_; }
  std::uint64_t errors() const { return errors_; }

 private:
  void format_row(const avc::cloud::Vehicle& v, const avc::pipeline::Event& e, const char* pcd);

  std::string dir_;
  std::FILE* csv_ = nullptr;
  std::vector<std::uint8_t> bytes_;
  std::string row_;
  std::uint64_t written_ = 0, errors_ = 0;
};

}  // namespace avcd
