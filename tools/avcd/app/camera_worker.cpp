#include "camera_worker.hpp"

#if AVCD_HAVE_VISION
#include <cmath>
#include <exception>

#include "session_recorder.hpp"

namespace avcd::rt {
namespace {

using avc::Status;
using avc::hal::monotonic_ns;
using avc::speed::CameraState;

void push_camera(Shared& sh, const CameraMsg& m) {
  CameraMsg* slot = acquire_slot(sh.camera_q, sh);
  if (slot == nullptr) {
    sh.camera_msg_drops.fetch_add(1, std::memory_order_relaxed);
    return;
  }
  *slot = m;
  sh.camera_q.commit();
}

class CameraWorker {
 public:
  CameraWorker(Shared& sh, CameraSetup& cs) : sh_(sh), cs_(cs) {}
  void run();

 private:
  enum class Open : std::uint8_t { Streaming, Retry, Fail };
  Open open_camera();
  bool configure_estimator();
  /// A failed grab: replay ends (false); live: the camera is down, reopened in 1 s (true).
  bool on_grab_error();
  void on_frame();
  bool estimate(const avc::vision::GrayFrame& gf, avc::vision::FrameResult* fr);
  void push_samples(std::int64_t t_ns);
  void count_warmup();
  void finish();
  void state(CameraState s);
  void drain_tracks();
  void go_down(const char* why);

  Shared& sh_;
  CameraSetup& cs_;
  avc::vision::SpeedEstimator estimator_;
  avc::hal::FrameBuffer frame_;
  bool configured_ = false;       // the camera streams
  bool estimator_ready_ = false;  // the estimator is configured for the camera's frame size
  bool up_ = false;
  bool fault_reported_ = false;
  std::int64_t last_frame_mono_ = monotonic_ns();
  std::int64_t next_try_mono_ = 0;
  std::uint64_t frames_ = 0;
  bool begun_ = false;
};

void CameraWorker::state(CameraState s) {
  CameraMsg m;
  m.kind = CameraMsg::Kind::State;
  m.state = s;
  m.t_ns = monotonic_ns() - sh_.t0_mono_ns;
  push_camera(sh_, m);
}

void CameraWorker::drain_tracks() {
  while (estimator_.finished_count() > 0) {
    CameraMsg m;
    m.kind = CameraMsg::Kind::Track;
    m.track = estimator_.finished(0);
    m.t_ns = m.track.t_end_ns;
    push_camera(sh_, m);
    estimator_.pop_finished();
  }
}

// Camera lost (or never there): one fault per loss, tracks ended, the speed falls back.
void CameraWorker::go_down(const char* why) {
  if (up_ || !fault_reported_) {
    sh_.counters.camera_faults.fetch_add(1, std::memory_order_relaxed);
    log_line("camera %s: %s (speed fallback until it is back)", cs_.camera->name(), why);
    fault_reported_ = true;
  }
  up_ = false;
  sh_.counters.camera_up.store(false);
  if (estimator_ready_) {
    estimator_.flush();
    drain_tracks();
    estimator_.reset();
  }
  state(CameraState::Missing);
}

/// The estimator is sized for the frames the camera really delivers. @return false on a
/// configuration error (restarting does not help).
bool CameraWorker::configure_estimator() {
  avc::vision::VisionConfig v = cs_.vision;
  v.frame_width = cs_.camera->width();
  v.frame_height = cs_.camera->height();
  if (cs_.roi_whole_frame) v.roi = avc::vision::RoiRect{0, 0, v.frame_width, v.frame_height};
  if (estimator_.configure(v) != Status::Ok) {
    log_line("camera: speed estimator: %s", estimator_.last_error());
    return false;
  }
  estimator_ready_ = true;
  return true;
}

CameraWorker::Open CameraWorker::open_camera() {
  if (monotonic_ns() < next_try_mono_) {
    avc::hal::sleep_ns(50 * kNsPerMs);
    return Open::Retry;
  }
  Status s = cs_.camera->configure(cs_.width, cs_.height, cs_.format);
  if (s == Status::Ok && (frame_.width() != cs_.camera->width() || frame_.height() != cs_.camera->height()))
    s = frame_.allocate(cs_.camera->width(), cs_.camera->height());
  if (s == Status::Ok && !estimator_ready_ && !configure_estimator()) {
    sh_.fatal.store(true);
    return Open::Fail;
  }
  if (s == Status::Ok) s = cs_.camera->start();
  if (s != Status::Ok) {
    if (cs_.replay) {
      log_line("camera %s: %s", cs_.camera->name(), cs_.camera->last_error());
      return Open::Fail;
    }
    go_down(cs_.camera->last_error());
    next_try_mono_ = monotonic_ns() + 2000 * kNsPerMs;
    return Open::Retry;
  }
  configured_ = true;
  if (sh_.recorder) sh_.recorder->configure_frames(frame_.width(), frame_.height());
  last_frame_mono_ = monotonic_ns();
  return Open::Streaming;
}

bool CameraWorker::on_grab_error() {
  if (cs_.replay) {
    log_line("camera %s: %s", cs_.camera->name(), cs_.camera->last_error());
    return false;
  }
  go_down(cs_.camera->last_error());
  (void)cs_.camera->stop();
  configured_ = false;
  next_try_mono_ = monotonic_ns() + 1000 * kNsPerMs;
  return true;
}

bool CameraWorker::estimate(const avc::vision::GrayFrame& gf, avc::vision::FrameResult* fr) {
  Status ps = Status::Ok;
  try {  // OpenCV asserts throw cv::Exception; they should not fire (validated sizes)
    ps = estimator_.process(gf, fr);
  } catch (const std::exception& e) {
    log_line("camera: speed estimator: %s", e.what());
    ps = Status::InvalidArgument;
  }
  if (ps != Status::Ok) {
    sh_.counters.camera_faults.fetch_add(1, std::memory_order_relaxed);
    return false;
  }
  return true;
}

// The active tracks' measurements of this frame, before its frame time: a pass is answered as
// soon as its window is covered, without waiting for the track to finish.
void CameraWorker::push_samples(std::int64_t t_ns) {
  for (std::size_t i = 0; i < estimator_.active_tracks(); ++i) {
    const avc::vision::TrackView tv = estimator_.track(i);
    if (!std::isfinite(tv.measured_mps)) continue;
    CameraMsg sm;
    sm.kind = CameraMsg::Kind::Sample;
    sm.t_ns = t_ns;
    sm.track_id = tv.id;
    sm.sample.t_ns = estimator_.measurement_t_ns();  // mid-interval: what the displacement measures
    sm.sample.measured_mps = tv.measured_mps;
    sm.sample.kalman_mps = tv.kalman_mps;
    sm.sample.mean_mps = tv.mean_mps;
    push_camera(sh_, sm);
  }
}

void CameraWorker::count_warmup() {
  if (!begun_ && sh_.hooks && sh_.hooks->begin && frames_ > static_cast<std::uint64_t>(cs_.vision.warmup_frames) + 5) {
    sh_.hooks->begin();  // warm-up: background model trained, first tracks made
    begun_ = true;
  } else if (begun_ && sh_.result) {
    ++sh_.result->frames_measured;
  }
}

/// A grabbed frame: recorded, counted, through the estimator, its results into the queue.
void CameraWorker::on_frame() {
  last_frame_mono_ = monotonic_ns();
  if (sh_.recorder) {
    const std::uint64_t a0 = begun_ ? sh_.hooks->count() : 0;
    sh_.recorder->on_frame(frame_.data(), frame_.stride(), frame_.width(), frame_.height(),
                           static_cast<std::int64_t>(frame_.t_ns) + sh_.t0_mono_ns, frame_.index);
    if (begun_ && sh_.result) sh_.result->allocs_frame_hook += sh_.hooks->count() - a0;
  }
  ++frames_;
  sh_.counters.frames.fetch_add(1, std::memory_order_relaxed);
  if (!up_) {
    up_ = true;
    sh_.counters.camera_up.store(true);
    state(CameraState::Ok);
  }
  avc::vision::GrayFrame gf;
  gf.data = frame_.data();
  gf.width = frame_.width();
  gf.height = frame_.height();
  gf.stride = frame_.stride();
  gf.t_ns = static_cast<std::int64_t>(frame_.t_ns);
  gf.index = frame_.index;
  avc::vision::FrameResult fr;
  if (!estimate(gf, &fr)) return;
  drain_tracks();
  push_samples(gf.t_ns);
  CameraMsg m;
  m.kind = CameraMsg::Kind::FrameTime;
  m.t_ns = gf.t_ns;
  m.state = fr.state == avc::vision::FrameState::Dark ? CameraState::Dark : CameraState::Ok;
  push_camera(sh_, m);
  count_warmup();
}

void CameraWorker::finish() {
  if (begun_ && sh_.result) sh_.result->allocs_camera = sh_.hooks->count();
  if (estimator_ready_) {
    estimator_.flush();
    drain_tracks();
  }
  (void)cs_.camera->stop();
  CameraMsg end;
  end.kind = CameraMsg::Kind::End;
  end.t_ns = monotonic_ns() - sh_.t0_mono_ns;
  push_camera(sh_, end);
  sh_.counters.camera_up.store(false);
  sh_.camera_done.store(true);
}

void CameraWorker::run() {
  while (!sh_.stop.load()) {
    if (!configured_) {
      const Open o = open_camera();
      if (o == Open::Fail) break;
      if (o == Open::Retry) continue;
    }
    const Status g = cs_.camera->grab_into(frame_, 100);
    if (g == Status::Timeout) {
      if (!cs_.replay && monotonic_ns() - last_frame_mono_ > cs_.fault_timeout_ms * kNsPerMs &&
          (up_ || !fault_reported_))
        go_down("no frame within camera.fault_timeout_ms");
      continue;
    }
    if (g == Status::Closed && cs_.replay) break;  // end of the frame file
    if (g != Status::Ok) {
      if (!on_grab_error()) break;
      continue;
    }
    on_frame();
  }
  finish();
}

}  // namespace

void camera_thread(Shared& sh, CameraSetup& cs) {
  CameraWorker worker(sh, cs);
  worker.run();
}

}  // namespace avcd::rt
#endif
