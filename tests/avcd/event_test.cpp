// Event JSON Lines serialiser: round trip through nlohmann-json (an independent parser),
// escaping, non-finite numbers, buffer too small, no heap allocation.
#include "avc/pipeline/event.hpp"

#include <gtest/gtest.h>

#include <cstdio>

#include <cmath>
#include <limits>
#include <nlohmann/json.hpp>
#include <random>
#include <string>

#include "latency_stats.hpp"
#include "support/alloc_counter.hpp"

namespace {

using avc::pipeline::Event;
using avc::pipeline::format_event_json;
using avc::pipeline::kMaxEventJsonBytes;

Event sample_event(std::mt19937& rng) {
  std::uniform_real_distribution<float> u(0.f, 1.f);
  Event e;
  e.id = rng();
  e.class_id = static_cast<int>(rng() % avc::kNumClasses);
  float sum = 0.f;
  for (auto& s : e.scores) sum += (s = u(rng));
  for (auto& s : e.scores) s /= sum;
  e.confidence = e.scores[static_cast<std::size_t>(e.class_id)];
  e.best_guess_id = e.class_id;
  if (rng() % 4 == 0) e.class_id = avc::pipeline::kUnknownClass;  // rejected: below the threshold
  e.head = "svm";
  e.model_id = "0123456789abcdef";
  e.speed_mps = 30.f * u(rng);
  e.speed_source = "camera";
  e.speed_samples = static_cast<std::uint32_t>(rng() % 400);
  const bool no_samples = rng() % 5 == 0;  // a fallback: no measurements, the quality is null
  e.speed_spread_mps = no_samples ? std::numeric_limits<float>::quiet_NaN() : 2.f * u(rng);
  e.speed_coverage = no_samples ? std::numeric_limits<float>::quiet_NaN() : u(rng);
  e.speed_doubtful = no_samples || rng() % 3 == 0;
  e.length_m = 20.f * u(rng);
  e.width_m = 3.f * u(rng);
  e.height_m = 4.f * u(rng);
  e.t_start_s = 3600.0 * u(rng);
  e.t_end_s = e.t_start_s + 2.0;
  e.latency_ms = 100.f * u(rng);
  e.compute_ms = 10.f * u(rng);
  e.n_scans = static_cast<std::uint32_t>(rng() % 2000);
  e.n_points = static_cast<std::uint32_t>(rng() % 200000);
  e.truncated = (rng() & 1) != 0;
  e.seq = rng();
  return e;
}

TEST(EventJson, RoundTripThroughAnIndependentParser) {
  std::mt19937 rng(12345);
  char buf[kMaxEventJsonBytes];
  for (int trial = 0; trial < 500; ++trial) {
    const Event e = sample_event(rng);
    const std::size_t n = format_event_json(e, buf);
    ASSERT_GT(n, 0u);
    ASSERT_EQ(buf[n - 1], '\n');
    for (std::size_t i = 0; i + 1 < n; ++i) ASSERT_NE(buf[i], '\n') << "one line per event";
    const auto j = nlohmann::json::parse(std::string(buf, n - 1));
    ASSERT_TRUE(j.is_object());
    EXPECT_EQ(j.at("id").get<std::uint64_t>(), e.id);
    EXPECT_EQ(j.at("class").get<std::string>(), avc::pipeline::event_class_name(e.class_id));
    EXPECT_EQ(j.at("best_guess").get<std::string>(), avc::kClassNames[e.best_guess_id]);
    EXPECT_NEAR(j.at("confidence").get<double>(), e.confidence, 5e-5);
    const auto& scores = j.at("scores");
    ASSERT_EQ(scores.size(), static_cast<std::size_t>(avc::kNumClasses));
    for (int c = 0; c < avc::kNumClasses; ++c)
      EXPECT_NEAR(scores.at(avc::kClassNames[c]).get<double>(), e.scores[static_cast<std::size_t>(c)], 5e-5);
    EXPECT_EQ(j.at("head").get<std::string>(), "svm");
    EXPECT_EQ(j.at("model_id").get<std::string>(), "0123456789abcdef");
    EXPECT_NEAR(j.at("speed_mps").get<double>(), e.speed_mps, 5e-4);
    EXPECT_EQ(j.at("speed_source").get<std::string>(), "camera");
    const auto& q = j.at("speed_quality");
    ASSERT_TRUE(q.is_object());
    EXPECT_EQ(q.at("samples").get<std::uint32_t>(), e.speed_samples);
    if (std::isnan(e.speed_spread_mps)) {
      EXPECT_TRUE(q.at("spread_mps").is_null());
      EXPECT_TRUE(q.at("coverage").is_null());
    } else {
      EXPECT_NEAR(q.at("spread_mps").get<double>(), e.speed_spread_mps, 5e-4);
      EXPECT_NEAR(q.at("coverage").get<double>(), e.speed_coverage, 5e-4);
    }
    EXPECT_EQ(q.at("doubtful").get<bool>(), e.speed_doubtful);
    EXPECT_NEAR(j.at("length_m").get<double>(), e.length_m, 5e-4);
    EXPECT_NEAR(j.at("width_m").get<double>(), e.width_m, 5e-4);
    EXPECT_NEAR(j.at("height_m").get<double>(), e.height_m, 5e-4);
    EXPECT_NEAR(j.at("t_start_s").get<double>(), e.t_start_s, 5e-7);
    EXPECT_NEAR(j.at("t_end_s").get<double>(), e.t_end_s, 5e-7);
    EXPECT_NEAR(j.at("latency_ms").get<double>(), e.latency_ms, 5e-4);
    EXPECT_NEAR(j.at("compute_ms").get<double>(), e.compute_ms, 5e-4);
    EXPECT_EQ(j.at("scans").get<std::uint32_t>(), e.n_scans);
    EXPECT_EQ(j.at("points").get<std::uint32_t>(), e.n_points);
    EXPECT_EQ(j.at("truncated").get<bool>(), e.truncated);
    EXPECT_EQ(j.at("seq").get<std::uint64_t>(), e.seq);
  }
}

TEST(EventJson, KeysInDocumentedOrder) {
  Event e;
  e.class_id = 7;
  char buf[kMaxEventJsonBytes];
  const std::size_t n = format_event_json(e, buf);
  ASSERT_GT(n, 0u);
  const std::string s(buf, n);
  const char* keys[] = {"\"id\"",       "\"class\"",      "\"best_guess\"", "\"confidence\"",   "\"scores\"",
                        "\"head\"",     "\"model_id\"",   "\"speed_mps\"",  "\"speed_source\"", "\"speed_quality\"",
                        "\"samples\"",  "\"spread_mps\"", "\"coverage\"",   "\"doubtful\"",   "\"length_m\"",     "\"width_m\"",
                        "\"height_m\"", "\"t_start_s\"",  "\"t_end_s\"",    "\"latency_ms\"",   "\"compute_ms\"",
                        "\"scans\"",    "\"points\"",     "\"truncated\"",  "\"seq\""};
  std::size_t at = 0;
  for (const char* k : keys) {
    const auto p = s.find(k, at);
    ASSERT_NE(p, std::string::npos) << k;
    at = p;
  }
  EXPECT_NE(s.find("\"class\":\"sedan\""), std::string::npos);
}

TEST(EventJson, RejectedVehicleKeepsItsBestGuess) {
  Event e;
  e.class_id = avc::pipeline::kUnknownClass;  // below the reject threshold
  e.best_guess_id = 4;
  e.confidence = 0.41f;
  char buf[kMaxEventJsonBytes];
  const std::size_t n = format_event_json(e, buf);
  ASSERT_GT(n, 0u);
  const std::string s(buf, n);
  EXPECT_NE(s.find("\"class\":\"unknown\",\"best_guess\":\"van\",\"confidence\":0.4100"), std::string::npos) << s;
  e.best_guess_id = avc::pipeline::kUnknownClass;  // no decision at all
  const auto j = nlohmann::json::parse(std::string(buf, format_event_json(e, buf)));
  EXPECT_EQ(j.at("best_guess").get<std::string>(), "unknown");
}

TEST(EventJson, EscapesNonFiniteAndUnknownClass) {
  Event e;
  e.class_id = avc::pipeline::kUnknownClass;
  e.head = "a\"b\\c\x01";
  e.model_id = "tab\there";
  e.speed_mps = std::numeric_limits<float>::quiet_NaN();
  e.length_m = std::numeric_limits<float>::infinity();
  e.width_m = -0.00001f;  // rounds to zero: printed without a sign
  e.t_end_s = 1e40;       // huge: scientific notation, still JSON
  char buf[kMaxEventJsonBytes];
  const std::size_t n = format_event_json(e, buf);
  ASSERT_GT(n, 0u);
  const auto j = nlohmann::json::parse(std::string(buf, n));
  EXPECT_EQ(j.at("class").get<std::string>(), "unknown");
  EXPECT_EQ(j.at("head").get<std::string>(), "a\"b\\c\x01");
  EXPECT_EQ(j.at("model_id").get<std::string>(), "tab\there");
  EXPECT_TRUE(j.at("speed_mps").is_null());
  EXPECT_TRUE(j.at("length_m").is_null());
  EXPECT_EQ(std::string(buf, n).find("-0.000"), std::string::npos);
  EXPECT_NEAR(j.at("t_end_s").get<double>(), 1e40, 1e34);
}

TEST(EventJson, TooSmallBufferIsRefusedNotOverrun) {
  std::mt19937 rng(7);
  const Event e = sample_event(rng);
  char full[kMaxEventJsonBytes];
  const std::size_t n = format_event_json(e, full);
  ASSERT_GT(n, 10u);
  // Every shorter buffer is refused, and nothing is written past its end.
  for (std::size_t cap = 0; cap < n; cap += 7) {
    std::string guard(n + 16, '#');
    EXPECT_EQ(format_event_json(e, std::span<char>(guard.data(), cap)), 0u) << cap;
    for (std::size_t i = cap; i < guard.size(); ++i) ASSERT_EQ(guard[i], '#') << "overrun at " << i;
  }
  EXPECT_EQ(format_event_json(e, std::span<char>(full, n)), n);  // exactly enough is enough
}

TEST(EventJson, LongestEventFitsTheDocumentedMaximum) {
  Event e;
  e.id = std::numeric_limits<std::uint64_t>::max();
  e.class_id = 5;  // "hatchback", the longest name
  e.confidence = -9.9e14f;
  for (auto& s : e.scores) s = -9.9e14f;
  e.head = std::string(100, '\x01');  // every char escaped to 6
  e.model_id = std::string(100, '"');
  e.speed_source = std::string(100, '\x1f');
  e.speed_mps = e.length_m = e.width_m = e.height_m = e.latency_ms = e.compute_ms = -9.9e14f;
  e.speed_samples = std::numeric_limits<std::uint32_t>::max();
  e.speed_spread_mps = e.speed_coverage = -9.9e14f;
  e.t_start_s = e.t_end_s = -9.99e14;
  e.n_scans = e.n_points = std::numeric_limits<std::uint32_t>::max();
  e.truncated = false;
  e.speed_doubtful = false;  // "false" is the longer
  e.seq = std::numeric_limits<std::uint64_t>::max();
  e.axles = e.raised_axles = e.trailer_axles = 255;
  for (auto& p : e.axle_positions_m) p = -9.9e14f;
  e.height_over_first_axle_m = e.trailer_length_m = -9.9e14f;
  e.trailer = e.semitrailer = true;  // "true" + "semitrailer" is longer than "false" + null
  e.reversed = true;  // the optional key (issue 12 §3) counts too
  e.toll_class = std::string(100, '\x01');
  e.toll_scheme = std::string(100, '\x01');
  char buf[kMaxEventJsonBytes];
  const std::size_t n = format_event_json(e, buf);
  std::printf("longest event: %zu bytes (kMaxEventJsonBytes %zu)\n", n, kMaxEventJsonBytes);
  EXPECT_GT(n, 0u);
  EXPECT_TRUE(nlohmann::json::accept(std::string(buf, n)));
}

TEST(EventJson, AxlesTrailerAndTollClass) {
  Event e;
  e.axles = 3;
  e.axle_positions_m = {1.2f, 5.1f, 6.4f};
  e.raised_axles = 1;
  e.height_over_first_axle_m = 2.95f;
  char buf[kMaxEventJsonBytes];
  auto j = nlohmann::json::parse(std::string(buf, format_event_json(e, buf)));
  EXPECT_EQ(j.at("axles").get<int>(), 3);
  ASSERT_EQ(j.at("axle_positions_m").size(), 3u);
  EXPECT_NEAR(j.at("axle_positions_m")[2].get<double>(), 6.4, 1e-3);
  EXPECT_EQ(j.at("raised_axles").get<int>(), 1);
  EXPECT_NEAR(j.at("height_over_first_axle_m").get<double>(), 2.95, 1e-3);
  EXPECT_FALSE(j.at("trailer").get<bool>());
  EXPECT_TRUE(j.at("trailer_length_m").is_null());
  EXPECT_TRUE(j.at("trailer_kind").is_null());
  EXPECT_TRUE(j.at("toll_class").is_null());  // no scheme configured
  EXPECT_TRUE(j.at("toll_scheme").is_null());
  // More axles than listed: the count stays, the list stops at kMaxEventAxles.
  e.axles = 20;
  e.toll_scheme = "tls8+1";
  e.toll_class = "truck";
  j = nlohmann::json::parse(std::string(buf, format_event_json(e, buf)));
  EXPECT_EQ(j.at("axles").get<int>(), 20);
  EXPECT_EQ(j.at("axle_positions_m").size(), avc::pipeline::kMaxEventAxles);
  EXPECT_EQ(j.at("toll_class").get<std::string>(), "truck");
  EXPECT_EQ(j.at("toll_scheme").get<std::string>(), "tls8+1");
  e.trailer = true;  // trailer_kind: towed behind a tow bar, or a semitrailer
  j = nlohmann::json::parse(std::string(buf, format_event_json(e, buf)));
  EXPECT_EQ(j.at("trailer_kind").get<std::string>(), "towed");
  e.semitrailer = true;
  j = nlohmann::json::parse(std::string(buf, format_event_json(e, buf)));
  EXPECT_EQ(j.at("trailer_kind").get<std::string>(), "semitrailer");
  const std::string s(buf, format_event_json(e, buf));
  EXPECT_LT(s.find("\"truncated\""), s.find("\"axles\""));
  EXPECT_LT(s.find("\"axles\""), s.find("\"toll_scheme\""));
  // "reversed" only for a vehicle that backed out of the plane (other events keep their bytes).
  EXPECT_FALSE(j.contains("reversed"));
  e.reversed = true;
  j = nlohmann::json::parse(std::string(buf, format_event_json(e, buf)));
  EXPECT_TRUE(j.at("reversed").get<bool>());
}

TEST(EventJson, NoHeapAllocation) {
  std::mt19937 rng(99);
  Event events[16];
  for (auto& e : events) e = sample_event(rng);
  char buf[kMaxEventJsonBytes];
  std::size_t total = 0;
  avc::test::AllocScope scope;
  for (int i = 0; i < 2000; ++i) total += format_event_json(events[i % 16], buf);
  EXPECT_EQ(scope.count(), 0u);
  EXPECT_GT(total, 0u);
}

TEST(LatencyStats, MedianOverWindowAndMax) {
  avcd::LatencyStats s;
  EXPECT_EQ(s.p50_ms(), 0.f);
  for (int i = 1; i <= 5; ++i) s.add(static_cast<float>(i));
  EXPECT_EQ(s.p50_ms(), 3.f);
  EXPECT_EQ(s.max_ms(), 5.f);
  // Fill the window with 100s: the old samples leave the median, the max stays.
  for (std::size_t i = 0; i < avcd::LatencyStats::kWindow; ++i) s.add(1.f);
  EXPECT_EQ(s.p50_ms(), 1.f);
  EXPECT_EQ(s.max_ms(), 5.f);
  avc::test::AllocScope scope;
  float acc = 0.f;
  for (int i = 0; i < 100; ++i) {
    s.add(static_cast<float>(i));
    acc += s.p50_ms();
  }
  EXPECT_EQ(scope.count(), 0u);
  EXPECT_GT(acc, 0.f);
}

}  // namespace
