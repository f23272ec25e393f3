// The emulator's pseudo-terminal, its symlink and the client's sessions (emulator_impl.hpp).
#include "emulator_impl.hpp"

#include <fcntl.h>
#include <pty.h>
#include <sys/inotify.h>
#include <sys/stat.h>
#include <termios.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

namespace avc::sim {
using hal::kNsPerMs;
using hal::kNsPerS;
using hal::monotonic_ns;

bool Lms200Emulator::Impl::create_pty(std::string* error) {
  int m = -1, s = -1;
  char name[128] = {};
  if (::openpty(&m, &s, name, nullptr, nullptr) != 0) {
    if (error) *error = std::string("openpty failed: ") + std::strerror(errno);
    return false;
  }
  termios t{};
  ::tcgetattr(s, &t);
  ::cfmakeraw(&t);  // no echo, no line editing: a serial line, not a terminal
  ::cfsetispeed(&t, B9600);
  ::cfsetospeed(&t, B9600);
  ::tcsetattr(s, TCSANOW, &t);
  ::close(s);  // the emulator holds no slave fd, so POLLHUP on the master means "no client"
  ::fcntl(m, F_SETFL, ::fcntl(m, F_GETFL) | O_NONBLOCK);
  ::fcntl(m, F_SETFD, FD_CLOEXEC);
  master = m;
  slave = name;
  connected = false;
  ++st.ptys_created;
  // Watch the slave before the symlink exists, so that no client open can be missed.
  if (inotify_fd < 0) inotify_fd = ::inotify_init1(IN_NONBLOCK | IN_CLOEXEC);
  watch = inotify_fd >= 0 ? ::inotify_add_watch(inotify_fd, slave.c_str(), IN_OPEN | IN_CLOSE) : -1;
  open_count = 0;
  if (!cfg.link_path.empty()) {
    // Replace the symlink atomically (rename over it); never clobber a non-symlink.
    struct stat ls {};
    if (::lstat(cfg.link_path.c_str(), &ls) == 0 && !S_ISLNK(ls.st_mode)) {
      if (error) *error = "--link " + cfg.link_path + " exists and is not a symlink; refusing to replace it";
      ::close(master);
      master = -1;
      return false;
    }
    const std::string tmp = cfg.link_path + ".tmp" + std::to_string(::getpid());
    ::unlink(tmp.c_str());
    if (::symlink(slave.c_str(), tmp.c_str()) != 0 || ::rename(tmp.c_str(), cfg.link_path.c_str()) != 0) {
      if (error) *error = "cannot make symlink " + cfg.link_path + " -> " + slave + ": " + std::strerror(errno);
      ::unlink(tmp.c_str());
      ::close(master);
      master = -1;
      return false;
    }
  }
  {
    std::lock_guard<std::mutex> lock(mu);
    slave_pub = slave;
  }
  log("pty %s%s%s%s", slave.c_str(), cfg.link_path.empty() ? "" : " <- ", cfg.link_path.c_str(),
      watch >= 0 ? "" : " (no inotify: sessions from POLLHUP)");
  return true;
}

void Lms200Emulator::Impl::close_pty() {
  if (watch >= 0) ::inotify_rm_watch(inotify_fd, watch);
  watch = -1;
  open_count = 0;
  if (master >= 0) ::close(master);
  master = -1;
  connected = false;
  clear_output(false);
  rx_len = 0;
}

Lms200Emulator::Impl::~Impl() {
  if (inotify_fd >= 0) ::close(inotify_fd);
}

void Lms200Emulator::Impl::remove_link() {
  if (cfg.link_path.empty()) return;
  char target[256] = {};
  const ssize_t n = ::readlink(cfg.link_path.c_str(), target, sizeof target - 1);
  if (n > 0 && slave == std::string(target, static_cast<std::size_t>(n))) ::unlink(cfg.link_path.c_str());
}

void Lms200Emulator::Impl::power_cycle_state(bool first) {
  const std::uint32_t old = baud;
  if (first)
    baud = cfg.power_on_baud;
  else if (cfg.reset_baud_on_new_session)
    baud = 9600;
  if (first || cfg.reset_baud_on_new_session) {
    mode = 0x25;  // values on request, the power-on default (TL §7.4.1)
    install = false;
  }
  if (old != baud) log("power cycle: %u -> %u Bd", old, baud);
}

void Lms200Emulator::Impl::new_session(std::int64_t now) {
  ++st.sessions;
  connected = true;
  power_cycle_state(first_session);
  first_session = false;
  rx_len = 0;
  clear_output(false);
  wire_free_ns = now;
  log("session %llu begins at %u Bd, mode %02X", static_cast<unsigned long long>(st.sessions), baud, mode);
}

void Lms200Emulator::Impl::end_session() {
  if (!connected) return;
  connected = false;
  clear_output(false);
  rx_len = 0;
  log("client closed the line");
}

void Lms200Emulator::Impl::drain_inotify(std::int64_t now) {
  if (watch < 0) return;
  alignas(inotify_event) char buf[4096];
  for (;;) {
    const ssize_t n = ::read(inotify_fd, buf, sizeof buf);
    if (n <= 0) return;
    for (ssize_t off = 0; off < n;) {
      const auto* e = reinterpret_cast<const inotify_event*>(buf + off);
      if (e->wd == watch) {
        if (e->mask & IN_OPEN) {
          if (open_count++ == 0) new_session(now);
        } else if (e->mask & (IN_CLOSE_WRITE | IN_CLOSE_NOWRITE)) {
          if (open_count > 0 && --open_count == 0) end_session();
        }
      }
      off += static_cast<ssize_t>(sizeof(inotify_event) + e->len);
    }
  }
}

}  // namespace avc::sim
