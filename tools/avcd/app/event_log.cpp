#include "event_log.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <vector>

namespace avcd {
namespace {

/// Longer lines are not ours (events are < 1 KiB): recovery treats them as garbage.
constexpr std::uint64_t kMaxLineBytes = 64 * 1024;

std::string dir_of(const std::string& path) {
  const auto slash = path.rfind('/');
  if (slash == std::string::npos) return ".";
  if (slash == 0) return "/";
  return path.substr(0, slash);
}

/// fsync on a directory makes a create / rename in it durable (POSIX leaves it to fsync(dir)).
int sync_dir(const std::string& dir) {
  const int dfd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (dfd < 0) return errno;
  const int rc = ::fsync(dfd) == 0 ? 0 : errno;
  ::close(dfd);
  return rc;
}

ssize_t pread_full(int fd, char* buf, std::size_t n, off_t off) {
  std::size_t got = 0;
  while (got < n) {
    const ssize_t r = ::pread(fd, buf + got, n - got, off + static_cast<off_t>(got));
    if (r < 0 && errno == EINTR) continue;
    if (r < 0) return -1;
    if (r == 0) break;
    got += static_cast<std::size_t>(r);
  }
  return static_cast<ssize_t>(got);
}

/// A complete event line: '{' ... '}' with no NUL (a power loss can leave zeros).
bool looks_like_object(const char* s, std::size_t n) {
  if (n < 2 || s[0] != '{' || s[n - 1] != '}') return false;
  for (std::size_t i = 0; i < n; ++i)
    if (s[i] == '\0') return false;
  return true;
}

}  // namespace

EventLog::~EventLog() { close(); }

void EventLog::set_error(const char* what, const std::string& path, int err) {
  std::snprintf(error_, sizeof error_, "event log %s: %s: %s", path.c_str(), what, std::strerror(err));
}

avc::Status EventLog::recover_file(const std::string& path, Recovery* recovery, char* error, std::size_t error_size) {
  Recovery rec;
  const int fd = ::open(path.c_str(), O_RDWR | O_CLOEXEC);
  if (fd < 0) {
    if (errno == ENOENT) {
      if (recovery) *recovery = rec;
      return avc::Status::Ok;
    }
    std::snprintf(error, error_size, "event log %s: open: %s", path.c_str(), std::strerror(errno));
    return avc::Status::IoError;
  }
  auto fail = [&](const char* what) {
    std::snprintf(error, error_size, "event log %s: %s: %s", path.c_str(), what, std::strerror(errno));
    ::close(fd);
    return avc::Status::IoError;
  };
  struct stat st {};
  if (::fstat(fd, &st) != 0) return fail("stat");
  const auto size = static_cast<std::uint64_t>(st.st_size);
  rec.size_before = size;

  // The last '\n' at an offset < `before`, or -1. Reads backwards in blocks.
  auto last_newline = [&](std::uint64_t before, std::int64_t* out) -> bool {
    char block[4096];
    std::uint64_t pos = before;
    while (pos > 0) {
      const std::uint64_t start = pos >= sizeof block ? pos - sizeof block : 0;
      const auto n = static_cast<std::size_t>(pos - start);
      if (pread_full(fd, block, n, static_cast<off_t>(start)) != static_cast<ssize_t>(n)) return false;
      for (std::size_t i = n; i-- > 0;)
        if (block[i] == '\n') {
          *out = static_cast<std::int64_t>(start + i);
          return true;
        }
      pos = start;
    }
    *out = -1;
    return true;
  };

  // `keep` shrinks until the file ends with a complete line that looks like an event object.
  // Step 1 cuts a trailing fragment without '\n' (a write torn by a kill); step 2 cuts complete
  // lines that are not objects (zeros or garbage after a power loss), one at a time.
  std::uint64_t keep = size;
  std::int64_t nl = -1;
  if (!last_newline(keep, &nl)) return fail("reading");
  keep = static_cast<std::uint64_t>(nl + 1);  // 0 if there is no newline at all
  std::vector<char> line;
  while (keep > 0) {
    std::int64_t prev = -1;
    if (!last_newline(keep - 1, &prev)) return fail("reading");
    const auto start = static_cast<std::uint64_t>(prev + 1);
    const std::uint64_t len = keep - 1 - start;
    bool ok = false;
    if (len <= kMaxLineBytes) {
      line.resize(static_cast<std::size_t>(len));
      if (pread_full(fd, line.data(), line.size(), static_cast<off_t>(start)) != static_cast<ssize_t>(len))
        return fail("reading");
      ok = looks_like_object(line.data(), line.size());
    }
    if (ok) break;
    keep = start;
  }
  if (keep < size) {
    if (::ftruncate(fd, static_cast<off_t>(keep)) != 0) return fail("truncating a torn tail");
    if (::fsync(fd) != 0) return fail("syncing after truncation");
    rec.truncated_bytes = size - keep;
  }
  ::close(fd);
  if (recovery) *recovery = rec;
  return avc::Status::Ok;
}

avc::Status EventLog::open(const Options& options, Recovery* recovery) {
  close();
  options_ = options;
  dir_ = dir_of(options.path);
  struct stat st {};
  if (::stat(dir_.c_str(), &st) != 0 || !S_ISDIR(st.st_mode)) {
    set_error("directory does not exist", dir_, errno ? errno : ENOTDIR);
    return avc::Status::NotFound;
  }
  Recovery rec;
  if (recover_file(options.path, &rec, error_, sizeof error_) != avc::Status::Ok) return avc::Status::IoError;
  if (recovery) *recovery = rec;
  if (const avc::Status s = open_fd(); s != avc::Status::Ok) return s;
  // Lines a killed run wrote but had not synced (never reported) are kept, and from now on
  // counted as logged (the uplink may send them): make them durable first.
  if (rec.size_before > 0 && ::fdatasync(fd_) != 0) {
    set_error("fdatasync at open", options_.path, errno);
    close();
    return avc::Status::IoError;
  }
  return avc::Status::Ok;
}

avc::Status EventLog::open_fd() {
  fd_ = ::open(options_.path.c_str(), O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
  if (fd_ < 0) {
    set_error("open", options_.path, errno);
    return avc::Status::IoError;
  }
  struct stat st {};
  if (::fstat(fd_, &st) != 0) {
    set_error("stat", options_.path, errno);
    close();
    return avc::Status::IoError;
  }
  size_ = static_cast<std::uint64_t>(st.st_size);
  // Make the file's directory entry durable (a new file, or one just rotated in).
  if (const int err = sync_dir(dir_); err != 0) {
    set_error("syncing the directory", dir_, err);
    close();
    return avc::Status::IoError;
  }
  return avc::Status::Ok;
}

void EventLog::close() {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
}

avc::Status EventLog::rotate() {
  // Lines of the current group are in the file about to be renamed: sync them first (the next
  // sync() covers only the new file's descriptor).
  if (unsynced_ > 0 && ::fdatasync(fd_) != 0) {
    set_error("fdatasync before rotation", options_.path, errno);
    close();
    return avc::Status::IoError;
  }
  close();
  // path.keep-1 -> path.keep, ..., path -> path.1 (keep == 0: the old file is removed).
  char from[4096];
  char to[4096];
  const char* p = options_.path.c_str();
  if (options_.keep == 0) {
    if (::unlink(p) != 0 && errno != ENOENT) {
      set_error("removing for rotation", options_.path, errno);
      return avc::Status::IoError;
    }
  } else {
    for (int i = options_.keep - 1; i >= 1; --i) {
      std::snprintf(from, sizeof from, "%s.%d", p, i);
      std::snprintf(to, sizeof to, "%s.%d", p, i + 1);
      if (::rename(from, to) != 0 && errno != ENOENT) {
        set_error("rotating", from, errno);
        return avc::Status::IoError;
      }
    }
    std::snprintf(to, sizeof to, "%s.1", p);
    if (::rename(p, to) != 0 && errno != ENOENT) {
      set_error("rotating", options_.path, errno);
      return avc::Status::IoError;
    }
  }
  ++rotations_;
  return open_fd();  // syncs the directory: the renames and the new file are durable
}

avc::Status EventLog::write(std::span<const char> line) {
  if (line.empty() || line.back() != '\n') {
    std::snprintf(error_, sizeof error_, "event log %s: refusing a line without its newline", options_.path.c_str());
    ++errors_;
    return avc::Status::InvalidArgument;  // nothing written: the group's other lines stand
  }
  if (fd_ < 0) {
    // A previous failure closed the file: try to reopen it (the disk may be back).
    if (open_fd() != avc::Status::Ok) {
      ++errors_;
      group_failed_ = true;
      return avc::Status::IoError;
    }
  }
  if (size_ > 0 && size_ + line.size() > options_.rotate_bytes) {
    if (rotate() != avc::Status::Ok) {
      ++errors_;
      group_failed_ = true;
      return avc::Status::IoError;
    }
  }
  std::size_t done = 0;
  const std::size_t first = options_.test_split_pause_us > 0 ? line.size() / 2 : line.size();
  while (done < line.size()) {
    const std::size_t want = done < first ? first - done : line.size() - done;
    const ssize_t n = ::write(fd_, line.data() + done, want);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      set_error("write", options_.path, n < 0 ? errno : EIO);
      ++errors_;
      group_failed_ = true;
      close();  // reopen (and re-examine the size) on the next append
      if (done > 0) {
        // A partial line is on disk: repair it now so that the next line starts clean.
        (void)recover_file(options_.path, nullptr, error_, sizeof error_);
      }
      return avc::Status::IoError;
    }
    done += static_cast<std::size_t>(n);
    if (done == first && done < line.size()) {
      const timespec pause{0, static_cast<long>(options_.test_split_pause_us) * 1000L};
      ::nanosleep(&pause, nullptr);
    }
  }
  size_ += line.size();
  ++unsynced_;
  return avc::Status::Ok;
}

avc::Status EventLog::sync() {
  const std::uint64_t group = unsynced_;
  const bool failed = group_failed_;
  unsynced_ = 0;
  group_failed_ = false;
  if (failed) return avc::Status::IoError;  // last_error() names the write that failed
  if (group == 0) return avc::Status::Ok;
  int err = test_sync_errno_;
  test_sync_errno_ = 0;
  if (err == 0 && ::fdatasync(fd_) != 0) err = errno;
  if (err != 0) {
    set_error("fdatasync", options_.path, err);
    ++errors_;
    close();  // reopen (and re-examine the size) on the next write
    return avc::Status::IoError;
  }
  lines_ += group;
  return avc::Status::Ok;
}

avc::Status EventLog::append(std::span<const char> line) {
  const avc::Status w = write(line);
  const avc::Status s = sync();
  return w != avc::Status::Ok ? w : s;
}

}  // namespace avcd
