// avcd run|replay --export-dir DIR (docs/avcd.md, "Exporting vehicle clouds"): each event's
// registered vehicle cloud as a binary PCD, DIR/event_<id>.pcd, and a row in DIR/vehicles.csv
//   event_id,t_start_s,t_end_s,class,confidence,pcd,label
// with `label` empty, for an operator to fill in (avc-model build --data DIR then trains on the
// labelled rows; docs/formats.md). vehicles.csv is started afresh at each run (event ids restart
// at 1). A write error is logged and counted, never stops avcd.
#pragma once
#include <cstdint>
#include <cstdio>
#include <string>
#include <vector>

#include "vehicle_sink.hpp"

namespace avcd {

class ExportSink final : public VehicleSink {
 public:
  ExportSink() = default;
  ~ExportSink() override;
  ExportSink(const ExportSink&) = delete;
  ExportSink& operator=(const ExportSink&) = delete;

  /// Creates DIR if needed and writes vehicles.csv's header. @return "" or why not.
  std::string open(const std::string& dir);
  void on_vehicle(const avc::cloud::Vehicle& v, const avc::pipeline::Event& e) override;
  void close();

  std::uint64_t written() const { return written_; }
  std::uint64_t errors() const { return errors_; }

 private:
  std::string dir_;
  std::FILE* csv_ = nullptr;
  std::vector<std::uint8_t> bytes_;
  std::uint64_t written_ = 0, errors_ = 0;
};

}  // namespace avcd
