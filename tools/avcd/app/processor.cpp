#include "processor.hpp"

#include <unistd.h>

#include <cerrno>
#include <cinttypes>
#include <span>

#include "session_recorder.hpp"

namespace avcd::rt {
namespace {

using avc::Status;
using avc::hal::monotonic_ns;

bool write_all_fd(int fd, const char* p, std::size_t n) {
  while (n > 0) {
    const ssize_t w = ::write(fd, p, n);
    if (w < 0 && errno == EINTR) continue;
    if (w <= 0) return false;
    p += w;
    n -= static_cast<std::size_t>(w);
  }
  return true;
}

}  // namespace

void GpioOut::flush_log() {
  if (!fake || !log) return;
  const auto ch = fake->changes();
  for (; logged < ch.size(); ++logged) {
    const auto& c = ch[logged];
    std::fprintf(log, "gpio t=%.6f %s offset=%u %s\n", static_cast<double>(c.t_ns) * 1e-9,
                 avc::hal::gpio_role_name(c.role), c.offset, c.active ? "active" : "inactive");
  }
  if (ch.size() > 3000) {  // keep the fake's fixed storage from filling up
    fake->clear_changes();
    logged = 0;
  }
  std::fflush(log);
}

bool Processor::drain_camera() {
  bool any = false;
  while (CameraMsg* m = sh_.camera_q.front()) {
    any = true;
    if (camera_feed_ != nullptr) {
      switch (m->kind) {
        case CameraMsg::Kind::FrameTime:
          camera_feed_->note_frame_time(m->t_ns);
          if (m->state != camera_feed_->camera_state()) camera_feed_->note_camera_state(m->state, m->t_ns);
          break;
        case CameraMsg::Kind::Sample: camera_feed_->add_sample(m->track_id, m->sample); break;
        case CameraMsg::Kind::Track: camera_feed_->add_track(m->track); break;
        case CameraMsg::Kind::State: camera_feed_->note_camera_state(m->state, m->t_ns); break;
        case CameraMsg::Kind::End:
          camera_ended_ = true;
          camera_feed_->note_camera_state(avc::speed::CameraState::Missing, m->t_ns);
          break;
      }
    }
    sh_.camera_q.pop();
  }
  return any;
}

/// A pass the pipeline dropped (InvalidArgument: no usable speed; Mismatch: too short at its
/// speed): logged (counted by the front end; publish() reports every kind of drop).
void Processor::note_discarded(Status why, double q0_s, double q1_s) {
  log_line("vehicle in the scan plane %.3f-%.3f s discarded: %s", q0_s, q1_s,
           why == Status::Mismatch ? "shorter than front_end.min_length_m at its speed" : "no usable speed");
}

/// Vehicles the front end dropped when they ended, before they were pending (below
/// front_end.min_scans / min_points / min_height_m, or no free buffer): logged (publish()
/// counts them as discarded like the others, so that vehicles = events + discarded + pending).
void Processor::note_rejected_at_end() {
  avc::cloud::VehicleFrontEnd::RejectedPass r;
  if (!pipe_.take_rejected(&r)) return;
  if (r.why == avc::cloud::VehicleFrontEnd::RejectedPass::Why::TooSmall) {
    log_line(
        "vehicle in the scan plane %.3f-%.3f s discarded: below front_end.min_scans, min_points or "
        "min_height_m (%u occupied scans, %llu foreground points, %.2f m high)",
        static_cast<double>(r.t_start_ns) * 1e-9, static_cast<double>(r.t_end_ns) * 1e-9, r.occupied_scans,
        static_cast<unsigned long long>(r.fg_points), static_cast<double>(r.max_height_m));
  } else {
    log_line(
        "vehicle in the scan plane %.3f-%.3f s discarded: front_end.max_pending_vehicles completed vehicles "
        "were waiting",
        static_cast<double>(r.t_start_ns) * 1e-9, static_cast<double>(r.t_end_ns) * 1e-9);
  }
}

bool Processor::emit_ready(bool final_pass) {
  bool any = false;
  while (pipe_.pending() > 0) {
    const avc::speed::PassQuery& q = *pipe_.peek_pending();
    // A streaming source's answer (the camera's) is final once it has processed frames past the
    // pass, or once the source is gone.
    if (!final_pass && !camera_ended_ && !source_.ready(q)) break;
    const double q0_s = static_cast<double>(q.t_start_ns) * 1e-9;
    const double q1_s = static_cast<double>(q.t_end_ns) * 1e-9;
    const std::int64_t closed = pipe_.closed_rx_ns();
    avc::pipeline::Event e;
    const std::int64_t t_begin = monotonic_ns();
    const bool answered = source_.pass_speed(q, &pass_) == Status::Ok;
    const Status s = pipe_.next_event(answered ? &pass_ : nullptr, &e);
    e.compute_ms = static_cast<float>(static_cast<double>(monotonic_ns() - t_begin) * 1e-6);
    if (s == Status::InvalidArgument || s == Status::Mismatch) {
      note_discarded(s, q0_s, q1_s);
      continue;
    }
    if (s != Status::Ok) break;
    e.latency_ms = static_cast<float>(static_cast<double>(monotonic_ns() - closed) * 1e-6);
    emit(e);
    any = true;
  }
  commit_group();  // the events ready now: one group, one fdatasync
  return any;
}

void Processor::emit(avc::pipeline::Event& e) {
  latency_.add(e.latency_ms);
  e.seq = next_seq_++;  // never reused, even when the append fails (the line may be on disk)
  Staged& g = group_[n_group_++];
  g.toll_code = avc::pipeline::apply_toll_scheme(toll_, &e);  // 0: no scheme
  g.e = e;
  g.n = avc::pipeline::format_event_json(e, g.line);
  g.written = g.n == 0              ? Status::Overflow
              : log_.path().empty() ? Status::Ok
                                    : log_.write(std::span<const char>(g.line.data(), g.n));
  if (mode_.sink != nullptr || n_group_ == group_.size()) commit_group();
}

void Processor::commit_group() {
  if (n_group_ == 0) return;
  const Status synced = log_.path().empty() ? Status::Ok : log_.sync();  // one fdatasync for the group
  for (std::size_t i = 0; i < n_group_; ++i)
    report(group_[i], group_[i].written == Status::Ok ? synced : group_[i].written);
  n_group_ = 0;
}

/// After the sync that covered the event's line (s: its outcome).
void Processor::report(const Staged& g, Status s) {
  const avc::pipeline::Event& e = g.e;
  const std::uint8_t toll_code = g.toll_code;
  if (s == Status::Ok) {
    sh_.counters.events.fetch_add(1, std::memory_order_relaxed);
    sh_.logged_seq.store(e.seq, std::memory_order_release);  // the uplink may send it now
    // Reported only once on stable storage.
    if (cfg_.events.echo_stdout) (void)write_all_fd(STDOUT_FILENO, g.line.data(), g.n);
  } else {
    sh_.counters.event_log_errors.fetch_add(1, std::memory_order_relaxed);
    std::fprintf(stderr, "avcd: event %" PRIu64 " NOT written to %s: %s\n", e.id, log_.path().c_str(),
                 log_.last_error());
  }
  if (mode_.sink != nullptr) mode_.sink->on_vehicle(pipe_.last_vehicle(), e);  // after the log
  if (gpio_.gpio) {
    // Class code = class id + 1; 0 = unknown (still strobed: a vehicle passed).
    std::uint32_t code = e.class_id >= 0 ? static_cast<std::uint32_t>(e.class_id + 1) : 0u;
    if (cfg_.gpio.code == "toll") code = toll_code;  // gpio.code = toll: the toll class's code
    gpio_.check(gpio_.gpio->publish_class(code, gpio_now()));
  }
  ++events_;
  if (!begun_ && sh_.hooks && sh_.hooks->begin) {
    sh_.hooks->begin();  // warm-up: the first vehicle (descriptor workspace, stdio buffers)
    begun_ = true;
  } else if (begun_ && sh_.result) {
    ++sh_.result->events_measured;
  }
}

void Processor::update_gpio() {
  if (!gpio_.gpio) return;
  const std::uint64_t t = gpio_now();
  const bool present = pipe_.vehicle_present();
  if (present != gpio_.present) {
    gpio_.present = present;
    if (cfg_.gpio.hw.vehicle_present_line >= 0) gpio_.check(gpio_.gpio->set_vehicle_present(present, t));
  }
  const bool camera_fault = cfg_.gpio.fault_on_camera && cfg_.camera.enabled && !sh_.counters.camera_up.load();
  const bool fault =
      (!mode_.replay && !sh_.counters.serial_up.load()) || log_.errors() > log_errors_at_start_ || camera_fault;
  if (fault != gpio_.fault) {
    gpio_.fault = fault;
    if (cfg_.gpio.hw.fault_line >= 0) gpio_.check(gpio_.gpio->set_fault(fault, t));
  }
  gpio_.check(gpio_.gpio->poll(t));
  gpio_.flush_log();
}

void Processor::publish() {
  constexpr auto r = std::memory_order_relaxed;
  const auto& fs = pipe_.front_end_stats();
  const auto& ps = pipe_.stats();
  sh_.counters.vehicles.store(fs.vehicles_started, r);
  // Every segmented vehicle that gave no event: too small to be one (min_scans, min_points,
  // min_height_m), no free buffer, no usable speed, or too short at its speed.
  sh_.counters.vehicles_discarded.store(
      fs.vehicles_rejected_small + fs.vehicles_dropped_busy + fs.vehicles_no_speed + fs.vehicles_rejected_short, r);
  sh_.counters.truncated.store(ps.truncated, r);
  sh_.counters.rejected.store(ps.rejected, r);
  sh_.counters.speed_fallbacks.store(ps.speed_fallbacks, r);
  sh_.counters.scans_processed.store(ps.scans, r);
  sh_.counters.latency_p50_ms.store(latency_.p50_ms(), r);
  sh_.counters.latency_max_ms.store(latency_.max_ms(), r);
  sh_.counters.frame_drops.store(sh_.camera_msg_drops.load(r), r);
  sh_.counters.loop_iterations.fetch_add(1, r);
}

/// Scans: a batch per turn, so camera messages and events interleave with them. @return whether
/// any scan was taken.
bool Processor::push_scans(std::size_t max_pending) {
  bool did = false;
  for (int k = 0; k < 32; ++k) {
    // Replay as fast as possible: let the camera catch up instead of piling up pending
    // vehicles (the front end would drop them when its pending queue is full).
    if (sh_.backpressure && pipe_.pending() >= max_pending) break;
    ScanItem* s = sh_.scan_q.front();
    if (s == nullptr) break;
    // Latency starts when the closing scan arrived (live, --realtime: its receive time, so
    // queueing counts); replay as fast as possible has no arrival time: from its processing.
    const std::int64_t arrived = sh_.backpressure ? monotonic_ns() : s->rx_mono_ns;
    (void)pipe_.push_scan(s->scan, s->t_ns, arrived);
    last_data_ns_ = s->t_ns;
    note_rejected_at_end();
    sh_.scan_q.pop();
    did = true;
    if (mode_.replay) update_gpio();  // GPIO runs on data time in replay: poll at every scan
  }
  return did;
}

void Processor::finish() {
  update_gpio();
  publish();
  if (begun_ && sh_.result) sh_.result->allocs_processing = sh_.hooks->count();
  if (gpio_.gpio) {
    gpio_.gpio->close(gpio_now());
    gpio_.flush_log();
  }
  sh_.processing_done.store(true, std::memory_order_release);
}

void Processor::run() {
  log_errors_at_start_ = log_.errors();
  next_seq_ = sh_.first_seq;
  const std::size_t max_pending = pipe_.ready() ? cfg_.front_end.capacity.max_pending_vehicles : 1;
  bool flushed = false;
  for (;;) {
    bool did = drain_camera();
    did |= emit_ready(false);
    did |= push_scans(max_pending);
    const bool input_over = sh_.serial_done.load(std::memory_order_acquire) && sh_.scan_q.front() == nullptr;
    if (input_over && !flushed) {
      if (mode_.replay) {
        // End of the session: a vehicle still in the scan plane is closed. (On a stop signal
        // in live mode the vehicle is cut in half: it is dropped, not classified.)
        pipe_.flush(monotonic_ns());
        note_rejected_at_end();
      }
      flushed = true;
    }
    if (flushed) {
      // Wait for the camera only while it can still answer.
      const bool camera_over = camera_ended_ || sh_.camera_done.load() || sh_.stop.load();
      if (camera_over) {
        drain_camera();
        emit_ready(true);
      }
      if (camera_over && pipe_.pending() == 0) break;
    }
    update_gpio();
    if (sh_.recorder) sh_.recorder->note_vehicle(pipe_.vehicle_present(), monotonic_ns());
    publish();
    if (!did) avc::hal::sleep_ns(500'000);  // idle: 0.5 ms keeps the latency bound small
  }
  finish();
}

}  // namespace avcd::rt
