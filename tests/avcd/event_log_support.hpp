// Helpers of the event log tests (event_log_test.cpp, event_log_group_test.cpp): test
// directories (removed after the last test unless AVCD_TEST_KEEP=1), event lines, reading ids.
#pragma once
#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "avc/pipeline/event.hpp"
#include "event_log.hpp"
#include "file_text.hpp"

namespace event_log_test {

namespace fs = std::filesystem;
using avcd::EventLog;

inline std::vector<fs::path>& made_dirs() {
  static std::vector<fs::path> dirs;
  return dirs;
}

inline fs::path fresh_dir(const std::string& name) {
  const fs::path d = fs::path(::testing::TempDir()) / ("avcd_event_log_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  made_dirs().push_back(d);
  return d;
}

/// Removes the test directories after the last test (AVCD_TEST_KEEP=1 keeps them).
class CleanUp : public ::testing::Environment {
 public:
  void TearDown() override {
    if (std::getenv("AVCD_TEST_KEEP")) return;
    for (const auto& d : made_dirs()) fs::remove_all(d);
  }
};
inline const auto* const kCleanUp = ::testing::AddGlobalTestEnvironment(new CleanUp);

using avcd_test::read_file;
using avcd_test::write_file;

inline std::string event_line(std::uint64_t id) {
  avc::pipeline::Event e;
  e.id = id;
  e.class_id = 7;  // fixed: equal line lengths for ids of equal digit count
  e.confidence = 0.5f;
  e.head = "svm";
  e.model_id = "test-model";
  e.speed_source = "camera";
  e.speed_mps = 10.f;
  e.t_start_s = static_cast<double>(id);
  e.t_end_s = static_cast<double>(id) + 1.0;
  char buf[avc::pipeline::kMaxEventJsonBytes];
  const std::size_t n = avc::pipeline::format_event_json(e, buf);
  return std::string(buf, n);
}

/// Parses every line of a JSON Lines file. @return the ids; sets *torn if the file does not end
/// in '\n' (the fragment is not parsed), *bad for complete lines that are not JSON objects.
inline std::vector<std::uint64_t> read_ids(const fs::path& p, bool* torn, int* bad) {
  std::vector<std::uint64_t> ids;
  const std::string s = read_file(p);
  *torn = !s.empty() && s.back() != '\n';
  std::size_t start = 0;
  while (start < s.size()) {
    const auto nl = s.find('\n', start);
    if (nl == std::string::npos) break;  // torn fragment
    const std::string line = s.substr(start, nl - start);
    start = nl + 1;
    const auto j = nlohmann::json::parse(line, nullptr, /*allow_exceptions=*/false);
    if (!j.is_object() || !j.contains("id")) {
      ++*bad;
      continue;
    }
    ids.push_back(j["id"].get<std::uint64_t>());
  }
  return ids;
}

inline EventLog::Options options(const fs::path& p, std::uint64_t rotate = 1ull << 30, int keep = 5) {
  EventLog::Options o;
  o.path = p.string();
  o.rotate_bytes = rotate;
  o.keep = keep;
  return o;
}

/// Forks a writer process (`child(report_fd)`, which must not return: it reports ids, one per
/// line, on report_fd), waits until it reported `want_reports` lines (at most 10 s, whatever
/// the disk's sync latency), then `delay_us` more (the kill lands anywhere in its cycle), and
/// kills it with SIGKILL. @return the ids it reported; *status: its wait status.
template <class Writer>
std::set<std::uint64_t> kill_writer(Writer child, int want_reports, int delay_us, int* status) {
  std::set<std::uint64_t> ids;
  int fds[2];
  if (::pipe(fds) != 0) return ids;
  const pid_t pid = ::fork();
  if (pid == 0) {
    ::close(fds[0]);
    child(fds[1]);
    _exit(6);
  }
  ::close(fds[1]);
  std::string reports;
  char buf[4096];
  const auto give_up = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  while (std::count(reports.begin(), reports.end(), '\n') < want_reports &&
         std::chrono::steady_clock::now() < give_up) {
    pollfd pfd{fds[0], POLLIN, 0};
    if (::poll(&pfd, 1, 100) > 0) {
      const ssize_t got = ::read(fds[0], buf, sizeof buf);
      if (got <= 0) break;
      reports.append(buf, static_cast<std::size_t>(got));
    }
  }
  ::usleep(static_cast<useconds_t>(delay_us));
  ::kill(pid, SIGKILL);
  *status = 0;
  ::waitpid(pid, status, 0);
  // Everything the writer reported before it died is still in the pipe.
  for (ssize_t n; (n = ::read(fds[0], buf, sizeof buf)) > 0;) reports.append(buf, static_cast<std::size_t>(n));
  ::close(fds[0]);
  std::istringstream rs(reports);
  for (std::uint64_t id; rs >> id;) ids.insert(id);
  return ids;
}

}  // namespace event_log_test
