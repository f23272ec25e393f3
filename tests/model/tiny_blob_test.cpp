// One file serves x86-64 and aarch64: tests/data/model/tiny.avcm (built on x86-64 by the command
// in tests/data/model/README.md) is loaded here on every architecture, and the decisions of all
// three heads for the probe vehicles of tools/model/probes.hpp must equal the golden list
// tests/data/model/tiny.golden.txt that `avc-model inspect --probes 6` printed on x86-64.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <iterator>
#include <sstream>
#include <string>
#include <vector>

#include "../tools/model/probes.hpp"
#include "avc/bow/classifier.hpp"
#include "avc/model/model_view.hpp"

namespace avc::model {
namespace {

std::vector<std::uint8_t> read_all(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>()};
}

TEST(TinyBlob, LoadsAndDecidesAsOnTheHostThatBuiltIt) {
  const std::string dir = std::string(AVC_TEST_DATA_DIR) + "/model/";
  const auto bytes = read_all(dir + "tiny.avcm");
  ASSERT_GT(bytes.size(), kHeaderBytes) << "missing " << dir << "tiny.avcm";
  ModelView view;
  char msg[256];
  ASSERT_EQ(load_model(bytes, "tiny.avcm", &view, msg), Status::Ok) << msg;
  EXPECT_STREQ(view.model_id(), "tiny-k8-s1");
  // Committed before format version 2: a version-1 blob still loads, without a reject threshold.
  EXPECT_EQ(view.info().version, 1u);
  EXPECT_EQ(view.info().min_confidence, 0.f);
  EXPECT_EQ(view.info().vocab_size, 8u);
  EXPECT_EQ(view.info().class_count, 3u);
  EXPECT_STREQ(view.class_name(0), "bike");
  EXPECT_STREQ(view.class_name(1), "bus");
  EXPECT_STREQ(view.class_name(2), "sedan");

  std::ifstream golden(dir + "tiny.golden.txt");
  ASSERT_TRUE(golden) << "missing tiny.golden.txt";
  std::string line;
  ASSERT_TRUE(std::getline(golden, line));
  // "# avc-model inspect --probes N tiny.avcm (model ID, hash HEX)"
  const auto h = line.find("hash ");
  ASSERT_NE(h, std::string::npos) << line;
  EXPECT_EQ(std::strtoull(line.substr(h + 5, 16).c_str(), nullptr, 16), view.info().content_hash);

  bow::Classifier clf;
  ASSERT_EQ(clf.load(view, "tiny.avcm", msg), Status::Ok) << msg;
  int lines = 0;
  while (std::getline(golden, line)) {
    std::istringstream ss(line);
    std::string word, head, cls;
    std::size_t probe = 0;
    double conf = 0;
    ss >> word >> probe >> head >> cls >> conf;
    ASSERT_EQ(word, "probe") << line;
    Head hd = Head::Svm;
    if (head == "vote") hd = Head::Vote;
    if (head == "vfh") hd = Head::VfhNn;
    const tools::Probe p = tools::make_probe(view, probe);
    bow::ClassifyResult r;
    ASSERT_EQ(clf.classify(p.view(), hd, &r), Status::Ok);
    EXPECT_EQ(std::string(r.class_id >= 0 ? r.class_name : "none"), cls) << line;
    EXPECT_NEAR(r.confidence, conf, 2e-6) << line;
    for (std::size_t c = 0; c < kNumClasses; ++c) {
      double s = 0;
      ss >> s;
      EXPECT_NEAR(r.scores[c], s, 2e-6) << line << " class " << c;
    }
    ++lines;
  }
  EXPECT_EQ(lines, 6 * kNumHeads);
}

}  // namespace
}  // namespace avc::model
