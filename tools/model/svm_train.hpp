// Linear one-vs-rest SVM training with liblinear (Debian liblinear 2.3, L2-regularised L2-loss
// dual solver), C chosen by stratified k-fold cross-validation on the training set only, and a
// softmax temperature fitted to the cross-validated margins. Deterministic: folds from our
// seeded PRNG, srand(seed) before every liblinear train() (its dual solver shuffles with rand()).
#pragma once
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "reject_threshold.hpp"

namespace avc::tools {

struct SvmTrainOptions {
  std::vector<double> c_grid = {1.0 / 1024, 1.0 / 256, 1.0 / 64, 1.0 / 16, 1.0 / 4, 1.0, 4.0, 16.0};
  int folds = 5;
  std::uint64_t seed = 1;
  double eps = 0.01;  ///< liblinear stopping tolerance
};

struct SvmResult {
  std::vector<float> weights;  ///< n_classes x dims
  std::vector<float> bias;     ///< n_classes
  double c = 0.0;              ///< chosen C
  double cv_accuracy = 0.0;    ///< overall, at the chosen C
  double cv_macro = 0.0;       ///< macro-averaged per-class recall, at the chosen C (the criterion)
  float softmax_temperature = 1.f;
  std::vector<std::pair<double, double>> cv_table;  ///< (C, macro accuracy) for every C tried
  /// Every training vehicle's out-of-fold decision at the chosen C, with confidence =
  /// softmax(margins / T) of the winner at the fitted T (the reject threshold's input).
  std::vector<CvDecision> cv_decisions;
};

/// Decision values w_c . x + b_c, double accumulation in index order (as bow::Classifier).
std::vector<double> svm_margins(const SvmResult& m, const std::vector<float>& x);

/// @param x scaled feature vectors (all of one length D); y model class indices in [0, n_classes).
SvmResult train_svm(const std::vector<std::vector<float>>& x, const std::vector<int>& y, int n_classes,
                    const SvmTrainOptions& opt, const std::function<void(const std::string&)>& progress = {});

}  // namespace avc::tools
