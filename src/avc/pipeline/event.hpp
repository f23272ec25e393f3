// One classified vehicle: the record avcd writes to its event log (JSON Lines), to stdout, and
// signals on GPIO. Fixed size, no heap: names are short fixed strings so that the processing
// thread can build and serialise events without allocating (docs/avcd.md, "Event format").
#pragma once
#include <array>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <span>
#include <string_view>

#include "avc/common/geometry.hpp"

namespace avc::pipeline {

/// A NUL-terminated string of at most N-1 chars, truncated on assignment (never overflows).
template <std::size_t N>
struct FixedString {
  std::array<char, N> text{};
  std::uint8_t length = 0;
  static_assert(N >= 2 && N <= 256);

  FixedString() = default;
  FixedString(std::string_view s) { assign(s); }  // NOLINT: implicit on purpose
  FixedString& operator=(std::string_view s) {
    assign(s);
    return *this;
  }
  void assign(std::string_view s) {
    const std::size_t n = s.size() < N - 1 ? s.size() : N - 1;
    for (std::size_t i = 0; i < n; ++i) text[i] = s[i];
    text[n] = '\0';
    length = static_cast<std::uint8_t>(n);
  }
  std::string_view view() const { return {text.data(), length}; }
  const char* c_str() const { return text.data(); }
};

/// Class id of a vehicle the classifier could not label (too few points, no model answer).
inline constexpr int kUnknownClass = -1;

/// Axle positions an event lists at most (a vehicle with more lists the first 12).
inline constexpr std::size_t kMaxEventAxles = 12;

struct Event {
  std::uint64_t id = 0;                     ///< vehicle id, 1-based, in order of t_end_s within a run
  int class_id = kUnknownClass;             ///< index into kClassNames, or kUnknownClass
  int best_guess_id = kUnknownClass;        ///< the classifier's winner: class_id, unless the vehicle
                                            ///< was rejected (confidence below the threshold)
  float confidence = 0.f;                   ///< the winning class's probability-like score, [0, 1]
  std::array<float, kNumClasses> scores{};  ///< per-class scores, same scale as confidence
  FixedString<16> head;                     ///< classifier head that decided ("svm", "vote", "vfh")
  FixedString<40> model_id;                 ///< the model blob's id (from its header)
  float speed_mps = 0.f;                    ///< along-lane speed used for registration (m/s)
  FixedString<16> speed_source;  ///< to_string(SpeedSourceKind): "camera", "configured", "truth", "last-good", "none"
  /// speed_quality: the speed source's own support for speed_mps (speed_source.hpp SpeedQuality):
  /// per-frame camera measurements used (0: a fallback, a fixed or a true speed), their standard
  /// deviation (m/s, NaN without), the fraction of the pass they span (NaN: a whole-track mean).
  std::uint32_t speed_samples = 0;
  float speed_spread_mps = std::numeric_limits<float>::quiet_NaN();
  float speed_coverage = std::numeric_limits<float>::quiet_NaN();
  bool speed_doubtful = false;  ///< the source's verdict: the speed may be off (SpeedQuality::doubtful)
  float length_m = 0.f;        ///< vehicle extent along the lane (m)
  float width_m = 0.f;         ///< across the lane (m)
  float height_m = 0.f;        ///< above the road (m)
  double t_start_s = 0.0;      ///< front crossed the scan plane, recording clock (s)
  double t_end_s = 0.0;        ///< back left the scan plane, recording clock (s)
  float latency_ms = 0.f;      ///< arrival of the scan that closed the vehicle -> event (ms),
                               ///< including the wait for the camera's track (docs/avcd.md)
  float compute_ms = 0.f;      ///< time the pipeline spent on this vehicle (registration,
                               ///< descriptors, classification) (ms)
  std::uint32_t n_scans = 0;   ///< scan profiles in the vehicle
  std::uint32_t n_points = 0;  ///< points in the vehicle cloud after road removal
  bool truncated = false;      ///< a configured maximum cut the vehicle short (counted)
  // Axles, trailer and toll class (issue 12; docs/toll.md).
  std::uint8_t axles = 0;                                ///< grounded axles (twin tyres count once)
  std::uint8_t raised_axles = 0;                         ///< lifted axles, clear of the road (not in `axles`)
  std::array<float, kMaxEventAxles> axle_positions_m{};  ///< from the front (m), first min(axles, 12)
  float height_over_first_axle_m = std::numeric_limits<float>::quiet_NaN();  ///< SICK TIC's measure (m)
  bool trailer = false;  ///< a trailer was towed (one event with its towing vehicle)
  bool semitrailer = false;  ///< ... a tractor's semitrailer (fifth wheel): trailer_kind "semitrailer"
  float trailer_length_m = std::numeric_limits<float>::quiet_NaN();  ///< the trailer's own length (m)
  std::uint8_t trailer_axles = 0;                                    ///< the trailer's axles (included in `axles`)
  FixedString<16> toll_class;                                        ///< the toll scheme's class ("" without a scheme)
  FixedString<24> toll_scheme;                                       ///< the scheme's name ("" without a scheme)

  bool reversed = false;  ///< it stopped in the scan plane and backed out: not a pass (written only when true)
  /// Position in the lane's event stream: +1 per event, kept across restarts (avcd recovers it
  /// from its event log); the uplink's resume point and the collector's key (docs/fleet.md).
  std::uint64_t seq = 0;
};

/// Largest serialised event (the serialiser never writes more); a buffer of this size always
/// fits any Event.
inline constexpr std::size_t kMaxEventJsonBytes = 1920;

/// @brief Serialises `e` as one JSON object followed by '\n' into `out` (JSON Lines).
/// Keys, in this order: id, class, best_guess, confidence, scores {bike..suv}, head, model_id,
/// speed_mps, speed_source, speed_quality {samples, spread_mps, coverage, doubtful}, length_m, width_m, height_m, t_start_s,
/// t_end_s, latency_ms, compute_ms, scans, points, truncated, axles, axle_positions_m [..], raised_axles,
/// height_over_first_axle_m, trailer, trailer_length_m, trailer_axles, reversed (only when true),
/// toll_class, toll_scheme,
/// seq (toll_* are null without a scheme). class is "unknown" for a rejected vehicle (confidence
/// below the reject threshold) while best_guess names the classifier's winner; both are
/// "unknown" when there was no decision. Non-finite numbers become null; strings are JSON-escaped. No heap, locale-free
/// (std::to_chars).
/// @return bytes written (including the '\n'), or 0 if `out` is too small (then `out` holds
/// garbage and must not be used).
std::size_t format_event_json(const Event& e, std::span<char> out);

/// The class name written for `class_id` ("unknown" for kUnknownClass or out of range).
const char* event_class_name(int class_id);

}  // namespace avc::pipeline
