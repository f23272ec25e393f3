#include "avc/pipeline/vehicle_pipeline.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "avc/pipeline/front_end_params.hpp"
#include "avc/pipeline/geometry_features.hpp"

namespace avc::pipeline {
namespace {

void say(std::span<char> out, const char* text) {
  if (out.empty()) return;
  std::snprintf(out.data(), out.size(), "%s", text);
}

bool finite_or_zero(float* v) {
  if (std::isfinite(*v)) return true;
  *v = 0.f;
  return false;
}

void copy_axles(const cloud::AxleMeasurements& a, Event* out) {
  out->axles = a.axles;
  out->raised_axles = a.raised_axles;
  for (std::size_t i = 0; i < kMaxEventAxles && i < cloud::kMaxAxles; ++i) out->axle_positions_m[i] = a.positions_m[i];
  out->height_over_first_axle_m = a.height_over_first_axle_m;
}

void copy_trailer(const cloud::TrailerMeasurements& t, Event* out) {
  out->trailer = t.present;
  out->semitrailer = t.present && t.semitrailer;
  out->trailer_length_m = t.length_m;
  out->trailer_axles = t.axles;
}

}  // namespace

VehiclePipeline::VehiclePipeline() = default;
VehiclePipeline::~VehiclePipeline() = default;

Status VehiclePipeline::init(const VehiclePipelineConfig& cfg, const model::ModelView& model, const char* model_name,
                             std::span<char> message) {
  if (const Status s = reset_to(cfg, message); s != Status::Ok) return s;
  if (!model.valid()) {
    if (!message.empty()) std::snprintf(message.data(), message.size(), "model '%s': not loaded", model_name);
    return Status::InvalidArgument;
  }
  // The model must have been built with exactly this front end and these descriptors.
  model::ParamSet running;
  if (!describe_front_end(cfg.features, cfg.front_end, &running)) {
    say(message, "internal: too many front-end parameters for a ParamSet");
    return Status::Overflow;
  }
  if (const Status s = model::check_params(model, running, model_name, message); s != Status::Ok) return s;
  if (const Status s = check_model_geometry(model.info(), model_name, message); s != Status::Ok) return s;

  classifier_ = std::make_unique<bow::Classifier>(cfg.limits);
  if (const Status s = classifier_->load(model, model_name, message); s != Status::Ok) return s;
  model_ = &model;
  head_ = cfg.use_model_head ? model.info().default_head : cfg.head;
  if (std::isnan(cfg.min_confidence) || cfg.min_confidence > 1.f) {
    if (!message.empty()) {
      std::snprintf(message.data(), message.size(), "min_confidence %g outside [0, 1] (< 0: the model's)",
                    static_cast<double>(cfg.min_confidence));
    }
    return Status::InvalidArgument;
  }
  // The model's threshold was calibrated on its default head's confidences.
  if (cfg.min_confidence >= 0.f)
    min_confidence_ = cfg.min_confidence;
  else
    min_confidence_ = head_ == model.info().default_head ? model.info().min_confidence : 0.f;

  // The descriptors' input is the vehicle cloud, never larger than the front end's cap: no
  // buffer is sized beyond it (docs/avcd.md, "Memory budget").
  features::DescriptorConfig dc = cfg.features;
  dc.capacity.max_points = std::min(dc.capacity.max_points, cfg.front_end.capacity.max_points_per_vehicle);
  if (descriptors_.reserve(dc) != Status::Ok) {
    say(message, "features: invalid descriptor configuration (radius, leaf or capacities)");
    return Status::InvalidArgument;
  }
  geometry_.reserve_exact(model.info().geom_dims);
  (void)geometry_.resize(model.info().geom_dims);
  start_front_end();
  return Status::Ok;
}

Status VehiclePipeline::init_capture(const VehiclePipelineConfig& cfg, std::span<char> message) {
  if (const Status s = reset_to(cfg, message); s != Status::Ok) return s;
  classifier_.reset();
  model_ = nullptr;
  start_front_end();
  return Status::Ok;
}

Status VehiclePipeline::reset_to(const VehiclePipelineConfig& cfg, std::span<char> message) {
  say(message, "");
  front_end_.reset();
  cfg_ = cfg;
  if (const char* why = cfg.front_end.validate()) {
    if (!message.empty()) std::snprintf(message.data(), message.size(), "front end: %s", why);
    return Status::InvalidArgument;
  }
  return Status::Ok;
}

void VehiclePipeline::start_front_end() {
  vehicle_ = cloud::Vehicle(cfg_.front_end.capacity);
  front_end_ = std::make_unique<cloud::VehicleFrontEnd>(cfg_.front_end);
  next_id_ = 1;
  stats_ = {};
}

Status VehiclePipeline::push_scan(const lms200::Scan& scan, std::int64_t t_ns, std::int64_t rx_ns) {
  ++stats_.scans;
  const Status s = front_end_->push_scan(scan, t_ns, rx_ns);
  if (s != Status::Ok) ++stats_.scans_skipped;
  return s;
}

void VehiclePipeline::flush(std::int64_t rx_ns) { front_end_->flush(rx_ns); }

bool VehiclePipeline::vehicle_present() const { return front_end_->state() == cloud::SegmenterState::Active; }

Status VehiclePipeline::next_event(const speed::PassSpeed* answer, Event* out) {
  if (const Status fs = front_end_->pop_vehicle(answer, &vehicle_); fs != Status::Ok) return fs;
  const cloud::Vehicle& v = vehicle_;
  *out = Event{};
  out->id = next_id_++;
  out->t_start_s = static_cast<double>(v.t_start_ns) * 1e-9;
  out->t_end_s = static_cast<double>(v.t_end_ns) * 1e-9;
  out->speed_mps = v.measurements.speed_mps;
  out->speed_source = speed::to_string(v.speed_kind);
  out->speed_samples = v.speed_quality.samples;
  out->speed_spread_mps = v.speed_quality.spread_mps;
  out->speed_coverage = v.speed_quality.coverage;
  out->speed_doubtful = v.speed_quality.doubtful;
  out->length_m = v.measurements.length_m;
  out->width_m = v.measurements.width_m;
  out->height_m = v.measurements.height_m;
  out->n_scans = v.n_scans;
  out->n_points = static_cast<std::uint32_t>(v.points.size());
  out->truncated = v.diagnostics.truncated || v.diagnostics.points_dropped > 0;
  copy_axles(v.axles, out);
  copy_trailer(v.trailer, out);
  out->reversed = v.reversal.reversed;  // backed out of the plane (reversal.hpp)
  out->head = model_ != nullptr ? model::to_string(head_) : "none";
  out->model_id = model_ != nullptr ? model_->model_id() : "";
  if (v.speed_kind != speed::SpeedSourceKind::Camera && v.speed_kind != speed::SpeedSourceKind::Truth)
    ++stats_.speed_fallbacks;
  if (out->truncated) ++stats_.truncated;
  ++stats_.events;
  if (model_ == nullptr) {  // capture mode: the registered vehicle is the product
    out->class_id = kUnknownClass;
    return Status::Ok;
  }

  // Descriptors of the vehicle cloud, as the model compiler computes them (tools/model).
  const Status ds = descriptors_.compute(v.points.span());
  // A descriptor maximum exceeded (counted by the workspace, never written past) cuts the
  // vehicle short as a front-end maximum does: the event says so and the status line counts it.
  const features::DescriptorStats& dst = descriptors_.stats();
  if (dst.points_over_capacity > 0 || dst.keypoints_over_capacity > 0 || dst.neighbour_overflow > 0 ||
      dst.keypoint_neighbour_overflow > 0 || dst.voxel_overflow > 0 || dst.spfh_count_saturated > 0) {
    ++stats_.descriptor_capacity_hits;
    if (!out->truncated) ++stats_.truncated;
    out->truncated = true;
  }
  if (ds != Status::Ok || !descriptors_.vfh_valid()) {
    ++stats_.descriptor_failures;
    ++stats_.unclassified;
    out->class_id = kUnknownClass;
    return Status::Ok;
  }
  const features::Vfh& vfh = descriptors_.vfh();
  const Status gs =
      model_geometry(*model_, v.points.span(), descriptors_.keypoints(), &v.measurements, geometry_.span());
  bow::VehicleDescriptors in;
  in.fpfh = bow::flatten(descriptors_.fpfh());  // a view of the rows: no copy
  in.vfh = std::span<const float>(vfh.data(), vfh.size());
  in.geometry = geometry_.span();
  const Status cs = gs == Status::Ok ? classifier_->classify(in, head_, &result_) : gs;
  if (cs != Status::Ok) {
    ++stats_.classify_failures;
    ++stats_.unclassified;
    out->class_id = kUnknownClass;
    return Status::Ok;
  }
  out->best_guess_id = result_.class_id;
  out->confidence = result_.confidence;
  finite_or_zero(&out->confidence);
  if (out->confidence < min_confidence_) {
    ++stats_.rejected;  // not classifiable: for manual review, with the best guess kept
    out->class_id = kUnknownClass;
  } else {
    out->class_id = result_.class_id;
  }
  for (int c = 0; c < kNumClasses; ++c) {
    out->scores[static_cast<std::size_t>(c)] = result_.scores[static_cast<std::size_t>(c)];
    finite_or_zero(&out->scores[static_cast<std::size_t>(c)]);
  }
  return Status::Ok;
}

}  // namespace avc::pipeline
