// The fleet path with real parts (docs/fleet.md, "Tests"): a real mosquitto broker started on
// 127.0.0.1 at a free port with its own config in a temporary folder, avc-collect storing into
// SQLite, and the uplink driven by uplink_feeder (synthetic events through the real event log
// and uplink) or by `avcd replay` on a simulated session. Each scenario ends with every logged
// event exactly once in SQLite: the set of seqs in the event log (all its rotated files) equals
// the set of rows of the lane, and (site, lane, seq) is unique in the database.
#include <gtest/gtest.h>

#include "fleet_support.hpp"

using namespace fleet_test;

namespace {

struct Dir {
  explicit Dir(const std::string& name) {
    path = fs::temp_directory_path() / ("fleet_" + name + "_" + std::to_string(::getpid()));
    fs::remove_all(path);
    fs::create_directories(path);
  }
  ~Dir() {
    if (!::testing::Test::HasFailure())
      fs::remove_all(path);
    else
      std::fprintf(stderr, "kept %s for inspection\n", path.c_str());
  }
  fs::path path;
};

/// A broker and a collector on it, both started (the usual set-up of a scenario).
struct Fleet {
  explicit Fleet(const Dir& d, Broker::Options o = {})
      : broker(d.path / "broker", std::move(o)), col(broker.url(), d.path / "fleet.db", d.path / "collect.err") {
    started = broker.start() && col.start();
  }
  Broker broker;
  Collector col;
  bool started = false;
};

std::vector<std::string> feeder_argv(const fs::path& conf, int count, double rate, double drain_s = 30) {
  return {kBin + "/uplink_feeder", "--config", conf.string(),          "--count", std::to_string(count), "--rate",
          std::to_string(rate),    "--drain",  std::to_string(drain_s)};
}

/// Runs the feeder to its end. @return its exit code.
int run_feeder(const fs::path& conf, int count, double rate, const fs::path& err, double drain_s = 30) {
  return avcd_test::run(feeder_argv(conf, count, rate, drain_s), err);
}

/// Waits until the lane's rows are the log's seqs, then checks exactly once.
/// (60 s: under a loaded machine the collector's fsync per row is the slow part.)
void expect_exactly_once(const fs::path& dir, const fs::path& db, const std::string& lane, int keep,
                         double timeout_s = 60) {
  const auto logged = log_seqs(dir / "events.jsonl", keep);
  ASSERT_FALSE(logged.empty());
  auto sorted = logged;
  std::sort(sorted.begin(), sorted.end());
  EXPECT_TRUE(std::adjacent_find(sorted.begin(), sorted.end()) == sorted.end()) << "a seq was logged twice";
  EXPECT_EQ(sorted, logged) << "the log's seqs are in order";
  std::vector<std::uint64_t> rows;
  wait_until([&] { return (rows = db_seqs(db, "plaza1", lane)).size() >= sorted.size(); }, timeout_s, 200);
  EXPECT_EQ(rows.size(), sorted.size()) << "rows in SQLite vs events in the log";
  EXPECT_EQ(rows, sorted);
}

std::string feeder_summary(const fs::path& err) {
  for (const auto& l : avcd_test::lines_of(read_file(err)))
    if (l.find("feeder: done:") != std::string::npos) return l;
  return "";
}

std::uint64_t summary_field(const std::string& summary, const std::string& key) {
  const auto at = summary.find(" " + key + "=");
  return at == std::string::npos ? 0 : std::stoull(summary.substr(at + key.size() + 2));
}

/// A misconfigured uplink (`bad_uplink`): 20 events at 10/s, then the error on stderr, at least
/// two attempts, nothing acknowledged, every event in the local log. Then the corrected uplink
/// (`good_uplink`) with a collector (`collector_args`): the whole backlog arrives exactly once.
void refused_then_delivered(const Dir& d, const std::string& url, const std::string& lane,
                            const std::string& bad_uplink, const std::string& expected_error,
                            const std::string& good_uplink, const std::vector<std::string>& collector_args) {
  write_file(d.path / "bad.conf", fleet_config(d.path, url, lane, bad_uplink));
  ASSERT_EQ(run_feeder(d.path / "bad.conf", 20, 10, d.path / "bad.err", 2), 0);
  const std::string err = read_file(d.path / "bad.err");
  EXPECT_NE(err.find(expected_error), std::string::npos) << err;
  EXPECT_GE(summary_field(feeder_summary(d.path / "bad.err"), "attempts"), 2u) << "retried";
  EXPECT_EQ(summary_field(feeder_summary(d.path / "bad.err"), "acked"), 0u);
  EXPECT_EQ(log_seqs(d.path / "events.jsonl", 5).size(), 20u) << "still logged locally";
  Collector col(url, d.path / "fleet.db", d.path / "collect.err");
  ASSERT_TRUE(col.start(collector_args));
  write_file(d.path / "good.conf", fleet_config(d.path, url, lane, good_uplink));
  ASSERT_EQ(run_feeder(d.path / "good.conf", 10, 0, d.path / "good.err"), 0);
  expect_exactly_once(d.path, d.path / "fleet.db", lane, 5);
}

}  // namespace

// Steady stream, with the log rotating every ~90 events: everything arrives once, the
// collector keeps the lane's retained status (offline after the clean stop).
TEST(FleetStream, SteadyStreamArrivesExactlyOnce) {
  Dir d("steady");
  Fleet f(d);
  ASSERT_TRUE(f.started) << read_file(d.path / "broker/mosquitto.log");
  Broker& broker = f.broker;
  Collector& col = f.col;
  write_file(d.path / "avcd.conf", fleet_config(d.path, broker.url(), "1", "", "rotate_bytes = 64K\nkeep = 100\n"));
  ASSERT_EQ(run_feeder(d.path / "avcd.conf", 1500, 500, d.path / "feeder.err"), 0) << read_file(d.path / "feeder.err");
  const std::string sum = feeder_summary(d.path / "feeder.err");
  EXPECT_EQ(summary_field(sum, "acked"), 1500u) << sum;
  EXPECT_TRUE(fs::exists(d.path / "events.jsonl.10")) << "the stream crossed rotations";
  expect_exactly_once(d.path, d.path / "fleet.db", "1", 100);
  std::uint64_t off = 0;
  EXPECT_EQ(avcd::uplink::read_offset((d.path / "uplink.offset").string(), &off), "");
  EXPECT_EQ(off, 1500u) << "the offset file holds the last acknowledged seq";
  col.stop();
  std::string out;
  ASSERT_EQ(
      avcd_test::run({kBin + "/avc-collect", "query", "--db", (d.path / "fleet.db").string()}, d.path / "q.err", &out),
      0);
  EXPECT_NE(out.find("plaza1       1            1500          1       1500        0"), std::string::npos) << out;
  ASSERT_EQ(avcd_test::run({kBin + "/avc-collect", "export", "--db", (d.path / "fleet.db").string(), "--csv"},
                           d.path / "e.err", &out),
            0);
  EXPECT_EQ(avcd_test::lines_of(out).size(), 1501u) << "a header and one line per event";
  EXPECT_EQ(avcd_test::lines_of(out)[0].rfind("site,lane,seq,", 0), 0u);
}

// The broker stopped for 20 s in the middle of a stream, then started again: the uplink
// reconnects with its backoff and catches up from the log, in order.
TEST(FleetOutage, BrokerDownTwentySecondsMidStream) {
  Dir d("outage");
  Fleet f(d);
  ASSERT_TRUE(f.started);
  Broker& broker = f.broker;
  write_file(d.path / "avcd.conf", fleet_config(d.path, broker.url(), "2"));
  Child feeder(feeder_argv(d.path / "avcd.conf", 2500, 100), d.path / "feeder.err");
  ASSERT_TRUE(feeder.started());
  ASSERT_TRUE(wait_until([&] { return db_seqs(d.path / "fleet.db", "plaza1", "2").size() >= 100; }, 15));
  broker.stop();
  const auto during = log_seqs(d.path / "events.jsonl", 5).size();
  std::this_thread::sleep_for(std::chrono::seconds(20));
  EXPECT_GT(log_seqs(d.path / "events.jsonl", 5).size(), during + 1500)
      << "events kept being logged while the broker was down";
  ASSERT_TRUE(broker.start());
  EXPECT_EQ(WEXITSTATUS(feeder.finish(120000)), 0);
  const std::string sum = feeder_summary(d.path / "feeder.err");
  EXPECT_EQ(summary_field(sum, "acked"), 2500u) << sum;
  EXPECT_GE(summary_field(sum, "connects"), 2u) << sum;
  EXPECT_NE(read_file(d.path / "feeder.err").find("retrying in"), std::string::npos);
  expect_exactly_once(d.path, d.path / "fleet.db", "2", 5);
}

// The uplink's process killed with SIGKILL mid-stream (the log may have a torn line, the
// offset is behind), then restarted: seq continues, nothing is lost; the collector killed with
// SIGKILL and restarted: its persistent session gets the rest, duplicates are dropped.
TEST(FleetRestart, FeederKilledAndRestarted) {
  Dir d("kill");
  Fleet f(d);
  ASSERT_TRUE(f.started);
  Broker& broker = f.broker;
  write_file(d.path / "avcd.conf", fleet_config(d.path, broker.url(), "3", "", "rotate_bytes = 32K\nkeep = 100\n"));
  {
    Child feeder(feeder_argv(d.path / "avcd.conf", 100000, 400), d.path / "feeder1.err");
    ASSERT_TRUE(wait_until([&] { return db_seqs(d.path / "fleet.db", "plaza1", "3").size() >= 600; }, 20));
    feeder.signal(SIGKILL);
    feeder.finish();
  }
  const auto before = log_seqs(d.path / "events.jsonl", 100);
  ASSERT_FALSE(before.empty());
  ASSERT_EQ(run_feeder(d.path / "avcd.conf", 500, 0, d.path / "feeder2.err"), 0) << read_file(d.path / "feeder2.err");
  EXPECT_NE(read_file(d.path / "feeder2.err").find("first seq " + std::to_string(before.back() + 1)), std::string::npos)
      << "seq continues after the last logged one";
  expect_exactly_once(d.path, d.path / "fleet.db", "3", 100);
}

TEST(FleetRestart, CollectorKilledAndRestarted) {
  Dir d("collector");
  Fleet f(d);
  ASSERT_TRUE(f.started);
  write_file(d.path / "avcd.conf", fleet_config(d.path, f.broker.url(), "4"));
  Child feeder(feeder_argv(d.path / "avcd.conf", 2500, 250), d.path / "feeder.err");
  // Killed twice mid-stream, most likely inside a commit (its fsync is the collector's slow
  // part): an event acknowledged before its row was committed would be missing.
  ASSERT_TRUE(wait_until([&] { return db_seqs(d.path / "fleet.db", "plaza1", "4").size() >= 300; }, 15));
  f.col.stop(SIGKILL);
  std::this_thread::sleep_for(std::chrono::seconds(2));
  Collector col2(f.broker.url(), d.path / "fleet.db", d.path / "collect2.err");
  ASSERT_TRUE(col2.start());
  ASSERT_TRUE(wait_until([&] { return db_seqs(d.path / "fleet.db", "plaza1", "4").size() >= 900; }, 30));
  col2.stop(SIGKILL);
  std::this_thread::sleep_for(std::chrono::seconds(1));
  Collector col3(f.broker.url(), d.path / "fleet.db", d.path / "collect3.err");
  ASSERT_TRUE(col3.start());
  EXPECT_EQ(WEXITSTATUS(feeder.finish(60000)), 0);
  expect_exactly_once(d.path, d.path / "fleet.db", "4", 5);
  col3.stop();
  EXPECT_NE(read_file(d.path / "collect3.err").find("stopped: stored="), std::string::npos);
}

// Bad input: each gives a clear error on stderr, the events stay in the local log, and the
// uplink keeps retrying; with the input corrected the backlog goes up.
TEST(FleetBadInput, CredentialsRefusedThenAccepted) {
  Dir d("creds");
  fs::create_directories(d.path / "broker");
  ASSERT_EQ(
      avcd_test::run({"/usr/bin/mosquitto_passwd", "-b", "-c", (d.path / "broker/passwd").string(), "lane5", "right"},
                     d.path / "passwd.err"),
      0);
  Broker::Options bo;
  bo.anonymous = false;
  bo.extra = "password_file " + (d.path / "broker/passwd").string() + "\n";
  Broker broker(d.path / "broker", bo);
  ASSERT_TRUE(broker.start());
  write_file(d.path / "wrong.pw", "wrong\n");
  write_file(d.path / "right.pw", "right\n");
  refused_then_delivered(d, broker.url(), "5",
                         "username = lane5\npassword_file = " + (d.path / "wrong.pw").string() + "\n",
                         "broker refused the connection: Connection Refused: not authorised",
                         "username = lane5\npassword_file = " + (d.path / "right.pw").string() + "\n",
                         {"--username", "lane5", "--password-file", (d.path / "right.pw").string()});
}

TEST(FleetBadInput, WrongCaThenRightCa) {
  Dir d("tls");
  const fs::path t = d.path / "tls";
  fs::create_directories(t);
  auto ssl = [&](std::vector<std::string> args) {
    args.insert(args.begin(), "/usr/bin/openssl");
    return avcd_test::run(args, t / "openssl.err");
  };
  const std::string ec = "ec", curve = "ec_paramgen_curve:prime256v1";
  for (const std::string ca : {"ca1", "ca2"})
    ASSERT_EQ(ssl({"req", "-x509", "-newkey", ec, "-pkeyopt", curve, "-nodes", "-keyout", (t / (ca + ".key")).string(),
                   "-out", (t / (ca + ".pem")).string(), "-days", "2", "-subj", "/CN=avc test " + ca}),
              0)
        << read_file(t / "openssl.err");
  ASSERT_EQ(ssl({"req", "-newkey", ec, "-pkeyopt", curve, "-nodes", "-keyout", (t / "server.key").string(), "-out",
                 (t / "server.csr").string(), "-subj", "/CN=127.0.0.1"}),
            0);
  write_file(t / "ext.cnf", "subjectAltName=IP:127.0.0.1\n");
  ASSERT_EQ(ssl({"x509", "-req", "-in", (t / "server.csr").string(), "-CA", (t / "ca1.pem").string(), "-CAkey",
                 (t / "ca1.key").string(), "-CAcreateserial", "-out", (t / "server.pem").string(), "-days", "2",
                 "-extfile", (t / "ext.cnf").string()}),
            0)
      << read_file(t / "openssl.err");
  Broker::Options bo;
  bo.listener_extra = "cafile " + (t / "ca1.pem").string() + "\ncertfile " + (t / "server.pem").string() +
                      "\nkeyfile " + (t / "server.key").string() + "\n";
  Broker broker(d.path / "broker", bo);
  ASSERT_TRUE(broker.start()) << read_file(d.path / "broker/mosquitto.log");
  const std::string url = "mqtts://127.0.0.1:" + std::to_string(broker.port());
  refused_then_delivered(d, url, "6", "ca_file = " + (t / "ca2.pem").string() + "\n", "certificate verify failed",
                         "ca_file = " + (t / "ca1.pem").string() + "\n", {"--ca-file", (t / "ca1.pem").string()});
}

TEST(FleetBadInput, UnreachableBroker) {
  Dir d("unreachable");
  const int closed = free_port();  // nothing listens there
  write_file(d.path / "refused.conf", fleet_config(d.path, "mqtt://127.0.0.1:" + std::to_string(closed), "7"));
  ASSERT_EQ(run_feeder(d.path / "refused.conf", 20, 10, d.path / "refused.err", 2), 0);
  std::string err = read_file(d.path / "refused.err");
  EXPECT_NE(err.find("connecting to 127.0.0.1:" + std::to_string(closed) + " failed: Connection refused"),
            std::string::npos)
      << err;
  EXPECT_GE(summary_field(feeder_summary(d.path / "refused.err"), "attempts"), 2u);
  write_file(d.path / "dns.conf", fleet_config(d.path, "mqtt://no-such-host.invalid:1883", "7"));
  ASSERT_EQ(run_feeder(d.path / "dns.conf", 10, 10, d.path / "dns.err", 1), 0);
  err = read_file(d.path / "dns.err");
  EXPECT_NE(err.find("connecting to no-such-host.invalid:1883"), std::string::npos) << err;
  EXPECT_EQ(log_seqs(d.path / "events.jsonl", 5).size(), 30u) << "still logged locally";
  // A refused config: exit 2 with file, line, key and reason.
  write_file(d.path / "badurl.conf", "[uplink]\nenabled = true\nurl = tcp://x\nsite = a\nlane = b\n");
  EXPECT_EQ(run_feeder(d.path / "badurl.conf", 1, 0, d.path / "badurl.err"), 2);
  EXPECT_NE(read_file(d.path / "badurl.err").find("badurl.conf:3: uplink.url = 'tcp://x': not mqtt://"),
            std::string::npos)
      << read_file(d.path / "badurl.err");
}

// End to end through the real program: avcd replay on a simulated session with [uplink], twice
// (seq continues across runs), into the collector.
TEST(FleetReplay, AvcdReplayEventsReachTheCollector) {
  Dir d("replay");
  const std::string why = avcd_test::make_six_vehicle_session(kBin, d.path / "session", d.path / "sim.err");
  ASSERT_EQ(why, "");
  avcd_test::write_bytes(d.path / "model.avcm", avcd_test::synthetic_model_blob(7, [](avc::model::ModelData&) {}));
  Fleet f(d);
  ASSERT_TRUE(f.started);
  Broker& broker = f.broker;
  write_file(d.path / "avcd.conf", fleet_config(d.path, broker.url(), "8") + "\n[gpio]\nbackend = none\n");
  for (int run = 0; run < 2; ++run) {
    const fs::path err = d.path / ("replay" + std::to_string(run) + ".err");
    ASSERT_EQ(avcd_test::run({kBin + "/avcd", "replay", (d.path / "session").string(), "--model",
                              (d.path / "model.avcm").string(), "--config", (d.path / "avcd.conf").string(), "--events",
                              (d.path / "events.jsonl").string(), "--quiet"},
                             err),
              0)
        << read_file(err);
    EXPECT_NE(read_file(err).find("uplink=up uplink_lag=0 (final)"), std::string::npos) << read_file(err);
  }
  const auto logged = log_seqs(d.path / "events.jsonl", 5);
  ASSERT_GE(logged.size(), 8u) << "two runs of the six-vehicle session";
  EXPECT_EQ(logged.front(), 1u);
  EXPECT_EQ(logged.back(), logged.size()) << "seq continues from the log: 1..N without gaps";
  expect_exactly_once(d.path, d.path / "fleet.db", "8", 5);
  // Without an event log the uplink has no buffer: refused at start (exit 2).
  const fs::path err = d.path / "nolog.err";
  EXPECT_EQ(avcd_test::run({kBin + "/avcd", "replay", (d.path / "session").string(), "--model",
                            (d.path / "model.avcm").string(), "--config", (d.path / "avcd.conf").string(), "--quiet"},
                           err),
            2);
  EXPECT_NE(read_file(err).find("uplink.enabled needs the event log"), std::string::npos) << read_file(err);
}

// The whole avcd killed mid-stream (issue 13): `avcd replay --realtime` of a simulated session
// (eight cars at their recorded pace) with [uplink], SIGKILLed the moment its second event is
// reported (synced and printed: the uplink has most likely not had its PUBACK yet, and the
// offset file, written at most every 0.1 s, is behind), then restarted on the same session as
// fast as possible to its end. Every logged event of both runs is exactly once in SQLite, and
// the restart's seqs continue after the killed run's (1..N without gaps or repeats).
TEST(FleetAvcdKill, AvcdKilledMidStreamAndRestarted) {
  Dir d("avcd_kill");
  const fs::path session = d.path / "session";
  ASSERT_EQ(avcd_test::run({kBin + "/avc-sim", "session",
                            "--vehicles",      "8",
                            "--out",           session.string(),
                            "--no-frames",     "--no-pedestrians",
                            "--seed",          "13",
                            "--lead-in-s",     "1",
                            "--motion",        "constant",
                            "--min-speed-kmh", "40",
                            "--max-speed-kmh", "60",
                            "--classes",       "sedan,hatchback,van,suv",
                            "--quiet"},
                           d.path / "sim.err"),
            0)
      << read_file(d.path / "sim.err");
  avcd_test::write_bytes(d.path / "model.avcm", avcd_test::synthetic_model_blob(7, [](avc::model::ModelData&) {}));
  Fleet f(d);
  ASSERT_TRUE(f.started);
  std::string conf = fleet_config(d.path, f.broker.url(), "9") + "\n[gpio]\nbackend = none\n";
  conf.replace(conf.find("echo_stdout = false"), 19, "echo_stdout = true");
  write_file(d.path / "avcd.conf", conf);
  auto avcd_argv = [&](bool realtime) {
    std::vector<std::string> a = {kBin + "/avcd",
                                  "replay",
                                  session.string(),
                                  "--model",
                                  (d.path / "model.avcm").string(),
                                  "--speed",
                                  "truth",
                                  "--config",
                                  (d.path / "avcd.conf").string(),
                                  "--events",
                                  (d.path / "events.jsonl").string()};
    if (realtime) a.push_back("--realtime");
    return a;
  };
  std::size_t reported = 0;
  {
    Child avcd(avcd_argv(true), d.path / "avcd1.err");
    ASSERT_TRUE(avcd.started());
    ASSERT_TRUE(avcd.wait_lines(2, 60000)) << read_file(d.path / "avcd1.err");
    avcd.signal(SIGKILL);
    const int st = avcd.finish(10000);
    ASSERT_TRUE(WIFSIGNALED(st) && WTERMSIG(st) == SIGKILL) << "avcd ended by itself: the kill was not mid-stream";
    reported = avcd_test::lines_of(avcd.out()).size();
  }
  const auto before = log_seqs(d.path / "events.jsonl", 5);
  ASSERT_GE(before.size(), reported) << "an event avcd reported is not in its log";
  std::printf("avcd killed: %zu events reported, %zu logged (last seq %llu), offset file '%s'\n", reported,
              before.size(), static_cast<unsigned long long>(before.back()),
              read_file(d.path / "uplink.offset").c_str());
  const fs::path err2 = d.path / "avcd2.err";
  std::string out2;
  ASSERT_EQ(avcd_test::run(avcd_argv(false), err2, &out2), 0) << read_file(err2);
  EXPECT_NE(read_file(err2).find("uplink=up uplink_lag=0 (final)"), std::string::npos) << read_file(err2);
  const auto logged = log_seqs(d.path / "events.jsonl", 5);
  ASSERT_GT(logged.size(), before.size() + 1) << "the restarted avcd logged the session's events";
  EXPECT_EQ(logged.front(), 1u);
  EXPECT_EQ(logged.back(), logged.size()) << "seq continues after the killed run's last logged one: 1..N";
  expect_exactly_once(d.path, d.path / "fleet.db", "9", 5);
}
