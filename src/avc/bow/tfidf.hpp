// tf-idf weighting of a bag of visual words (seed 000 eq. 2, after Sivic & Zisserman 2003):
//   t_i = (n_id / n_d) * log(N / N_i)
// n_id: occurrences of word i in vehicle d; n_d: descriptors (words) in d; N: training vehicles;
// N_i: training vehicles containing word i. Seed 000's wording of N ("total number of features")
// is ambiguous; we follow Sivic & Zisserman, where N counts documents (vehicles).
// The same functions are used by the model compiler (idf) and on the device (t_i), so both
// sides compute identical numbers.
#pragma once
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <span>

#include "avc/model/blob_reader.hpp"

namespace avc::bow {

/// idf_i = log(N / N_i) in double, rounded to float; 0 when N_i == 0 (a word no training vehicle
/// contains carries no evidence).
inline float idf_weight(std::uint32_t n_documents, std::uint32_t n_containing) {
  if (n_containing == 0 || n_documents == 0) return 0.f;
  return static_cast<float>(std::log(static_cast<double>(n_documents) / static_cast<double>(n_containing)));
}

/// @brief out[i] = (counts[i] / n_d) * idf[i], n_d = sum of counts. All zeros when n_d == 0.
/// Arithmetic: float division, then float product (bit-identical on every platform with
/// -ffp-contract=off). counts, idf and out have the same length K.
void tfidf_histogram(std::span<const std::uint32_t> counts, const model::F32Array& idf, std::span<float> out);
void tfidf_histogram(std::span<const std::uint32_t> counts, std::span<const float> idf, std::span<float> out);

/// Scales v to unit L2 norm in place (double accumulation); leaves an all-zero vector as is.
/// @return the norm before scaling.
double l2_normalize(std::span<float> v);

}  // namespace avc::bow
