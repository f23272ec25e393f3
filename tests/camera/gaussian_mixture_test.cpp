// GaussianMixtureBackground against its oracle, OpenCV's BackgroundSubtractorMOG2 with the same
// parameters: the masks (0, 127, 255) agree pixel for pixel on a synthetic sequence with noise,
// vehicles brighter and darker than the road (shadows), one that stops for longer than the
// model takes to learn it, frozen frames (learning rate 0, where classify() must give the same mask) and a restart
// (learning rate 1); no allocation per
// frame. Bit-for-bit equality is not asserted: the two may round a multiply-add differently
// (fused on one, not the other), which can flip a comparison at a threshold now and then.
#include <gtest/gtest.h>

#include <opencv2/video/background_segm.hpp>
#include <random>
#include <vector>

#include "avc/vision/gaussian_mixture.hpp"
#include "support/alloc_counter.hpp"

namespace {

using namespace avc::vision;

struct Scene {
  int w, h;
  std::vector<std::uint8_t> road;
  std::mt19937 rng{11};
  std::normal_distribution<float> noise{0.f, 2.5f};
  Scene(int w_, int h_) : w(w_), h(h_), road(static_cast<std::size_t>(w_) * h_) {
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) road[static_cast<std::size_t>(y) * w + x] = static_cast<std::uint8_t>(60 + (x * 7 + y * 13) % 50);
  }
  // Frame i: a bright box crossing at 5 px/frame; a darker box (a shadow-like 0.7 x road) at
  // 3 px/frame; a textured box that drives in, stands frames 120-320 and drives off.
  void frame(int i, cv::Mat& out) {
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) {
        float v = road[static_cast<std::size_t>(y) * w + x];
        const int bx = -60 + 5 * (i % 80), dx = w - 3 * (i % 120);
        if (x >= bx && x < bx + 50 && y >= 10 && y < 40) v = 200.f + static_cast<float>((x * 3) % 20);
        if (x >= dx && x < dx + 40 && y >= 50 && y < 70) v *= 0.7f;
        const int sx = i < 120 ? -80 + 2 * i : (i < 320 ? 160 : 160 + 4 * (i - 320));
        if (x >= sx && x < sx + 60 && y >= 75 && y < 100) v = 20.f + static_cast<float>((x * 11 + y * 5) % 90);
        v += noise(rng);
        out.at<std::uint8_t>(y, x) = static_cast<std::uint8_t>(std::clamp(v, 0.f, 255.f));
      }
  }
};

void run_against_opencv(int mixtures, int w, int h) {
  Scene scene(w, h);
  MixtureConfig mc;
  mc.mixtures = mixtures;
  GaussianMixtureBackground ours;
  ASSERT_EQ(ours.configure(w, h, mc), avc::Status::Ok);
  cv::Ptr<cv::BackgroundSubtractorMOG2> oracle = cv::createBackgroundSubtractorMOG2(500, 16, true);
  oracle->setNMixtures(mixtures);
  cv::Mat img(h, w, CV_8UC1), want(h, w, CV_8UC1), got(h, w, CV_8UC1), cls(h, w, CV_8UC1);
  std::uint64_t differ = 0, total = 0, fg = 0, shadow = 0, allocs = 0;
  for (int i = 0; i < 420; ++i) {
    scene.frame(i, img);
    // frozen while the box stands; a learning rate of 1 restarts the model
    const double lr = (i >= 150 && i < 250) ? 0.0 : (i == 380 ? 1.0 : -1.0);
    const bool frozen = lr == 0.0;
    if (frozen) ours.classify(ConstMaskView(img.data, w, h, img.step), MaskView{cls.data, w, h, cls.step});
    oracle->apply(img, want, lr);
    {
      avc::test::AllocScope scope;
      ours.apply(ConstMaskView(img.data, w, h, img.step), MaskView{got.data, w, h, got.step}, lr);
      allocs += scope.count();
    }
    // classify() gives apply()'s mask without learning (and leaves the model as it was)
    if (frozen) {
      EXPECT_EQ(cv::countNonZero(cls != got), 0) << "classify, frame " << i;
    }
    std::uint64_t d = 0;
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) {
        const std::uint8_t a = want.at<std::uint8_t>(y, x), b = got.at<std::uint8_t>(y, x);
        d += a != b;
        fg += a == 255;
        shadow += a == 127;
      }
    EXPECT_LE(d, static_cast<std::uint64_t>(w * h / 200)) << "frame " << i;  // <= 0.5 % in any frame
    differ += d;
    total += static_cast<std::uint64_t>(w) * h;
  }
  EXPECT_EQ(allocs, 0u);
  // the sequence exercises all three classes
  EXPECT_GT(fg, total / 100);
  EXPECT_GT(shadow, total / 200);
  EXPECT_LE(differ, total / 10000) << differ << " of " << total << " pixels differ";  // <= 0.01 %
  std::printf("mixtures %d, %dx%d: %llu of %llu mask pixels differ from OpenCV's MOG2 (foreground %llu, shadow %llu)\n",
              mixtures, w, h, static_cast<unsigned long long>(differ), static_cast<unsigned long long>(total),
              static_cast<unsigned long long>(fg), static_cast<unsigned long long>(shadow));
}

TEST(GaussianMixture, MatchesOpenCvMog2FiveMixtures) { run_against_opencv(5, 322, 110); }
TEST(GaussianMixture, MatchesOpenCvMog2ThreeMixtures) { run_against_opencv(3, 320, 110); }
TEST(GaussianMixture, MatchesOpenCvMog2OneMixture) { run_against_opencv(1, 161, 110); }

TEST(GaussianMixture, RefusesBadConfig) {
  GaussianMixtureBackground g;
  MixtureConfig mc;
  EXPECT_EQ(g.configure(0, 10, mc), avc::Status::InvalidArgument);
  mc.mixtures = 9;
  EXPECT_EQ(g.configure(10, 10, mc), avc::Status::InvalidArgument);
  mc.mixtures = 5;
  mc.history = 0;
  EXPECT_EQ(g.configure(10, 10, mc), avc::Status::InvalidArgument);
}

}  // namespace
