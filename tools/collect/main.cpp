// avc-collect (docs/fleet.md, "Collector"): the fleet's events from an MQTT broker into SQLite.
//   avc-collect run --url mqtt://HOST:PORT --db FILE [options]   subscribe and store
//   avc-collect query --db FILE                                   counts per lane, class, hour
//   avc-collect export --db FILE --csv [--out FILE]               every event as CSV
// run subscribes to avc/+/+/events (QoS 1) and avc/+/+/status with a persistent session
// (clean_session = false, a fixed client id), so the broker keeps the events for it while it is
// away. Batch commit: the collector runs libmosquitto's loop itself (mosquitto_loop_read, then
// one SQLite COMMIT for every message read, then mosquitto_loop_write sends their PUBACKs), so
// an acknowledged event is always in the database (see run_loop below).
#include <mosquitto.h>
#include <poll.h>
#include <signal.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <fstream>
#include <string>
#include <thread>

#include "store.hpp"
#include "uplink_config.hpp"

namespace {

std::atomic<bool> g_stop{false};
void on_signal(int) { g_stop.store(true); }

double utc_now_s() {
  timespec ts{};
  ::clock_gettime(CLOCK_REALTIME, &ts);
  return static_cast<double>(ts.tv_sec) + static_cast<double>(ts.tv_nsec) * 1e-9;
}

void usage(std::FILE* out) {
  std::fprintf(out,
               "usage: avc-collect run --url mqtt://HOST:PORT|mqtts://HOST:PORT --db FILE [options]\n"
               "         --client-id ID      persistent session id (default avc-collect)\n"
               "         --username U --password-file F\n"
               "         --ca-file F [--cert-file F --key-file F]   mqtts\n"
               "         --sync full|normal  SQLite synchronous (default full: a stored row survives power loss)\n"
               "         --stats-interval S  counters on stderr every S s (default 10; 0 off)\n"
               "       avc-collect query --db FILE\n"
               "       avc-collect export --db FILE --csv [--out FILE]\n");
}

struct RunOptions {
  std::string url, db, client_id = "avc-collect", username, password_file, ca_file, cert_file, key_file;
  bool sync_full = true;
  double stats_s = 10.0;
};

struct Collector {
  avc_collect::Store store;
  std::uint64_t stored = 0, duplicates = 0, bad = 0, db_errors = 0, statuses = 0;
  std::uint64_t batch = 0;  ///< messages read since the last commit (their PUBACKs are queued, not sent)
  std::uint64_t commits = 0, committed_messages = 0;
  bool connected = false;
  char refused[256] = {};
};

[[noreturn]] void die_db(Collector& c) {
  // Not stored: stop before any PUBACK of the batch goes out, so that the broker keeps the
  // messages for the next run (the persistent session redelivers them).
  ++c.db_errors;
  std::fprintf(stderr, "avc-collect: database: %s; stopping (the broker keeps the events)\n",
               c.store.last_error().c_str());
  std::fflush(stderr);
  std::_Exit(1);
}

void on_message(mosquitto*, void* obj, const mosquitto_message* msg) {
  auto& c = *static_cast<Collector*>(obj);
  if (c.batch++ == 0 && !c.store.begin_batch()) die_db(c);
  std::string_view site, lane, kind;
  const std::string_view payload(static_cast<const char*>(msg->payload), static_cast<std::size_t>(msg->payloadlen));
  if (!avc_collect::split_topic(msg->topic, &site, &lane, &kind)) {
    ++c.bad;
    std::fprintf(stderr, "avc-collect: topic %s: not avc/<site>/<lane>/<kind>; ignored\n", msg->topic);
    return;
  }
  using R = avc_collect::Store::Result;
  R r = R::BadPayload;
  if (kind == "events")
    r = c.store.insert_event(site, lane, payload, utc_now_s());
  else if (kind == "status" && msg->payloadlen > 0)
    r = c.store.upsert_status(site, lane, payload, utc_now_s());
  else if (kind == "status")
    return;  // a cleared retained message
  switch (r) {
    case R::Inserted: kind == "events" ? ++c.stored : ++c.statuses; break;
    case R::Duplicate: ++c.duplicates; break;
    case R::BadPayload:
      ++c.bad;
      std::fprintf(stderr, "avc-collect: %s: %s: '%.*s'; ignored\n", msg->topic, c.store.last_error().c_str(),
                   static_cast<int>(std::min<std::size_t>(payload.size(), 80)), payload.data());
      break;
    case R::DbError: die_db(c);
  }
}

void on_connect(mosquitto* m, void* obj, int rc) {
  auto& c = *static_cast<Collector*>(obj);
  if (rc != 0) {
    std::snprintf(c.refused, sizeof c.refused, "broker refused the connection: %s", mosquitto_connack_string(rc));
    return;
  }
  c.connected = true;
  c.refused[0] = '\0';
  char events[] = "avc/+/+/events", status[] = "avc/+/+/status";
  char* const topics[] = {events, status};
  mosquitto_subscribe_multiple(m, nullptr, 2, topics, 1, 0, nullptr);
  std::fprintf(stderr, "avc-collect: connected\n");
}

/// From the first SUBACK on, the broker keeps the lanes' events for this session.
void on_subscribe(mosquitto*, void*, int, int n, const int* granted) {
  const bool ok = n == 2 && granted[0] == 1 && granted[1] == 1;
  std::fprintf(stderr, "avc-collect: subscribed to avc/+/+/events and avc/+/+/status%s\n",
               ok ? " (QoS 1)" : ": the broker refused or downgraded the subscription");
}

void on_disconnect(mosquitto*, void* obj, int) { static_cast<Collector*>(obj)->connected = false; }

/// Commits the open batch (every message read since the last commit). A failed COMMIT stops
/// the collector before any of the batch's PUBACKs is written.
void commit_batch(Collector& c) {
  if (!c.store.commit_batch()) die_db(c);
  ++c.commits;
  c.committed_messages += c.batch;
  c.batch = 0;
}

/// One turn of the collector's own network loop (instead of mosquitto_loop, which may write
/// queued PUBACKs before we committed): wait up to timeout_ms for the socket; read every
/// message available (on_message inserts each into the open transaction; libmosquitto queues
/// its PUBACK, threaded mode, and writes nothing); COMMIT them in one transaction; only then
/// write the queued packets (the PUBACKs), and keepalive. A batch holds what the broker sent
/// unacknowledged within 50 ms (docs/fleet.md "Collector": 15 to 308 messages measured).
/// @return MOSQ_ERR_SUCCESS or the connection's error.
int loop_once(mosquitto* m, Collector& c, int timeout_ms) {
  const int sock = mosquitto_socket(m);
  if (sock < 0) return MOSQ_ERR_NO_CONN;
  pollfd pfd{sock, static_cast<short>(POLLIN | (mosquitto_want_write(m) ? POLLOUT : 0)), 0};
  const int ready = ::poll(&pfd, 1, timeout_ms);
  if (ready < 0 && errno != EINTR) return MOSQ_ERR_ERRNO;
  int rc = MOSQ_ERR_SUCCESS;
  if (ready > 0 && (pfd.revents & (POLLIN | POLLHUP | POLLERR))) {
    // Read while more is waiting (a batch), but commit at least every 50 ms.
    const auto until = std::chrono::steady_clock::now() + std::chrono::milliseconds(50);
    do {
      rc = mosquitto_loop_read(m, 1);
      pfd.events = POLLIN;
    } while (rc == MOSQ_ERR_SUCCESS && ::poll(&pfd, 1, 0) > 0 && (pfd.revents & POLLIN) &&
             std::chrono::steady_clock::now() < until);
  }
  if (c.batch > 0) commit_batch(c);  // before any PUBACK leaves
  if (rc != MOSQ_ERR_SUCCESS) return rc;
  if (mosquitto_want_write(m)) rc = mosquitto_loop_write(m, 1);
  if (rc != MOSQ_ERR_SUCCESS) return rc;
  return mosquitto_loop_misc(m);
}

int run_main(const RunOptions& o) {
  avcd::UplinkUrl url;
  if (std::string why = avcd::parse_uplink_url(o.url, &url); !why.empty())
    return std::fprintf(stderr, "avc-collect: --url %s: %s\n", o.url.c_str(), why.c_str()), 2;
  if (o.db.empty()) return std::fprintf(stderr, "avc-collect: run needs --db FILE\n"), 2;
  std::string password;
  if (!o.password_file.empty()) {
    std::ifstream in(o.password_file);
    if (!in || !std::getline(in, password))
      return std::fprintf(stderr, "avc-collect: --password-file %s: cannot read its first line\n",
                          o.password_file.c_str()),
             2;
  }
  Collector c;
  if (std::string err = c.store.open(o.db, o.sync_full); !err.empty())
    return std::fprintf(stderr, "avc-collect: %s\n", err.c_str()), 1;
  mosquitto_lib_init();
  mosquitto* m = mosquitto_new(o.client_id.c_str(), false, &c);  // persistent session
  if (!m) return std::fprintf(stderr, "avc-collect: mosquitto_new: %s\n", std::strerror(errno)), 1;
  mosquitto_int_option(m, MOSQ_OPT_PROTOCOL_VERSION, MQTT_PROTOCOL_V311);
  // libmosquitto 2.0 queues a QoS 1 message's PUBACK *before* it calls on_message, and in the
  // default (unthreaded) mode writes it to the socket at once: a kill between the two would
  // lose an acknowledged event (tests/fleet CollectorKilledAndRestarted caught it). Declared
  // "threaded", the library only queues it (packet__queue writes only when unthreaded); our
  // own loop (run_loop) writes the queued PUBACKs after the batch's COMMIT.
  mosquitto_threaded_set(m, true);
  mosquitto_connect_callback_set(m, on_connect);
  mosquitto_disconnect_callback_set(m, on_disconnect);
  mosquitto_message_callback_set(m, on_message);
  mosquitto_subscribe_callback_set(m, on_subscribe);
  if (!o.username.empty())
    mosquitto_username_pw_set(m, o.username.c_str(), o.password_file.empty() ? nullptr : password.c_str());
  if (url.tls) {
    const int rc = mosquitto_tls_set(m, o.ca_file.empty() ? nullptr : o.ca_file.c_str(),
                                     o.ca_file.empty() ? "/etc/ssl/certs" : nullptr,
                                     o.cert_file.empty() ? nullptr : o.cert_file.c_str(),
                                     o.key_file.empty() ? nullptr : o.key_file.c_str(), nullptr);
    if (rc != MOSQ_ERR_SUCCESS) return std::fprintf(stderr, "avc-collect: TLS set-up: %s\n", mosquitto_strerror(rc)), 2;
  }
  struct sigaction sa {};
  sa.sa_handler = on_signal;
  sigaction(SIGTERM, &sa, nullptr);
  sigaction(SIGINT, &sa, nullptr);
  std::fprintf(stderr, "avc-collect: %s as %s into %s (%lld events stored before)\n", o.url.c_str(),
               o.client_id.c_str(), o.db.c_str(), static_cast<long long>(c.store.count_events()));
  double backoff_s = 0.5;
  bool have_socket = false;
  auto last_stats = std::chrono::steady_clock::now();
  std::string last_error;
  while (!g_stop.load()) {
    int rc = have_socket ? loop_once(m, c, 100) : mosquitto_connect(m, url.host.c_str(), url.port, 30);
    if (rc == MOSQ_ERR_SUCCESS && !have_socket) have_socket = true;
    if (rc != MOSQ_ERR_SUCCESS) {
      std::string why = c.refused[0] ? c.refused : rc == MOSQ_ERR_ERRNO ? std::strerror(errno) : mosquitto_strerror(rc);
      if (why != last_error)
        std::fprintf(stderr, "avc-collect: %s:%d: %s; retrying (backoff up to 10 s)\n", url.host.c_str(), url.port,
                     why.c_str());
      last_error = why;
      if (have_socket) mosquitto_disconnect(m);
      if (c.batch > 0) commit_batch(c);  // rows read before the loss: their PUBACKs are lost, the broker resends
      have_socket = false;
      c.connected = false;
      for (double t = 0; t < backoff_s && !g_stop.load(); t += 0.05)
        std::this_thread::sleep_for(std::chrono::milliseconds(50));
      backoff_s = std::min(backoff_s * 2.0, 10.0);
      continue;
    }
    if (c.connected) {
      backoff_s = 0.5;
      last_error.clear();
    }
    const auto now = std::chrono::steady_clock::now();
    if (o.stats_s > 0 && std::chrono::duration<double>(now - last_stats).count() >= o.stats_s) {
      std::fprintf(stderr, "avc-collect: stored=%llu duplicates=%llu bad=%llu statuses=%llu commits=%llu broker=%s\n",
                   static_cast<unsigned long long>(c.stored), static_cast<unsigned long long>(c.duplicates),
                   static_cast<unsigned long long>(c.bad), static_cast<unsigned long long>(c.statuses),
                   static_cast<unsigned long long>(c.commits), c.connected ? "up" : "down");
      last_stats = now;
    }
  }
  if (c.batch > 0) commit_batch(c);
  if (have_socket) {
    (void)mosquitto_loop_write(m, 1);  // the committed batch's PUBACKs
    mosquitto_disconnect(m);
    (void)mosquitto_loop_write(m, 1);
  }
  mosquitto_destroy(m);
  mosquitto_lib_cleanup();
  std::fprintf(stderr,
               "avc-collect: stopped: stored=%llu duplicates=%llu bad=%llu commits=%llu (%.1f messages per commit)\n",
               static_cast<unsigned long long>(c.stored), static_cast<unsigned long long>(c.duplicates),
               static_cast<unsigned long long>(c.bad), static_cast<unsigned long long>(c.commits),
               c.commits ? static_cast<double>(c.committed_messages) / static_cast<double>(c.commits) : 0.0);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2 || std::strcmp(argv[1], "--help") == 0 || std::strcmp(argv[1], "-h") == 0) {
    usage(argc < 2 ? stderr : stdout);
    return argc < 2 ? 2 : 0;
  }
  const std::string cmd = argv[1];
  RunOptions o;
  bool csv = false;
  std::string out_path;
  for (int i = 2; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&](std::string* v) {
      if (i + 1 >= argc) return std::fprintf(stderr, "avc-collect: %s needs a value\n", a.c_str()), false;
      *v = argv[++i];
      return true;
    };
    std::string tmp;
    bool ok = true;
    if (a == "--url")
      ok = value(&o.url);
    else if (a == "--db")
      ok = value(&o.db);
    else if (a == "--client-id")
      ok = value(&o.client_id);
    else if (a == "--username")
      ok = value(&o.username);
    else if (a == "--password-file")
      ok = value(&o.password_file);
    else if (a == "--ca-file")
      ok = value(&o.ca_file);
    else if (a == "--cert-file")
      ok = value(&o.cert_file);
    else if (a == "--key-file")
      ok = value(&o.key_file);
    else if (a == "--out")
      ok = value(&out_path);
    else if (a == "--csv")
      csv = true;
    else if (a == "--sync") {
      ok = value(&tmp);
      if (ok && tmp != "full" && tmp != "normal")
        ok = (std::fprintf(stderr, "avc-collect: --sync %s: not full nor normal\n", tmp.c_str()), false);
      o.sync_full = tmp == "full";
    } else if (a == "--stats-interval") {
      ok = value(&tmp);
      char* end = nullptr;
      if (ok) o.stats_s = std::strtod(tmp.c_str(), &end);
      if (ok && (end == tmp.c_str() || *end != '\0' || o.stats_s < 0))
        ok = (std::fprintf(stderr, "avc-collect: --stats-interval %s: not a number >= 0\n", tmp.c_str()), false);
    } else {
      std::fprintf(stderr, "avc-collect: unknown option '%s'\n", a.c_str());
      usage(stderr);
      return 2;
    }
    if (!ok) return 2;
  }
  if (cmd == "run") return run_main(o);
  if (cmd != "query" && cmd != "export") {
    std::fprintf(stderr, "avc-collect: unknown command '%s'\n", cmd.c_str());
    usage(stderr);
    return 2;
  }
  if (o.db.empty()) return std::fprintf(stderr, "avc-collect: %s needs --db FILE\n", cmd.c_str()), 2;
  if (cmd == "export" && !csv) return std::fprintf(stderr, "avc-collect: export needs --csv (the one format)\n"), 2;
  avc_collect::Store store;
  if (std::ifstream probe(o.db); !probe)
    return std::fprintf(stderr, "avc-collect: --db %s: no such database\n", o.db.c_str()), 2;
  if (std::string err = store.open(o.db); !err.empty())
    return std::fprintf(stderr, "avc-collect: %s\n", err.c_str()), 1;
  std::FILE* out = stdout;
  if (!out_path.empty() && !(out = std::fopen(out_path.c_str(), "w")))
    return std::fprintf(stderr, "avc-collect: --out %s: %s\n", out_path.c_str(), std::strerror(errno)), 1;
  const std::string err = cmd == "query" ? store.print_counts(out) : store.export_csv(out);
  if (out != stdout) std::fclose(out);
  if (!err.empty()) return std::fprintf(stderr, "avc-collect: %s\n", err.c_str()), 1;
  return 0;
}
