// .avcf camera frame files (layout in src/avc/rec/formats.hpp, docs/formats.md): the writer.
// The reader is the replay camera (hal/camera.hpp, make_replay_camera).
#pragma once
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>

#include "avc/common/status.hpp"
#include "avc/rec/formats.hpp"
#include "hal/serial_port.hpp"  // ErrorText

namespace avc::hal {

/// Appends GRAY8 frames to a new .avcf file. One write per frame (header + pixels, writev), no
/// user-space buffer, no allocation after open().
class FramesWriter {
 public:
  FramesWriter() = default;
  ~FramesWriter();
  FramesWriter(const FramesWriter&) = delete;
  FramesWriter& operator=(const FramesWriter&) = delete;

  /// Creates (truncates) `path` and writes the file header. InvalidArgument for a zero size or
  /// a format other than GRAY8; NotFound / IoError (last_error() names the path and errno).
  Status open(std::string_view path, const rec::FramesHeader& h);
  /// Appends one frame; `pixels` holds width*height bytes, rows packed, top to bottom.
  /// `t_ns` is the capture time on the file's clock (the serial recording's zero).
  Status append(std::uint64_t t_ns, std::uint32_t index, std::span<const std::uint8_t> pixels);
  /// fsync (if `sync`) and close. Safe to call twice.
  Status close(bool sync = true);

  bool is_open() const { return fd_ >= 0; }
  const rec::FramesHeader& header() const { return header_; }
  std::uint64_t frames() const { return frames_; }
  std::uint64_t bytes_written() const { return bytes_written_; }
  /// errno of the last failure (0: none).
  int last_errno() const { return errno_; }
  const char* last_error() const { return err_.c_str(); }

 private:
  Status fail(const char* what, int e);

  int fd_ = -1;
  std::string path_;
  rec::FramesHeader header_;
  std::uint64_t frames_ = 0;
  std::uint64_t bytes_written_ = 0;
  int errno_ = 0;
  ErrorText err_;
};

}  // namespace avc::hal
