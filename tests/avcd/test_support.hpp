// Helpers for the avcd end-to-end tests: child processes with captured output, a simulated
// session made by avc-sim, and a synthetic model that this build's front end accepts.
#pragma once
#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "avc/cloud/front_end_config.hpp"
#include "avc/features/config.hpp"
#include "avc/model/model_writer.hpp"
#include "avc/pipeline/front_end_params.hpp"
#include "file_text.hpp"

extern char** environ;

namespace avcd_test {

namespace fs = std::filesystem;

inline std::vector<std::string> lines_of(const std::string& s) {
  std::vector<std::string> out;
  std::size_t start = 0;
  while (start < s.size()) {
    const auto nl = s.find('\n', start);
    if (nl == std::string::npos) break;
    out.push_back(s.substr(start, nl - start));
    start = nl + 1;
  }
  return out;
}

/// A child process: stdout through a pipe (read incrementally), stderr into a file.
class Child {
 public:
  Child(const std::vector<std::string>& argv, const fs::path& stderr_file) {
    int fds[2];
    if (::pipe(fds) != 0) return;
    posix_spawn_file_actions_t fa;
    posix_spawn_file_actions_init(&fa);
    posix_spawn_file_actions_adddup2(&fa, fds[1], STDOUT_FILENO);
    posix_spawn_file_actions_addclose(&fa, fds[0]);
    posix_spawn_file_actions_addopen(&fa, STDERR_FILENO, stderr_file.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    std::vector<char*> args;
    for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
    args.push_back(nullptr);
    if (posix_spawn(&pid_, args[0], &fa, nullptr, args.data(), environ) != 0) pid_ = -1;
    posix_spawn_file_actions_destroy(&fa);
    ::close(fds[1]);
    out_fd_ = fds[0];
  }
  ~Child() {
    if (pid_ > 0 && !reaped_) {
      ::kill(pid_, SIGKILL);
      int st;
      ::waitpid(pid_, &st, 0);
    }
    if (out_fd_ >= 0) ::close(out_fd_);
  }
  bool started() const { return pid_ > 0; }
  pid_t pid() const { return pid_; }

  /// Reads stdout for up to `timeout_ms` (or until EOF). @return false at EOF.
  bool pump(int timeout_ms) {
    pollfd p{out_fd_, POLLIN, 0};
    if (::poll(&p, 1, timeout_ms) <= 0) return true;
    char buf[8192];
    const ssize_t n = ::read(out_fd_, buf, sizeof buf);
    if (n <= 0) return false;
    out_.append(buf, static_cast<std::size_t>(n));
    return true;
  }
  /// Waits until stdout has `lines` complete lines (or EOF, or the deadline).
  bool wait_lines(std::size_t lines, int timeout_ms) {
    const auto end = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeout_ms);
    while (lines_of(out_).size() < lines) {
      if (std::chrono::steady_clock::now() > end) return false;
      if (!pump(50)) return lines_of(out_).size() >= lines;
    }
    return true;
  }
  /// Reads stdout to EOF and reaps. @return the wait status.
  int finish(int timeout_ms = 600000) {
    const auto end = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeout_ms);
    while (pump(100)) {
      if (std::chrono::steady_clock::now() > end) {
        ::kill(pid_, SIGKILL);
        break;
      }
    }
    int st = 0;
    ::waitpid(pid_, &st, 0);
    reaped_ = true;
    return st;
  }
  void signal(int sig) { ::kill(pid_, sig); }
  const std::string& out() const { return out_; }

 private:
  pid_t pid_ = -1;
  int out_fd_ = -1;
  bool reaped_ = false;
  std::string out_;
};

/// Runs a command to completion. @return its exit code (128 + signal if killed).
inline int run(const std::vector<std::string>& argv, const fs::path& stderr_file, std::string* out = nullptr) {
  Child c(argv, stderr_file);
  if (!c.started()) return -1;
  const int st = c.finish();
  if (out) *out = c.out();
  return WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
}

/// The laser-only session of six vehicles (no pedestrians, seed 11) the replay tests run on,
/// made by avc-sim in `out` (its stderr in `err`). @return "" or why avc-sim failed.
inline std::string make_six_vehicle_session(const std::string& bin_dir, const fs::path& out, const fs::path& err) {
  const int rc = run({bin_dir + "/avc-sim", "session", "--vehicles", "6", "--out", out.string(), "--no-frames",
                      "--no-pedestrians", "--seed", "11", "--quiet"},
                     err);
  return rc == 0 ? "" : "avc-sim session failed (" + std::to_string(rc) + "): " + read_file(err);
}

/// `in` with the entry `key` replaced, in place, by what `add(ParamSet*)` adds (appended if
/// `in` has no such key): a model record for another front end in the tests.
template <class Add>
avc::model::ParamSet replace_param(const avc::model::ParamSet& in, const char* key, Add add) {
  avc::model::ParamSet out;
  bool done = false;
  for (std::size_t i = 0; i < in.size(); ++i) {
    if (std::string(in[i].key.data()) != key) {
      (void)out.add(in[i]);
    } else {
      add(&out);
      done = true;
    }
  }
  if (!done) add(&out);
  return out;
}

/// A model the running (default) front end accepts: its parameter record is this build's own
/// (pipeline::describe_front_end of the defaults), the rest is random (fixed seed). It classifies
/// arbitrarily but exercises every stage. `tweak` edits the data before the blob is built.
template <class Tweak>
std::vector<std::uint8_t> synthetic_model_blob(std::uint32_t seed, Tweak tweak) {
  std::mt19937 rng(seed);
  auto u = [&](float lo, float hi) { return lo + (hi - lo) * static_cast<float>(rng() >> 8) * (1.0f / 16777216.0f); };
  avc::model::ModelData m;
  m.model_id = "avcd-test-" + std::to_string(seed);
  for (int c = 0; c < avc::kNumClasses; ++c) m.class_ids.push_back(c);
  const auto C = static_cast<std::uint32_t>(m.class_ids.size());
  (void)avc::pipeline::describe_front_end(avc::features::DescriptorConfig{}, avc::cloud::FrontEndConfig{}, &m.params);
  m.params.add_u32("train.seed", seed);
  m.vocab_size = 8;
  for (std::uint32_t i = 0; i < m.vocab_size * 33; ++i) m.vocabulary.push_back(u(0.f, 40.f));
  for (std::uint32_t i = 0; i < m.vocab_size; ++i) m.idf.push_back(u(0.f, 2.f));
  for (std::uint32_t t = 0; t < C; ++t) m.targets.push_back(t);
  m.index_offsets.push_back(0);
  for (std::uint32_t i = 0; i < m.vocab_size; ++i) {
    for (std::uint32_t t = 0; t < C; ++t)
      if ((rng() & 3u) != 0) m.postings.push_back({t, u(0.f, 1.f)});
    m.index_offsets.push_back(static_cast<std::uint32_t>(m.postings.size()));
  }
  m.geom_layout = avc::model::GeomLayout::FrontEndMeasurements;
  m.geom_profile_bins = 16;
  const std::uint32_t D = m.feature_dims();
  for (std::uint32_t i = 0; i < C * D; ++i) m.svm_weights.push_back(u(-0.2f, 0.2f));
  for (std::uint32_t c = 0; c < C; ++c) m.svm_bias.push_back(u(-1.f, 1.f));
  for (std::uint32_t j = 0; j < m.vocab_size + avc::model::kVfhDims; ++j) {
    m.feature_scale.push_back(u(0.f, 1.f));
    m.feature_scale.push_back(u(0.5f, 2.f));
  }
  for (std::uint32_t j = 0; j < m.geom_dims(); ++j) {
    m.geom_scale.push_back(u(0.f, 2.f));
    m.geom_scale.push_back(u(0.2f, 1.f));
  }
  for (std::uint32_t r = 0; r < 9; ++r) {
    for (std::uint32_t j = 0; j < avc::model::kVfhDims; ++j) m.vfh_database.push_back(u(0.f, 5.f));
    m.vfh_labels.push_back(r % C);
  }
  m.vfh_knn = 3;
  m.softmax_temperature = 0.5f;
  m.train_vehicles = 9;
  tweak(m);
  std::vector<std::uint8_t> out;
  char msg[256];
  if (avc::model::build_blob(m, &out, msg) != avc::Status::Ok) {
    std::fprintf(stderr, "synthetic model: %s\n", msg);
    out.clear();
  }
  return out;
}

inline void write_bytes(const fs::path& p, const std::vector<std::uint8_t>& b) {
  std::ofstream out(p, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(b.data()), static_cast<std::streamsize>(b.size()));
}

}  // namespace avcd_test
