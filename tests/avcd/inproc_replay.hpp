// The in-process replay setup the avcd tests share: avcd's default config with a model, an event
// log and nothing else on (no stdout echo, no status line, no final summary), in replay mode on a
// session with a given speed source.
#pragma once
#include <filesystem>
#include <string>

#include "config.hpp"
#include "runtime.hpp"

namespace avcd_test {

struct InProcessReplay {
  avcd::AvcdConfig cfg;
  avcd::RunMode mode;
};

inline InProcessReplay in_process_replay(const std::filesystem::path& model, const std::filesystem::path& events,
                                         const std::filesystem::path& session, const std::string& speed) {
  InProcessReplay r;
  r.cfg.model.path = model.string();
  r.cfg.events.path = events.string();
  r.cfg.events.echo_stdout = false;
  r.cfg.status.interval_s = 0;
  r.mode.replay = true;
  r.mode.session_dir = session.string();
  r.mode.speed = speed;
  r.mode.print_summary = false;
  return r;
}

}  // namespace avcd_test
