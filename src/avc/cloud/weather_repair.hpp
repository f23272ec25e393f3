// Weather repair of a vehicle's range image (docs/cloud.md, "The lane's hard cases"): in rain
// or snow a share of the beams that hit the vehicle read a raindrop or a flake in front of it
// instead (the nearest particle replaces the reading: a point nearer than the surface), and
// the wet or snowy front screen loses others (no return). The descriptors of the shipped model
// were trained on dry clouds: both change the surface they see (issue 12 §3, "classes kept").
//
// Used only on the clouds of vehicles that started in weather (RoadVisibility::weather()).
// For each cell (scan s, beam b) of the range image the surface is interpolated from the
// pairs of cells either side of it (beams b-1 / b+1 and b-2 / b+2 of its scan, beam b of the
// scans before and after) that read and agree within `max_pair_gap_m` (the closest pair
// wins): a cell nearer than that by more than `outlier_m` (a particle) or reading nothing (a
// dropout) takes it. A cell without such a pair is left as read (edges, windows, the road
// beyond the silhouette). Then a cell not seen again (within temporal_gap_m, temporal_beams)
// in the scan before or after is dropped (unless it lies on a run of surface_run_beams beams
// of its own scan), and the isolated-return filter that follows removes the particles left free.
// A vehicle surface is continuous across neighbouring scans and beams; a particle is one beam
// in one scan (the same sparsity as scan_robustness.hpp), so its neighbours are the surface.
// Portable, no allocation after construction: three decoded rows are kept in a ring.
#pragma once
#include <cstddef>
#include <cstdint>
#include <span>

#include "avc/common/fixed_vector.hpp"

namespace avc::cloud {

struct WeatherRepairConfig {
  /// On by default since session 7 (docs/results.md): with surface_run_beams and the cloud
  /// filter's far-range rule (scan_robustness.hpp, cloud_min_neighbours_far) it keeps the
  /// measurements of HardCases.RainKeepsVehiclesAndMeasurements. Runs only on vehicles that
  /// started in weather: dry clouds are unchanged.
  bool enabled = true;
  float max_pair_gap_m = 0.10f;  ///< the two cells either side of a cell agree within this (m)
  float outlier_m = 0.08f;       ///< a cell nearer than their mean by more than this is a particle (m)
  bool fill_dropouts = false;    ///< an invalid cell between two such cells takes their mean (tested
                                 ///< worse in snow on the design seeds: off)
  /// A cell (after the repair) with no return within temporal_gap_m of its range on beams
  /// b ± temporal_beams of the scan before or after it is dropped: a particle is one scan,
  /// a surface is seen again one scan later; 0 = off.
  std::uint16_t temporal_beams = 1;
  float temporal_gap_m = 0.1f;
  /// The temporal rule spares a return that lies on a run of at least this many beams of its
  /// scan, each within outlier_m of the next (a surface; a drop or a flake covers 1-3 beams):
  /// the rows of a vehicle's front and rear, whose faces move along the beams between scans
  /// (without it a vehicle lost most of its first and last rows); 0 = off.
  std::uint16_t surface_run_beams = 4;
};

/// The counts of one repaired vehicle.
struct WeatherRepairCounts {
  std::uint32_t particles = 0;  ///< cells replaced: nearer than their surface (raindrop, flake)
  std::uint32_t dropouts = 0;   ///< invalid cells filled from their surface
  std::uint32_t transient = 0;  ///< cells dropped: not seen in the scan before or after
};

/// Repairs one range-image row from its neighbours. `prev` / `next` may be empty (first or last
/// row). `out` receives the repaired row (same size as `cur`). @return counts for this row.
WeatherRepairCounts repair_weather_row(const WeatherRepairConfig& cfg, std::span<const float> prev,
                                       std::span<const float> cur, std::span<const float> next, std::span<float> out);

/// Streams a vehicle's rows through repair_weather_row: row(s) decodes rows s-1..s+1 once each
/// (through `decode(row, span<float>)`, NaN = no return) and returns row s repaired.
class WeatherRowRepair {
 public:
  explicit WeatherRowRepair(std::size_t n_beams);
  void start(std::size_t rows);  ///< a new vehicle of `rows` rows
  template <class Decode>
  std::span<const float> row(const WeatherRepairConfig& cfg, std::size_t s, Decode&& decode);
  const WeatherRepairCounts& counts() const { return counts_; }

 private:
  std::span<float> slot(std::size_t s) { return {ring_.data() + (s % 3) * n_, n_}; }
  std::size_t n_;
  std::size_t rows_ = 0;
  std::size_t decoded_ = 0;  ///< rows [0, decoded_) have been decoded into the ring
  FixedVector<float> ring_;  ///< 3 × n_beams
  FixedVector<float> out_;   ///< n_beams
  WeatherRepairCounts counts_;
};

template <class Decode>
std::span<const float> WeatherRowRepair::row(const WeatherRepairConfig& cfg, std::size_t s, Decode&& decode) {
  const std::size_t want = s + 2 < rows_ ? s + 2 : rows_;
  for (; decoded_ < want; ++decoded_) decode(decoded_, slot(decoded_));
  const std::span<const float> none;
  const std::span<const float> prev = s > 0 ? std::span<const float>(slot(s - 1)) : none;
  const std::span<const float> next = s + 1 < rows_ ? std::span<const float>(slot(s + 1)) : none;
  const WeatherRepairCounts c = repair_weather_row(cfg, prev, slot(s), next, out_.span());
  counts_.particles += c.particles;
  counts_.dropouts += c.dropouts;
  counts_.transient += c.transient;
  return out_.span();
}

}  // namespace avc::cloud
