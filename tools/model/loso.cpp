// avc-model loso: leave-one-subtype-out evaluation, and transfer to another dataset.
//
//   avc-model loso --data DIR [options]             for every subtype of a class that has at
//       least two subtypes: train without it, test on it (per-subtype and per-class recall)
//   avc-model loso --data DIR --test DIR2 [options] train on all of DIR, test on DIR2 (per
//       class and per subtype of DIR2): the transfer to shapes the model has not seen
//
// Descriptors are computed once per dataset (--features-cache); the hyperparameters (C and the
// block weights) are chosen once by cross-validation on all of DIR and then fixed: they are
// not re-tuned on the held-out subtype. docs/results.md explains the figures.
#include <algorithm>
#include <cstdio>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <set>
#include <string>
#include <vector>

#include "avc/bow/classifier.hpp"
#include "avc/model/model_view.hpp"
#include "avc/model/model_writer.hpp"
#include "avc/pipeline/geometry_features.hpp"
#include "compiler.hpp"
#include "pcl_features.hpp"

namespace avc::tools {
namespace {

const char* kLosoUsage =
    "usage: avc-model loso --data DIR [--test DIR2] [options]\n"
    "  Leave-one-subtype-out: for every subtype (index.json \"subtype\") of a class with at least\n"
    "  two subtypes, trains without it and tests on it. With --test: trains on all of DIR and\n"
    "  tests on DIR2. Hyperparameters (C, block weights) are chosen once by CV on DIR, then fixed.\n"
    "  --features core|pcl       descriptor implementation (default core: the device's, ~11x faster)\n"
    "  --features-cache FILE     descriptor cache of DIR   --test-cache FILE  the same for DIR2\n"
    "  --vocab K                 vocabulary size (default 64)\n"
    "  --seed S                  k-means / fold seed (default 1)\n"
    "  --restarts R              k-means restarts per model (default 1)\n"
    "  --c-grid a,b,...          C values for the one CV choice (default the build's grid)\n"
    "  --block-weights W|auto    as avc-model build (default 1:1:1)\n"
    "  --geometry G              silhouette|derived|measurements: geometry layout (default\n"
    "                            silhouette, as avc-model build on front-end clouds)\n"
    "  --base-subtypes           group subtypes by their base name: drop the equipment / body\n"
    "                            suffixes (_3door _5door _softtop _canopy _rollbar _rack _passenger\n"
    "                            _cargo _highroof _lowroof _bonneted), so that a held-out subtype's\n"
    "                            variants are held out with it\n"
    "  --json FILE --md FILE     write the table as JSON / markdown\n";

struct LosoArgs {
  std::string data, test, features = "core", cache, test_cache, json_path, md_path;
  bool base_subtypes = false;
  BuildOptions build;
};

bool parse_weights(std::string v, std::vector<std::array<float, 3>>* out) {
  if (v == "auto") v = "1:1:1,1:0.5:1,1:0.25:1,1:0:1,0.5:0.5:1,0.5:0.25:1,0.5:0:1,0:0.25:1,0:0:1";
  out->clear();
  for (const std::string& item : split_list(v)) {
    std::array<float, 3> w{};
    if (std::sscanf(item.c_str(), "%f:%f:%f", &w[0], &w[1], &w[2]) != 3 || w[0] < 0 || w[1] < 0 || w[2] < 0)
      return false;
    out->push_back(w);
  }
  return !out->empty();
}

/// @return -1 to go on, else the exit code.
int parse_args(int argc, char** argv, LosoArgs* a) {
  a->build.restarts = 1;
  for (int i = 1; i < argc; ++i) {
    const std::string f = argv[i];
    if (f == "--help" || f == "-h") return std::fputs(kLosoUsage, stdout), 0;
    if (f == "--base-subtypes") {
      a->base_subtypes = true;
      continue;
    }
    if (i + 1 >= argc)
      return std::fprintf(stderr, "avc-model loso: %s needs a value (or is unknown)\n%s", f.c_str(), kLosoUsage), 2;
    const std::string v = argv[++i];
    try {
      if (f == "--data")
        a->data = v;
      else if (f == "--test")
        a->test = v;
      else if (f == "--features")
        a->features = v;
      else if (f == "--features-cache")
        a->cache = v;
      else if (f == "--test-cache")
        a->test_cache = v;
      else if (f == "--json")
        a->json_path = v;
      else if (f == "--md")
        a->md_path = v;
      else if (f == "--vocab")
        a->build.vocab = static_cast<std::uint32_t>(std::stoul(v));
      else if (f == "--seed")
        a->build.seed = std::stoull(v);
      else if (f == "--restarts")
        a->build.restarts = std::stoi(v);
      else if (f == "--c-grid") {
        for (const std::string& c : split_list(v)) a->build.c_grid.push_back(std::stod(c));
        std::sort(a->build.c_grid.begin(), a->build.c_grid.end());
      } else if (f == "--block-weights") {
        if (!parse_weights(v, &a->build.block_weights))
          return std::fprintf(stderr, "avc-model loso: --block-weights T:V:G[,...]|auto\n"), 2;
      } else if (f == "--geometry") {
        if (v == "silhouette")
          a->build.geom_layout = model::GeomLayout::Silhouette;
        else if (v == "derived")
          a->build.geom_layout = model::GeomLayout::FrontEndDerived;
        else if (v == "measurements")
          a->build.geom_layout = model::GeomLayout::FrontEndMeasurements;
        else
          return std::fprintf(stderr, "avc-model loso: --geometry silhouette|derived|measurements\n"), 2;
      } else {
        return std::fprintf(stderr, "avc-model loso: unknown option %s\n%s", f.c_str(), kLosoUsage), 2;
      }
    } catch (const std::exception&) {
      return std::fprintf(stderr, "avc-model loso: %s: bad value '%s'\n", f.c_str(), v.c_str()), 2;
    }
  }
  if (a->data.empty()) return std::fputs(kLosoUsage, stderr), 2;
  if (a->features != "core" && a->features != "pcl")
    return std::fprintf(stderr, "avc-model loso: --features core|pcl\n"), 2;
  if (a->build.vocab == 0 || a->build.vocab > model::kMaxVocab)
    return std::fprintf(stderr, "avc-model loso: --vocab 1..%u\n", model::kMaxVocab), 2;
  if (a->build.restarts < 1) return std::fprintf(stderr, "avc-model loso: --restarts >= 1\n"), 2;
  return -1;
}

/// A simulator dataset's descriptors (front-end clouds), from the cache when it matches.
std::string dataset_samples(const std::string& dir, const std::string& features, const std::string& cache, Dataset* ds,
                            std::vector<Sample>* out) {
  *ds = Dataset{};
  std::string err = read_dataset(dir, DataOptions{}, ds);
  if (!err.empty()) return err;
  if (!ds->sessions) return dir + ": loso needs a simulator dataset (index.json with subtypes)";
  SampleOptions so;
  so.source = CloudSource::FrontEnd;
  so.descriptors = default_descriptor_config();
  const std::string key = cache_key(*ds, so.source, features.c_str(), so.descriptors, 0);
  if (!cache.empty() && load_samples(cache, key, out)) {
    std::fprintf(stderr, "avc-model loso: descriptors of %s from cache %s\n", dir.c_str(), cache.c_str());
    return "";
  }
  *out = compute_samples(*ds, so, features == "pcl" ? DescriptorFn(&pcl_descriptors) : DescriptorFn(&core_descriptors));
  if (!cache.empty()) save_samples(cache, key, *out);
  return "";
}

/// A trained model ready to classify (the classifier views the blob's bytes).
struct Trained {
  std::vector<std::uint8_t> bytes;
  model::ModelView view;
  bow::Classifier clf;
  model::ModelData data;
};

std::string train(const std::vector<const Sample*>& set, const BuildOptions& opt, const cloud::FrontEndConfig& fe,
                  Trained* out) {
  std::vector<Sample> copy;
  copy.reserve(set.size());
  for (const Sample* s : set) copy.push_back(*s);
  std::string err = build_model(copy, opt, default_descriptor_config(), fe, &out->data);
  if (!err.empty()) return err;
  char msg[256];
  if (model::build_blob(out->data, &out->bytes, msg) != Status::Ok) return msg;
  if (model::load_model(out->bytes, "loso", &out->view, msg) != Status::Ok) return msg;
  if (pipeline::check_model_geometry(out->view.info(), "loso", msg) != Status::Ok ||
      out->clf.load(out->view, "loso", msg) != Status::Ok)
    return msg;
  return "";
}

/// The SVM head's class for one sample (-1: no decision).
int predict(Trained& t, const Sample& s) {
  if (!s.ok) return -1;
  const std::vector<float> g = geometry_for(t.view.info().geom_layout, s.geometry, s.desc.keypoint_xyz);
  bow::ClassifyResult r;
  if (t.clf.classify({s.desc.fpfh, s.desc.vfh, g}, model::Head::Svm, &r) != Status::Ok) return -1;
  return r.class_id;
}

struct Tally {
  std::size_t n = 0, correct = 0;
  std::map<std::string, std::size_t> predicted;  ///< class name (or "none") -> count
  double recall() const { return n ? static_cast<double>(correct) / static_cast<double>(n) : 0.0; }
  void add(int truth, int pred) {
    ++n;
    correct += pred == truth;
    ++predicted[pred >= 0 ? kClassNames[pred] : "none"];
  }
};

struct Row {
  int cls;
  std::string subtype;
  Tally t;
  std::size_t train_n = 0;  ///< vehicles the row's model was trained on
};

float param_f32(const model::ModelData& m, const char* key, float dflt) {
  const model::Param* p = m.params.find(key);
  return p ? p->as_f32() : dflt;
}

/// Chooses C and the block weights by CV on all of `samples`, and fixes them in `opt`.
std::string fix_hyperparameters(const std::vector<Sample>& samples, const cloud::FrontEndConfig& fe,
                                BuildOptions* opt) {
  std::vector<const Sample*> all;
  for (const Sample& s : samples) all.push_back(&s);
  Trained t;
  const std::string err = train(all, *opt, fe, &t);
  if (!err.empty()) return err;
  const float c = param_f32(t.data, "train.svm_c", 1.f);
  const std::array<float, 3> w = {param_f32(t.data, "train.w_tfidf", 1.f), param_f32(t.data, "train.w_vfh", 1.f),
                                  param_f32(t.data, "train.w_geometry", 1.f)};
  opt->c_grid = {static_cast<double>(c)};
  opt->block_weights = {w};
  std::fprintf(stderr, "avc-model loso: fixed C = %g, block weights %g:%g:%g (CV macro %.4f on all %zu vehicles)\n",
               static_cast<double>(c), static_cast<double>(w[0]), static_cast<double>(w[1]), static_cast<double>(w[2]),
               static_cast<double>(param_f32(t.data, "train.svm_cv_macro", 0.f)), samples.size());
  return "";
}

/// The row name of a vehicle: its subtype, or with `base` its base subtype (suffixes dropped).
std::string subtype_of(const DatasetEntry& e, bool base) {
  if (e.subtype.empty()) return "(none)";
  std::string s = e.subtype;
  if (!base) return s;
  static const char* const kSuffixes[] = {"_3door",     "_5door", "_softtop",  "_canopy",  "_rollbar", "_rack",
                                          "_passenger", "_cargo", "_highroof", "_lowroof", "_bonneted"};
  for (bool again = true; again;) {
    again = false;
    for (const char* suf : kSuffixes) {
      const std::string x = suf;
      if (s.size() > x.size() && s.compare(s.size() - x.size(), x.size(), x) == 0) {
        s.resize(s.size() - x.size());
        again = true;
      }
    }
  }
  return s;
}

/// Leave-one-subtype-out rows.
std::string run_loso(const Dataset& ds, const std::vector<Sample>& samples, const BuildOptions& opt,
                     const cloud::FrontEndConfig& fe, bool base, std::vector<Row>* rows) {
  std::map<int, std::set<std::string>> subtypes;
  for (std::size_t i = 0; i < samples.size(); ++i)
    if (samples[i].ok) subtypes[ds.entries[i].class_id].insert(subtype_of(ds.entries[i], base));
  std::size_t folds = 0, done = 0;
  for (const auto& [cls, set] : subtypes) folds += set.size() >= 2 ? set.size() : 0;
  for (const auto& [cls, set] : subtypes) {
    if (set.size() < 2) continue;
    for (const std::string& held : set) {
      std::vector<const Sample*> train_set;
      std::vector<std::size_t> test_idx;
      for (std::size_t i = 0; i < samples.size(); ++i) {
        if (!samples[i].ok) continue;
        const bool out = ds.entries[i].class_id == cls && subtype_of(ds.entries[i], base) == held;
        if (out)
          test_idx.push_back(i);
        else
          train_set.push_back(&samples[i]);
      }
      Trained t;
      const std::string err = train(train_set, opt, fe, &t);
      if (!err.empty()) return held + ": " + err;
      Row row{cls, held, {}, train_set.size()};
      for (std::size_t i : test_idx) row.t.add(cls, predict(t, samples[i]));
      std::fprintf(stderr, "avc-model loso: [%zu/%zu] %s / %s: %zu held out, recall %.3f\n", ++done, folds,
                   kClassNames[cls], held.c_str(), row.t.n, row.t.recall());
      rows->push_back(std::move(row));
    }
  }
  return "";
}

/// Train on all of `train_samples`, test on every vehicle of `test`, one row per subtype.
std::string run_transfer(const std::vector<Sample>& train_samples, const Dataset& test,
                         const std::vector<Sample>& test_samples, const BuildOptions& opt,
                         const cloud::FrontEndConfig& fe, bool base, std::vector<Row>* rows) {
  std::vector<const Sample*> all;
  for (const Sample& s : train_samples)
    if (s.ok) all.push_back(&s);
  Trained t;
  const std::string err = train(all, opt, fe, &t);
  if (!err.empty()) return err;
  std::map<std::pair<int, std::string>, Tally> by;
  for (std::size_t i = 0; i < test_samples.size(); ++i) {
    const DatasetEntry& e = test.entries[i];
    by[{e.class_id, subtype_of(e, base)}].add(e.class_id,
                                              predict(t, test_samples[i]));  // failures count as no decision
  }
  for (auto& [k, tally] : by) rows->push_back(Row{k.first, k.second, tally, all.size()});
  return "";
}

std::string predicted_text(const Tally& t, int truth) {
  std::vector<std::pair<std::size_t, std::string>> wrong;
  for (const auto& [name, n] : t.predicted)
    if (name != kClassNames[truth]) wrong.push_back({n, name});
  std::sort(wrong.rbegin(), wrong.rend());
  std::string s;
  for (const auto& [n, name] : wrong) s += (s.empty() ? "" : ", ") + name + " " + std::to_string(n);
  return s.empty() ? "-" : s;
}

/// Prints the table and writes the JSON / markdown files.
int report(const LosoArgs& a, const std::vector<Row>& rows) {
  std::map<int, Tally> per_class;
  for (const Row& r : rows) {
    Tally& c = per_class[r.cls];
    c.n += r.t.n;
    c.correct += r.t.correct;
  }
  double macro = 0.0;
  for (const auto& [cls, t] : per_class) macro += t.recall();
  macro = per_class.empty() ? 0.0 : macro / static_cast<double>(per_class.size());
  const char* mode = a.test.empty() ? "leave-one-subtype-out" : "transfer";
  std::string md = std::string("| class | subtype | n | recall | taken for |\n|---|---|---:|---:|---|\n");
  std::printf("%s: train %s%s%s\n%-10s %-34s %5s %7s  %s\n", mode, a.data.c_str(), a.test.empty() ? "" : ", test ",
              a.test.c_str(), "class", "subtype", "n", "recall", "taken for");
  nlohmann::json jrows = nlohmann::json::array();
  for (const Row& r : rows) {
    const std::string wrong = predicted_text(r.t, r.cls);
    std::printf("%-10s %-34s %5zu %7.3f  %s\n", kClassNames[r.cls], r.subtype.c_str(), r.t.n, r.t.recall(),
                wrong.c_str());
    char line[256];
    std::snprintf(line, sizeof line, "| %s | %s | %zu | %.3f | %s |\n", kClassNames[r.cls], r.subtype.c_str(), r.t.n,
                  r.t.recall(), wrong.c_str());
    md += line;
    jrows.push_back({{"class", kClassNames[r.cls]},
                     {"subtype", r.subtype},
                     {"n", r.t.n},
                     {"recall", r.t.recall()},
                     {"train_n", r.train_n},
                     {"predicted", r.t.predicted}});
  }
  md += "\n| class | n | recall |\n|---|---:|---:|\n";
  nlohmann::json jclasses = nlohmann::json::object();
  for (const auto& [cls, t] : per_class) {
    std::printf("class %-10s n %5zu recall %.3f\n", kClassNames[cls], t.n, t.recall());
    char line[128];
    std::snprintf(line, sizeof line, "| %s | %zu | %.3f |\n", kClassNames[cls], t.n, t.recall());
    md += line;
    jclasses[kClassNames[cls]] = {{"n", t.n}, {"recall", t.recall()}};
  }
  std::printf("macro recall over %zu classes: %.4f\n", per_class.size(), macro);
  char line[128];
  std::snprintf(line, sizeof line, "| **macro** | | **%.3f** |\n", macro);
  md += line;
  const BuildOptions& o = a.build;
  const nlohmann::json j = {{"mode", mode},
                            {"data", a.data},
                            {"test", a.test},
                            {"features", a.features},
                            {"vocab", o.vocab},
                            {"seed", o.seed},
                            {"base_subtypes", a.base_subtypes},
                            {"c", o.c_grid.empty() ? 0.0 : o.c_grid[0]},
                            {"block_weights", o.block_weights},
                            {"geometry", o.geom_layout == model::GeomLayout::FrontEndMeasurements ? "measurements"
                                         : o.geom_layout == model::GeomLayout::FrontEndDerived    ? "derived"
                                                                                                  : "silhouette"},
                            {"subtypes", jrows},
                            {"classes", jclasses},
                            {"macro_recall", macro}};
  for (const auto& [path, text] : {std::pair{a.json_path, j.dump(1) + "\n"}, std::pair{a.md_path, md}}) {
    if (path.empty()) continue;
    const std::string err = write_file(path, std::vector<std::uint8_t>(text.begin(), text.end()));
    if (!err.empty()) return std::fprintf(stderr, "avc-model loso: %s\n", err.c_str()), 1;
  }
  return 0;
}

}  // namespace

int loso_main(int argc, char** argv) {
  LosoArgs a;
  const int rc = parse_args(argc, argv, &a);
  if (rc >= 0) return rc;
  Dataset ds;
  std::vector<Sample> samples;
  std::string err = dataset_samples(a.data, a.features, a.cache, &ds, &samples);
  if (!err.empty()) return std::fprintf(stderr, "avc-model loso: %s\n", err.c_str()), 1;
  cloud::FrontEndConfig fe;
  if (!ds.entries.empty()) err = front_end_config_for(ds.entries[0].path, &fe);
  if (!err.empty()) return std::fprintf(stderr, "avc-model loso: %s\n", err.c_str()), 1;
  a.build.source = CloudSource::FrontEnd;
  a.build.dataset_seed = ds.seed;
  err = fix_hyperparameters(samples, fe, &a.build);
  if (!err.empty()) return std::fprintf(stderr, "avc-model loso: %s\n", err.c_str()), 1;
  std::vector<Row> rows;
  if (a.test.empty()) {
    err = run_loso(ds, samples, a.build, fe, a.base_subtypes, &rows);
  } else {
    Dataset test;
    std::vector<Sample> test_samples;
    err = dataset_samples(a.test, a.features, a.test_cache, &test, &test_samples);
    if (err.empty()) err = run_transfer(samples, test, test_samples, a.build, fe, a.base_subtypes, &rows);
  }
  if (!err.empty()) return std::fprintf(stderr, "avc-model loso: %s\n", err.c_str()), 1;
  return report(a, rows);
}

}  // namespace avc::tools
