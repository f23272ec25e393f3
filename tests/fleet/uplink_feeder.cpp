// uplink_feeder: the uplink without the vehicle pipeline, for the fleet tests and the benchmark
// (tests/fleet, tools/bench_fleet.sh). It logs synthetic events into the durable event log
// as avcd's processing thread does (seq recovered from the log; group commit: every event due
// at that moment, at most --group, is written with EventLog::write, then one EventLog::sync,
// then the group's last seq is handed to the uplink) and runs the real uplink
// (tools/avcd/uplink) from the same avcd config file ([events], [uplink]). Not a fake: the log,
// libmosquitto and the broker are the real ones; only the vehicles are made up.
//   uplink_feeder --config FILE --count N [--rate EVENTS_PER_S] [--group N] [--drain S] [--rss-every S]
// --rate 0: as fast as the log syncs (every group full); --group 1: one fdatasync per event.
// Prints "feeder: ..." lines on stderr; exit 0, or 2 when the uplink refuses to start.
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cinttypes>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include "avc/pipeline/event.hpp"
#include "config.hpp"
#include "counters.hpp"
#include "event_log.hpp"
#include "uplink.hpp"

namespace {

long rss_kib() {
  std::ifstream in("/proc/self/status");
  std::string line;
  while (std::getline(in, line))
    if (line.rfind("VmRSS:", 0) == 0) return std::strtol(line.c_str() + 6, nullptr, 10);
  return -1;
}

}  // namespace

int main(int argc, char** argv) {
  std::string config;
  long long count = 0;
  double rate = 0.0, drain_s = 30.0, rss_every_s = 0.0;
  long long max_group = 64;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string a = argv[i];
    if (a == "--config")
      config = argv[i + 1];
    else if (a == "--count")
      count = std::atoll(argv[i + 1]);
    else if (a == "--rate")
      rate = std::atof(argv[i + 1]);
    else if (a == "--group")
      max_group = std::max(1LL, std::atoll(argv[i + 1]));
    else if (a == "--drain")
      drain_s = std::atof(argv[i + 1]);
    else if (a == "--rss-every")
      rss_every_s = std::atof(argv[i + 1]);
    else
      return std::fprintf(stderr, "feeder: unknown option %s\n", a.c_str()), 2;
  }
  avcd::AvcdConfig cfg;
  std::vector<avcd::ConfigError> errors;
  if (config.empty() || !avcd::load_config_file(config, &cfg, &errors)) {
    for (const auto& e : errors) std::fprintf(stderr, "feeder: config: %s\n", e.to_string().c_str());
    return 2;
  }
  avcd::EventLog log;
  avcd::EventLog::Options lo;
  lo.path = cfg.events.path;
  lo.rotate_bytes = cfg.events.rotate_bytes;
  lo.keep = cfg.events.keep;
  if (log.open(lo) != avc::Status::Ok) return std::fprintf(stderr, "feeder: %s\n", log.last_error()), 1;
  avcd::Counters counters;
  std::atomic<std::uint64_t> logged{0};
  std::uint64_t seq = avcd::uplink::next_event_seq(lo.path, lo.keep, cfg.uplink.enabled ? cfg.uplink.offset_file : "");
  logged.store(seq - 1);
  avcd::uplink::Uplink up({cfg.uplink, lo.path, lo.keep, "feeder-model", AVCD_VERSION, &counters, &logged});
  if (cfg.uplink.enabled) {
    if (std::string why = up.start(); !why.empty()) return std::fprintf(stderr, "feeder: %s\n", why.c_str()), 2;
  }
  std::fprintf(stderr, "feeder: first seq %" PRIu64 ", %lld events at %.0f/s\n", seq, count, rate);
  const auto t0 = std::chrono::steady_clock::now();
  auto last_rss = t0;
  char buf[avc::pipeline::kMaxEventJsonBytes];
  std::uint64_t groups = 0, failed = 0;
  for (long long i = 0; i < count;) {
    // The group: every event due by now (paced: the rate's schedule), at most max_group.
    const double t_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const long long due = rate > 0 ? std::min(count, static_cast<long long>(t_s * rate) + 1) : count;
    if (due <= i) {
      std::this_thread::sleep_until(
          t0 + std::chrono::microseconds(static_cast<long long>(static_cast<double>(i) * 1e6 / rate)));
      continue;
    }
    const long long end = std::min(due, i + max_group);
    const std::uint64_t first_seq = seq;
    for (; i < end; ++i) {
      avc::pipeline::Event e;
      e.id = static_cast<std::uint64_t>(i + 1);
      e.class_id = static_cast<int>(i % avc::kNumClasses);
      e.best_guess_id = e.class_id;
      e.confidence = 0.9f;
      e.head = "svm";
      e.model_id = "feeder-model";
      e.speed_mps = 10.f;
      e.speed_source = "configured";
      e.length_m = 4.5f;
      e.t_end_s = static_cast<double>(i);
      e.seq = seq++;
      const std::size_t n = avc::pipeline::format_event_json(e, buf);
      (void)log.write(std::span<const char>(buf, n));
    }
    ++groups;
    if (log.sync() != avc::Status::Ok) {  // one fdatasync for the group; a failure fails all of it
      failed += seq - first_seq;
      std::fprintf(stderr, "feeder: events %" PRIu64 "..%" PRIu64 " NOT written: %s\n", first_seq, seq - 1,
                   log.last_error());
    } else {
      logged.store(seq - 1, std::memory_order_release);  // durable: the uplink may send them
    }
    const auto now = std::chrono::steady_clock::now();
    if (rss_every_s > 0 && std::chrono::duration<double>(now - last_rss).count() >= rss_every_s) {
      std::fprintf(stderr, "feeder: t=%.1f s logged=%" PRIu64 " acked=%" PRIu64 " rss_kib=%ld\n",
                   std::chrono::duration<double>(now - t0).count(), logged.load(), up.acked_seq(), rss_kib());
      last_rss = now;
    }
  }
  const double log_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::fprintf(stderr,
               "feeder: logged up to seq %" PRIu64 " in %.2f s (%" PRIu64 " groups, %.1f events per fdatasync, %" PRIu64
               " failed); draining\n",
               logged.load(), log_s, groups, groups ? static_cast<double>(count) / static_cast<double>(groups) : 0.0,
               failed);
  up.stop(drain_s);
  const double total_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::fprintf(stderr,
               "feeder: done: logged=%" PRIu64 " acked=%" PRIu64 " published=%" PRIu64 " attempts=%" PRIu64
               " connects=%" PRIu64 " total_s=%.2f rss_kib=%ld\n",
               logged.load(), up.acked_seq(), up.published(), up.attempts(), up.connects(), total_s, rss_kib());
  return 0;
}
