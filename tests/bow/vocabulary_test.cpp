// Vocabulary KD-tree against the brute-force nearest word (style G11): random sets, exact ties,
// duplicates, 1..5 words, wide ranges; queries allocate nothing (G7).
#include <gtest/gtest.h>

#include <random>
#include <vector>

#include "avc/bow/vocabulary.hpp"
#include "model/synthetic_model.hpp"
#include "support/alloc_counter.hpp"

namespace avc::bow {
namespace {

using test::uniform;

std::vector<float> random_words(std::mt19937& rng, std::size_t k, float lo, float hi) {
  std::vector<float> w(k * kWordDims);
  for (float& v : w) v = uniform(rng, lo, hi);
  return w;
}

void expect_same_as_brute_force(const Vocabulary& vocab, const std::vector<float>& words, const float* q) {
  float d_tree = 0.f, d_brute = 0.f;
  const std::uint32_t a = vocab.nearest(q, &d_tree);
  const std::uint32_t b = nearest_word_brute_force(words, q, &d_brute);
  ASSERT_EQ(a, b);
  ASSERT_EQ(d_tree, d_brute);
}

TEST(Vocabulary, BruteForceOracleIsItselfRight) {
  // LoadCheck on the oracle: three words on a line, queries with known answers.
  std::vector<float> w(3 * kWordDims, 0.f);
  w[1 * kWordDims] = 10.f;
  w[2 * kWordDims] = 20.f;
  std::vector<float> q(kWordDims, 0.f);
  q[0] = 14.f;
  EXPECT_EQ(nearest_word_brute_force(w, q.data()), 1u);
  q[0] = 16.f;
  EXPECT_EQ(nearest_word_brute_force(w, q.data()), 2u);
  q[0] = 15.f;  // exact tie between 1 and 2 (distances 25 and 25): lower index
  float d = 0.f;
  EXPECT_EQ(nearest_word_brute_force(w, q.data(), &d), 1u);
  EXPECT_EQ(d, 25.f);
}

TEST(Vocabulary, MatchesBruteForceOnRandomSets) {
  std::mt19937 rng(7);
  for (const std::size_t k : {1u, 2u, 3u, 4u, 5u, 17u, 64u, 256u, 1000u}) {
    const auto words = random_words(rng, k, 0.f, 30.f);
    Vocabulary v;
    v.reserve(1024);
    ASSERT_EQ(v.load(words), Status::Ok);
    EXPECT_EQ(v.size(), k);
    for (int i = 0; i < 300; ++i) {
      std::vector<float> q(kWordDims);
      for (float& x : q) x = uniform(rng, -5.f, 35.f);
      expect_same_as_brute_force(v, words, q.data());
    }
    // Queries exactly on words.
    for (std::size_t i = 0; i < k; i += 1 + k / 20) expect_same_as_brute_force(v, words, &words[i * kWordDims]);
  }
}

TEST(Vocabulary, ExactTiesGoToTheLowerIndex) {
  // Integer-valued words so every distance is exact: many words at the same distance from the
  // query, and duplicated words.
  std::mt19937 rng(11);
  for (int trial = 0; trial < 40; ++trial) {
    const std::size_t k = 2 + rng() % 60;
    std::vector<float> words(k * kWordDims, 0.f);
    for (std::size_t i = 0; i < k; ++i) {
      // Each word is the origin plus +-1 on one axis (2 x 33 distinct words at distance 1) or a duplicate.
      const std::size_t axis = rng() % 4;
      words[i * kWordDims + axis] = (rng() & 1u) ? 1.f : -1.f;
    }
    Vocabulary v;
    v.reserve(64);
    ASSERT_EQ(v.load(words), Status::Ok);
    std::vector<float> q(kWordDims, 0.f);  // equidistant (d = 1) from every word
    expect_same_as_brute_force(v, words, q.data());
    EXPECT_EQ(v.nearest(q.data()), 0u);
    for (int i = 0; i < 50; ++i) {
      for (std::size_t d = 0; d < 4; ++d) q[d] = static_cast<float>(static_cast<int>(rng() % 5) - 2) * 0.5f;
      expect_same_as_brute_force(v, words, q.data());
    }
  }
}

TEST(Vocabulary, AllDuplicatesAndWideRanges) {
  std::vector<float> words(50 * kWordDims, 3.f);
  Vocabulary v;
  v.reserve(64);
  ASSERT_EQ(v.load(words), Status::Ok);
  std::vector<float> q(kWordDims, 0.f);
  EXPECT_EQ(v.nearest(q.data()), 0u);
  std::mt19937 rng(3);
  const auto wide = random_words(rng, 200, -1e4f, 1e4f);
  ASSERT_EQ(v.load(std::span<const float>(wide).first(50 * kWordDims)), Status::Ok);
  const std::vector<float> w50(wide.begin(), wide.begin() + 50 * kWordDims);
  for (int i = 0; i < 300; ++i) {
    for (float& x : q) x = uniform(rng, -1.2e4f, 1.2e4f);
    expect_same_as_brute_force(v, w50, q.data());
  }
}

TEST(Vocabulary, CapacityAndBadSizes) {
  Vocabulary v;
  v.reserve(4);
  std::vector<float> words(5 * kWordDims, 1.f);
  EXPECT_EQ(v.load(words), Status::Overflow);
  EXPECT_EQ(v.load(std::span<const float>(words).first(3)), Status::InvalidArgument);
  EXPECT_EQ(v.load(std::span<const float>{}), Status::InvalidArgument);
  EXPECT_EQ(v.load(std::span<const float>(words).first(4 * kWordDims)), Status::Ok);
}

TEST(Vocabulary, QueriesDoNotAllocate) {
  std::mt19937 rng(5);
  const auto words = random_words(rng, 512, 0.f, 30.f);
  Vocabulary v;
  v.reserve(512);
  ASSERT_EQ(v.load(words), Status::Ok);
  std::vector<float> queries(1000 * kWordDims);
  for (float& x : queries) x = uniform(rng, 0.f, 30.f);
  std::uint64_t sum = 0;
  test::AllocScope scope;
  for (std::size_t i = 0; i < 1000; ++i) sum += v.nearest(&queries[i * kWordDims]);
  EXPECT_EQ(scope.count(), 0u);
  EXPECT_GT(sum, 0u);
}

}  // namespace
}  // namespace avc::bow
