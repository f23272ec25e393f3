// LMS200 emulator on a pseudo-terminal (lms200_emulator.hpp; docs/serial.md).
// Protocol facts from the SICK telegram listing 8007954 (TL) as summarised in
// /work/shared/guides/lms200_protocol.md (§1.3 timing, §1.4 commands, §1.6 scan rate, §2.3-2.5
// pty behaviour, §4 recommendations).
#include "emulator_impl.hpp"

#include <poll.h>
#include <termios.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdarg>
#include <cstdio>

#include "avc/cloud/scanner_geometry.hpp"
#include "avc/lms200/link_model.hpp"

namespace avc::sim {
using hal::kNsPerMs;
using hal::kNsPerS;
using hal::monotonic_ns;

namespace {

constexpr std::int64_t kRotationNs = lms200::kMirrorPeriodNs;  // one mirror rotation (link_model.hpp)

std::uint32_t speed_to_bps(speed_t s) {
  switch (s) {
    case B1200: return 1200;
    case B2400: return 2400;
    case B4800: return 4800;
    case B9600: return 9600;
    case B19200: return 19200;
    case B38400: return 38400;
    case B57600: return 57600;
    case B115200: return 115200;
    case B230400: return 230400;
    case B460800: return 460800;
    case B500000: return 500000;
    case B921600: return 921600;
    default: return 0;
  }
}

}  // namespace

double EmptyLane::range_mm(double theta_deg) const {
  cloud::MountPose pose;
  pose.height_m = height_m;
  pose.roll_deg = roll_deg;
  const cloud::LaneVec3 d = cloud::beam_direction_lane(cloud::make_scanner_transform(pose), theta_deg);
  if (d.z >= -1e-12) return -1.0;  // horizontal or upwards: no ground to hit
  // The ground is invariant along x: intersect in the y-z plane, nearest hit wins.
  double best = -1.0;
  auto consider = [&](double t) {
    if (t > 0 && (best < 0 || t < best)) best = t;
  };
  // Flat pieces: footway (y < near), road (near <= y < far), footway (y >= far).
  const double t_foot = (kerb_height_m - height_m) / d.z;
  const double y_foot = d.y * t_foot;
  if (y_foot < near_kerb_y_m || y_foot >= far_kerb_y_m) consider(t_foot);
  const double t_road = -height_m / d.z;
  const double y_road = d.y * t_road;
  if (y_road >= near_kerb_y_m && y_road < far_kerb_y_m) consider(t_road);
  // Kerb faces: vertical, from the road up to the footway.
  for (double yk : {near_kerb_y_m, far_kerb_y_m}) {
    if (std::fabs(d.y) < 1e-12) continue;
    const double t = yk / d.y;
    const double z = height_m + d.z * t;
    if (z >= 0.0 && z <= kerb_height_m) consider(t);
  }
  return best < 0 ? -1.0 : best * 1000.0;
}

void Lms200Emulator::Impl::log(const char* fmt, ...) {
  if (!cfg.verbose) return;
  char line[400];
  va_list ap;
  va_start(ap, fmt);
  std::vsnprintf(line, sizeof line, fmt, ap);
  va_end(ap);
  std::fprintf(stderr, "[emulate %8.3f] %s\n", static_cast<double>(monotonic_ns() - t_start) / 1e9, line);
}

std::uint32_t Lms200Emulator::Impl::client_bps() const {
  termios t{};
  if (master < 0 || ::tcgetattr(master, &t) != 0) return 0;
  return speed_to_bps(::cfgetospeed(&t));
}

void Lms200Emulator::Impl::start_stall(std::int64_t now, std::int64_t dur_ns) {
  ++st.stalls;
  stall_until = std::max(stall_until, now + dur_ns);
  clear_output(true);
  rx_len = 0;
  log("stall for %.3f s", static_cast<double>(dur_ns) / 1e9);
}

void Lms200Emulator::Impl::start_disconnect(std::int64_t now, std::int64_t down_ns) {
  ++st.disconnects;
  log("disconnect for %.3f s", static_cast<double>(down_ns) / 1e9);
  close_pty();
  reopen_at = now + down_ns;
}

void Lms200Emulator::Impl::apply_requests(std::int64_t now) {
  int stall_ms, disc_ms, naks;
  double b, d;
  {
    std::lock_guard<std::mutex> lock(mu);
    stall_ms = req_stall_ms;
    disc_ms = req_disconnect_ms;
    naks = req_naks;
    b = req_ber;
    d = req_drop;
    req_stall_ms = 0;
    req_disconnect_ms = -1;
    req_naks = 0;
    req_ber = req_drop = -1.0;
  }
  if (stall_ms > 0) start_stall(now, static_cast<std::int64_t>(stall_ms) * kNsPerMs);
  if (disc_ms >= 0 && master >= 0) start_disconnect(now, static_cast<std::int64_t>(disc_ms) * kNsPerMs);
  naks_pending += naks;
  if (b >= 0) ber = b;
  if (d >= 0) drop = d;
  const FaultSpec& f = cfg.faults;
  for (std::size_t i = 0; i < f.stalls.size(); ++i) {
    if (!stall_done[i] && now >= t_start + static_cast<std::int64_t>(f.stalls[i].at_s * 1e9)) {
      stall_done[i] = true;
      start_stall(now, static_cast<std::int64_t>(f.stalls[i].dur_s * 1e9));
    }
  }
  for (std::size_t i = 0; i < f.disconnects.size(); ++i) {
    if (!disconnect_done[i] && now >= t_start + static_cast<std::int64_t>(f.disconnects[i].at_s * 1e9)) {
      disconnect_done[i] = true;
      if (master >= 0) start_disconnect(now, static_cast<std::int64_t>(f.disconnects[i].dur_s * 1e9));
    }
  }
}

void Lms200Emulator::Impl::publish() {
  st.baud = baud;
  st.mode = mode;
  st.connected = connected;
  st.streaming = mode == 0x24 || mode == 0x2A;
  std::lock_guard<std::mutex> lock(mu);
  pub = st;
}

void Lms200Emulator::Impl::run() {
  const std::int64_t end = cfg.seconds > 0 ? t_start + static_cast<std::int64_t>(cfg.seconds * 1e9) : -1;
  std::array<std::uint8_t, 4096> buf{};
  while (!stop.load()) {
    std::int64_t now = monotonic_ns();
    if (end >= 0 && now >= end) break;
    apply_requests(now);
    if (master < 0) {
      if (reopen_at >= 0 && now >= reopen_at) {
        std::string err;
        if (!create_pty(&err)) {
          std::fprintf(stderr, "emulate: %s\n", err.c_str());
          break;
        }
        reopen_at = -1;
      } else {
        hal::sleep_ns(kNsPerMs);
      }
      publish();
      continue;
    }
    pollfd p[2] = {{master, POLLIN, 0}, {inotify_fd, POLLIN, 0}};
    const int timeout_ms = txq.empty() ? 2 : 1;
    const std::int64_t t_poll = monotonic_ns();
    const int pr = ::poll(p, watch >= 0 ? 2 : 1, timeout_ms);
    now = monotonic_ns();
    // The wait counts as line silence, up to the moment data was there (poll returned).
    idle_since_rx_ns += now - t_poll;
    drain_inotify(now);  // opens and closes first: they precede the bytes sent in a session
    const bool hup = pr > 0 && (p[0].revents & POLLHUP);
    if (watch < 0) {
      if (hup)
        end_session();
      else if (!connected)
        new_session(now);
    } else if (!hup && !connected && pr >= 0) {
      // The slave is open (no POLLHUP) but no IN_OPEN was seen: count it as a session anyway.
      open_count = std::max(open_count, 1);
      new_session(now);
    }
    if (hup) {
      hal::sleep_ns(2 * kNsPerMs);  // nobody has the slave open; POLLHUP is level-triggered
    } else if (pr > 0 && (p[0].revents & POLLIN)) {
      const ssize_t r = ::read(master, buf.data(), buf.size());
      if (r > 0 && connected) on_host_bytes(buf.data(), static_cast<std::size_t>(r), now);
    }
    while (now >= next_rotation_ns) {
      on_rotation(next_rotation_ns);
      next_rotation_ns += kRotationNs;
    }
    if (poweron_at >= 0 && now >= poweron_at) {
      poweron_at = -1;
      if (connected) {
        std::vector<std::uint8_t> d(cfg.type_string.begin(), cfg.type_string.end());
        queue_reply(lms::Reply::PowerOn, d, now);
      }
    }
    source_tick(now);
    if (connected && !stalled(now)) transmit(now);
    publish();
  }
  publish();
}

// ---------------------------------------------------------------------------------------------

Lms200Emulator::Lms200Emulator(EmulatorConfig cfg) : impl_(std::make_unique<Impl>(std::move(cfg))) {}

Lms200Emulator::~Lms200Emulator() { stop(); }

bool Lms200Emulator::start(std::string* error) {
  if (running_.load()) return true;
  Impl& m = *impl_;
  if (m.cfg.power_on_baud != 9600 && m.cfg.power_on_baud != 19200 && m.cfg.power_on_baud != 38400 &&
      m.cfg.power_on_baud != 500000) {
    if (error)
      *error = "--baud " + std::to_string(m.cfg.power_on_baud) + " is not an LMS200 rate (9600, 19200, 38400, 500000)";
    return false;
  }
  m.angle = m.cfg.angle_deg;
  m.res = m.cfg.resolution_cdeg;
  if (!m.cfg.source_dir.empty()) {
    m.source = ScanSource::open(m.cfg.source_dir, error, !m.cfg.source_once);
    if (!m.source) return false;
    m.angle = m.source->angle_deg();
    m.res = m.source->resolution_cdeg();
    if (m.source->units() != m.config.units()) m.config.set_units(m.source->units());
    if (m.source->mode_known()) m.config.set_measuring_mode(m.source->measuring_mode());
  }
  m.ber = m.cfg.faults.bit_error_rate;
  m.drop = m.cfg.faults.drop_rate;
  m.naks_pending = m.cfg.faults.nak_first;
  m.stall_done.assign(m.cfg.faults.stalls.size(), false);
  m.disconnect_done.assign(m.cfg.faults.disconnects.size(), false);
  m.t_start = monotonic_ns();
  m.next_rotation_ns = m.t_start + kRotationNs;
  m.baud = m.cfg.power_on_baud;
  if (!m.create_pty(error)) return false;
  m.publish();
  m.stop = false;
  running_ = true;
  thread_ = std::thread([this] {
    impl_->run();
    running_ = false;
  });
  return true;
}

void Lms200Emulator::wait() {
  if (thread_.joinable()) thread_.join();
}

void Lms200Emulator::stop() {
  impl_->stop = true;
  if (thread_.joinable()) thread_.join();
  running_ = false;
  impl_->remove_link();
  impl_->close_pty();
}

std::string Lms200Emulator::slave_path() const {
  std::lock_guard<std::mutex> lock(impl_->mu);
  return impl_->slave_pub;
}

EmulatorStats Lms200Emulator::stats() const {
  std::lock_guard<std::mutex> lock(impl_->mu);
  return impl_->pub;
}

void Lms200Emulator::inject_stall(int ms) {
  std::lock_guard<std::mutex> lock(impl_->mu);
  impl_->req_stall_ms = ms;
}
void Lms200Emulator::inject_disconnect(int down_ms) {
  std::lock_guard<std::mutex> lock(impl_->mu);
  impl_->req_disconnect_ms = down_ms;
}
void Lms200Emulator::inject_naks(int n) {
  std::lock_guard<std::mutex> lock(impl_->mu);
  impl_->req_naks += n;
}
void Lms200Emulator::set_bit_error_rate(double p) {
  std::lock_guard<std::mutex> lock(impl_->mu);
  impl_->req_ber = p;
}
void Lms200Emulator::set_drop_rate(double p) {
  std::lock_guard<std::mutex> lock(impl_->mu);
  impl_->req_drop = p;
}

}  // namespace avc::sim
