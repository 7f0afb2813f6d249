// The file frame source: a single image repeated, a folder, a video, and the
// errors a user can make.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "camera/frame_source.h"

namespace mien {
namespace {

namespace fs = std::filesystem;

class FileSourceTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::path(MIEN_BINARY_DIR) / "test_camera_file" /
           ::testing::UnitTest::GetInstance()->current_test_info()->name();
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  cv::Mat pattern(int w, int h, int seed) {
    cv::Mat m(h, w, CV_8UC3);
    for (int y = 0; y < h; ++y) {
      for (int x = 0; x < w; ++x) m.at<cv::Vec3b>(y, x) = cv::Vec3b(x + seed, y, (x ^ y) & 255);
    }
    return m;
  }
  fs::path dir_;
};

TEST_F(FileSourceTest, RepeatsAnImageAndTimesItAtTheGivenRate) {
  const cv::Mat img = pattern(40, 30, 0);
  const std::string path = (dir_ / "a.png").string();
  ASSERT_TRUE(cv::imwrite(path, img));
  std::string error;
  auto src = openFrameSource("file:" + path + "?repeat=3&fps=10", error);
  ASSERT_TRUE(src) << error;
  cv::Mat grey;
  cv::cvtColor(img, grey, cv::COLOR_BGR2GRAY);
  for (uint32_t k = 0; k < 3; ++k) {
    Frame f;
    ASSERT_EQ(src->next(f), FrameStatus::Ok);
    EXPECT_EQ(f.index, k);
    EXPECT_EQ(f.captureTimeUs, k * 100000u);
    ASSERT_EQ(f.grey.width, 40);
    ASSERT_EQ(f.grey.height, 30);
    EXPECT_EQ(f.grey.at(5, 7), grey.at<uint8_t>(7, 5));
  }
  Frame f;
  EXPECT_EQ(src->next(f), FrameStatus::End);
  EXPECT_EQ(src->next(f), FrameStatus::End);
}

TEST_F(FileSourceTest, PlaysAFolderInNameOrder) {
  for (int k : {2, 0, 1}) {
    cv::Mat m(8, 8, CV_8UC1, cv::Scalar(10 * k));
    ASSERT_TRUE(cv::imwrite((dir_ / ("f" + std::to_string(k) + ".png")).string(), m));
  }
  std::ofstream((dir_ / "notes.txt").string()) << "not an image";
  std::string error;
  auto src = openFrameSource("file:" + dir_.string(), error);
  ASSERT_TRUE(src) << error;
  for (int k = 0; k < 3; ++k) {
    Frame f;
    ASSERT_EQ(src->next(f), FrameStatus::Ok);
    EXPECT_EQ(f.grey.at(0, 0), 10 * k);
  }
  Frame f;
  EXPECT_EQ(src->next(f), FrameStatus::End);
}

TEST_F(FileSourceTest, SkipsAnImageItCannotDecodeAndSaysWhichOnce) {
  // f1.png is a PNG cut to its first 40 bytes; f3.png, the last, is cut too.
  for (int k : {0, 1, 2, 3}) {
    cv::Mat m(8, 8, CV_8UC1, cv::Scalar(10 * k));
    const std::string path = (dir_ / ("f" + std::to_string(k) + ".png")).string();
    ASSERT_TRUE(cv::imwrite(path, m));
    if (k == 1 || k == 3) fs::resize_file(path, 40);
  }
  std::string error;
  auto src = openFrameSource("file:" + dir_.string() + "?repeat=2", error);
  ASSERT_TRUE(src) << error;
  std::vector<int> seen;
  std::vector<uint64_t> times;
  std::vector<std::string> warnings;
  Frame f;
  FrameStatus st;
  while ((st = src->next(f)) == FrameStatus::Ok) {
    seen.push_back(f.grey.at(0, 0));
    times.push_back(f.captureTimeUs);
    for (auto& w : src->takeWarnings()) warnings.push_back(w);
  }
  EXPECT_EQ(st, FrameStatus::End);  // the folder finishes: no error, no endless reopening
  EXPECT_EQ(seen, (std::vector<int>{0, 20, 0, 20}));
  for (size_t i = 1; i < times.size(); ++i) EXPECT_GT(times[i], times[i - 1]);
  for (auto& w : src->takeWarnings()) warnings.push_back(w);
  ASSERT_EQ(warnings.size(), 2u);  // each bad file once, over both passes
  EXPECT_NE(warnings[0].find("f1.png: cannot decode it as an image"), std::string::npos);
  EXPECT_NE(warnings[1].find("f3.png"), std::string::npos);
}

TEST_F(FileSourceTest, AFolderOfUndecodableImagesIsAnError) {
  for (int k : {0, 1}) {
    const std::string path = (dir_ / ("g" + std::to_string(k) + ".png")).string();
    std::ofstream(path) << "\x89PNG not really";
  }
  std::string error;
  EXPECT_FALSE(openFrameSource("file:" + dir_.string(), error));
  EXPECT_NE(error.find("no image in " + dir_.string() + " can be decoded"), std::string::npos)
      << error;
}

TEST_F(FileSourceTest, PlaysAVideo) {
  const std::string path = (dir_ / "v.avi").string();
  cv::VideoWriter w(path, cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), 25, cv::Size(64, 48));
  ASSERT_TRUE(w.isOpened());
  for (int k = 0; k < 5; ++k) w.write(pattern(64, 48, 40 * k));
  w.release();
  std::string error;
  auto src = openFrameSource("file:" + path, error);
  ASSERT_TRUE(src) << error;
  EXPECT_DOUBLE_EQ(src->fps(), 25.0);
  int n = 0;
  Frame f;
  while (src->next(f) == FrameStatus::Ok) {
    EXPECT_EQ(f.grey.width, 64);
    EXPECT_EQ(f.captureTimeUs, uint64_t(n) * 40000u);
    ++n;
  }
  EXPECT_EQ(n, 5);
}

TEST_F(FileSourceTest, ErrorsAreOneClearLine) {
  std::string error;
  EXPECT_FALSE(openFrameSource("file:" + (dir_ / "missing.mp4").string(), error));
  EXPECT_NE(error.find("no such file"), std::string::npos) << error;
  EXPECT_FALSE(openFrameSource("file:" + dir_.string(), error));
  EXPECT_NE(error.find("no images"), std::string::npos) << error;
  EXPECT_FALSE(openFrameSource("file:", error));
  EXPECT_FALSE(openFrameSource("webcam:0", error));
  EXPECT_NE(error.find("unknown camera"), std::string::npos) << error;
  const std::string junk = (dir_ / "junk.png").string();
  std::ofstream(junk) << "this is not a png";
  EXPECT_FALSE(openFrameSource("file:" + junk, error));
  EXPECT_NE(error.find("cannot decode"), std::string::npos) << error;
  ASSERT_TRUE(cv::imwrite((dir_ / "ok.png").string(), pattern(8, 8, 0)));
  EXPECT_FALSE(openFrameSource("file:" + (dir_ / "ok.png").string() + "?repeat=0", error));
  EXPECT_FALSE(openFrameSource("file:" + (dir_ / "ok.png").string() + "?speed=2", error));
  EXPECT_NE(error.find("unknown option"), std::string::npos) << error;
  for (const std::string& e : {error}) EXPECT_EQ(e.find('\n'), std::string::npos);
}

}  // namespace
}  // namespace mien
