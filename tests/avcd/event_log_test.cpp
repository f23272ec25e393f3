// The durable event log: append + sync, torn-tail repair, rotation, no heap per append, and
// the kill -9 invariant: a writer process is killed with SIGKILL at random moments (fixed
// seed) many times; after each kill every event it reported as written is in the log, and after
// the next open the log is valid JSON Lines again.
#include "event_log.hpp"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <random>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "avc/pipeline/event.hpp"
#include "support/alloc_counter.hpp"

#include "event_log_support.hpp"

namespace {

using namespace event_log_test;

TEST(EventLog, AppendsCompleteLinesAndReopensAppending) {
  const fs::path dir = fresh_dir("append");
  const fs::path p = dir / "events.jsonl";
  {
    EventLog log;
    ASSERT_EQ(log.open(options(p)), avc::Status::Ok) << log.last_error();
    for (std::uint64_t id = 1; id <= 3; ++id) {
      const std::string l = event_line(id);
      ASSERT_EQ(log.append(l), avc::Status::Ok) << log.last_error();
    }
    EXPECT_EQ(log.lines_written(), 3u);
    EXPECT_EQ(log.append(std::string("{\"no\":\"newline\"}")), avc::Status::InvalidArgument);
  }
  EventLog log;
  EventLog::Recovery rec;
  ASSERT_EQ(log.open(options(p), &rec), avc::Status::Ok);
  EXPECT_EQ(rec.truncated_bytes, 0u);
  ASSERT_EQ(log.append(event_line(4)), avc::Status::Ok);
  bool torn = false;
  int bad = 0;
  EXPECT_EQ(read_ids(p, &torn, &bad), (std::vector<std::uint64_t>{1, 2, 3, 4}));
  EXPECT_FALSE(torn);
  EXPECT_EQ(bad, 0);
}

TEST(EventLog, MissingDirectoryIsAClearError) {
  EventLog log;
  EXPECT_EQ(log.open(options("/nonexistent-dir-avcd/events.jsonl")), avc::Status::NotFound);
  EXPECT_NE(std::string(log.last_error()).find("/nonexistent-dir-avcd"), std::string::npos) << log.last_error();
}

struct TornCase {
  const char* name;
  std::string tail;        ///< appended after two good lines
  std::size_t keep_lines;  ///< good lines left after repair
};

TEST(EventLog, RepairsTornAndGarbageTails) {
  const std::string good = event_line(1) + event_line(2);
  const std::vector<TornCase> cases = {
      {"clean", "", 2},
      {"fragment", event_line(3).substr(0, 57), 2},
      {"fragment_of_one_byte", "{", 2},
      {"zeros_after_power_loss", std::string(300, '\0'), 2},
      {"zero_line", std::string(300, '\0') + "\n", 2},
      {"non_object_line", "garbage\n", 2},
      {"half_line_with_newline", event_line(3).substr(0, 40) + "\n", 2},
      {"garbage_then_fragment", "xx\n{\"id\":", 2},
  };
  for (const auto& c : cases) {
    const fs::path dir = fresh_dir(std::string("torn_") + c.name);
    const fs::path p = dir / "events.jsonl";
    write_file(p, good + c.tail);
    EventLog log;
    EventLog::Recovery rec;
    ASSERT_EQ(log.open(options(p), &rec), avc::Status::Ok) << c.name << ": " << log.last_error();
    EXPECT_EQ(rec.truncated_bytes, c.tail.size()) << c.name;
    EXPECT_EQ(read_file(p), good) << c.name;
    ASSERT_EQ(log.append(event_line(9)), avc::Status::Ok);
    bool torn = false;
    int bad = 0;
    EXPECT_EQ(read_ids(p, &torn, &bad), (std::vector<std::uint64_t>{1, 2, 9})) << c.name;
    EXPECT_EQ(bad, 0) << c.name;
  }
  // A file holding only a fragment becomes empty.
  const fs::path dir = fresh_dir("torn_only");
  write_file(dir / "e.jsonl", "{\"id\":1,");
  EventLog::Recovery rec;
  char err[256];
  ASSERT_EQ(EventLog::recover_file((dir / "e.jsonl").string(), &rec, err, sizeof err), avc::Status::Ok);
  EXPECT_EQ(rec.truncated_bytes, 8u);
  EXPECT_EQ(fs::file_size(dir / "e.jsonl"), 0u);
}

TEST(EventLog, RotatesBySizeAndKeepsN) {
  const fs::path dir = fresh_dir("rotate");
  const fs::path p = dir / "events.jsonl";
  const std::size_t line_bytes = event_line(100).size();
  const std::uint64_t rotate = 5 * line_bytes;  // 5 lines per file (ids 100..999 have equal length)
  EventLog log;
  ASSERT_EQ(log.open(options(p, rotate, 3)), avc::Status::Ok);
  for (std::uint64_t id = 100; id < 123; ++id)
    ASSERT_EQ(log.append(event_line(id)), avc::Status::Ok) << log.last_error();
  // 23 lines, 5 per file: current file has 3, .1 .2 .3 have 5 each, the oldest 5 are gone.
  EXPECT_EQ(log.rotations(), 4u);
  std::vector<std::uint64_t> all;
  for (const char* suffix : {".3", ".2", ".1", ""}) {
    const fs::path f = p.string() + suffix;
    ASSERT_TRUE(fs::exists(f)) << f;
    EXPECT_LE(fs::file_size(f), rotate) << f;
    bool torn = false;
    int bad = 0;
    const auto ids = read_ids(f, &torn, &bad);
    EXPECT_FALSE(torn);
    EXPECT_EQ(bad, 0);
    all.insert(all.end(), ids.begin(), ids.end());
  }
  EXPECT_FALSE(fs::exists(p.string() + ".4"));
  std::vector<std::uint64_t> want;
  for (std::uint64_t id = 105; id < 123; ++id) want.push_back(id);
  EXPECT_EQ(all, want);
}

TEST(EventLog, NoHeapAllocationPerAppendIncludingRotation) {
  const fs::path dir = fresh_dir("alloc");
  const fs::path p = dir / "events.jsonl";
  EventLog log;
  ASSERT_EQ(log.open(options(p, 4 * event_line(1000).size(), 2)), avc::Status::Ok);
  std::vector<std::string> lines;
  for (std::uint64_t id = 1000; id < 1020; ++id) lines.push_back(event_line(id));
  avc::test::AllocScope scope;
  for (const auto& l : lines) ASSERT_EQ(log.append(l), avc::Status::Ok);
  EXPECT_EQ(scope.count(), 0u);
  EXPECT_GE(log.rotations(), 4u);
}

// ---- kill -9 ---------------------------------------------------------------------------------

/// The writer process: opens the log (repairing what the previous kill left), then appends
/// events first_id, first_id + 1, ... and reports each id on `report_fd` only after append()
/// returned Ok (i.e. after write + fdatasync), exactly as avcd reports on stdout.
[[noreturn]] void writer_child(const EventLog::Options& o, std::uint64_t first_id, int report_fd) {
  EventLog log;
  if (log.open(o) != avc::Status::Ok) _exit(3);
  for (std::uint64_t id = first_id;; ++id) {
    const std::string l = event_line(id);
    if (log.append(l) != avc::Status::Ok) _exit(4);
    char msg[32];
    const int n = std::snprintf(msg, sizeof msg, "%llu\n", static_cast<unsigned long long>(id));
    if (::write(report_fd, msg, static_cast<std::size_t>(n)) != n) _exit(5);
  }
}

TEST(EventLog, KillNineAtRandomPointsLosesNothingReported) {
  const fs::path dir = fresh_dir("kill9");
  const fs::path p = dir / "events.jsonl";
  // Small files so that kills also land around rotations; keep enough to lose nothing.
  EventLog::Options o = options(p, 24 * event_line(1000000).size(), 1000);
  std::mt19937 rng(20240607u);  // fixed seed: the same kill schedule every run
  std::uniform_int_distribution<int> delay_us(0, 4000);
  std::uniform_int_distribution<int> min_reports(0, 6);
  std::set<std::uint64_t> reported;
  int torn_seen = 0;
  int unreported_in_file = 0;
  const int kIterations = 60;
  for (int it = 0; it < kIterations; ++it) {
    // Half of the runs write each line in two halves with a pause between, so that a kill lands
    // inside a line often (a real torn write) and the repair path is exercised.
    o.test_split_pause_us = (it % 2 == 1) ? 400 : 0;
    const std::uint64_t first_id = 1000000ull * static_cast<std::uint64_t>(it + 1);
    // The kill point: after a random number of reported events, plus a random delay.
    const int want_reports = min_reports(rng);
    const int wait_us = delay_us(rng);
    int status = 0;
    const std::set<std::uint64_t> this_run =
        kill_writer([&](int fd) { writer_child(o, first_id, fd); }, want_reports, wait_us, &status);
    ASSERT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL)
        << "writer exited by itself (status " << status << ") at iteration " << it;

    // Invariant right after the kill, before any repair: every reported id is in the files, and
    // every complete line is valid JSON (only the very last line of the newest file may be torn).
    std::set<std::uint64_t> in_files;
    int bad = 0;
    for (const auto& entry : fs::directory_iterator(dir)) {
      bool torn = false;
      const auto ids = read_ids(entry.path(), &torn, &bad);
      in_files.insert(ids.begin(), ids.end());
      if (torn) {
        EXPECT_EQ(entry.path(), p) << "only the live file can have a torn tail";
        ++torn_seen;
      }
    }
    EXPECT_EQ(bad, 0) << "a complete line is not JSON after kill " << it;
    for (std::uint64_t id : this_run) EXPECT_TRUE(in_files.count(id)) << "reported id " << id << " lost by kill " << it;
    // At most one event can be written but not reported (killed between sync and report).
    int extra = 0;
    for (std::uint64_t id : in_files)
      if (id >= first_id && id < first_id + 1000000ull && !this_run.count(id)) ++extra;
    EXPECT_LE(extra, 1) << "kill " << it;
    unreported_in_file += extra;
    reported.insert(this_run.begin(), this_run.end());
  }
  // A final open repairs the last tail: the whole log is valid JSON Lines and complete.
  EventLog log;
  ASSERT_EQ(log.open(o), avc::Status::Ok) << log.last_error();
  log.close();
  std::set<std::uint64_t> final_ids;
  for (const auto& entry : fs::directory_iterator(dir)) {
    bool torn = false;
    int bad = 0;
    const auto ids = read_ids(entry.path(), &torn, &bad);
    EXPECT_FALSE(torn) << entry.path();
    EXPECT_EQ(bad, 0) << entry.path();
    for (std::uint64_t id : ids) EXPECT_TRUE(final_ids.insert(id).second) << "duplicate id " << id;
  }
  for (std::uint64_t id : reported) EXPECT_TRUE(final_ids.count(id)) << id;
  std::printf(
      "kill -9: %d kills, %zu events reported, %zu in the log, %d torn tails repaired, "
      "%d written but unreported\n",
      kIterations, reported.size(), final_ids.size(), torn_seen, unreported_in_file);
  EXPECT_GT(reported.size(), 100u) << "the writers barely ran: the test proves little";
  EXPECT_GT(torn_seen, 0) << "no kill landed inside a line: the repair path was not exercised";
}

}  // namespace
