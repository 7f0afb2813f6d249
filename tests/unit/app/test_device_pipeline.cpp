// mien-device's pipeline, composed: a face gives a face packet, losing it
// gives "no face" packets that keep the last pose and relax the AUs to
// neutral.
#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>

#include "device_pipeline.h"

namespace mien {
namespace {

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

}  // namespace
}  // namespace mien
