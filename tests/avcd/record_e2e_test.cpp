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

#include <nlohmann/json.hpp>

#include "config.hpp"
#include "hal/camera.hpp"
#include "runtime.hpp"
#include "session_recorder.hpp"
#include "support/alloc_counter.hpp"
#include "test_support.hpp"

namespace {

using namespace avcd_test;
using nlohmann::json;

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

std::string live_config(const fs::path& link, const fs::path& model, const fs::path& events, const std::string& record,
                        const std::string& camera = "enabled = false\n") {
  return "[serial]\nport = termios:" + link.string() + "\nbaud = 500000\n[camera]\n" + camera +
         "[gpio]\nbackend = none\n[model]\npath = " + model.string() + "\n[events]\npath = " + events.string() +
         "\necho_stdout = false\n[status]\ninterval_s = 0\n[record]\n" + record;
}

/// A fresh DIR (under the test temp dir) with sim/, a simulated session of `vehicles` without
/// frames or pedestrians (seed 23), and model.avcm, a synthetic model. @return "" or why not.
std::string laser_only_lane(const fs::path& dir, const char* vehicles) {
  fs::remove_all(dir);
  fs::create_directories(dir);
  if (run({kBin + "/avc-sim", "session", "--vehicles", vehicles, "--out", (dir / "sim").string(), "--no-frames",
           "--no-pedestrians", "--seed", "23", "--quiet"},
          dir / "sim.err") != 0)
    return "avc-sim session: " + read_file(dir / "sim.err");
  write_bytes(dir / "model.avcm", synthetic_model_blob(7, [](avc::model::ModelData&) {}));
  return "";
}

TEST(AvcdRecord, LiveSessionReplaysToTheSameScansAndEvents) {
  const fs::path dir = fs::path(::testing::TempDir()) / ("avcd_record_" + std::to_string(::getpid()));
  const fs::path sim = dir / "sim", link = dir / "lms", model = dir / "model.avcm", rec = dir / "rec";
  ASSERT_EQ(laser_only_lane(dir, "4"), "");
  Child emu({kBin + "/avc-sim", "emulate", "--link", link.string(), "--source", sim.string(), "--seconds", "120"},
            dir / "emu.err");
  ASSERT_TRUE(emu.started());
  for (int i = 0; i < 100 && !fs::exists(link); ++i) ::usleep(50000);
  ASSERT_TRUE(fs::exists(link)) << read_file(dir / "emu.err");

  write_file(dir / "live.conf",
             live_config(link, model, dir / "live.jsonl", "dir = " + rec.string() + "\nsegment_s = 4\n"));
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
    const fs::path ev = dir / ("replay" + std::to_string(i) + ".jsonl"),
                   er = dir / ("replay" + std::to_string(i) + ".err");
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
  std::printf("live: %" PRIu64 " scans, %" PRIu64 " events, %" PRIu64
              " bytes recorded in %zu sessions; replay: %lld "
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

// ---- record.frames with the hardware-in-the-loop file camera --------------------------------

/// run_pipeline leaves SIGTERM blocked in this thread, and children inherit that.
void unblock_stop_signals() {
  sigset_t s;
  sigemptyset(&s);
  sigaddset(&s, SIGTERM);
  sigaddset(&s, SIGINT);
  pthread_sigmask(SIG_UNBLOCK, &s, nullptr);
}

std::vector<json> parse_events(const std::string& text) {
  std::vector<json> out;
  for (const auto& l : lines_of(text)) out.push_back(json::parse(l));
  return out;
}

struct HilRun {
  int rc = -1;
  avcd::RunResult res;
  std::vector<json> events;
  fs::path conf;
};

/// `avcd run` live (in process) on a fresh emulator streaming `sim`'s scans, with the camera
/// from sim/frames.avcf through the file camera (camera.device = replay:FILE) and `record` as
/// its [record] section; SIGTERM `tail_s` after the `n_events`-th event.
HilRun run_hil(const fs::path& dir, const std::string& tag, const fs::path& sim, const fs::path& model,
               const std::string& record, std::size_t n_events, double tail_s) {
  HilRun out;
  unblock_stop_signals();
  const fs::path link = dir / ("lms_" + tag), events = dir / (tag + ".jsonl");
  // --once: the session's scans once, no loop, so a run that lags on a loaded machine (its stop
  // comes tail_s after the n-th event) cannot log the same vehicles a second time.
  Child emu(
      {kBin + "/avc-sim", "emulate", "--link", link.string(), "--source", sim.string(), "--once", "--seconds", "60"},
      dir / (tag + "_emu.err"));
  EXPECT_TRUE(emu.started());
  for (int i = 0; i < 100 && !fs::exists(link); ++i) ::usleep(50000);
  EXPECT_TRUE(fs::exists(link)) << read_file(dir / (tag + "_emu.err"));
  out.conf = dir / (tag + ".conf");
  write_file(out.conf,
             live_config(link, model, events, record, "device = replay:" + (sim / "frames.avcf").string() + "\n"));
  avcd::AvcdConfig cfg;
  std::vector<avcd::ConfigError> errors;
  EXPECT_TRUE(avcd::load_config_file(out.conf.string(), &cfg, &errors))
      << (errors.empty() ? "" : errors[0].to_string());
  // The session's camera calibration and scanner mount, as a bench config would carry them.
  EXPECT_EQ(avcd::apply_scene_json((sim / "scene.json").string(), &cfg), "");
  std::atomic<bool> done{false};
  std::optional<std::chrono::steady_clock::time_point> seen;  // when the n-th event was logged
  std::thread stopper = sigterm_when(
      [&] {
        if (!seen && lines_of(read_file(events)).size() >= n_events) seen = std::chrono::steady_clock::now();
        return seen && std::chrono::steady_clock::now() - *seen > std::chrono::duration<double>(tail_s);
      },
      50, &done);
  avcd::RunMode mode;  // live
  mode.print_summary = false;
  avcd::AllocHooks hooks{&hook_begin, &hook_count};
  out.rc = avcd::run_pipeline(cfg, mode, &hooks, &out.res);
  done.store(true);
  stopper.join();
  emu.signal(SIGTERM);
  (void)emu.finish(10000);
  out.events = parse_events(read_file(events));
  return out;
}

/// Every frame time (ns) of a .avcf file, read by the replay camera as avcd replay reads it.
std::vector<std::int64_t> frame_times(const fs::path& avcf) {
  std::vector<std::int64_t> t;
  auto cam = avc::hal::make_replay_camera(avcf.c_str(), {false, nullptr, -1});
  EXPECT_EQ(cam->configure(0, 0, avc::hal::PixelFormat::Gray8), avc::Status::Ok) << cam->last_error();
  avc::hal::FrameBuffer fb;
  if (fb.allocate(cam->width(), cam->height()) != avc::Status::Ok || cam->start() != avc::Status::Ok) return t;
  avc::Status s;
  while ((s = cam->grab_into(fb, -1)) == avc::Status::Ok) t.push_back(static_cast<std::int64_t>(fb.t_ns));
  EXPECT_EQ(s, avc::Status::Closed) << cam->last_error();
  return t;
}

TEST(AvcdRecord, LiveWaitsForAScannerAbsentAtStartWithTheDriversBackoff) {
  // `avcd run` with no scanner yet (the emulator's pty appears 1.5 s later): avcd starts, the
  // driver retries with its own doubling backoff (one backoff, no outer retry loop), then
  // streams and classifies.
  const fs::path dir = fs::path(::testing::TempDir()) / ("avcd_absent_" + std::to_string(::getpid()));
  const fs::path sim = dir / "sim", link = dir / "lms", model = dir / "model.avcm", events = dir / "ev.jsonl";
  ASSERT_EQ(laser_only_lane(dir, "2"), "");
  write_file(dir / "c.conf", live_config(link, model, events, ""));
  avcd::AvcdConfig cfg;
  std::vector<avcd::ConfigError> errors;
  ASSERT_TRUE(avcd::load_config_file((dir / "c.conf").string(), &cfg, &errors)) << errors[0].to_string();
  std::unique_ptr<Child> emu;
  std::thread late([&] {
    ::usleep(1500000);
    emu = std::make_unique<Child>(std::vector<std::string>{kBin + "/avc-sim", "emulate", "--link", link.string(),
                                                           "--source", sim.string(), "--seconds", "60"},
                                  dir / "emu.err");
  });
  std::atomic<bool> done{false};
  std::thread stopper = sigterm_when([&] { return lines_of(read_file(events)).size() >= 1; }, 60, &done);
  avcd::RunMode mode;  // live
  mode.print_summary = false;
  avcd::RunResult res;
  testing::internal::CaptureStderr();
  const int rc = avcd::run_pipeline(cfg, mode, nullptr, &res);
  const std::string err = testing::internal::GetCapturedStderr();
  done.store(true);
  stopper.join();
  late.join();
  ASSERT_TRUE(emu && emu->started());
  ASSERT_EQ(rc, 0) << res.error << "\n" << err;
  EXPECT_GE(res.counters.events, 1u) << err;
  EXPECT_EQ(res.counters.reconnects, 0u) << "no reconnect: the first stream";
  // The pauses while the port was missing: the driver's, doubling from backoff_initial_ms.
  std::vector<int> pauses;
  for (const auto& l : lines_of(err)) {
    const auto at = l.find("serial: backoff ");
    if (at != std::string::npos) pauses.push_back(std::stoi(l.substr(at + 16)));
  }
  ASSERT_GE(pauses.size(), 3u) << err;
  EXPECT_EQ(pauses[0], cfg.driver.backoff_initial_ms) << err;
  for (std::size_t i = 1; i < pauses.size(); ++i) EXPECT_EQ(pauses[i], 2 * pauses[i - 1]) << err;
  EXPECT_EQ(err.find("retrying"), std::string::npos) << "a second retry loop around the driver's:\n" << err;
  EXPECT_NE(err.find("streaming at 500000 Bd"), std::string::npos) << err;
  std::string seq;
  for (int p : pauses) seq += std::to_string(p) + " ";
  std::printf("scanner absent for 1.5 s at start: backoff pauses %s(ms), then streaming\n", seq.c_str());
  emu->signal(SIGTERM);
  (void)emu->finish(10000);
  unblock_stop_signals();
  fs::remove_all(dir);
}

TEST(AvcdRecord, AMissingOrCorruptCameraFileIsRefusedNamingIt) {
  // camera.device = replay:FILE that is missing or not a .avcf: avcd refuses to start (exit 2)
  // with the path in the message, before it opens the serial port.
  const fs::path dir = fs::path(::testing::TempDir()) / ("avcd_filecam_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  write_bytes(dir / "model.avcm", synthetic_model_blob(7, [](avc::model::ModelData&) {}));
  write_file(dir / "junk.avcf", "this is not a frame file, but it is long enough for a header");
  for (const fs::path& frames : {dir / "missing.avcf", dir / "junk.avcf"}) {
    avcd::AvcdConfig cfg;
    std::vector<avcd::ConfigError> errors;
    write_file(dir / "c.conf", live_config(dir / "no-port", dir / "model.avcm", dir / "ev.jsonl", "",
                                           "device = replay:" + frames.string() + "\n"));
    ASSERT_TRUE(avcd::load_config_file((dir / "c.conf").string(), &cfg, &errors)) << errors[0].to_string();
    avcd::RunMode mode;
    mode.print_summary = false;
    avcd::RunResult res;
    testing::internal::CaptureStderr();
    EXPECT_EQ(avcd::run_pipeline(cfg, mode, nullptr, &res), 2);
    (void)testing::internal::GetCapturedStderr();
    EXPECT_NE(res.error.find("camera.device: replay camera " + frames.string()), std::string::npos) << res.error;
  }
  unblock_stop_signals();
  fs::remove_all(dir);
}

TEST(AvcdRecord, FramesAroundPassesFromTheFileCameraReplayToTheLiveCameraSpeeds) {
  const fs::path dir = fs::path(::testing::TempDir()) / ("avcd_record_frames_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  const fs::path sim = dir / "sim", model = dir / "model.avcm", rec = dir / "rec";
  // Two vehicles (4.2-4.8 s and 11.4-12.7 s), 15.7 s of frames (640 x 320 GRAY8 at 25 fps).
  ASSERT_EQ(run({kBin + "/avc-sim", "session", "--vehicles", "2", "--out", sim.string(), "--no-pedestrians", "--seed",
                 "12", "--lead-in-s", "2", "--min-speed-kmh", "20", "--quiet"},
                dir / "sim.err"),
            0)
      << read_file(dir / "sim.err");
  const json truth = json::parse(read_file(sim / "truth.json"));
  write_bytes(model, synthetic_model_blob(7, [](avc::model::ModelData&) {}));
  // A 2 s pad: the camera's warm-up (25 frames) and its view of the vehicle before the laser's
  // pass fit in it (the ring, 80 frames, covers pad + 0.5 s).
  constexpr double kPadS = 2.0, kFrameS = 0.04, kTailS = 2.4;
  // Stop 2.4 s after the second event: the pass's trailing pad and the writer's 0.5 s are
  // over. The emulator plays the session once (run_hil), so a late stop sees no third pass.
  const HilRun live =
      run_hil(dir, "rec", sim, model,
              "dir = " + rec.string() + "\nframes = true\nframe_pad_s = 2\nframe_buffers = 80\n", 2, kTailS);
  ASSERT_EQ(live.rc, 0) << live.res.error;
  const auto& c = live.res.counters;
  ASSERT_EQ(live.events.size(), 2u);
  const auto& tv = truth["vehicles"];
  for (std::size_t i = 0; i < live.events.size(); ++i) {
    const auto& e = live.events[i];
    EXPECT_EQ(e["speed_source"], "camera") << e.dump();
    // Frames and scans line up (the file camera is paced from the stream's first scan): the
    // camera's speed is the truth's within the camera path's 5 % (tests/avcd/replay_test.cpp).
    const double truth_mps = tv[i]["mean_speed_mps"].get<double>();
    EXPECT_NEAR(e["speed_mps"].get<double>(), truth_mps, 0.05 * truth_mps) << e.dump();
  }
  EXPECT_GT(c.frames, 300u);
  EXPECT_GT(c.rec_frames, 0u);
  EXPECT_EQ(c.rec_frame_drops, 0u);
  EXPECT_EQ(c.rec_drops, 0u);
  EXPECT_EQ(c.rec_errors, 0u);

  // Each recorded session: its frames.avcf read by the replay camera, its events by avcd replay
  // --speed camera (its own scene.json, the live config for the rest).
  std::vector<fs::path> sessions;
  for (const auto& e : fs::directory_iterator(rec)) sessions.push_back(e.path());
  std::sort(sessions.begin(), sessions.end());
  ASSERT_FALSE(sessions.empty());
  std::vector<json> replayed;
  std::uint64_t frames_read = 0;
  for (std::size_t i = 0; i < sessions.size(); ++i) {
    const fs::path ev = dir / ("replay" + std::to_string(i) + ".jsonl"),
                   er = dir / ("replay" + std::to_string(i) + ".err");
    ASSERT_EQ(
        run({kBin + "/avcd", "replay", sessions[i].string(), "--model", model.string(), "--config", live.conf.string(),
             "--events", ev.string(), "--speed", "camera", "--status-interval", "0", "--quiet"},
            er),
        0)
        << read_file(er);
    const auto evs = parse_events(read_file(ev));
    replayed.insert(replayed.end(), evs.begin(), evs.end());
    if (evs.empty()) continue;
    ASSERT_TRUE(fs::exists(sessions[i] / "frames.avcf")) << sessions[i] << " has passes but no frames";
    const auto t = frame_times(sessions[i] / "frames.avcf");
    frames_read += t.size();
    EXPECT_TRUE(std::is_sorted(t.begin(), t.end()));
    // Only frames from pad before a pass to pad after it (the pass: the laser's vehicle
    // present, within a scan of the event's first and last scan), and all of them.
    std::vector<std::pair<double, double>> windows;
    for (const auto& e : evs) {
      const double a = e["t_start_s"].get<double>() - kPadS, b = e["t_end_s"].get<double>() + kPadS;
      if (!windows.empty() && a <= windows.back().second)
        windows.back().second = std::max(windows.back().second, b);
      else
        windows.emplace_back(a, b);
    }
    double expected = 0.0;
    for (const auto& [a, b] : windows) expected += (b - a) / kFrameS;
    std::size_t outside = 0;
    for (const std::int64_t ns : t) {
      const double s = static_cast<double>(ns) * 1e-9;
      const bool in = std::any_of(windows.begin(), windows.end(), [&](const auto& w) {
        return s >= w.first - 2 * kFrameS && s <= w.second + 2 * kFrameS;
      });
      if (!in) ++outside;
    }
    std::printf(
        "session %zu: %zu events, %zu frames in %zu pass windows (expected %.1f = (pass + 2 x %.1f s pad) x 25 fps)\n",
        i, evs.size(), t.size(), windows.size(), expected, kPadS);
    EXPECT_EQ(outside, 0u) << "frames kept outside the passes' pads";
    EXPECT_NEAR(static_cast<double>(t.size()), expected, 3.0 * static_cast<double>(windows.size()));
  }
  EXPECT_EQ(frames_read, c.rec_frames) << "every frame written can be read back";
  ASSERT_EQ(replayed.size(), live.events.size());
  for (std::size_t i = 0; i < replayed.size(); ++i) {
    const double live_mps = live.events[i]["speed_mps"].get<double>(), got = replayed[i]["speed_mps"].get<double>();
    std::printf("vehicle %zu: live %.3f m/s (%s), replay of the recording %.3f m/s (%s), truth %.3f m/s\n", i, live_mps,
                live.events[i]["speed_source"].get<std::string>().c_str(), got,
                replayed[i]["speed_source"].get<std::string>().c_str(), tv[i]["mean_speed_mps"].get<double>());
    EXPECT_EQ(replayed[i]["speed_source"], "camera");
    EXPECT_NEAR(got, live_mps, 0.03 * live_mps) << "the recorded frames give the live camera speed";
  }

  // The camera thread's allocations after warm-up with the recorder's frame hook on are what
  // they are without it (OpenCV's own per-frame allocations are in both).
  const HilRun plain = run_hil(dir, "plain", sim, model, "", 2, kTailS);
  ASSERT_EQ(plain.rc, 0) << plain.res.error;
  ASSERT_NE(live.res.allocs_camera, avcd::RunResult::kNotMeasured);
  ASSERT_NE(plain.res.allocs_camera, avcd::RunResult::kNotMeasured);
  ASSERT_GT(live.res.frames_measured, 100u);
  ASSERT_GT(plain.res.frames_measured, 100u);
  const double with_rec = static_cast<double>(live.res.allocs_camera) / static_cast<double>(live.res.frames_measured);
  const double without = static_cast<double>(plain.res.allocs_camera) / static_cast<double>(plain.res.frames_measured);
  std::printf("camera thread allocations after warm-up: %" PRIu64 " over %" PRIu64
              " frames (%.2f/frame) recording "
              "frames, %" PRIu64 " over %" PRIu64 " (%.2f/frame) without; malloc counted: %s\n",
              live.res.allocs_camera, live.res.frames_measured, with_rec, plain.res.allocs_camera,
              plain.res.frames_measured, without, avc::test::counts_malloc() ? "yes" : "operator new only");
  // Counted around the hook itself: the means above differ by OpenCV's share of frames with
  // tracks (a tracking frame's LK call allocates 12 more than a frame without features), which
  // two live runs of one session do not hit alike; the hook's own count does not depend on it.
  std::printf("inside the recorder's frame hook: %" PRIu64 " allocations\n", live.res.allocs_frame_hook);
  EXPECT_EQ(live.res.allocs_frame_hook, 0u) << "the frame hook allocates";
  EXPECT_LE(with_rec, without + 1.5) << "far more allocations per frame with the recorder on";
  if (!std::getenv("AVCD_TEST_KEEP")) fs::remove_all(dir);
}

}  // namespace
