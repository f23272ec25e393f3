// The durable JSON Lines event log (docs/avcd.md, "Event log").
//
// Guarantees:
//  - Group commit: write() puts one whole line with one write() on an O_APPEND descriptor and
//    does NOT sync it; sync() issues one fdatasync() for every line written since the last
//    sync() (the group). A line is durable, and may be reported (stdout, counters, the uplink's
//    logged seq), only after a sync() covering it returned Ok; avcd reports nothing before.
//    append() is write() + sync() (a group of one). So every event reported as written
//    survives a kill -9 at any moment, and (the file system permitting) a power loss; a kill
//    between write() and sync() can leave lines on disk that were never reported (they are
//    complete lines, kept and synced by the next open(), which counts them as logged; their seqs
//    are never reused), never the other way round.
//  - Lines reach the file in the order of the write() calls (one writer, O_APPEND), so a group
//    cannot reorder events; a rotation inside a group first fdatasync()s the old file.
//  - A failure anywhere in a group (a write, the rotation, the fdatasync) fails the whole group:
//    sync() returns IoError and last_error() names the path and the errno; none of its lines may
//    be reported (some may be on disk, as after any failed append).
//  - A kill -9 (or power loss) in the middle of write() can leave a torn last line (a prefix
//    without its '\n'). open() detects it (the file does not end in '\n', or its last line is
//    not a '{...}' object, e.g. zeros after a power loss) and truncates the file after the last
//    complete line, then syncs. The torn line was never reported, so nothing reported is lost,
//    and the file is valid JSON Lines again.
//  - Rotation by size: before an append that would take the file past rotate_bytes, the file
//    is renamed path -> path.1 (path.1 -> path.2, ... path.keep is dropped) and a new file is
//    started; each rename is atomic and the directory is synced, so a crash during rotation
//    loses nothing either.
// Start-up allocates (paths); append() makes no heap allocation.
#pragma once
#include <cstdint>
#include <span>
#include <string>

#include "avc/common/status.hpp"

namespace avcd {

class EventLog {
 public:
  struct Options {
    std::string path;                          ///< the log file; its directory must exist
    std::uint64_t rotate_bytes = 16ull << 20;  ///< rotate before the file would exceed this
    int keep = 5;                              ///< rotated files kept: path.1 .. path.keep
    /// Test hook only (tests/avcd kill -9 test): write each line in two write() calls with
    /// this pause between them, so that a kill can land inside a line. 0 in production.
    int test_split_pause_us = 0;
  };
  /// What open() found and repaired.
  struct Recovery {
    std::uint64_t size_before = 0;      ///< bytes in the file at open
    std::uint64_t truncated_bytes = 0;  ///< torn trailing bytes removed (0: the file was clean)
  };

  EventLog() = default;
  ~EventLog();
  EventLog(const EventLog&) = delete;
  EventLog& operator=(const EventLog&) = delete;

  /// Opens (creates) the log, repairs a torn tail. @return Ok, or IoError / NotFound with
  /// last_error() naming the path and the OS error.
  avc::Status open(const Options& options, Recovery* recovery = nullptr);
  /// Appends one complete line (must end with '\n'), rotating first if needed, then syncs.
  /// @return Ok once the line is on stable storage; IoError otherwise (last_error()).
  avc::Status append(std::span<const char> line);
  /// Group commit, step 1: writes one complete line (rotating first if needed), not synced:
  /// not durable yet. @return Ok (written), InvalidArgument (no newline) or IoError; any
  /// failure also fails the group's sync().
  avc::Status write(std::span<const char> line);
  /// Group commit, step 2: one fdatasync() for all lines written since the last sync().
  /// @return Ok: every one of them is on stable storage; IoError: none may be reported (the
  /// group failed here or in a write()). Ok without unsynced lines.
  avc::Status sync();
  /// Lines written and not yet covered by a sync().
  std::uint64_t unsynced_lines() const { return unsynced_; }
  /// Test hook: sync() fails with this errno (as if fdatasync had), once. 0: off.
  void test_fail_next_sync(int err) { test_sync_errno_ = err; }
  void close();
  bool is_open() const { return fd_ >= 0; }

  std::uint64_t size_bytes() const { return size_; }
  std::uint64_t lines_written() const { return lines_; }  ///< lines made durable (synced)
  std::uint64_t rotations() const { return rotations_; }
  std::uint64_t errors() const { return errors_; }
  const char* last_error() const { return error_; }
  const std::string& path() const { return options_.path; }

  /// Repairs a torn tail of an existing file without keeping it open (used by open(); public
  /// for tools and tests). @return Ok (also when the file does not exist) or IoError.
  static avc::Status recover_file(const std::string& path, Recovery* recovery, char* error, std::size_t error_size);

 private:
  avc::Status open_fd();
  avc::Status rotate();
  void set_error(const char* what, const std::string& path, int err);

  Options options_;
  std::string dir_;
  int fd_ = -1;
  std::uint64_t size_ = 0;
  std::uint64_t lines_ = 0;
  std::uint64_t rotations_ = 0;
  std::uint64_t errors_ = 0;
  std::uint64_t unsynced_ = 0;  ///< lines of the current group (written, not synced)
  bool group_failed_ = false;   ///< a write or rotation of the current group failed
  int test_sync_errno_ = 0;
  char error_[512] = {};
};

}  // namespace avcd
