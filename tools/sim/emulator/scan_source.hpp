// B0 scans from a recorded (or simulated) session, for `avc-sim emulate --source DIR`:
// DIR/serial.avcrec is read with bounded memory, its device->host chunks decoded with the
// stream decoder, and every B0 scan handed out with its time offset. Loops at the end unless told
// to play it once.
#pragma once
#include <cstdint>
#include <deque>
#include <memory>
#include <string>

#include "avc/lms200/stream_decoder.hpp"
#include "avc/lms200/telegram.hpp"
#include "hal/recording_file.hpp"

namespace avc::sim {

class ScanSource {
 public:
  /// Opens DIR/serial.avcrec and checks it (one pass): at least one B0 scan, all scans of one
  /// variant. Null + *error (naming the file and the cause) otherwise.
  /// `loop`: start again at the end (the default); false: next() returns false after the last scan.
  static std::unique_ptr<ScanSource> open(const std::string& dir, std::string* error, bool loop = true);

  /// Next scan in recorded order; `*t_rel_ns` is its offset from the first scan (it keeps
  /// growing across loops). False on a read error, or after the last scan when not looping.
  bool next(lms200::Scan* out, std::int64_t* t_rel_ns);

  std::uint16_t angle_deg() const { return angle_deg_; }
  std::uint16_t resolution_cdeg() const { return resolution_cdeg_; }
  std::uint16_t n_values() const { return n_values_; }
  lms200::Units units() const { return units_; }
  /// True if the recording holds an F4/F7 reply, which tells the scans' measuring mode.
  bool mode_known() const { return mode_known_; }
  lms200::MeasuringMode measuring_mode() const { return mode_; }
  std::uint64_t scans_in_file() const { return scans_in_file_; }
  std::int64_t loop_period_ns() const { return loop_period_ns_; }
  const std::string& path() const { return path_; }

 private:
  bool refill();

  std::string path_;
  hal::RecordingReader reader_;
  lms200::StreamDecoder decoder_{lms200::Direction::FromDevice};
  struct Item {
    lms200::Scan scan;
    std::uint64_t t_ns;
  };
  std::deque<Item> pending_;
  std::uint16_t angle_deg_ = 180;
  std::uint16_t resolution_cdeg_ = 50;
  std::uint16_t n_values_ = 0;
  lms200::Units units_ = lms200::Units::Mm;
  bool mode_known_ = false;
  lms200::MeasuringMode mode_ = lms200::MeasuringMode::M8m_FieldsAB_Dazzle;
  std::uint64_t scans_in_file_ = 0;
  std::uint64_t first_t_ns_ = 0;
  std::int64_t loop_period_ns_ = 0;
  std::int64_t loop_offset_ns_ = 0;
  bool eof_ = false;
  bool loop_ = true;
};

/// The variant whose scans have `n` values (181: 180/1, 361: 180/0.5, 101: 100/1, 201: 100/0.5,
/// 401: 100/0.25). False for any other count.
bool variant_for_count(std::uint16_t n, std::uint16_t* angle_deg, std::uint16_t* resolution_cdeg);

}  // namespace avc::sim
