#include "startup.hpp"

#include <sys/stat.h>

#include <array>
#include <cerrno>
#include <cinttypes>
#include <cstring>

#include "hal/camera.hpp"

namespace avcd {
namespace rt {
namespace {

using avc::Status;

StartError refused(int code, std::string why) { return StartError{code, std::move(why)}; }

bool parse_head(const std::string& name, avc::pipeline::VehiclePipelineConfig* pc) {
  pc->use_model_head = name == "default";
  if (name == "svm")
    pc->head = avc::model::Head::Svm;
  else if (name == "vote")
    pc->head = avc::model::Head::Vote;
  else if (name == "vfh")
    pc->head = avc::model::Head::VfhNn;
  else if (name != "default")
    return false;
  return true;
}

std::string load_truth(const std::string& path, std::unique_ptr<avc::speed::ProfileSpeedSource>* holder) {
  avc::hal::SessionTruth truth;
  std::string err = avc::hal::load_truth(path, &truth);
  if (!err.empty()) return err;
  *holder = avc::hal::truth_speed_source(truth, path, &err);
  return err;
}

/// Replay: the session's files, its scene.json applied to the configuration, serial.avcrec open.
StartError open_session(const RunMode& mode, Startup* st) {
  if (!mode.replay) return {};
  std::string err = avc::hal::find_session(mode.session_dir, &st->session);
  if (err.empty() && !st->session.scene.empty()) err = apply_scene_json(st->session.scene, &st->cfg);
  if (err.empty()) err = avc::hal::open_recording(st->session, &st->reader);
  if (!err.empty()) return refused(2, "replay: " + err);
  return {};
}

/// The model: corrupt, truncated or built for another front end -> refuse to start. (Capture
/// mode runs without one.) Then the pipeline on it.
StartError load_model(const RunMode& mode, Startup* st) {
  const AvcdConfig& cfg = st->cfg;
  struct stat mst {};
  if (!mode.capture && ::stat(cfg.model.path.c_str(), &mst) != 0)
    return refused(2, "model '" + cfg.model.path + "': " + std::strerror(errno) + " (refusing to start)");
  // mapped read-only, not copied (hal/include/hal/model_file.hpp; docs/avcd.md "Memory budget")
  st->model = std::make_unique<avc::hal::ModelFile>(mode.capture ? 64 : avc::hal::ModelFile::kMapped);
  avc::hal::ModelFile& model = *st->model;
  std::array<char, 512> msg{};
  if (!mode.capture && model.load(cfg.model.path.c_str(), msg) != Status::Ok)
    return refused(2, std::string(msg.data()) + " (refusing to start)");
  avc::pipeline::VehiclePipelineConfig pc;
  pc.front_end = cfg.front_end;
  pc.features = cfg.features;
  if (!parse_head(cfg.model.head, &pc)) return refused(2, "model.head: unknown head '" + cfg.model.head + "'");
  pc.min_confidence = cfg.model.min_confidence;
  st->pipeline = std::make_unique<avc::pipeline::VehiclePipeline>();
  const Status ps =
      mode.capture ? st->pipeline->init_capture(pc, msg) : st->pipeline->init(pc, model.view(), model.path(), msg);
  if (ps != Status::Ok)  // a model for another scan layout: name the shipped one that fits (link_budget.hpp)
    return refused(2, std::string(msg.data()) + (mode.capture ? "" : model_layout_hint(cfg, model.view())) +
                          " (refusing to start)");
  st->link = compute_link_budget(cfg, mode.capture ? nullptr : &model.view());
  if (!mode.capture) log_line("%s", describe_link_budget(st->link).c_str());
  return {};
}

/// Speed: the camera's tracks (with its fallbacks), or truth / configured speeds in replay.
StartError choose_speed(const RunMode& mode, Startup* st) {
  const AvcdConfig& cfg = st->cfg;
  st->constant = std::make_unique<avc::speed::ConstantSpeedSource>(cfg.speed.configured_speed_mps);
  st->want_camera = cfg.camera.enabled;
  if (mode.replay && mode.speed == "truth") {
    if (st->session.truth.empty()) return refused(2, "replay --speed truth: " + st->session.dir + ": no truth.json");
    const std::string err = load_truth(st->session.truth, &st->truth);
    if (!err.empty()) return refused(2, "replay --speed truth: " + err);
    st->source = st->truth.get();
    st->want_camera = false;
  } else if (mode.replay && mode.speed == "config") {
    st->source = st->constant.get();
    st->want_camera = false;
  } else {
    avc::speed::CameraSpeedConfig sc = cfg.speed;
    sc.camera_y_m = static_cast<float>(cfg.camera.position_m[1]);
    sc.plane_y_m = static_cast<float>(cfg.camera.plane_y_m);
    st->cam_source = std::make_unique<avc::speed::CameraSpeedSource>(sc);
    st->source = st->cam_source.get();
  }
  if (mode.replay && st->want_camera && st->session.frames.empty()) {
    log_line("replay: %s/frames.avcf not found: no camera, speed fallback for every vehicle", st->session.dir.c_str());
    st->want_camera = false;
  }
#if !AVCD_HAVE_VISION
  if (st->want_camera) log_line("camera: this build has no speed estimator (OpenCV off): speed fallback");
  st->want_camera = false;
#endif
  if (!st->want_camera && st->cam_source) st->cam_source->note_camera_state(avc::speed::CameraState::Missing, 0);
  return {};
}

/// The event log, repaired if a crash left a torn line. (Replay may run without one: an
/// empty path means stdout only.)
StartError open_event_log(const RunMode& mode, Startup* st) {
  EventLog::Options lo;
  lo.path = st->cfg.events.path;
  lo.rotate_bytes = st->cfg.events.rotate_bytes;
  lo.keep = st->cfg.events.keep;
  if (!lo.path.empty()) {
    EventLog::Recovery rec;
    if (st->log.open(lo, &rec) != Status::Ok) return refused(1, st->log.last_error());
    if (rec.truncated_bytes > 0)
      log_line("event log %s: removed a torn last line (%" PRIu64 " bytes) left by a crash", lo.path.c_str(),
               rec.truncated_bytes);
  } else if (!mode.replay) {
    return refused(2, "events.path: empty");
  }
  return {};
}

/// The GPIO lines: libgpiod live (a fake in replay), the fake, or none; --gpio-log for the fake.
StartError open_gpio(const RunMode& mode, Startup* st) {
  const AvcdConfig& cfg = st->cfg;
  const std::string backend = mode.replay && cfg.gpio.backend == "gpiod" ? "fake" : cfg.gpio.backend;
  if (backend == "none") return {};
  if (backend == "fake") {
    auto fake = std::make_unique<avc::hal::FakeGpio>(4096);
    st->gout.fake = fake.get();
    st->gpio = std::move(fake);
  } else {
    st->gpio = avc::hal::make_libgpiod_gpio();
  }
  avc::hal::GpioConfig hw = cfg.gpio.hw;
  hw.chip = cfg.gpio.chip.c_str();
  const Status s = st->gpio->open(hw);
  if (s != Status::Ok)
    return refused(s == Status::InvalidArgument ? 2 : 1, std::string("gpio: ") + st->gpio->last_error());
  st->gout.gpio = st->gpio.get();
  if (!mode.gpio_log.empty() && st->gout.fake) {
    st->gpio_log = mode.gpio_log == "-" ? stderr : std::fopen(mode.gpio_log.c_str(), "w");
    if (!st->gpio_log) return refused(1, "--gpio-log " + mode.gpio_log + ": " + std::strerror(errno));
    st->gout.log = st->gpio_log;
  }
  return {};
}

#if AVCD_HAVE_VISION
/// The camera's set-up: the estimator's configuration, the frame size (a file camera's is the
/// file's: opened once here to learn it and to refuse a bad file), validated.
StartError set_up_camera(const RunMode& mode, Startup* st) {
  if (!st->want_camera) return {};
  const AvcdConfig& cfg = st->cfg;
  CameraSetup& cs = st->cs;
  cs.replay = mode.replay;
  cs.fault_timeout_ms = cfg.camera.fault_timeout_ms;
  cs.vision = cfg.vision;
  const auto& r = cfg.camera.roi_px;
  cs.roi_whole_frame = r[2] == 0;
  if (!cs.roi_whole_frame) cs.vision.roi = avc::vision::RoiRect{r[0], r[1], r[2], r[3]};
  cs.vision.camera = avc::vision::side_plane_model(cfg.camera.fx_px, cfg.camera.fy_px, cfg.camera.cx_px,
                                                   cfg.camera.cy_px, cfg.camera.position_m, cfg.camera.yaw_deg,
                                                   cfg.camera.pitch_deg, cfg.camera.roll_deg, cfg.camera.plane_y_m);
  const auto& lane = cfg.front_end.lane;  // the rows MOG2 covers (camera.lane_band, docs/camera.md)
  cs.vision.lane = avc::vision::lane_volume(lane.near_edge_m, lane.width_m, lane.margin_m, lane.max_height_m);
  avc::hal::CameraSpec spec;
  if (!mode.replay && avc::hal::parse_camera_spec(cfg.camera.device, &spec) != Status::Ok)
    return refused(2, "camera.device: invalid camera spec '" + cfg.camera.device + "'");
  const bool from_file = mode.replay || spec.backend == avc::hal::CameraBackend::File;
  if (from_file) {
    auto probe = avc::hal::make_replay_camera(mode.replay ? st->session.frames.c_str() : spec.path.c_str(), {});
    if (probe->configure(0, 0, avc::hal::PixelFormat::Gray8) != Status::Ok)
      return refused(2, std::string(mode.replay ? "replay: " : "camera.device: ") + probe->last_error());
    cs.vision.frame_width = probe->width();
    cs.vision.frame_height = probe->height();
  } else {
    cs.width = static_cast<std::uint16_t>(cfg.camera.width_px);
    cs.height = static_cast<std::uint16_t>(cfg.camera.height_px);
    cs.format = cfg.camera.format == "yuyv" ? avc::hal::PixelFormat::Yuyv : avc::hal::PixelFormat::Gray8;
    cs.vision.frame_width = cs.width;
    cs.vision.frame_height = cs.height;
  }
  if (cs.vision.frame_width > 0 && cs.vision.frame_height > 0) {
    avc::vision::VisionConfig v = cs.vision;
    if (cs.roi_whole_frame) v.roi = avc::vision::RoiRect{0, 0, v.frame_width, v.frame_height};
    char why[320] = {};
    if (avc::vision::validate(v, why) != Status::Ok) return refused(2, std::string("camera: ") + why);
  }
  return {};
}
#endif

}  // namespace

Startup::~Startup() {
  if (gpio_log && gpio_log != stderr) std::fclose(gpio_log);
}

StartError prepare(const AvcdConfig& cfg, const RunMode& mode, Startup* st) {
  st->cfg = cfg;
  StartError e = open_session(mode, st);
  if (e.code == 0) e = load_model(mode, st);
  if (e.code == 0) e = choose_speed(mode, st);
  if (e.code == 0) e = open_event_log(mode, st);
  if (e.code == 0) e = open_gpio(mode, st);
#if AVCD_HAVE_VISION
  if (e.code == 0) e = set_up_camera(mode, st);
#endif
  return e;
}

StartError open_camera([[maybe_unused]] const RunMode& mode, [[maybe_unused]] Shared& sh,
                       [[maybe_unused]] Startup* st) {
#if AVCD_HAVE_VISION
  if (st->want_camera && mode.replay) {
    // Paced on the same zero as the serial replay, so frames and scans stay in step.
    avc::hal::ReplayCameraOptions ro;
    ro.realtime = mode.realtime;
    ro.clock_zero_ns = sh.t0_mono_ns;
    st->cs.camera = avc::hal::make_replay_camera(st->session.frames.c_str(), ro);
  }
  if (st->want_camera && !mode.replay) {
    // V4L2, or the hardware-in-the-loop file camera paced from the serial stream's first scan.
    avc::hal::CameraFactoryOptions co;
    co.v4l2_buffers = static_cast<std::uint32_t>(st->cfg.camera.buffers);
    co.clock_zero_monotonic_ns = sh.t0_mono_ns;
    co.stream_start_monotonic_ns = &sh.first_scan_rx_mono_ns;
    std::string err;
    st->cs.camera = avc::hal::make_camera(st->cfg.camera.device, co, &err);
    if (!st->cs.camera) return refused(2, "camera.device: " + err);
  }
#endif
  return {};
}

}  // namespace rt

std::string apply_scene_json(const std::string& scene_path, AvcdConfig* cfg) {
  avc::hal::SessionScene sc;
  const std::string err = avc::hal::load_scene(scene_path, &sc);
  if (!err.empty()) return err;
  avc::hal::apply_scene(sc, &cfg->front_end);
  // The driver's layout is the one finalize_config hands to the front end.
  if (sc.angle_deg) cfg->driver.angle_deg = static_cast<std::uint16_t>(*sc.angle_deg);
  if (sc.resolution_cdeg) cfg->driver.resolution_cdeg = static_cast<std::uint16_t>(*sc.resolution_cdeg);
  if (sc.baud && *sc.baud >= 1.0 && *sc.baud <= 4e6)
    cfg->driver.target_baud = static_cast<std::uint32_t>(*sc.baud);  // link budget
  auto& k = cfg->camera;
  if (sc.cam_width_px) k.width_px = static_cast<int>(*sc.cam_width_px);
  if (sc.cam_height_px) k.height_px = static_cast<int>(*sc.cam_height_px);
  k.fx_px = sc.cam_fx_px.value_or(k.fx_px);
  k.fy_px = sc.cam_fy_px.value_or(k.fy_px);
  k.cx_px = sc.cam_cx_px.value_or(k.cx_px);
  k.cy_px = sc.cam_cy_px.value_or(k.cy_px);
  k.yaw_deg = sc.cam_yaw_deg.value_or(k.yaw_deg);
  k.pitch_deg = sc.cam_pitch_deg.value_or(k.pitch_deg);
  k.roll_deg = sc.cam_roll_deg.value_or(k.roll_deg);
  k.plane_y_m = sc.cam_plane_y_m.value_or(k.plane_y_m);
  if (sc.cam_position_m)
    for (std::size_t i = 0; i < 3; ++i) k.position_m[i] = (*sc.cam_position_m)[i];
  finalize_config(cfg);
  return "";
}

std::string replay_config(const std::string& session_dir, AvcdConfig* cfg) {
  avc::hal::SessionPaths paths;
  const std::string err = avc::hal::find_session(session_dir, &paths);
  if (!err.empty()) return err;
  return paths.scene.empty() ? "" : apply_scene_json(paths.scene, cfg);
}

}  // namespace avcd
