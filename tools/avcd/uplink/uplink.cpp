#include "uplink.hpp"

#include "log_line.hpp"

#include <mosquitto.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <chrono>
#include <cinttypes>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <fstream>
#include <mutex>
#include <thread>

#include "log_cursor.hpp"
#include "offset_file.hpp"

namespace avcd::uplink {
namespace {

using Clock = std::chrono::steady_clock;
constexpr double kBackoffFirstS = 0.5;  ///< first pause after a failed connection
constexpr double kBackoffMaxS = 10.0;   ///< cap of the doubling pause
constexpr double kPersistEveryS = 0.1;  ///< the offset file is rewritten at most this often
constexpr int kLoopTimeoutMs = 20;      ///< mosquitto_loop's wait for the socket

double since_s(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

double utc_now_s() {
  timespec ts{};
  ::clock_gettime(CLOCK_REALTIME, &ts);
  return static_cast<double>(ts.tv_sec) + static_cast<double>(ts.tv_nsec) * 1e-9;
}

}  // namespace

/// One event in flight: its message id and seq, and whether its PUBACK came.
struct Slot {
  int mid = 0;
  std::uint64_t seq = 0;
  bool acked = false;
};

struct Uplink::Impl {
  UplinkUrl url;
  std::string password;
  std::string topic_events, topic_status, client_id;
  mosquitto* m = nullptr;
  bool connected = false;
  Clock::time_point connect_started{};
  Clock::time_point next_attempt{};
  double backoff_s = kBackoffFirstS;
  std::array<Slot, kWindow> ring{};
  std::size_t head = 0, count = 0;
  std::uint64_t acked = 0;      ///< contiguous acknowledged prefix (the offset)
  std::uint64_t persisted = 0;  ///< what the offset file holds
  Clock::time_point last_persist{};
  Clock::time_point last_status{};
  Clock::time_point started{};
  std::string last_error;  ///< last reported failure (repeats are not logged again)
  Clock::time_point last_error_at{};
  char mosq_log[512] = {};  ///< libmosquitto's last error-level log line (TLS details)
  std::uint64_t lost_reported = 0;
  std::thread thread;
  std::mutex stop_mu;
  std::atomic<bool> stop{false};
  double drain_s = 0.0;
  Clock::time_point stop_at{};
  std::uint64_t connects = 0;
};

std::uint64_t next_event_seq(const std::string& log_path, int keep, const std::string& offset_file) {
  std::uint64_t off = 0;
  if (!offset_file.empty()) (void)read_offset(offset_file, &off);
  return std::max(last_logged_seq(log_path, keep), off) + 1;
}

Uplink::Uplink(UplinkSetup setup) : s_(std::move(setup)), impl_(std::make_unique<Impl>()) {}

Uplink::~Uplink() { stop(0.0); }

std::string Uplink::start() {
  Impl& im = *impl_;
  const UplinkConfig& c = s_.cfg;
  if (std::string why = parse_uplink_url(c.url, &im.url); !why.empty()) return "uplink.url: " + why;
  if (s_.log_path.empty())
    return "uplink.enabled needs the event log (it is the uplink's buffer): set events.path (replay: --events FILE)";
  for (const auto& [key, file] :
       {std::pair{"ca_file", c.ca_file}, {"cert_file", c.cert_file}, {"key_file", c.key_file}})
    if (!file.empty() && ::access(file.c_str(), R_OK) != 0)
      return std::string("uplink.") + key + " " + file + ": " + std::strerror(errno);
  if (!c.password_file.empty()) {
    std::ifstream in(c.password_file);
    if (!in || !std::getline(in, im.password))
      return "uplink.password_file " + c.password_file + ": cannot read its first line";
  }
  std::uint64_t off = 0;
  if (std::string why = read_offset(c.offset_file, &off); !why.empty()) return why;
  // The offset file must be writable before anything is sent (else acks could not be kept).
  if (std::string why = write_offset(c.offset_file, off); !why.empty()) return why;
  im.acked = im.persisted = off;
  acked_.store(off);
  im.client_id = uplink_client_id(c);
  im.topic_events = "avc/" + c.site + "/" + c.lane + "/events";
  im.topic_status = "avc/" + c.site + "/" + c.lane + "/status";
  static std::once_flag init;
  std::call_once(init, [] { mosquitto_lib_init(); });
  im.started = Clock::now();
  s_.counters->uplink_state.store(2);
  log_tagged("uplink", "%s as %s, publishing %s from seq %" PRIu64 " (offset %s)", c.url.c_str(), im.client_id.c_str(),
             im.topic_events.c_str(), off + 1, c.offset_file.c_str());
  im.thread = std::thread([this] { run(); });
  return "";
}

void Uplink::stop(double drain_s) {
  Impl& im = *impl_;
  {
    std::lock_guard<std::mutex> lock(im.stop_mu);
    if (!im.thread.joinable()) return;
    im.drain_s = drain_s;
    im.stop_at = Clock::now();
    im.stop.store(true);
  }
  im.thread.join();
}

namespace {

Uplink::Impl* impl_of(void* obj) { return static_cast<Uplink::Impl*>(obj); }

}  // namespace

// The thread and its libmosquitto callbacks (all on this thread: mosquitto_loop runs them).
namespace detail {

void on_connect(mosquitto*, void* obj, int rc);
void on_disconnect(mosquitto*, void* obj, int rc);
void on_publish(mosquitto*, void* obj, int mid);
void on_log(mosquitto*, void* obj, int level, const char* msg);

}  // namespace detail

namespace {

/// The retained status message (online or not), JSON, into `out`.
int status_json(const UplinkSetup& s, const Uplink::Impl& im, bool online, const char* reason, char* out,
                std::size_t size) {
  constexpr auto r = std::memory_order_relaxed;
  const Counters& c = *s.counters;
  const std::uint64_t logged = s.logged_seq->load(r);
  return std::snprintf(
      out, size,
      "{\"online\":%s,\"site\":\"%s\",\"lane\":\"%s\",\"client_id\":\"%s\",\"model_id\":\"%s\",\"version\":\"%s\","
      "\"utc_s\":%.3f,\"uptime_s\":%.1f,\"reason\":\"%s\",\"events\":%" PRIu64 ",\"logged_seq\":%" PRIu64
      ",\"acked_seq\":%" PRIu64 ",\"lag\":%" PRIu64 ",\"vehicles\":%" PRIu64 ",\"discarded\":%" PRIu64
      ",\"rejected\":%" PRIu64 ",\"log_errors\":%" PRIu64 ",\"serial\":\"%s\",\"camera\":\"%s\",\"connects\":%" PRIu64
      "}",
      online ? "true" : "false", s.cfg.site.c_str(), s.cfg.lane.c_str(), im.client_id.c_str(), s.model_id.c_str(),
      s.version.c_str(), utc_now_s(), since_s(im.started), reason, c.events.load(r), logged, im.acked,
      logged > im.acked ? logged - im.acked : 0, c.vehicles.load(r), c.vehicles_discarded.load(r), c.rejected.load(r),
      c.event_log_errors.load(r), c.serial_up.load(r) ? "up" : "down", c.camera_up.load(r) ? "up" : "down",
      im.connects);
}

}  // namespace

namespace {

/// The uplink thread's work, one method per job: connect, send, tear down, persist, stop.
class Runner {
 public:
  struct Stats {
    std::atomic<std::uint64_t>& acked;
    std::atomic<std::uint64_t>& published;
    std::atomic<std::uint64_t>& connects;
    std::atomic<std::uint64_t>& attempts;
  };
  Runner(const UplinkSetup& s, Uplink::Impl& im, Stats st)
      : s_(s), c_(s.cfg), im_(im), st_(st), cur_(s.log_path, s.log_keep) {
    cur_.seek_after(im_.acked);
  }
  /// One turn of the loop. @return false when the thread is to stop.
  bool step();
  /// Offline status (clean stop), disconnect, the offset saved.
  void finish();

 private:
  void report(const std::string& why);
  void persist(bool force);
  void teardown(const std::string& why);
  void connect();
  void publish_status();
  void pump();
  std::string where() const { return im_.url.host + ":" + std::to_string(im_.url.port); }

  const UplinkSetup& s_;
  const UplinkConfig& c_;
  Uplink::Impl& im_;
  Stats st_;
  LogCursor cur_;
  char status_[1024];
};

void Runner::report(const std::string& why) {
  // A new reason is logged at once; the same one again at most once a minute.
  if (why != im_.last_error || since_s(im_.last_error_at) > 60.0) {
    log_tagged("uplink", "%s; retrying in %.1f s (events stay in the log)", why.c_str(), im_.backoff_s);
    im_.last_error = why;
    im_.last_error_at = Clock::now();
  }
}

void Runner::persist(bool force) {
  if (im_.acked == im_.persisted) return;
  if (!force && since_s(im_.last_persist) < kPersistEveryS) return;
  if (std::string why = write_offset(c_.offset_file, im_.acked); !why.empty())
    log_tagged("uplink", "%s", why.c_str());
  else
    im_.persisted = im_.acked;
  im_.last_persist = Clock::now();
}

void Runner::teardown(const std::string& why) {
  if (im_.m) mosquitto_destroy(im_.m);  // frees libmosquitto's own queue: memory stays bounded
  im_.m = nullptr;
  im_.connected = false;
  im_.count = 0;
  im_.head = 0;
  s_.counters->uplink_state.store(2);
  cur_.seek_after(im_.acked);  // unacknowledged events go again (at least once)
  if (!why.empty()) report(why);
  im_.next_attempt = Clock::now() + std::chrono::milliseconds(static_cast<long>(im_.backoff_s * 1000));
  im_.backoff_s = std::min(im_.backoff_s * 2.0, kBackoffMaxS);
}

void Runner::connect() {
  st_.attempts.fetch_add(1, std::memory_order_relaxed);
  im_.mosq_log[0] = '\0';
  im_.m = mosquitto_new(im_.client_id.c_str(), true, &im_);
  if (!im_.m) return teardown("mosquitto_new failed: " + std::string(std::strerror(errno)));
  mosquitto_int_option(im_.m, MOSQ_OPT_PROTOCOL_VERSION, MQTT_PROTOCOL_V311);
  mosquitto_max_inflight_messages_set(im_.m, kWindow);
  mosquitto_connect_callback_set(im_.m, detail::on_connect);
  mosquitto_disconnect_callback_set(im_.m, detail::on_disconnect);
  mosquitto_publish_callback_set(im_.m, detail::on_publish);
  mosquitto_log_callback_set(im_.m, detail::on_log);
  const int n = status_json(s_, im_, false, "connection lost", status_, sizeof status_);
  mosquitto_will_set(im_.m, im_.topic_status.c_str(), n, status_, 1, true);
  if (!c_.username.empty())
    mosquitto_username_pw_set(im_.m, c_.username.c_str(), c_.password_file.empty() ? nullptr : im_.password.c_str());
  if (im_.url.tls) {
    auto opt = [](const std::string& f) { return f.empty() ? nullptr : f.c_str(); };
    const int rc = mosquitto_tls_set(im_.m, opt(c_.ca_file), c_.ca_file.empty() ? "/etc/ssl/certs" : nullptr,
                                     opt(c_.cert_file), opt(c_.key_file), nullptr);
    if (rc != MOSQ_ERR_SUCCESS) return teardown(std::string("TLS set-up: ") + mosquitto_strerror(rc));
  }
  im_.connect_started = Clock::now();
  const int rc = mosquitto_connect_async(im_.m, im_.url.host.c_str(), im_.url.port, c_.keepalive_s);
  if (rc != MOSQ_ERR_SUCCESS)
    teardown("connecting to " + where() +
             " failed: " + (rc == MOSQ_ERR_ERRNO ? std::strerror(errno) : mosquitto_strerror(rc)));
}

void Runner::publish_status() {
  const int n = status_json(s_, im_, true, "", status_, sizeof status_);
  mosquitto_publish(im_.m, nullptr, im_.topic_status.c_str(), n, status_, 1, true);
  im_.last_status = Clock::now();
}

void Runner::pump() {
  const std::uint64_t logged = s_.logged_seq->load(std::memory_order_acquire);
  std::string_view line;
  std::uint64_t seq = 0;
  while (im_.count < static_cast<std::size_t>(kWindow) && cur_.peek(&line, &seq) && seq <= logged) {
    int mid = 0;
    // The payload is the log line without its '\n'.
    const int rc = mosquitto_publish(im_.m, &mid, im_.topic_events.c_str(), static_cast<int>(line.size() - 1),
                                     line.data(), c_.qos, false);
    if (rc != MOSQ_ERR_SUCCESS) return teardown(std::string("publish: ") + mosquitto_strerror(rc));
    im_.ring[(im_.head + im_.count) % kWindow] = {mid, seq, false};
    ++im_.count;
    cur_.pop();
    st_.published.fetch_add(1, std::memory_order_relaxed);
  }
  if (cur_.lost() > im_.lost_reported) {
    log_tagged("uplink",
               "%" PRIu64 " events were rotated out of the event log before the broker had them (raise events.keep)",
               cur_.lost() - im_.lost_reported);
    im_.lost_reported = cur_.lost();
  }
}

bool Runner::step() {
  const std::uint64_t logged = s_.logged_seq->load(std::memory_order_acquire);
  s_.counters->uplink_lag.store(logged > im_.acked ? logged - im_.acked : 0, std::memory_order_relaxed);
  if (im_.stop.load() && (im_.acked >= logged || since_s(im_.stop_at) >= im_.drain_s)) return false;
  if (!im_.m) {
    if (Clock::now() >= im_.next_attempt)
      connect();
    else
      std::this_thread::sleep_for(std::chrono::milliseconds(kLoopTimeoutMs));
    return true;
  }
  if (!im_.connected && since_s(im_.connect_started) > c_.keepalive_s) {
    teardown("no CONNACK from " + where() + " within uplink.keepalive_s (" + std::to_string(c_.keepalive_s) + " s)" +
             (im_.mosq_log[0] ? std::string(": ") + im_.mosq_log : ""));
    return true;
  }
  if (im_.connected) {
    pump();
    if (!im_.m) return true;
    if (since_s(im_.last_status) >= c_.status_interval_s) publish_status();
  }
  const bool was_connected = im_.connected;
  const int rc = mosquitto_loop(im_.m, kLoopTimeoutMs, 1);  // runs the callbacks (acks, connack)
  if (rc != MOSQ_ERR_SUCCESS && im_.m) {
    std::string why = rc == MOSQ_ERR_ERRNO ? std::strerror(errno) : mosquitto_strerror(rc);
    const std::string what = (was_connected ? "connection to " : "connecting to ") + where() + " failed: ";
    if (std::strncmp(im_.mosq_log, "broker refused", 14) == 0)
      why = where() + ": " + im_.mosq_log;
    else
      why = what + why + (im_.mosq_log[0] ? std::string(" (") + im_.mosq_log + ")" : "");
    teardown(why);
    return true;
  }
  s_.counters->uplink_state.store(im_.connected ? 1 : 2, std::memory_order_relaxed);
  st_.acked.store(im_.acked, std::memory_order_relaxed);
  st_.connects.store(im_.connects, std::memory_order_relaxed);
  persist(false);
  return true;
}

void Runner::finish() {
  if (im_.m && im_.connected) {
    // A clean stop says so (the last will is for a lost connection).
    const int n = status_json(s_, im_, false, "stopped", status_, sizeof status_);
    mosquitto_publish(im_.m, nullptr, im_.topic_status.c_str(), n, status_, 1, true);
    const auto t = Clock::now();
    while (mosquitto_want_write(im_.m) && since_s(t) < 1.0) mosquitto_loop(im_.m, kLoopTimeoutMs, 1);
    for (int i = 0; i < 5; ++i) mosquitto_loop(im_.m, kLoopTimeoutMs, 1);
    mosquitto_disconnect(im_.m);
    mosquitto_loop(im_.m, kLoopTimeoutMs, 1);
  }
  if (im_.m) mosquitto_destroy(im_.m);
  im_.m = nullptr;
  st_.acked.store(im_.acked);
  persist(true);  // uplink_state keeps its last value for the final status line
  log_tagged("uplink", "stopped: acknowledged up to seq %" PRIu64 ", %" PRIu64 " logged", im_.acked,
             s_.logged_seq->load(std::memory_order_acquire));
}

}  // namespace

void Uplink::run() {
  Runner r(s_, *impl_, {acked_, published_, connects_, attempts_});
  while (r.step()) {}
  r.finish();
}

namespace detail {

void on_connect(mosquitto*, void* obj, int rc) {
  Uplink::Impl& im = *impl_of(obj);
  if (rc != 0) {
    // Refused (bad credentials, not authorised, client id): the loop tears down on the
    // disconnect that follows; the reason goes into the log line.
    std::snprintf(im.mosq_log, sizeof im.mosq_log, "broker refused the connection: %s", mosquitto_connack_string(rc));
    return;
  }
  im.connected = true;
  im.backoff_s = kBackoffFirstS;
  ++im.connects;
  im.last_status = {};  // publish the status at once
  im.mosq_log[0] = '\0';
  im.last_error.clear();
  log_tagged("uplink", "connected to %s:%d, sending after seq %" PRIu64, im.url.host.c_str(), im.url.port, im.acked);
}

void on_disconnect(mosquitto*, void* obj, int) { impl_of(obj)->connected = false; }

void on_publish(mosquitto*, void* obj, int mid) {
  Uplink::Impl& im = *impl_of(obj);
  for (std::size_t i = 0; i < im.count; ++i) {
    Slot& sl = im.ring[(im.head + i) % kWindow];
    if (sl.mid == mid) {
      sl.acked = true;
      break;
    }
  }
  while (im.count > 0 && im.ring[im.head].acked) {
    im.acked = im.ring[im.head].seq;
    im.head = (im.head + 1) % kWindow;
    --im.count;
  }
}

void on_log(mosquitto*, void* obj, int level, const char* msg) {
  if ((level & (MOSQ_LOG_ERR | MOSQ_LOG_WARNING)) == 0) return;
  std::snprintf(impl_of(obj)->mosq_log, sizeof impl_of(obj)->mosq_log, "%s", msg);
}

}  // namespace detail

}  // namespace avcd::uplink
