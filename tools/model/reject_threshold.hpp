// The reject option's threshold ("not classifiable", docs/model-format.md "Reject threshold"):
// chosen on the training set only, from the out-of-fold decisions of the cross-validation that
// picks the SVM (svm_train.hpp), for a target precision of the accepted vehicles. Pure
// functions of the decisions (tests/model/reject_threshold_test.cpp checks them against a
// brute-force oracle).
#pragma once
#include <vector>

namespace avc::tools {

/// One out-of-fold decision: the winner's softmax probability and whether it was the truth.
struct CvDecision {
  float confidence = 0.f;
  bool correct = false;
};

/// What accepting the vehicles with confidence >= min_confidence gives on the decisions.
struct RejectChoice {
  float min_confidence = 0.f;  ///< accept iff confidence >= min_confidence; 0 = accept all
  double coverage = 0.0;       ///< share of the decisions accepted (0 for no decisions)
  double precision = 0.0;      ///< share of the accepted that are correct (0 if none accepted)
  bool reached = false;        ///< precision >= the target (reject_at: always false)
};

/// Coverage and precision at a given threshold.
RejectChoice reject_at(const std::vector<CvDecision>& decisions, float min_confidence);

/// @brief The lowest threshold t at which the accepted decisions' precision reaches `target`.
/// Candidates: 0 (accept all) and every decision's confidence (accept those >= it); the first
/// candidate, in ascending order, whose precision is >= target wins (reached = true), so a
/// training set already at the target gives 0 (never reject). If no candidate reaches it, the
/// candidate of highest precision (the lowest of equals) is returned with reached = false.
RejectChoice choose_min_confidence(const std::vector<CvDecision>& decisions, double target);

}  // namespace avc::tools
