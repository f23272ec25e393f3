// POSIX termios serial backend: pseudo-terminals and plain ttys. Raw mode, 8N1, no flow
// control, non-blocking fd with poll() for timeouts. Exclusive access via flock(LOCK_EX|LOCK_NB)
// (TIOCEXCL does not stop root, flock does). 500000 Bd is set through the standard B500000
// constant, which ptys and most UART drivers accept natively (lms200_protocol.md §2.3); a rate
// outside the B table is set by number through termios2 (BOTHER, serial_termios2.hpp). After
// every change the rate the driver reports back is checked: a UART whose clock cannot make the
// rate (the driver falls back to another) is refused by name instead of streaming garbage.
#include <fcntl.h>
#include <poll.h>
#include <sys/file.h>
#include <sys/ioctl.h>
#include <termios.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <string>

#include "hal/clock.hpp"
#include "hal/serial_port.hpp"
#include "serial_termios2.hpp"

namespace avc::hal {
namespace {

bool speed_constant(std::uint32_t bps, speed_t* out) {
  switch (bps) {
    case 1200: *out = B1200; return true;
    case 2400: *out = B2400; return true;
    case 4800: *out = B4800; return true;
    case 9600: *out = B9600; return true;
    case 19200: *out = B19200; return true;
    case 38400: *out = B38400; return true;
    case 57600: *out = B57600; return true;
    case 115200: *out = B115200; return true;
    case 230400: *out = B230400; return true;
    case 460800: *out = B460800; return true;
    case 500000: *out = B500000; return true;
    case 921600: *out = B921600; return true;
    case 1000000: *out = B1000000; return true;
    case 2000000: *out = B2000000; return true;
    case 4000000: *out = B4000000; return true;
    default: return false;
  }
}

Status status_from_errno(int e) {
  switch (e) {
    case ENOENT:
    case ENODEV:
    case ENXIO: return Status::NotFound;
    case EBUSY:
    case EWOULDBLOCK: return Status::Busy;
    case EIO:
    case EPIPE: return Status::Closed;
    default: return Status::IoError;
  }
}

class TermiosPort final : public SerialPort {
 public:
  explicit TermiosPort(std::string_view path) : path_(path) {}
  ~TermiosPort() override { close(); }

  Status open(std::uint32_t baud_bps) override {
    close();
    err_.clear();
    if (baud_bps == 0) {
      err_.set("%s: baud rate 0 is not a line rate", path_.c_str());
      return Status::InvalidArgument;
    }
    speed_t sp = B9600;  // a rate outside the B table is set by number after tcsetattr
    const bool in_table = speed_constant(baud_bps, &sp);
    int fd = ::open(path_.c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
    if (fd < 0) {
      const int e = errno;
      err_.set("%s: cannot open serial port: %s", path_.c_str(), std::strerror(e));
      return e == EIO ? Status::NotFound : status_from_errno(e);
    }
    if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
      const int e = errno;
      ::close(fd);
      if (e == EWOULDBLOCK) {
        err_.set("%s: serial port is busy (opened by another program or handle)", path_.c_str());
        return Status::Busy;
      }
      err_.set("%s: cannot lock serial port: %s", path_.c_str(), std::strerror(e));
      return Status::IoError;
    }
    if (!::isatty(fd)) {
      ::close(fd);
      err_.set("%s: not a terminal device (termios backend needs a tty or pty)", path_.c_str());
      return Status::Unsupported;
    }
    termios tio{};
    if (::tcgetattr(fd, &tio) != 0) {
      const int e = errno;
      ::close(fd);
      err_.set("%s: tcgetattr failed: %s", path_.c_str(), std::strerror(e));
      return Status::IoError;
    }
    ::cfmakeraw(&tio);
    tio.c_cflag &= ~static_cast<tcflag_t>(CSTOPB | PARENB | CRTSCTS | CSIZE);
    tio.c_cflag |= CS8 | CLOCAL | CREAD;
    tio.c_iflag &= ~static_cast<tcflag_t>(IXON | IXOFF | IXANY);
    tio.c_cc[VMIN] = 0;
    tio.c_cc[VTIME] = 0;
    ::cfsetispeed(&tio, sp);
    ::cfsetospeed(&tio, sp);
    if (::tcsetattr(fd, TCSANOW, &tio) != 0) {
      const int e = errno;
      ::close(fd);
      err_.set("%s: tcsetattr failed: %s", path_.c_str(), std::strerror(e));
      return Status::IoError;
    }
    if (const Status s = finish_rate(fd, baud_bps, in_table); s != Status::Ok) {
      ::close(fd);
      return s;
    }
    ::tcflush(fd, TCIOFLUSH);
    fd_ = fd;
    baud_ = baud_bps;
    return Status::Ok;
  }

  void close() override {
    if (fd_ >= 0) {
      ::flock(fd_, LOCK_UN);
      ::close(fd_);
      fd_ = -1;
    }
  }
  bool is_open() const override { return fd_ >= 0; }

  Status set_baud(std::uint32_t baud_bps) override {
    if (fd_ < 0) return not_open();
    if (baud_bps == 0) {
      err_.set("%s: baud rate 0 is not a line rate", path_.c_str());
      return Status::InvalidArgument;
    }
    speed_t sp{};
    const bool in_table = speed_constant(baud_bps, &sp);
    if (in_table) {
      termios tio{};
      if (::tcgetattr(fd_, &tio) != 0) return fail("tcgetattr");
      ::cfsetispeed(&tio, sp);
      ::cfsetospeed(&tio, sp);
      if (::tcsetattr(fd_, TCSANOW, &tio) != 0) return fail("tcsetattr");
    }
    if (const Status s = finish_rate(fd_, baud_bps, in_table); s != Status::Ok) return s;
    baud_ = baud_bps;
    return Status::Ok;
  }
  std::uint32_t baud() const override { return baud_; }

  Status read(std::span<std::uint8_t> buf, int timeout_ms, ReadResult* out) override {
    out->n = 0;
    out->t_ns = 0;
    if (fd_ < 0) return not_open();
    if (buf.empty()) return Status::InvalidArgument;
    const std::int64_t deadline = monotonic_ns() + static_cast<std::int64_t>(timeout_ms) * kNsPerMs;
    for (;;) {
      const ssize_t r = ::read(fd_, buf.data(), buf.size());
      if (r > 0) {
        out->n = static_cast<std::size_t>(r);
        out->t_ns = monotonic_ns();
        return Status::Ok;
      }
      if (r == 0) {
        // A tty read of 0 with VMIN=0 means "nothing yet", unless the other end hung up.
        if (hung_up()) return closed("peer closed the line");
      } else if (errno != EAGAIN && errno != EINTR) {
        return errno == EIO ? closed("read: input/output error (line hung up)") : fail("read");
      }
      const std::int64_t left_ns = deadline - monotonic_ns();
      if (left_ns <= 0) return Status::Timeout;
      pollfd p{fd_, POLLIN, 0};
      const int wait_ms = ns_to_ms_ceil(left_ns);
      const int pr = ::poll(&p, 1, wait_ms);
      if (pr < 0 && errno != EINTR) return fail("poll");
      if (pr > 0 && (p.revents & (POLLHUP | POLLERR | POLLNVAL)) && !(p.revents & POLLIN)) {
        return closed("peer closed the line");
      }
    }
  }

  Status write(std::span<const std::uint8_t> bytes, int timeout_ms) override {
    if (fd_ < 0) return not_open();
    const std::int64_t deadline = monotonic_ns() + static_cast<std::int64_t>(timeout_ms) * kNsPerMs;
    std::size_t done = 0;
    while (done < bytes.size()) {
      const ssize_t w = ::write(fd_, bytes.data() + done, bytes.size() - done);
      if (w > 0) {
        done += static_cast<std::size_t>(w);
        continue;
      }
      if (w < 0 && errno != EAGAIN && errno != EINTR) {
        return errno == EIO ? closed("write: input/output error (line hung up)") : fail("write");
      }
      const std::int64_t left_ns = deadline - monotonic_ns();
      if (left_ns <= 0) {
        err_.set("%s: write timed out after %d ms (%zu of %zu bytes written)", path_.c_str(), timeout_ms, done,
                 bytes.size());
        return Status::Timeout;
      }
      pollfd p{fd_, POLLOUT, 0};
      const int pr = ::poll(&p, 1, ns_to_ms_ceil(left_ns));
      if (pr < 0 && errno != EINTR) return fail("poll");
      if (pr > 0 && (p.revents & (POLLHUP | POLLERR | POLLNVAL))) return closed("peer closed the line");
    }
    return Status::Ok;
  }

  Status drain(int timeout_ms) override {
    if (fd_ < 0) return not_open();
    // tcdrain() can block forever on a pty whose master stopped reading; poll TIOCOUTQ instead.
    const std::int64_t deadline = monotonic_ns() + static_cast<std::int64_t>(timeout_ms) * kNsPerMs;
    for (;;) {
      int queued = 0;
      if (::ioctl(fd_, TIOCOUTQ, &queued) != 0) {
        return ::tcdrain(fd_) == 0 ? Status::Ok : fail("tcdrain");
      }
      if (queued <= 0) return Status::Ok;
      if (monotonic_ns() >= deadline) {
        err_.set("%s: drain timed out with %d bytes queued", path_.c_str(), queued);
        return Status::Timeout;
      }
      sleep_ns(200 * kNsPerUs);
    }
  }

  Status flush_input() override {
    if (fd_ < 0) return not_open();
    return ::tcflush(fd_, TCIFLUSH) == 0 ? Status::Ok : fail("tcflush");
  }

  const char* name() const override { return path_.c_str(); }
  const char* backend() const override { return "termios"; }
  const char* last_error() const override { return err_.c_str(); }

 private:
  // A rate outside the B table is set by number (termios2); then the rate the driver reports
  // must be within 3 % of the request (termios2::rate_matches). A kernel without termios2
  // (ENOTTY, EINVAL) cannot report: the table rate stands unchecked.
  Status finish_rate(int fd, std::uint32_t bps, bool in_table) {
    if (!in_table) {
      if (const int e = termios2::set_rate(fd, bps); e != 0) {
        err_.set("%s: cannot set %u Bd by number (termios2 BOTHER): %s", path_.c_str(), bps, std::strerror(e));
        return e == ENOTTY || e == EINVAL ? Status::Unsupported : Status::IoError;
      }
    }
    std::uint32_t actual = 0;
    if (!termios2::rate_matches(fd, bps, &actual)) {
      err_.set(
          "%s: the tty driver set %u Bd when asked for %u Bd (its UART clock cannot make the rate: "
          "docs/deploy.md, RS-422 adapters)",
          path_.c_str(), actual, bps);
      return Status::Unsupported;
    }
    return Status::Ok;
  }

  bool hung_up() const {
    pollfd p{fd_, POLLIN, 0};
    return ::poll(&p, 1, 0) > 0 && (p.revents & (POLLHUP | POLLERR | POLLNVAL));
  }
  Status not_open() {
    err_.set("%s: port is not open", path_.c_str());
    return Status::Closed;
  }
  Status closed(const char* why) {
    err_.set("%s: %s", path_.c_str(), why);
    return Status::Closed;
  }
  Status fail(const char* what) {
    const int e = errno;
    err_.set("%s: %s failed: %s", path_.c_str(), what, std::strerror(e));
    return status_from_errno(e) == Status::Closed ? Status::Closed : Status::IoError;
  }

  std::string path_;
  int fd_ = -1;
  std::uint32_t baud_ = 0;
  ErrorText err_;
};

}  // namespace

std::unique_ptr<SerialPort> make_termios_port(std::string_view path) { return std::make_unique<TermiosPort>(path); }

bool is_standard_baud(std::uint32_t bps) {
  speed_t sp{};
  return speed_constant(bps, &sp);
}

}  // namespace avc::hal
