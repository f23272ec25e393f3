// [record] end to end: `avcd run` (run_pipeline in process, live mode) against the LMS200
// emulator (`avc-sim emulate --source`, a simulated session on a pty) with recording on and
// segment_s = 4; then `avcd replay DIR/<session>` (the program) on each recorded session: together
// they give the same scans and the same events as avcd saw live (no telegram lost or doubled at
// a boundary), and the serial thread allocated nothing after its first scan with the tap on.
#include <gtest/gtest.h>
#include <pthread.h>

#include <algorithm>
#include <atomic>
#include <cinttypes>
#include <optional>
#include <regex>
#include <thread>

#include "config.hpp"
#include "runtime.hpp"
#include "session_recorder.hpp"
#include "support/alloc_counter.hpp"
#include "test_support.hpp"

namespace {

using namespace avcd_test;

const std::string kBin = AVC_BIN_DIR;

thread_local std::optional<avc::test::AllocScope> t_scope;
void hook_begin() { t_scope.emplace(); }
std::uint64_t hook_count() { return t_scope ? t_scope->count() : 0; }

/// The number after `key=` in the line of `text` that contains `marker`.
long long field(const std::string& text, const std::string& marker, const std::string& key) {
  for (const auto& l : lines_of(text)) {
    if (l.find(marker) == std::string::npos) continue;
    std::smatch m;
    if (std::regex_search(l, m, std::regex(" " + key + "=([0-9]+)"))) return std::stoll(m[1]);
  }
  return -1;
}

/// A thread that sends SIGTERM to this process (taken by run_pipeline's sigtimedwait, as from
/// systemd) once `ready()` holds or after `max_s`; it blocks the stop signals itself first.
template <class Ready>
std::thread sigterm_when(Ready ready, double max_s, const std::atomic<bool>* done) {
  return std::thread([ready, max_s, done] {
    sigset_t s;
    sigemptyset(&s);
    sigaddset(&s, SIGTERM);
    sigaddset(&s, SIGINT);
    pthread_sigmask(SIG_BLOCK, &s, nullptr);
    const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(max_s);
    while (!done->load() && std::chrono::steady_clock::now() < end && !ready()) ::usleep(20000);
    ::kill(::getpid(), SIGTERM);
  });
}

std::string live_config(const fs::path& link, const fs::path& model, const fs::path& events, const std::string& record) {
  return "[serial]\nport = termios:" + link.string() +
         "\nbaud = 500000\n[camera]\nenabled = false\n[gpio]\nbackend = none\n[model]\npath = " + model.string() +
         "\n[events]\npath = " + events.string() + "\necho_stdout = false\n[status]\ninterval_s = 0\n[record]\n" +
         record;
}

TEST(AvcdRecord, LiveSessionReplaysToTheSameScansAndEvents) {
  const fs::path dir = fs::path(::testing::TempDir()) / ("avcd_record_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  const fs::path sim = dir / "sim", link = dir / "lms", model = dir / "model.avcm", rec = dir / "rec";
  ASSERT_EQ(run({kBin + "/avc-sim", "session", "--vehicles", "4", "--out", sim.string(), "--no-frames",
                 "--no-pedestrians", "--seed", "23", "--quiet"},
                dir / "sim.err"),
            0)
      << read_file(dir / "sim.err");
  write_bytes(model, synthetic_model_blob(7, [](avc::model::ModelData&) {}));
  Child emu({kBin + "/avc-sim", "emulate", "--link", link.string(), "--source", sim.string(), "--seconds", "120"},
            dir / "emu.err");
  ASSERT_TRUE(emu.started());
  for (int i = 0; i < 100 && !fs::exists(link); ++i) ::usleep(50000);
  ASSERT_TRUE(fs::exists(link)) << read_file(dir / "emu.err");

  write_file(dir / "live.conf", live_config(link, model, dir / "live.jsonl", "dir = " + rec.string() + "\nsegment_s = 4\n"));
  avcd::AvcdConfig cfg;
  std::vector<avcd::ConfigError> errors;
  ASSERT_TRUE(avcd::load_config_file((dir / "live.conf").string(), &cfg, &errors)) << errors[0].to_string();

  // Stop (SIGTERM, as systemd does) right after the second event: the lane is clear then, so
  // live and replay agree on the vehicles (a vehicle cut by the stop is dropped live).
  std::atomic<bool> done{false};
  std::thread stopper = sigterm_when([&] { return lines_of(read_file(dir / "live.jsonl")).size() >= 2; }, 90, &done);
  avcd::RunMode mode;  // live
  mode.print_summary = false;
  avcd::AllocHooks hooks{&hook_begin, &hook_count};
  avcd::RunResult res;
  const int rc = avcd::run_pipeline(cfg, mode, &hooks, &res);
  done.store(true);
  stopper.join();
  ASSERT_EQ(rc, 0) << res.error;
  const auto& live = res.counters;
  EXPECT_EQ(lines_of(read_file(dir / "live.jsonl")).size(), live.events);
  ASSERT_GE(live.events, 2u);
  EXPECT_GE(live.rec_sessions, 2u) << "segment_s = 4 over about 12 s";
  EXPECT_EQ(live.rec_drops, 0u);
  EXPECT_EQ(live.rec_errors, 0u);
  EXPECT_GT(live.rec_bytes, live.bytes) << "every byte read, plus headers";
  // The memory rule with the recorder's tap on the serial thread.
  ASSERT_NE(res.allocs_serial, avcd::RunResult::kNotMeasured);
  EXPECT_GT(res.scans_measured, 100u);
  EXPECT_EQ(res.allocs_serial, 0u) << "over " << res.scans_measured << " scans";

  // Session directories, each replayable as it is; together they hold every scan and event.
  std::vector<fs::path> sessions;
  for (const auto& e : fs::directory_iterator(rec)) sessions.push_back(e.path());
  std::sort(sessions.begin(), sessions.end());
  ASSERT_EQ(sessions.size(), live.rec_sessions);
  long long scans = 0, events = 0;
  std::vector<std::string> replay_lines;
  for (std::size_t i = 0; i < sessions.size(); ++i) {
    const fs::path& s = sessions[i];
    EXPECT_TRUE(avcd::is_session_name(s.filename().string())) << s;
    EXPECT_TRUE(fs::exists(s / "scene.json"));
    const fs::path ev = dir / ("replay" + std::to_string(i) + ".jsonl"), er = dir / ("replay" + std::to_string(i) + ".err");
    ASSERT_EQ(run({kBin + "/avcd", "replay", s.string(), "--model", model.string(), "--config",
                   (dir / "live.conf").string(), "--events", ev.string(), "--status-interval", "0", "--quiet"},
                  er),
              0)
        << read_file(er);
    const std::string err = read_file(er);
    const long long n = field(err, "(final)", "scans"), e = field(err, "(final)", "events");
    EXPECT_GT(n, 0) << err;
    if (i > 0 && i + 1 < sessions.size()) {  // (the first has the probes, the last the stop)
      EXPECT_EQ(field(err, "(final)", "resyncs"), 0) << "cut inside a telegram: " << err;
    }
    std::printf("session %zu %s: %lld scans, %lld events\n", i, s.filename().c_str(), n, e);
    scans += n;
    events += e;
    for (const auto& l : lines_of(read_file(ev))) replay_lines.push_back(l);
  }
  std::printf("live: %" PRIu64 " scans, %" PRIu64 " events, %" PRIu64 " bytes recorded in %zu sessions; replay: %lld "
              "scans, %lld events; serial thread allocations after warm-up: %" PRIu64 " over %" PRIu64 " scans\n",
              live.scans, live.events, live.rec_bytes, sessions.size(), scans, events, res.allocs_serial,
              res.scans_measured);
  EXPECT_EQ(scans, static_cast<long long>(live.scans)) << "no scan lost or doubled at a session boundary";
  EXPECT_EQ(events, static_cast<long long>(live.events));
  const auto live_lines = lines_of(read_file(dir / "live.jsonl"));
  ASSERT_EQ(replay_lines.size(), live_lines.size());
  // The same vehicles: class and length of each event, in order (the recorded receive times
  // are the ones the live front end used, so the lengths agree to the last digit).
  for (const char* key : {"class", "length_m", "width_m", "scans", "points"}) {
    const std::regex re(std::string("\"") + key + "\": *\"?([a-z_0-9.]+)");
    for (std::size_t i = 0; i < live_lines.size(); ++i) {
      std::smatch a, b;
      ASSERT_TRUE(std::regex_search(live_lines[i], a, re)) << key << " in " << live_lines[i];
      ASSERT_TRUE(std::regex_search(replay_lines[i], b, re)) << key << " in " << replay_lines[i];
      EXPECT_EQ(a[1], b[1]) << key << " of event " << i;
    }
  }
  emu.signal(SIGTERM);
  (void)emu.finish(10000);
  if (!std::getenv("AVCD_TEST_KEEP")) fs::remove_all(dir);
}

TEST(AvcdRecord, AnUnwritableDirIsLoggedOnceAndAvcdGoesOn) {
  // record.dir under a regular file: every attempt fails (ENOTDIR); the scans keep flowing
  // through the pipeline and avcd stops cleanly.
  const fs::path dir = fs::path(::testing::TempDir()) / ("avcd_record_bad_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  // run_pipeline (the test before) left SIGTERM blocked in this thread: children inherit that.
  sigset_t stop_signals;
  sigemptyset(&stop_signals);
  sigaddset(&stop_signals, SIGTERM);
  sigaddset(&stop_signals, SIGINT);
  pthread_sigmask(SIG_UNBLOCK, &stop_signals, nullptr);
  const fs::path link = dir / "lms", model = dir / "model.avcm", blocker = dir / "file";
  write_file(blocker, "not a directory");
  write_bytes(model, synthetic_model_blob(7, [](avc::model::ModelData&) {}));
  Child emu({kBin + "/avc-sim", "emulate", "--link", link.string(), "--seconds", "60"}, dir / "emu.err");  // empty lane
  ASSERT_TRUE(emu.started());
  for (int i = 0; i < 100 && !fs::exists(link); ++i) ::usleep(50000);
  ASSERT_TRUE(fs::exists(link)) << read_file(dir / "emu.err");
  const std::string rec = (blocker / "sessions").string();
  write_file(dir / "live.conf", live_config(link, model, dir / "live.jsonl", "dir = " + rec + "\nretry_s = 0.5\n"));
  avcd::AvcdConfig cfg;
  std::vector<avcd::ConfigError> errors;
  ASSERT_TRUE(avcd::load_config_file((dir / "live.conf").string(), &cfg, &errors)) << errors[0].to_string();
  std::atomic<bool> done{false};
  std::thread stopper = sigterm_when([] { return false; }, 4.0, &done);
  avcd::RunMode mode;
  mode.print_summary = false;
  avcd::RunResult res;
  testing::internal::CaptureStderr();
  const int rc = avcd::run_pipeline(cfg, mode, nullptr, &res);
  done.store(true);
  stopper.join();
  const std::string err = testing::internal::GetCapturedStderr();
  EXPECT_EQ(rc, 0) << res.error << err;
  const auto& c = res.counters;
  EXPECT_GT(c.scans, 75u) << "the scanner streamed while recording failed:\n" << err;
  EXPECT_GE(c.scans_processed + c.scan_drops, c.scans) << "and the pipeline took every scan";
  EXPECT_EQ(c.rec_sessions, 0u);
  EXPECT_EQ(c.rec_state, 2) << "paused";
  EXPECT_GE(c.rec_errors, 3u) << "retried every 0.5 s, each failure counted";
  std::size_t logged = 0;
  for (std::size_t p = err.find("recording paused"); p != std::string::npos; p = err.find("recording paused", p + 1))
    ++logged;
  EXPECT_EQ(logged, 1u) << err;
  EXPECT_NE(err.find("avcd: record: cannot create " + rec), std::string::npos) << err;
  EXPECT_NE(err.find("(errno "), std::string::npos) << err;
  emu.signal(SIGTERM);
  (void)emu.finish(10000);
  if (!std::getenv("AVCD_TEST_KEEP")) fs::remove_all(dir);
}

}  // namespace
