// mien-device's pipeline, composed: a face gives a face packet, losing it
// gives "no face" packets that keep the last pose and relax the AUs to
// neutral.
#include <gtest/gtest.h>

#include <filesystem>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "device_pipeline.h"

namespace mien {
namespace {

const std::string kData = MIEN_SHARED_DATA;

// The grey frames of a shared clip; empty when the shared data is absent.
std::vector<cv::Mat> clipFrames(const std::string& name, int most = 1 << 30) {
  std::vector<cv::Mat> out;
  cv::VideoCapture cap(kData + "/videos/" + name);
  cv::Mat bgr;
  while (int(out.size()) < most && cap.read(bgr)) {
    cv::Mat grey;
    cv::cvtColor(bgr, grey, cv::COLOR_BGR2GRAY);
    out.push_back(grey);
  }
  return out;
}

Frame frameOf(const cv::Mat& m, uint32_t index) {
  Frame f;
  f.grey = {m.data, m.cols, m.rows, int(m.step[0])};
  f.index = index;
  f.captureTimeUs = index * 33333ull;
  return f;
}

TEST(DevicePipeline, FaceThenNoFace) {
  ChainOptions options;
  options.deviceId = 7;
  DevicePipeline chain(ModelPaths::fromConfigDir(std::string(MIEN_SOURCE_DIR) + "/config"),
                       options);
  const cv::Mat face = cv::imread(std::string(MIEN_SOURCE_DIR) + "/config/samples/astronaut.png",
                                  cv::IMREAD_GRAYSCALE);
  ASSERT_FALSE(face.empty());
  AuFrame a = chain.process(frameOf(face, 0));
  ASSERT_TRUE(a.facePresent());
  EXPECT_EQ(a.deviceId, 7);
  EXPECT_GT(a.confidence, 0);
  EXPECT_GT(a.pose.tz.toDouble(), 100.0);
  // Second frame: tracked from the landmarks, no detector run.
  const uint64_t runs = chain.pipeline().detectorRuns();
  AuFrame b = chain.process(frameOf(face, 1));
  ASSERT_TRUE(b.facePresent());
  EXPECT_EQ(chain.pipeline().detectorRuns(), runs);

  const cv::Mat black(face.rows, face.cols, CV_8UC1, cv::Scalar(0));
  // Put a known expression into the last frame, then lose the face.
  AuFrame lost = chain.process(frameOf(black, 2));
  EXPECT_FALSE(lost.facePresent());
  EXPECT_EQ(lost.confidence, 0);
  EXPECT_EQ(lost.pose, b.pose);  // the last pose is kept
  double prev = 0;
  for (size_t i = 0; i < kAuCount; ++i) prev += std::abs(lost.au[i].toDouble());
  for (int k = 3; k < 60; ++k) lost = chain.process(frameOf(black, k));
  double sum = 0;
  for (size_t i = 0; i < kAuCount; ++i) sum += std::abs(lost.au[i].toDouble());
  EXPECT_EQ(sum, 0.0);  // relaxed all the way to neutral
  EXPECT_LE(sum, prev);
  EXPECT_EQ(lost.captureTimeUs, 59 * 33333ull);
}

TEST(DevicePipeline, KeepsAHalfTurnedFaceThroughItsReChecks) {
  // Willem Dafoe turns about 30 degrees in frames 70-90 of tv_dafoe: the
  // cascade's re-check at the usual scale misses him there, and one missed
  // re-check dropped the face for the ten frames re-acquisition took. The
  // detector's second, closer look (face_detector.h) keeps him.
  const std::vector<cv::Mat> frames = clipFrames("more/tv_dafoe.mp4");
  if (frames.empty())
    GTEST_SKIP() << "shared data absent: " << kData << "/videos/more/tv_dafoe.mp4";
  ChainOptions options;
  options.verify = VerifyMode::Inline;  // a run that depends on its frames only
  DevicePipeline chain(ModelPaths::fromConfigDir(std::string(MIEN_SOURCE_DIR) + "/config"),
                       options);
  int lost = 0;
  for (uint32_t i = 0; i < frames.size(); ++i) {
    lost += !chain.process(frameOf(frames[i], i)).facePresent();
  }
  EXPECT_EQ(lost, 0) << "of " << frames.size() << " frames";
  EXPECT_GE(chain.pipeline().detectorRuns(), frames.size() / 15) << "the face was re-checked";
}

TEST(DevicePipeline, DropsAFaceThatGaveWayToBackground) {
  // The second look must not keep a face that went: a talking head (d10),
  // then the lower half of another clip's frame (a shirt and a wall).
  const std::vector<cv::Mat> head = clipFrames("d10.mp4", 52);
  const std::vector<cv::Mat> other = clipFrames("d13.mp4", 1);
  if (head.size() < 52 || other.empty()) GTEST_SKIP() << "shared data absent: " << kData;
  cv::Mat background;
  cv::resize(other[0](cv::Rect(0, other[0].rows / 2, other[0].cols, other[0].rows / 2)), background,
             head[0].size());
  ChainOptions options;
  options.verify = VerifyMode::Inline;
  DevicePipeline chain(ModelPaths::fromConfigDir(std::string(MIEN_SOURCE_DIR) + "/config"),
                       options);
  uint32_t i = 0;
  for (; i < head.size(); ++i) ASSERT_TRUE(chain.process(frameOf(head[i], i)).facePresent()) << i;
  int face = 0;
  for (; i < 150; ++i) face += chain.process(frameOf(background, i)).facePresent();
  // At most until the next re-check (every 15 frames) and its second look;
  // the fit's error drops it sooner (4 frames after the cut, here).
  EXPECT_LE(face, 15);
}

}  // namespace
}  // namespace mien
