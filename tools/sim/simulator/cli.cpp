// avc-sim session / dataset: command-line front ends of the traffic simulator.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "../sim_commands.hpp"
#include "avc/common/geometry.hpp"
#include "session_io.hpp"

namespace avc::sim {

namespace {

using json = nlohmann::ordered_json;

const char* kCommonHelp =
    "  --seed S              PRNG seed (default 1); the same seed gives the same bytes\n"
    "  --baud B              9600 | 19200 | 38400 | 500000 (default 500000, RS-422)\n"
    "  --resolution R        1 | 0.5 | 0.25 degrees (default 0.5; 0.25 implies --angle 100)\n"
    "  --angle A             180 | 100 degrees (default 180)\n"
    "  --height M --lateral M --roll D --pitch D --yaw D   scanner mount (default 2.75 0 0 0 0)\n"
    "  --lane-width M        lane width (default 3.5)   --near-edge M  near edge y (default 1.0)\n"
    "  --min-speed-kmh V --max-speed-kmh V   cruise speed range (default 3 .. 60)\n"
    "  --no-stops            stop-and-go profiles slow down but never stop\n"
    "  --motion KIND         every vehicle's speed profile: constant | accelerating |\n"
    "                        braking | stop_and_go (default: a mix, docs/simulator.md)\n"
    "  --dwell-s LO,HI       stop_and_go: seconds standing still (default 0.5,5)\n"
    "  --classes LIST        comma-separated subset of: bike,bus,truck,jeep,van,hatchback,pickup,sedan,suv\n"
    "  --no-init             omit the driver-initialisation replies at the start of serial.avcrec\n"
    "  --chunk-bytes N       device->host bytes per recorded chunk (default 128)\n"
    "  --exposure-ms T       camera exposure (default 4)\n"
    "  --no-noise --no-dropouts --no-mixed-pixels   switch sensor effects off (tests)\n"
    "  --variety V           default | wide | broad: vehicle shape variety; wide and broad draw the\n"
    "                        installation (mount height, survey error, noise, dropouts, lane\n"
    "                        position) per dataset pass / per session (docs/simulator.md)\n"
    "  --quiet               no progress on stderr\n";

void session_usage() {
  std::fprintf(stderr,
               "usage: avc-sim session --vehicles N --out DIR [options]\n"
               "  Simulates a traffic session: DIR/serial.avcrec (LMS200 device->host stream at the\n"
               "  baud's wire timing), DIR/frames.avcf (640x320 GRAY8 at 25 fps), DIR/scene.json,\n"
               "  DIR/truth.json. See docs/simulator.md.\n"
               "  --vehicles N          number of vehicles (required)\n"
               "  --out DIR             output directory (created)\n"
               "  --no-frames           do not render camera frames (~5 MB per second of traffic)\n"
               "  --no-pedestrians      --pedestrian-rate R  pedestrians per minute (default 0.5)\n"
               "  --lead-in-s T         empty road before the first vehicle (default 4)\n"
               "  --trailers P          share of cars, vans, pickups, trucks towing a trailer (default 0)\n"
               "  --multi-axle P        share of trucks with 4-6 axles / tractor+semitrailer (default 0)\n"
               "  --raised-axles P      share of long trucks with a lifted axle (default 0)\n"
               "%s%s",
               kCommonHelp, kHardCaseHelp);
}

void dataset_usage() {
  std::fprintf(stderr,
               "usage: avc-sim dataset --per-class N --out DIR [options]\n"
               "  Labelled single-vehicle passes: DIR/index.json and DIR/vNNNNN/ per vehicle with\n"
               "  serial.avcrec, scene.json, truth.json, cloud.pcd (ground-truth surface, vehicle frame)\n"
               "  and frames.avcf with --frames (off by default: ~25-60 MB per pass).\n"
               "  --per-class N         passes per class (required)\n"
               "  --out DIR             output directory (created)\n"
               "  --frames              also render camera frames\n"
               "  --cloud-step M        station spacing of cloud.pcd (default 0.02)\n"
               "%s%s",
               kCommonHelp, kHardCaseHelp);
}

struct Args {
  int argc;
  char** argv;
  int i = 1;
  std::string error;
  const char* value(const char* name) {
    if (i + 1 >= argc) {
      error = std::string(name) + ": missing value";
      return nullptr;
    }
    return argv[++i];
  }
};

bool parse_double(const char* name, const char* s, double lo, double hi, double* out, std::string* err) {
  if (!s) return false;
  char* end = nullptr;
  const double v = std::strtod(s, &end);
  if (end == s || *end != 0 || !(v >= lo && v <= hi)) {
    *err =
        std::string(name) + ": '" + s + "' is not a number in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]";
    return false;
  }
  *out = v;
  return true;
}
bool parse_u64(const char* name, const char* s, std::uint64_t* out, std::string* err) {
  if (!s) return false;
  char* end = nullptr;
  errno = 0;
  const unsigned long long v = std::strtoull(s, &end, 10);
  if (end == s || *end != 0 || errno != 0 || s[0] == '-') {
    *err = std::string(name) + ": '" + s + "' is not a non-negative integer";
    return false;
  }
  *out = v;
  return true;
}

// Options shared by both commands. Returns 1 if consumed, 0 if unknown, -1 on error.
int common_option(Args& a, SessionConfig* cfg, bool* angle_given) {
  const char* o = a.argv[a.i];
  std::string& e = a.error;
  double d;
  std::uint64_t u;
  if (!std::strcmp(o, "--variety")) {
    const char* v = a.value(o);
    if (!v) return -1;
    if (!parse_variety(v, &cfg->variety)) {
      e = std::string("--variety: '") + v + "' is not default, wide or broad";
      return -1;
    }
  } else if (!std::strcmp(o, "--seed")) {
    if (!parse_u64(o, a.value(o), &u, &e)) return -1;
    cfg->seed = u;
  } else if (!std::strcmp(o, "--baud")) {
    if (!parse_u64(o, a.value(o), &u, &e)) return -1;
    if (u != 9600 && u != 19200 && u != 38400 && u != 500000) {
      e = "--baud: " + std::to_string(u) + " is not an LMS200 rate (9600, 19200, 38400, 500000)";
      return -1;
    }
    cfg->scanner.baud = static_cast<std::uint32_t>(u);
  } else if (!std::strcmp(o, "--resolution")) {
    if (!parse_double(o, a.value(o), 0.25, 1.0, &d, &e)) return -1;
    if (d != 1.0 && d != 0.5 && d != 0.25) {
      e = "--resolution: must be 1, 0.5 or 0.25";
      return -1;
    }
    cfg->scanner.resolution_cdeg = static_cast<int>(d * 100.0 + 0.5);
  } else if (!std::strcmp(o, "--angle")) {
    if (!parse_double(o, a.value(o), 100, 180, &d, &e)) return -1;
    if (d != 100.0 && d != 180.0) {
      e = "--angle: must be 180 or 100";
      return -1;
    }
    cfg->scanner.angle_deg = static_cast<int>(d);
    *angle_given = true;
  } else if (!std::strcmp(o, "--height")) {
    if (!parse_double(o, a.value(o), 0.5, 20.0, &cfg->scanner.height_m, &e)) return -1;
  } else if (!std::strcmp(o, "--lateral")) {
    if (!parse_double(o, a.value(o), -20.0, 20.0, &cfg->scanner.lateral_m, &e)) return -1;
  } else if (!std::strcmp(o, "--roll")) {
    if (!parse_double(o, a.value(o), -180.0, 180.0, &cfg->scanner.roll_deg, &e)) return -1;
  } else if (!std::strcmp(o, "--pitch")) {
    if (!parse_double(o, a.value(o), -90.0, 90.0, &cfg->scanner.pitch_deg, &e)) return -1;
  } else if (!std::strcmp(o, "--yaw")) {
    if (!parse_double(o, a.value(o), -180.0, 180.0, &cfg->scanner.yaw_deg, &e)) return -1;
  } else if (!std::strcmp(o, "--lane-width")) {
    if (!parse_double(o, a.value(o), 2.5, 6.0, &cfg->lane.width_m, &e)) return -1;
  } else if (!std::strcmp(o, "--near-edge")) {
    if (!parse_double(o, a.value(o), 0.6, 3.0, &cfg->lane.near_edge_m, &e)) return -1;
  } else if (!std::strcmp(o, "--min-speed-kmh")) {
    if (!parse_double(o, a.value(o), 1.0, 150.0, &cfg->motion.min_speed_kmh, &e)) return -1;
  } else if (!std::strcmp(o, "--max-speed-kmh")) {
    if (!parse_double(o, a.value(o), 2.0, 150.0, &cfg->motion.max_speed_kmh, &e)) return -1;
  } else if (!std::strcmp(o, "--no-stops")) {
    cfg->motion.allow_stops = false;
  } else if (!std::strcmp(o, "--motion")) {
    const char* v = a.value(o);
    if (!v) return -1;
    static const char* const kKinds[4] = {"constant", "accelerating", "braking", "stop_and_go"};
    double* const w[4] = {&cfg->motion.w_constant, &cfg->motion.w_accelerating, &cfg->motion.w_braking,
                          &cfg->motion.w_stop_and_go};
    int kind = -1;
    for (int k = 0; k < 4; ++k) {
      if (!std::strcmp(v, kKinds[k])) kind = k;
    }
    if (kind < 0) {
      e = std::string("--motion: '") + v + "' is not one of constant, accelerating, braking, stop_and_go";
      return -1;
    }
    for (int k = 0; k < 4; ++k) *w[k] = k == kind ? 1.0 : 0.0;
  } else if (!std::strcmp(o, "--dwell-s")) {
    const char* v = a.value(o);
    if (!v) return -1;
    double lo = 0, hi = 0;
    char tail = 0;
    if (std::sscanf(v, "%lf,%lf%c", &lo, &hi, &tail) != 2 || !(lo >= 0.0) || !(hi >= lo) || hi > 900.0) {
      e = std::string("--dwell-s: '") + v + "' is not LO,HI seconds with 0 <= LO <= HI <= 900";
      return -1;
    }
    cfg->motion.min_dwell_s = lo;
    cfg->motion.max_dwell_s = hi;
  } else if (!std::strcmp(o, "--classes")) {
    const char* v = a.value(o);
    if (!v) return -1;
    cfg->class_weights.fill(0.0);
    std::string s(v);
    std::size_t pos = 0;
    while (pos <= s.size()) {
      const std::size_t c = s.find(',', pos);
      const std::string name = s.substr(pos, c == std::string::npos ? std::string::npos : c - pos);
      const int id = class_id(name.c_str());
      if (id < 0) {
        e = "--classes: unknown class '" + name + "' (bike bus truck jeep van hatchback pickup sedan suv)";
        return -1;
      }
      cfg->class_weights[static_cast<std::size_t>(id)] = 1.0;
      if (c == std::string::npos) break;
      pos = c + 1;
    }
  } else if (!std::strcmp(o, "--no-init")) {
    cfg->init_preamble = false;
  } else if (!std::strcmp(o, "--chunk-bytes")) {
    if (!parse_u64(o, a.value(o), &u, &e)) return -1;
    if (u < 1 || u > 4096) {
      e = "--chunk-bytes: must be 1..4096";
      return -1;
    }
    cfg->chunk_bytes = u;
  } else if (!std::strcmp(o, "--exposure-ms")) {
    if (!parse_double(o, a.value(o), 0.05, 40.0, &d, &e)) return -1;
    cfg->camera.exposure_s = d * 1e-3;
  } else if (!std::strcmp(o, "--no-noise")) {
    cfg->scanner.noise = false;
  } else if (!std::strcmp(o, "--no-dropouts")) {
    cfg->scanner.dropouts = false;
  } else if (!std::strcmp(o, "--no-mixed-pixels")) {
    cfg->scanner.mixed_pixels = false;
  } else if (!std::strcmp(o, "--quiet")) {
    cfg->quiet = true;
  } else {
    return hard_case_option(a.argc, a.argv, &a.i, cfg, &e, parse_double);  // hard_cases.hpp
  }
  return 1;
}

bool finish_config(SessionConfig* cfg, bool angle_given, std::string* err) {
  if (cfg->scanner.resolution_cdeg == 25) {
    if (angle_given && cfg->scanner.angle_deg != 100) {
      *err = "--resolution 0.25 needs --angle 100 (the LMS200 has no 180 deg / 0.25 deg variant)";
      return false;
    }
    cfg->scanner.angle_deg = 100;
  }
  if (cfg->motion.min_speed_kmh > cfg->motion.max_speed_kmh) {
    *err = "--min-speed-kmh is above --max-speed-kmh";
    return false;
  }
  double s = 0.0;
  for (double w : cfg->class_weights) s += w;
  if (s <= 0.0) {
    *err = "--classes: no class selected";
    return false;
  }
  return true;
}

class Progress {
 public:
  explicit Progress(bool quiet) : quiet_(quiet), t0_(std::chrono::steady_clock::now()), last_(t0_) {}
  void operator()(const char* what, double done, double total, const std::string& prefix = "") {
    if (quiet_) return;
    const auto now = std::chrono::steady_clock::now();
    if (now - last_ < std::chrono::milliseconds(1000)) return;
    last_ = now;
    const double el = std::chrono::duration<double>(now - t0_).count();
    std::fprintf(stderr, "[avc-sim] %s%s %.1f / %.1f s simulated (%.0f%%), %.0f s elapsed\n", prefix.c_str(), what,
                 done, total, total > 0 ? 100.0 * done / total : 0.0, el);
  }
  void passes(std::size_t done, std::size_t total) {
    if (quiet_) return;
    const auto now = std::chrono::steady_clock::now();
    if (now - last_ < std::chrono::milliseconds(1000) && done != total) return;
    last_ = now;
    std::fprintf(stderr, "[avc-sim] dataset: %zu / %zu passes, %.0f s elapsed\n", done, total,
                 std::chrono::duration<double>(now - t0_).count());
  }
  double elapsed() const { return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_).count(); }

 private:
  bool quiet_;
  std::chrono::steady_clock::time_point t0_, last_;
};

}  // namespace

int session_main(int argc, char** argv) {
  SessionConfig cfg;
  Args a{argc, argv, 1, {}};
  std::string out;
  bool have_n = false, angle_given = false;
  for (; a.i < argc; ++a.i) {
    const char* o = argv[a.i];
    if (!std::strcmp(o, "--help") || !std::strcmp(o, "-h")) {
      session_usage();
      return 0;
    }
    const int c = common_option(a, &cfg, &angle_given);
    if (c < 0) {
      std::fprintf(stderr, "avc-sim session: %s\n", a.error.c_str());
      return 2;
    }
    if (c > 0) continue;
    std::uint64_t u;
    double d;
    if (!std::strcmp(o, "--vehicles")) {
      if (!parse_u64(o, a.value(o), &u, &a.error) || u > 1000000) {
        if (a.error.empty()) a.error = "--vehicles: at most 1000000";
        std::fprintf(stderr, "avc-sim session: %s\n", a.error.c_str());
        return 2;
      }
      cfg.vehicles = static_cast<int>(u);
      have_n = true;
    } else if (!std::strcmp(o, "--out")) {
      const char* v = a.value(o);
      if (!v) {
        std::fprintf(stderr, "avc-sim session: %s\n", a.error.c_str());
        return 2;
      }
      out = v;
    } else if (!std::strcmp(o, "--no-frames")) {
      cfg.frames = false;
    } else if (!std::strcmp(o, "--no-pedestrians")) {
      cfg.pedestrians = false;
    } else if (!std::strcmp(o, "--pedestrian-rate")) {
      if (!parse_double(o, a.value(o), 0.0, 60.0, &cfg.pedestrian_rate_per_min, &a.error)) {
        std::fprintf(stderr, "avc-sim session: %s\n", a.error.c_str());
        return 2;
      }
    } else if (!std::strcmp(o, "--trailers") || !std::strcmp(o, "--multi-axle") || !std::strcmp(o, "--raised-axles")) {
      double* p = o[2] == 't' ? &cfg.combos.p_trailer : (o[2] == 'm' ? &cfg.combos.p_multi_axle : &cfg.combos.p_raised);
      if (!parse_double(o, a.value(o), 0.0, 1.0, p, &a.error)) {
        std::fprintf(stderr, "avc-sim session: %s\n", a.error.c_str());
        return 2;
      }
    } else if (!std::strcmp(o, "--lead-in-s")) {
      if (!parse_double(o, a.value(o), 0.0, 7200.0, &d, &a.error)) {
        std::fprintf(stderr, "avc-sim session: %s\n", a.error.c_str());
        return 2;
      }
      cfg.lead_in_s = d;
    } else {
      std::fprintf(stderr, "avc-sim session: unknown option '%s'\n", o);
      session_usage();
      return 2;
    }
  }
  if (!have_n || out.empty()) {
    std::fprintf(stderr, "avc-sim session: --vehicles and --out are required\n");
    session_usage();
    return 2;
  }
  std::string err;
  if (!finish_config(&cfg, angle_given, &err)) {
    std::fprintf(stderr, "avc-sim session: %s\n", err.c_str());
    return 2;
  }
  Progress prog(cfg.quiet);
  if (cfg.variety != Variety::Default) {
    Rng ir(derive_seed(cfg.seed, 12));
    cfg.variety == Variety::Broad ? draw_broad_installation(&cfg, ir) : draw_installation(&cfg, ir);
  }
  SessionPlan plan = plan_session(cfg);
  if (!cfg.quiet) {
    std::fprintf(stderr, "[avc-sim] session: %d vehicles, %zu pedestrians, %.1f s, seed %llu, %u Bd, %.2f deg%s\n",
                 cfg.vehicles, plan.pedestrians.size(), plan.duration_s, static_cast<unsigned long long>(cfg.seed),
                 cfg.scanner.baud, cfg.scanner.resolution_cdeg / 100.0, cfg.frames ? "" : ", no frames");
    if (cfg.frames)
      std::fprintf(stderr, "[avc-sim] frames.avcf will be about %.0f MB\n",
                   plan.duration_s * cfg.camera.fps * cfg.camera.width_px * cfg.camera.height_px / 1e6);
  }
  SessionResult res;
  err = write_session(
      cfg, plan, out, [&](const char* w, double d, double t) { prog(w, d, t); }, &res);
  if (!err.empty()) {
    std::fprintf(stderr, "avc-sim session: %s\n", err.c_str());
    return 1;
  }
  if (!cfg.quiet)
    std::fprintf(stderr, "[avc-sim] wrote %s: %llu telegrams (%llu scans not sent, line busy), %llu frames, %.1f s\n",
                 out.c_str(), static_cast<unsigned long long>(res.telegrams),
                 static_cast<unsigned long long>(res.scans_dropped), static_cast<unsigned long long>(res.frames),
                 prog.elapsed());
  return 0;
}

int dataset_main(int argc, char** argv) {
  SessionConfig base;
  base.frames = false;
  base.pedestrians = false;
  Args a{argc, argv, 1, {}};
  std::string out;
  std::uint64_t per_class = 0;
  bool have_n = false, angle_given = false;
  double cloud_step = 0.02;
  for (; a.i < argc; ++a.i) {
    const char* o = argv[a.i];
    if (!std::strcmp(o, "--help") || !std::strcmp(o, "-h")) {
      dataset_usage();
      return 0;
    }
    const int c = common_option(a, &base, &angle_given);
    if (c < 0) {
      std::fprintf(stderr, "avc-sim dataset: %s\n", a.error.c_str());
      return 2;
    }
    if (c > 0) continue;
    if (!std::strcmp(o, "--per-class")) {
      if (!parse_u64(o, a.value(o), &per_class, &a.error) || per_class > 100000) {
        if (a.error.empty()) a.error = "--per-class: at most 100000";
        std::fprintf(stderr, "avc-sim dataset: %s\n", a.error.c_str());
        return 2;
      }
      have_n = true;
    } else if (!std::strcmp(o, "--out")) {
      const char* v = a.value(o);
      if (!v) {
        std::fprintf(stderr, "avc-sim dataset: %s\n", a.error.c_str());
        return 2;
      }
      out = v;
    } else if (!std::strcmp(o, "--frames")) {
      base.frames = true;
    } else if (!std::strcmp(o, "--cloud-step")) {
      if (!parse_double(o, a.value(o), 0.005, 0.5, &cloud_step, &a.error)) {
        std::fprintf(stderr, "avc-sim dataset: %s\n", a.error.c_str());
        return 2;
      }
    } else {
      std::fprintf(stderr, "avc-sim dataset: unknown option '%s'\n", o);
      dataset_usage();
      return 2;
    }
  }
  if (!have_n || out.empty()) {
    std::fprintf(stderr, "avc-sim dataset: --per-class and --out are required\n");
    dataset_usage();
    return 2;
  }
  std::string err;
  if (!finish_config(&base, angle_given, &err)) {
    std::fprintf(stderr, "avc-sim dataset: %s\n", err.c_str());
    return 2;
  }
  err = make_dirs(out);
  if (!err.empty()) {
    std::fprintf(stderr, "avc-sim dataset: %s\n", err.c_str());
    return 1;
  }
  // The pass list: every selected class per_class times, in a seeded shuffled order so that
  // ids and directories do not reveal the class.
  std::vector<int> classes;
  for (int c = 0; c < kNumClasses; ++c)
    if (base.class_weights[static_cast<std::size_t>(c)] > 0.0)
      for (std::uint64_t k = 0; k < per_class; ++k) classes.push_back(c);
  Rng order(derive_seed(base.seed, 0xDA7A));
  for (std::size_t i = classes.size(); i > 1; --i) {
    const std::size_t j = order.below(static_cast<std::uint32_t>(i));
    std::swap(classes[i - 1], classes[j]);
  }
  Progress prog(base.quiet);
  json index;
  json list = json::array();
  for (std::size_t id = 0; id < classes.size(); ++id) {
    SessionConfig cfg = base;
    cfg.seed = derive_seed(base.seed, 0xDA7A5E7, id);
    cfg.quiet = true;
    Rng lr(derive_seed(cfg.seed, 11));
    cfg.lead_in_s = lr.uniform(1.5, 3.0);
    cfg.tail_s = lr.uniform(0.5, 1.5);
    if (cfg.variety != Variety::Default) {
      Rng ir(derive_seed(cfg.seed, 12));
      cfg.variety == Variety::Broad ? draw_broad_installation(&cfg, ir) : draw_installation(&cfg, ir);
    }
    SessionPlan plan = plan_pass(cfg, classes[id], static_cast<int>(id));
    char name[32];
    std::snprintf(name, sizeof name, "v%05zu", id);
    const std::string dir = out + "/" + name;
    SessionResult res;
    err = write_session(cfg, plan, dir, nullptr, &res);
    if (err.empty()) err = write_pcd(dir + "/cloud.pcd", ground_truth_cloud(cfg, *plan.vehicles.front(), cloud_step));
    if (!err.empty()) {
      std::fprintf(stderr, "avc-sim dataset: %s\n", err.c_str());
      return 1;
    }
    list.push_back({{"id", static_cast<int>(id)},
                    {"class", kClassNames[classes[id]]},
                    {"dir", name},
                    {"subtype", plan.vehicles.front()->vehicle.subtype}});
    prog.passes(id + 1, classes.size());
  }
  index["vehicles"] = list;
  index["seed"] = base.seed;
  index["per_class"] = per_class;
  if (base.variety != Variety::Default) index["variety"] = variety_name(base.variety);
  index["frames"] = base.frames;
  index["cloud_pcd"] =
      "ground-truth vehicle surface: x = -distance behind the front (front at 0), y = lane y, z up; noise-free, as the "
      "scanner's beams see it";
  const std::string ipath = out + "/index.json";
  std::FILE* f = std::fopen(ipath.c_str(), "wb");
  if (!f) {
    std::fprintf(stderr, "avc-sim dataset: %s: cannot open for writing\n", ipath.c_str());
    return 1;
  }
  const std::string text = index.dump(2) + "\n";
  const bool ok = std::fwrite(text.data(), 1, text.size(), f) == text.size();
  if (std::fclose(f) != 0 || !ok) {
    std::fprintf(stderr, "avc-sim dataset: %s: write failed\n", ipath.c_str());
    return 1;
  }
  if (!base.quiet)
    std::fprintf(stderr, "[avc-sim] dataset: %zu passes in %s (%.1f s)\n", classes.size(), out.c_str(), prog.elapsed());
  return 0;
}

}  // namespace avc::sim
