// The emulated camera (synth:SCRIPT): opened through the dispatcher it is the
// renderer's frames and truth read from mien-synth-clip --stream (so that
// mien-device links no GL); its frames are reproducible, stamped like a
// file's, carry their ground truth, and the noise, blur, background and
// expression do what the script says.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <vector>

#include "camera/frame_source.h"
#include "camera/synth_source.h"

namespace mien {
namespace {

namespace fs = std::filesystem;

class SynthSourceTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::path(MIEN_BINARY_DIR) / "test_synth_source" /
           ::testing::UnitTest::GetInstance()->current_test_info()->name();
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  std::string script(const std::string& name, const std::string& text) {
    const std::string p = (dir_ / name).string();
    std::ofstream(p) << text;
    return p;
  }
  // Frame `index` of a source, as a copy.
  static std::vector<uint8_t> frameAt(FrameSource& s, int index) {
    Frame f;
    for (int i = 0; i <= index; ++i) EXPECT_EQ(s.next(f), FrameStatus::Ok);
    std::vector<uint8_t> out;
    for (int y = 0; y < f.grey.height; ++y)
      out.insert(out.end(), f.grey.row(y), f.grey.row(y) + f.grey.width);
    return out;
  }
  fs::path dir_;
};

TEST_F(SynthSourceTest, OpensABundledScriptByNameWithGroundTruthPerFrame) {
  std::string error;
  auto s = openFrameSource("synth:smile", error);
  ASSERT_TRUE(s) << error;
  auto* truth = dynamic_cast<GroundTruthSource*>(s.get());
  ASSERT_NE(truth, nullptr);
  EXPECT_EQ(truth->groundTruth(), nullptr);
  EXPECT_DOUBLE_EQ(s->fps(), 30.0);
  // The device's synth: camera is the renderer's, frame by frame and byte by byte.
  auto direct = synth::SynthSource::open("smile", error);
  ASSERT_TRUE(direct) << error;
  EXPECT_EQ(s->describe(), direct->describe());
  Frame f, g;
  int n = 0;
  while (s->next(f) == FrameStatus::Ok) {
    ASSERT_EQ(direct->next(g), FrameStatus::Ok);
    ASSERT_NE(truth->groundTruth(), nullptr);
    EXPECT_EQ(*truth->groundTruth(), *direct->groundTruth());
    EXPECT_EQ(truth->groundTruth()->sequence, f.index);
    EXPECT_EQ(truth->groundTruth()->captureTimeUs, f.captureTimeUs);
    EXPECT_EQ(f.captureTimeUs, uint64_t(double(n) * 1e6 / 30 + 0.5));
    EXPECT_EQ(f.index, g.index);
    EXPECT_EQ(f.captureTimeUs, g.captureTimeUs);
    ASSERT_EQ(f.grey.width, 640);
    ASSERT_EQ(f.grey.height, 480);
    for (int y = 0; y < 480; ++y)
      ASSERT_EQ(std::memcmp(f.grey.row(y), g.grey.row(y), 640), 0) << "frame " << n << " row " << y;
    ++n;
  }
  EXPECT_EQ(n, direct->script().frameCount);
  EXPECT_EQ(direct->next(g), FrameStatus::End);
  EXPECT_EQ(s->next(f), FrameStatus::End);
}

TEST_F(SynthSourceTest, BadScriptsGiveOneLine) {
  std::string error;
  EXPECT_FALSE(openFrameSource("synth:", error));
  EXPECT_NE(error.find("needs a script"), std::string::npos) << error;
  EXPECT_FALSE(openFrameSource("synth:no_such_script", error));
  EXPECT_NE(error.find("one of: asym_smile"), std::string::npos) << error;
  EXPECT_FALSE(
      openFrameSource("synth:" + script("b.toml", "[[key]]\nt = 0\nau = { CJV = 3 }\n"), error));
  EXPECT_NE(error.find("b.toml:3: key[0].au.CJV: must be in [0, 1]"), std::string::npos) << error;
  EXPECT_EQ(error.find('\n'), std::string::npos);
  EXPECT_FALSE(openFrameSource("synth:smile?noise=3", error));
  EXPECT_NE(error.find("takes no options"), std::string::npos) << error;
}

TEST_F(SynthSourceTest, FramesAreReproducibleWithNoiseOfTheScriptsSigma) {
  const std::string plain =
      script("plain.toml", "size = [160, 120]\n[[key]]\nt = 0\n[[key]]\nt = 1\n");
  const std::string noisy = script(
      "noisy.toml", "size = [160, 120]\nnoise = 4\nseed = 9\n[[key]]\nt = 0\n[[key]]\nt = 1\n");
  std::string error;
  auto a = synth::SynthSource::open(noisy, error);
  auto b = synth::SynthSource::open(noisy, error);
  auto c = synth::SynthSource::open(plain, error);
  ASSERT_TRUE(a && b && c) << error;
  const auto fa = frameAt(*a, 3), fb = frameAt(*b, 3), fc = frameAt(*c, 3);
  EXPECT_EQ(fa, fb);
  // The background (34, 36, 42) is far from 0 and 255: no clipping there.
  double sum = 0, sum2 = 0;
  int count = 0;
  for (int y = 0; y < 20; ++y) {
    for (int x = 0; x < 20; ++x) {
      const double d = double(fa[std::size_t(y * 160 + x)]) - double(fc[std::size_t(y * 160 + x)]);
      sum += d;
      sum2 += d * d;
      ++count;
    }
  }
  const double mean = sum / count, sd = std::sqrt(sum2 / count - mean * mean);
  EXPECT_NEAR(mean, 0.0, 0.6);
  EXPECT_NEAR(sd, 4.0, 0.5);
  // The next frame has fresh noise.
  EXPECT_NE(frameAt(*a, 0), fa);
}

// Sum of squared horizontal differences: a blurred frame has less.
double edgeEnergy(const std::vector<uint8_t>& g, int w) {
  double e = 0;
  for (std::size_t i = 1; i < g.size(); ++i) {
    if (i % std::size_t(w)) e += std::pow(double(g[i]) - double(g[i - 1]), 2);
  }
  return e;
}

TEST_F(SynthSourceTest, BlurSoftensTheFace) {
  std::string error;
  auto sharp =
      synth::SynthSource::open(script("s.toml", "size = [160, 120]\n[[key]]\nt = 0\n"), error);
  auto soft = synth::SynthSource::open(
      script("b.toml", "size = [160, 120]\nblur = 1.5\n[[key]]\nt = 0\n"), error);
  ASSERT_TRUE(sharp && soft) << error;
  const auto a = frameAt(*sharp, 0), b = frameAt(*soft, 0);
  EXPECT_LT(edgeEnergy(b, 160), 0.6 * edgeEnergy(a, 160));
  // Blur keeps the mean brightness.
  double ma = 0, mb = 0;
  for (std::size_t i = 0; i < a.size(); ++i) ma += a[i], mb += b[i];
  EXPECT_NEAR(mb / double(b.size()), ma / double(a.size()), 0.5);
}

TEST_F(SynthSourceTest, PlainAndImageBackgrounds) {
  cv::Mat img(120, 160, CV_8UC3);
  for (int y = 0; y < 120; ++y) {
    for (int x = 0; x < 160; ++x)
      img.at<cv::Vec3b>(y, x) = cv::Vec3b(uint8_t(x), uint8_t(2 * y), 90);
  }
  ASSERT_TRUE(cv::imwrite((dir_ / "bg.png").string(), img));
  std::string error;
  auto plain = synth::SynthSource::open(
      script("p.toml", "size = [160, 120]\nbackground = [200, 100, 50]\n[[key]]\nt = 0\n"), error);
  auto image = synth::SynthSource::open(
      script("i.toml", "size = [160, 120]\nbackground = \"bg.png\"\n[[key]]\nt = 0\n"), error);
  ASSERT_TRUE(plain && image) << error;
  Frame f;
  ASSERT_EQ(plain->next(f), FrameStatus::Ok);
  const auto rgb = plain->rgb();
  EXPECT_EQ(rgb[0], 200);
  EXPECT_EQ(rgb[1], 100);
  EXPECT_EQ(rgb[2], 50);
  EXPECT_EQ(f.grey.at(0, 0), (4899 * 200 + 9617 * 100 + 1868 * 50 + 8192) >> 14);
  ASSERT_EQ(image->next(f), FrameStatus::Ok);
  const auto irgb = image->rgb();
  for (auto [x, y] : {std::pair{3, 5}, {150, 7}, {10, 110}, {155, 115}}) {
    const std::size_t k = (std::size_t(y) * 160 + std::size_t(x)) * 3;
    EXPECT_EQ(irgb[k], 90) << x << "," << y;  // RGB: the image's BGR swapped
    EXPECT_EQ(irgb[k + 1], 2 * y);
    EXPECT_EQ(irgb[k + 2], x);
  }
  // The face covers the centre.
  const std::size_t c = (60 * 160 + 80) * 3;
  EXPECT_FALSE(irgb[c] == 90 && irgb[c + 1] == 120 && irgb[c + 2] == 80);
}

// An open jaw changes the lower part of the face, not the brows.
TEST_F(SynthSourceTest, TheJawMovesTheLowerFace) {
  std::string error;
  auto closed = synth::SynthSource::open(script("c.toml", "[[key]]\nt = 0\n"), error);
  auto open =
      synth::SynthSource::open(script("o.toml", "[[key]]\nt = 0\nau = { CJV = 1 }\n"), error);
  ASSERT_TRUE(closed && open) << error;
  const auto a = frameAt(*closed, 0), b = frameAt(*open, 0);
  int top = 480, bottom = 0;
  for (int y = 0; y < 480; ++y) {
    for (int x = 0; x < 640; ++x) {
      if (a[std::size_t(y * 640 + x)] != a[0]) top = std::min(top, y), bottom = std::max(bottom, y);
    }
  }
  ASSERT_LT(top, bottom);
  long upper = 0, lower = 0;
  const int mid = (top + bottom) / 2;
  for (int y = 0; y < 480; ++y) {
    for (int x = 0; x < 640; ++x) {
      if (std::abs(int(a[std::size_t(y * 640 + x)]) - int(b[std::size_t(y * 640 + x)])) > 20) {
        (y < mid ? upper : lower) += 1;
      }
    }
  }
  EXPECT_GT(lower, 500);
  EXPECT_LT(upper, lower / 10);
  // The face at the default 500 mm is a webcam's size: 150-300 rows.
  EXPECT_GT(bottom - top, 150);
  EXPECT_LT(bottom - top, 300);
}

}  // namespace
}  // namespace mien
