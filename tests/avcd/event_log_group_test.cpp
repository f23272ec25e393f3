// The event log's group commit (event_log.hpp): write() several lines, one sync(). What it must
// never do: report a line before the fdatasync covering it returned, lose a reported line, or
// reorder lines; and a failure anywhere in a group fails the whole group, naming path and errno.
//  - A writer process commits groups of 1..16 events (fixed seed), with pauses inside lines and
//    between the group's writes and its sync (so that kills land there), on small rotating
//    files (groups straddle rotations), and reports each group's ids on a pipe only after
//    sync() returned Ok. It is killed with SIGKILL at random points 30 times. After each kill:
//    every reported id is in the files, the ids read oldest file first are strictly increasing
//    (nothing reordered, nothing twice), and at most one group is written but unreported.
//  - sync() failing (the test hook: fdatasync's EIO) and write() failing mid-group (a file size
//    limit: EFBIG) fail the whole group; the next group goes through.
#include <poll.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>

#include <algorithm>
#include <chrono>
#include <cstring>
#include <random>
#include <set>
#include <thread>

#include "event_log_support.hpp"

namespace {

using namespace event_log_test;

constexpr int kMaxGroup = 16;

/// Every id in the log, oldest file first (path.keep .. path.1, path).
std::vector<std::uint64_t> ids_in_order(const fs::path& p, int keep, bool* torn_live, int* bad) {
  std::vector<std::uint64_t> all;
  for (int i = keep; i >= 0; --i) {
    const fs::path f = i == 0 ? p : fs::path(p.string() + "." + std::to_string(i));
    if (!fs::exists(f)) continue;
    bool torn = false;
    const auto ids = read_ids(f, &torn, bad);
    if (torn && i != 0) ++*bad;  // only the live file may have a torn tail
    if (i == 0) *torn_live = torn;
    all.insert(all.end(), ids.begin(), ids.end());
  }
  return all;
}

/// The writer: groups of random size, write() each line, pause, one sync(), then report the
/// group's ids. Exits 4 if a group fails (it must not, here).
[[noreturn]] void group_writer(const EventLog::Options& o, std::uint64_t first_id, unsigned seed, int report_fd) {
  EventLog log;
  if (log.open(o) != avc::Status::Ok) _exit(3);
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> size(1, kMaxGroup);
  for (std::uint64_t id = first_id;;) {
    const int n = size(rng);
    std::string report;
    for (int k = 0; k < n; ++k, ++id) {
      if (log.write(event_line(id)) != avc::Status::Ok) _exit(4);
      report += std::to_string(id) + "\n";
    }
    ::usleep(300);  // a kill here: the group is on disk, not synced, not reported
    if (log.sync() != avc::Status::Ok) _exit(4);
    if (::write(report_fd, report.data(), report.size()) != static_cast<ssize_t>(report.size())) _exit(5);
  }
}

TEST(EventLogGroup, KillNineMidGroupLosesAndReordersNothingReported) {
  const fs::path dir = fresh_dir("group_kill9");
  const fs::path p = dir / "events.jsonl";
  const int keep = 1000;
  EventLog::Options o = options(p, 20 * event_line(1000000).size(), keep);
  std::mt19937 rng(20261222u);  // fixed seed: the same kill schedule every run
  std::uniform_int_distribution<int> delay_us(0, 3000);
  std::uniform_int_distribution<int> min_reports(0, 24);
  std::set<std::uint64_t> reported;
  int unreported_total = 0, torn_seen = 0;
  const int kIterations = 30;
  for (int it = 0; it < kIterations; ++it) {
    o.test_split_pause_us = (it % 2 == 1) ? 200 : 0;
    const std::uint64_t first_id = 1000000ull * static_cast<std::uint64_t>(it + 1);
    const int want = min_reports(rng);
    const int wait_us = delay_us(rng);
    int status = 0;
    const std::set<std::uint64_t> this_run = kill_writer(
        [&](int fd) { group_writer(o, first_id, 7u + static_cast<unsigned>(it), fd); }, want, wait_us, &status);
    ASSERT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL) << "writer status " << status << ", run " << it;

    bool torn = false;
    int bad = 0;
    const auto ids = ids_in_order(p, keep, &torn, &bad);
    torn_seen += torn ? 1 : 0;
    EXPECT_EQ(bad, 0) << "a complete line is not JSON, or a rotated file is torn, after kill " << it;
    EXPECT_TRUE(std::adjacent_find(ids.begin(), ids.end(), std::greater_equal<>()) == ids.end())
        << "ids out of order or twice after kill " << it;
    const std::set<std::uint64_t> in_files(ids.begin(), ids.end());
    for (std::uint64_t id : this_run) EXPECT_TRUE(in_files.count(id)) << "reported id " << id << " lost, kill " << it;
    int extra = 0;
    for (std::uint64_t id : in_files)
      if (id >= first_id && !this_run.count(id)) ++extra;
    EXPECT_LE(extra, kMaxGroup) << "more than one group written but unreported, kill " << it;
    unreported_total += extra;
    reported.insert(this_run.begin(), this_run.end());
  }
  EventLog log;
  ASSERT_EQ(log.open(o), avc::Status::Ok) << log.last_error();
  log.close();
  bool torn = false;
  int bad = 0;
  const auto ids = ids_in_order(p, keep, &torn, &bad);
  EXPECT_FALSE(torn);
  EXPECT_EQ(bad, 0);
  EXPECT_TRUE(std::adjacent_find(ids.begin(), ids.end(), std::greater_equal<>()) == ids.end());
  const std::set<std::uint64_t> final_ids(ids.begin(), ids.end());
  for (std::uint64_t id : reported) EXPECT_TRUE(final_ids.count(id)) << id;
  std::printf(
      "group kill -9: %d kills, %zu events reported, %zu in the log, %d written but unreported, %d torn tails\n",
      kIterations, reported.size(), final_ids.size(), unreported_total, torn_seen);
  EXPECT_GT(reported.size(), 200u) << "the writers barely ran: the test proves little";
  EXPECT_GT(unreported_total, 0) << "no kill landed between a group's writes and its sync: that window was not tested";
}

TEST(EventLogGroup, AFailedSyncFailsTheWholeGroupAndTheNextGoesThrough) {
  const fs::path dir = fresh_dir("group_sync_fail");
  const fs::path p = dir / "events.jsonl";
  EventLog log;
  ASSERT_EQ(log.open(options(p)), avc::Status::Ok) << log.last_error();
  for (std::uint64_t id = 1; id <= 3; ++id) ASSERT_EQ(log.write(event_line(id)), avc::Status::Ok);
  EXPECT_EQ(log.unsynced_lines(), 3u);
  log.test_fail_next_sync(EIO);
  EXPECT_EQ(log.sync(), avc::Status::IoError);
  const std::string err = log.last_error();
  EXPECT_NE(err.find(p.string()), std::string::npos) << err;
  EXPECT_NE(err.find("fdatasync"), std::string::npos) << err;
  EXPECT_NE(err.find(std::strerror(EIO)), std::string::npos) << err;
  EXPECT_EQ(log.lines_written(), 0u) << "none of the failed group counts as durable";
  EXPECT_EQ(log.errors(), 1u);
  EXPECT_EQ(log.unsynced_lines(), 0u);
  // The next group reopens the file and commits.
  for (std::uint64_t id = 4; id <= 5; ++id) ASSERT_EQ(log.write(event_line(id)), avc::Status::Ok);
  ASSERT_EQ(log.sync(), avc::Status::Ok) << log.last_error();
  EXPECT_EQ(log.lines_written(), 2u);
  EXPECT_EQ(log.sync(), avc::Status::Ok) << "an empty group";
  log.close();
  bool torn = false;
  int bad = 0;
  const auto ids = read_ids(p, &torn, &bad);
  EXPECT_EQ(ids, (std::vector<std::uint64_t>{1, 2, 3, 4, 5})) << "failed lines may be on disk; order kept";
}

TEST(EventLogGroup, AWriteFailingMidGroupFailsTheWholeGroup) {
  const fs::path dir = fresh_dir("group_write_fail");
  const fs::path p = dir / "events.jsonl";
  const std::size_t line_bytes = event_line(1).size();
  const pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    // Room for 1.5 lines: the second write of the group fails (EFBIG), the first succeeded;
    // then the limit is lifted and the third goes to the reopened file: the group still fails.
    ::signal(SIGXFSZ, SIG_IGN);
    const rlimit lim{line_bytes * 3 / 2, RLIM_INFINITY};
    const rlimit unlimited{RLIM_INFINITY, RLIM_INFINITY};
    EventLog log;
    if (log.open(options(p)) != avc::Status::Ok) _exit(10);
    if (::setrlimit(RLIMIT_FSIZE, &lim) != 0) _exit(11);
    if (log.write(event_line(1)) != avc::Status::Ok) _exit(12);
    if (log.write(event_line(2)) != avc::Status::IoError) _exit(13);
    if (std::string(log.last_error()).find(std::strerror(EFBIG)) == std::string::npos) _exit(14);
    if (std::string(log.last_error()).find(p.string()) == std::string::npos) _exit(15);
    if (::setrlimit(RLIMIT_FSIZE, &unlimited) != 0 || log.write(event_line(3)) != avc::Status::Ok) _exit(18);
    if (log.sync() != avc::Status::IoError) _exit(16);  // lines 1 and 3 were written, but their group failed
    if (log.lines_written() != 0) _exit(17);
    _exit(0);
  }
  int status = 0;
  ASSERT_EQ(::waitpid(pid, &status, 0), pid);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 0) << "10 open, 11 setrlimit, 12 first write, 13 second write not refused, "
                                       "14/15 error without errno/path, 16 sync not failed, 17 counted as durable, "
                                       "18 the third write";
  bool torn = false;
  int bad = 0;
  EXPECT_EQ(read_ids(p, &torn, &bad), (std::vector<std::uint64_t>{1, 3})) << "the torn second line was repaired";
  EXPECT_FALSE(torn);
}

}  // namespace
