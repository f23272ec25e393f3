#include "compiler.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>

#include "avc/bow/tfidf.hpp"
#include "avc/bow/vocabulary.hpp"
#include "avc/cloud/vehicle.hpp"
#include "avc/pipeline/front_end_params.hpp"
#include "avc/pipeline/geometry_features.hpp"
#include "kmeans.hpp"
#include "reject_threshold.hpp"
#include "svm_train.hpp"

namespace avc::tools {

namespace {

/// Per-dimension scaling (offset, scale): x' = (x - offset) * scale (float, as on the device).
void standard_scaling(const std::vector<std::vector<float>>& rows, std::size_t first, std::size_t dims, bool enabled,
                      std::vector<float>* pairs) {
  const std::size_t n = rows.size();
  for (std::size_t j = 0; j < dims; ++j) {
    double mean = 0.0, var = 0.0;
    for (const auto& r : rows) mean += r[first + j];
    mean /= static_cast<double>(n);
    for (const auto& r : rows) var += (r[first + j] - mean) * (r[first + j] - mean);
    const double sd = std::sqrt(var / static_cast<double>(n));
    pairs->push_back(static_cast<float>(mean));
    pairs->push_back(enabled && sd > 1e-9 ? static_cast<float>(1.0 / sd) : 0.f);
  }
}

/// The default head's reject threshold: by hand, or from the chosen SVM's out-of-fold decisions.
/// The CV decisions are the SVM's, so another default head gets 0 unless set by hand.
RejectChoice choose_reject_threshold(const SvmResult& svm, const BuildOptions& opt) {
  RejectChoice r;
  if (opt.min_confidence >= 0.f) {
    r = reject_at(svm.cv_decisions, opt.min_confidence);
    std::fprintf(stderr, "reject: min_confidence %.4f (by hand): CV coverage %.4f, precision %.4f\n",
                 static_cast<double>(r.min_confidence), r.coverage, r.precision);
  } else if (opt.default_head != model::Head::Svm) {
    r = reject_at(svm.cv_decisions, 0.f);
    std::fprintf(stderr,
                 "reject: no CV threshold for the %s head (the CV confidences are the SVM's): 0, never reject\n",
                 model::to_string(opt.default_head));
  } else {
    r = choose_min_confidence(svm.cv_decisions, opt.target_precision);
    std::fprintf(stderr, "reject: min_confidence %.4f: CV coverage %.4f, precision %.4f (target %.4f%s)\n",
                 static_cast<double>(r.min_confidence), r.coverage, r.precision, opt.target_precision,
                 r.reached ? "" : ", NOT reached: the most precise threshold");
  }
  return r;
}

/// The usable training vehicles and their classes, shared by the steps of build_model().
struct Training {
  std::vector<const Sample*> samples;
  std::vector<int> class_ids;    // model class -> global class, in global order
  std::vector<int> model_class;  // global class -> model class (-1: absent)
  std::size_t C = 0, K = 0;
  int class_of(const Sample* s) const { return model_class[static_cast<std::size_t>(s->class_id)]; }
};

std::string pick_samples(const std::vector<Sample>& all, const BuildOptions& opt, Training* t) {
  for (const Sample& s : all) {
    if (s.ok) t->samples.push_back(&s);
  }
  if (t->samples.size() < 2) return "fewer than 2 usable training vehicles";
  // Model classes: those present, in global order.
  for (int c = 0; c < kNumClasses; ++c) {
    if (std::any_of(t->samples.begin(), t->samples.end(), [c](const Sample* s) { return s->class_id == c; })) {
      t->class_ids.push_back(c);
    }
  }
  t->model_class.assign(kNumClasses, -1);
  for (std::size_t i = 0; i < t->class_ids.size(); ++i)
    t->model_class[static_cast<std::size_t>(t->class_ids[i])] = static_cast<int>(i);
  t->C = t->class_ids.size();
  t->K = opt.vocab;
  return "";
}

/// 1. Vocabulary: k-means++ with restarts on a seeded sample of all FPFH descriptors.
/// *m: the number of descriptors sampled.
std::string train_vocabulary(const Training& t, const BuildOptions& opt, KMeansResult* km, std::size_t* m_out) {
  const std::size_t K = t.K;
  std::size_t total = 0;
  for (const Sample* s : t.samples) total += s->desc.fpfh.size() / 33;
  if (total < K) return "only " + std::to_string(total) + " FPFH descriptors for a vocabulary of " + std::to_string(K);
  std::vector<std::uint32_t> pick(total);
  for (std::size_t i = 0; i < total; ++i) pick[i] = static_cast<std::uint32_t>(i);
  SplitMix64 rng(opt.seed);
  const std::size_t m = std::min(total, opt.kmeans_samples);
  for (std::size_t i = 0; i < m; ++i) std::swap(pick[i], pick[i + rng.below(total - i)]);  // partial Fisher-Yates
  pick.resize(m);
  std::sort(pick.begin(), pick.end());
  std::vector<float> data;
  data.reserve(m * 33);
  std::size_t g = 0, next = 0;
  for (const Sample* s : t.samples) {
    const std::size_t nd = s->desc.fpfh.size() / 33;
    for (std::size_t d = 0; d < nd && next < m; ++d, ++g) {
      if (pick[next] == g) {
        data.insert(data.end(), s->desc.fpfh.begin() + static_cast<std::ptrdiff_t>(d * 33),
                    s->desc.fpfh.begin() + static_cast<std::ptrdiff_t>((d + 1) * 33));
        ++next;
      }
    }
  }
  KMeansOptions ko;
  ko.k = K;
  ko.seed = opt.seed;
  ko.restarts = opt.restarts;
  ko.max_iterations = opt.kmeans_iterations;
  std::fprintf(stderr, "k-means: K = %zu on %zu of %zu descriptors, %d restarts (seed %llu)\n", K, m, total,
               opt.restarts, static_cast<unsigned long long>(opt.seed));
  const auto t0 = std::chrono::steady_clock::now();
  int last_r = -1;
  *km = kmeans(data, ko, [&](int r, int it, double inertia) {
    if (r != last_r || it % 10 == 0) {
      std::fprintf(stderr, "  restart %d/%d iteration %2d inertia %.6g (%.0f s)\n", r + 1, opt.restarts, it, inertia,
                   std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
      last_r = r;
    }
  });
  if (km->centres.size() != K * 33) return "k-means failed";
  std::fprintf(stderr, "k-means: best restart %d, inertia %.6g\n", km->best_restart + 1, km->inertia);
  *m_out = m;
  return "";
}

/// 2. Words by the device's own KD-tree; document frequencies; idf (eq. 2) into out->idf; the
/// tf-idf vector of every training vehicle.
std::string tfidf_vectors(const Training& t, const KMeansResult& km, model::ModelData* out,
                          std::vector<std::vector<float>>* tfidf) {
  const std::size_t K = t.K;
  bow::Vocabulary vocab;
  vocab.reserve(K);
  if (vocab.load(km.centres) != Status::Ok) return "vocabulary load failed";
  std::vector<std::vector<std::uint32_t>> counts(t.samples.size(), std::vector<std::uint32_t>(K, 0));
  std::vector<std::uint32_t> df(K, 0);
  for (std::size_t i = 0; i < t.samples.size(); ++i) {
    const auto& f = t.samples[i]->desc.fpfh;
    for (std::size_t d = 0; d < f.size() / 33; ++d) ++counts[i][vocab.nearest(&f[d * 33])];
    for (std::size_t w = 0; w < K; ++w) df[w] += counts[i][w] > 0 ? 1u : 0u;
  }
  const auto N = static_cast<std::uint32_t>(t.samples.size());
  out->idf.resize(K);
  for (std::size_t w = 0; w < K; ++w) out->idf[w] = bow::idf_weight(N, df[w]);
  tfidf->assign(t.samples.size(), std::vector<float>(K));
  for (std::size_t i = 0; i < t.samples.size(); ++i) bow::tfidf_histogram(counts[i], out->idf, (*tfidf)[i]);
  return "";
}

/// 3. Inverted index (seed 000 §2.4): word -> (target, weight), weights = L2-normalised tf-idf
///    of a training vehicle, or the L2-normalised mean of a class's normalised vectors.
void build_inverted_index(const Training& t, const std::vector<std::vector<float>>& tfidf, const BuildOptions& opt,
                          model::ModelData* out) {
  const std::size_t C = t.C, K = t.K;
  std::vector<std::vector<float>> unit = tfidf;
  for (auto& u : unit) (void)bow::l2_normalize(u);
  std::vector<std::vector<float>> target_vec;
  out->vote_target_kind = opt.vote_targets;
  if (opt.vote_targets == model::VoteTargetKind::Class) {
    target_vec.assign(C, std::vector<float>(K, 0.f));
    std::vector<std::vector<double>> sum(C, std::vector<double>(K, 0.0));
    for (std::size_t i = 0; i < t.samples.size(); ++i) {
      const auto c = static_cast<std::size_t>(t.class_of(t.samples[i]));
      for (std::size_t w = 0; w < K; ++w) sum[c][w] += unit[i][w];
    }
    for (std::size_t c = 0; c < C; ++c) {
      for (std::size_t w = 0; w < K; ++w) target_vec[c][w] = static_cast<float>(sum[c][w]);
      (void)bow::l2_normalize(target_vec[c]);
      out->targets.push_back(static_cast<std::uint32_t>(c));
    }
  } else {
    target_vec = unit;
    for (const Sample* s : t.samples) out->targets.push_back(static_cast<std::uint32_t>(t.class_of(s)));
  }
  out->index_offsets.push_back(0);
  for (std::size_t w = 0; w < K; ++w) {
    for (std::size_t tv = 0; tv < target_vec.size(); ++tv) {
      if (target_vec[tv][w] > 0.f) out->postings.push_back({static_cast<std::uint32_t>(tv), target_vec[tv][w]});
    }
    out->index_offsets.push_back(static_cast<std::uint32_t>(out->postings.size()));
  }
}

/// What the classifier step chose.
struct ClassifierChoice {
  model::GeomLayout layout = model::GeomLayout::None;
  SvmResult svm;
  std::array<float, 3> block_weights{};
};

/// 4. Feature vectors [tf-idf | VFH | geometry], per-dimension standardisation, SVM (C and the
///    block weights by cross-validation); the scaling into out.
std::string train_classifier(const Training& t, const std::vector<std::vector<float>>& tfidf, const BuildOptions& opt,
                             model::ModelData* out, ClassifierChoice* choice) {
  const std::size_t C = t.C, K = t.K;
  const auto& samples = t.samples;
  model::GeomLayout layout = opt.geom_layout;
  if (layout == model::GeomLayout::None) {
    layout = opt.source == CloudSource::FrontEnd ? model::GeomLayout::Silhouette : geometry_layout(opt.source);
  }
  if (opt.source == CloudSource::Pcd && layout != model::GeomLayout::LwhProfile) {
    return "PCD clouds have no front-end measurements: use the cloud geometry layout";
  }
  choice->layout = layout;
  const std::size_t G = geometry_for(layout, samples[0]->geometry, samples[0]->desc.keypoint_xyz).size();
  std::vector<std::vector<float>> raw(samples.size());
  for (std::size_t i = 0; i < samples.size(); ++i) {
    raw[i] = tfidf[i];
    raw[i].insert(raw[i].end(), samples[i]->desc.vfh.begin(), samples[i]->desc.vfh.end());
    const std::vector<float> g = geometry_for(layout, samples[i]->geometry, samples[i]->desc.keypoint_xyz);
    raw[i].insert(raw[i].end(), g.begin(), g.end());
  }
  out->scaling_kind = model::ScalingKind::Standard;
  std::vector<float> base_fs, base_gs;
  standard_scaling(raw, 0, K, opt.use_tfidf, &base_fs);
  standard_scaling(raw, K, model::kVfhDims, opt.use_vfh, &base_fs);
  standard_scaling(raw, K + model::kVfhDims, G, opt.use_geometry, &base_gs);
  std::vector<int> y(samples.size());
  for (std::size_t i = 0; i < samples.size(); ++i) y[i] = t.class_of(samples[i]);
  SvmTrainOptions so;
  so.seed = opt.seed;
  so.folds = opt.folds;
  if (!opt.c_grid.empty()) so.c_grid = opt.c_grid;
  bool have = false;
  for (const std::array<float, 3>& w : opt.block_weights) {
    // Scaling pairs (offset, scale * block weight); x' = (x - offset) * scale in float, as on the device.
    std::vector<float> fs = base_fs, gs = base_gs;
    for (std::size_t j = 0; j < K + model::kVfhDims; ++j) fs[2 * j + 1] *= j < K ? w[0] : w[1];
    for (std::size_t j = 0; j < G; ++j) gs[2 * j + 1] *= w[2];
    std::vector<std::vector<float>> x(samples.size(), std::vector<float>(K + model::kVfhDims + G));
    for (std::size_t i = 0; i < samples.size(); ++i) {
      for (std::size_t j = 0; j < K + model::kVfhDims; ++j) x[i][j] = (raw[i][j] - fs[2 * j]) * fs[2 * j + 1];
      for (std::size_t j = 0; j < G; ++j) {
        const std::size_t k = K + model::kVfhDims + j;
        x[i][k] = (raw[i][k] - gs[2 * j]) * gs[2 * j + 1];
      }
    }
    if (opt.block_weights.size() > 1) {
      std::fprintf(stderr, "block weights tf-idf %g, VFH %g, geometry %g:\n", static_cast<double>(w[0]),
                   static_cast<double>(w[1]), static_cast<double>(w[2]));
    }
    SvmResult r = train_svm(x, y, static_cast<int>(C), so,
                            [](const std::string& l) { std::fprintf(stderr, "  %s\n", l.c_str()); });
    if (!have || r.cv_macro > choice->svm.cv_macro + 1e-12) {
      choice->svm = std::move(r);
      choice->block_weights = w;
      out->feature_scale = fs;
      out->geom_scale = gs;
      have = true;
    }
  }
  const std::array<float, 3>& best_w = choice->block_weights;
  if (opt.block_weights.size() > 1) {
    std::fprintf(stderr, "chose block weights tf-idf %g, VFH %g, geometry %g, C = %g (CV macro %.4f)\n",
                 static_cast<double>(best_w[0]), static_cast<double>(best_w[1]), static_cast<double>(best_w[2]),
                 choice->svm.c, choice->svm.cv_macro);
  }
  out->svm_weights = choice->svm.weights;
  out->svm_bias = choice->svm.bias;
  out->softmax_temperature = choice->svm.softmax_temperature;
  return "";
}

/// 5. VFH database (seed 000's global method), optionally capped per class in dataset order.
void fill_vfh_database(const Training& t, const BuildOptions& opt, model::ModelData* out) {
  std::vector<std::uint32_t> per_class(t.C, 0);
  for (const Sample* s : t.samples) {
    const auto c = static_cast<std::size_t>(t.class_of(s));
    if (opt.vfh_db_per_class && per_class[c] >= opt.vfh_db_per_class) continue;
    ++per_class[c];
    out->vfh_database.insert(out->vfh_database.end(), s->desc.vfh.begin(), s->desc.vfh.end());
    out->vfh_labels.push_back(static_cast<std::uint32_t>(c));
  }
}

/// 6. The training parameters that produced the model (`train.*`, docs/model-format.md).
bool record_training(const Training& t, const BuildOptions& opt, const KMeansResult& km, std::size_t m,
                     const ClassifierChoice& choice, const RejectChoice& reject, model::ModelData* out) {
  const auto N = static_cast<std::uint32_t>(t.samples.size());
  const SvmResult& svm = choice.svm;
  const std::array<float, 3>& best_w = choice.block_weights;
  bool ok = true;
  ok &= out->params.add_u32("train.seed", static_cast<std::uint32_t>(opt.seed));
  ok &= out->params.add_i32("train.dataset_seed", static_cast<std::int32_t>(opt.dataset_seed));
  ok &= out->params.add_u32("train.source", static_cast<std::uint32_t>(opt.source));
  ok &= out->params.add_u32("train.vehicles", N);
  ok &= out->params.add_u32("train.kmeans_restarts", static_cast<std::uint32_t>(opt.restarts));
  ok &= out->params.add_u32("train.kmeans_samples", static_cast<std::uint32_t>(m));
  ok &= out->params.add_u32("train.kmeans_best", static_cast<std::uint32_t>(km.best_restart));
  ok &= out->params.add_f32("train.kmeans_inertia", static_cast<float>(km.inertia));
  ok &= out->params.add_u32("train.svm_folds", static_cast<std::uint32_t>(opt.folds));
  ok &= out->params.add_f32("train.svm_c", static_cast<float>(svm.c));
  ok &= out->params.add_f32("train.svm_cv_macro", static_cast<float>(svm.cv_macro));
  ok &= out->params.add_f32("train.svm_cv_acc", static_cast<float>(svm.cv_accuracy));
  ok &= out->params.add_u32("train.blocks",
                            (opt.use_tfidf ? 1u : 0u) | (opt.use_vfh ? 2u : 0u) | (opt.use_geometry ? 4u : 0u));
  ok &= out->params.add_f32("train.w_tfidf", best_w[0]);
  ok &= out->params.add_f32("train.w_vfh", best_w[1]);
  ok &= out->params.add_f32("train.w_geometry", best_w[2]);
  ok &= out->params.add_u32("train.geom_layout", static_cast<std::uint32_t>(choice.layout));
  ok &= out->params.add_f32("train.reject_target", static_cast<float>(opt.target_precision));
  ok &= out->params.add_u32("train.reject_by_hand", opt.min_confidence >= 0.f ? 1u : 0u);
  ok &= out->params.add_f32("train.reject_cv_cover", static_cast<float>(reject.coverage));
  ok &= out->params.add_f32("train.reject_cv_prec", static_cast<float>(reject.precision));
  // The sparsest sampling the model was trained on (docs/deploy.md, "Link budget"): avcd warns
  // when the configured link gives fewer cross-sections per metre at lane.max_speed_kmh.
  float min_xsec = 0.f;
  for (const Sample* s : t.samples)
    if (s->xsec_per_m > 0.f && (min_xsec == 0.f || s->xsec_per_m < min_xsec)) min_xsec = s->xsec_per_m;
  if (min_xsec > 0.f) ok &= out->params.add_f32(pipeline::kTrainMinCrossSectionsPerM, min_xsec);
  return ok;
}

}  // namespace

std::string build_model(const std::vector<Sample>& all, const BuildOptions& opt, const features::DescriptorConfig& desc,
                        const cloud::FrontEndConfig& fe, model::ModelData* out) {
  Training t;
  if (std::string e = pick_samples(all, opt, &t); !e.empty()) return e;
  KMeansResult km;
  std::size_t m = 0;
  if (std::string e = train_vocabulary(t, opt, &km, &m); !e.empty()) return e;
  std::vector<std::vector<float>> tfidf;
  if (std::string e = tfidf_vectors(t, km, out, &tfidf); !e.empty()) return e;
  build_inverted_index(t, tfidf, opt, out);
  ClassifierChoice choice;
  if (std::string e = train_classifier(t, tfidf, opt, out, &choice); !e.empty()) return e;
  const RejectChoice reject = choose_reject_threshold(choice.svm, opt);
  out->min_confidence = reject.min_confidence;
  fill_vfh_database(t, opt, out);

  // Header fields, the front end's and descriptors' parameters, the training's.
  out->model_id = opt.model_id.empty() ? "avc-k" + std::to_string(t.K) + "-s" + std::to_string(opt.seed) : opt.model_id;
  out->class_ids = t.class_ids;
  out->vocab_size = static_cast<std::uint32_t>(t.K);
  out->vocabulary = km.centres;
  out->geom_layout = choice.layout;
  out->geom_profile_bins = static_cast<std::uint32_t>(cloud::kHeightProfileBins);
  out->default_head = opt.default_head;
  out->vfh_knn = std::min<std::uint32_t>(opt.vfh_knn, static_cast<std::uint32_t>(out->vfh_labels.size()));
  out->train_vehicles = static_cast<std::uint32_t>(t.samples.size());
  if (!pipeline::describe_front_end(desc, fe, &out->params)) return "too many parameters";
  if (!record_training(t, opt, km, m, choice, reject, out)) return "too many parameters";
  return "";
}

}  // namespace avc::tools
