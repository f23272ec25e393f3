#include "reject_threshold.hpp"

#include <algorithm>

namespace avc::tools {

RejectChoice reject_at(const std::vector<CvDecision>& decisions, float min_confidence) {
  RejectChoice r;
  r.min_confidence = min_confidence;
  std::size_t accepted = 0, correct = 0;
  for (const CvDecision& d : decisions) {
    if (d.confidence < min_confidence) continue;
    ++accepted;
    correct += d.correct ? 1u : 0u;
  }
  if (!decisions.empty()) r.coverage = static_cast<double>(accepted) / static_cast<double>(decisions.size());
  if (accepted > 0) r.precision = static_cast<double>(correct) / static_cast<double>(accepted);
  return r;
}

RejectChoice choose_min_confidence(const std::vector<CvDecision>& decisions, double target) {
  // Ascending confidence; the candidate at index i accepts [i, n) (the first of equal
  // confidences, so that ties are accepted or rejected together).
  std::vector<CvDecision> d = decisions;
  std::sort(d.begin(), d.end(), [](const CvDecision& a, const CvDecision& b) { return a.confidence < b.confidence; });
  const std::size_t n = d.size();
  std::size_t correct = 0;
  for (const CvDecision& x : d) correct += x.correct ? 1u : 0u;
  RejectChoice best = reject_at(decisions, 0.f);
  best.reached = n > 0 && best.precision >= target;
  if (n == 0 || best.reached) return best;
  // Suffix [i, n): accepted = n - i, correct = `correct` minus the correct ones below i.
  for (std::size_t i = 0; i < n; ++i) {
    if (i > 0 && d[i].confidence == d[i - 1].confidence) {
      correct -= d[i].correct ? 1u : 0u;
      continue;
    }
    const double precision = static_cast<double>(correct) / static_cast<double>(n - i);
    if (precision >= target || precision > best.precision) {
      best.min_confidence = d[i].confidence;
      best.coverage = static_cast<double>(n - i) / static_cast<double>(n);
      best.precision = precision;
      best.reached = precision >= target;
      if (best.reached) return best;
    }
    correct -= d[i].correct ? 1u : 0u;
  }
  return best;
}

}  // namespace avc::tools
