#include "avc/bow/tfidf.hpp"

#include "avc/common/assert.hpp"

namespace avc::bow {
namespace {

template <class Idf>
void tfidf_impl(std::span<const std::uint32_t> counts, const Idf& idf, std::span<float> out) {
  AVC_ASSERT(out.size() == counts.size());
  std::uint64_t n_d = 0;
  for (const std::uint32_t c : counts) n_d += c;
  if (n_d == 0) {
    for (float& v : out) v = 0.f;
    return;
  }
  const auto nd = static_cast<float>(n_d);
  for (std::size_t i = 0; i < counts.size(); ++i) {
    const float tf = static_cast<float>(counts[i]) / nd;
    out[i] = tf * idf[i];
  }
}

}  // namespace

void tfidf_histogram(std::span<const std::uint32_t> counts, const model::F32Array& idf, std::span<float> out) {
  AVC_ASSERT(idf.size() >= counts.size());
  tfidf_impl(counts, idf, out);
}

void tfidf_histogram(std::span<const std::uint32_t> counts, std::span<const float> idf, std::span<float> out) {
  AVC_ASSERT(idf.size() >= counts.size());
  tfidf_impl(counts, idf, out);
}

double l2_normalize(std::span<float> v) {
  double s = 0.0;
  for (const float x : v) s += static_cast<double>(x) * static_cast<double>(x);
  const double n = std::sqrt(s);
  if (n > 0.0) {
    for (float& x : v) x = static_cast<float>(static_cast<double>(x) / n);
  }
  return n;
}

}  // namespace avc::bow
