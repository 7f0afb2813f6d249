// dlib's reference predictor and the cascade on the bundled astronaut photo.
#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>

#include "reference/dlib_landmarks.h"
#include "face_detector.h"
#include "device_pipeline.h"

namespace mien::reference {
namespace {

GreyView viewOf(const cv::Mat& m) {
  return {m.data, m.cols, m.rows, int(m.step[0])};
}

TEST(ReferenceLandmarks, FindsTheAstronautsFace) {
  const ModelPaths paths;
  const cv::Mat img = cv::imread(std::string(MIEN_SOURCE_DIR) + "/config/samples/astronaut.png",
                                 cv::IMREAD_GRAYSCALE);
  ASSERT_FALSE(img.empty());
  CascadeDetector detector(paths.cascade);
  const auto box = detector.detect(viewOf(img));
  ASSERT_TRUE(box.has_value());
  // Her face is in the upper middle of the 512x512 photo.
  EXPECT_GT(box->x + box->width / 2, 150);
  EXPECT_LT(box->x + box->width / 2, 300);
  EXPECT_LT(box->y + box->height / 2, 220);

  DlibLandmarks predictor(paths.landmarkModel);
  Landmarks lm = predictor.predict(viewOf(img), *box);
  const FaceBox refined = predictor.boxFromLandmarks(lm);
  lm = predictor.predict(viewOf(img), refined);
  // Her right eye (36-41) is on the image's left; eyes above the mouth.
  EXPECT_LT(lm[36].x, lm[45].x);
  EXPECT_LT(lm[39].x, lm[42].x);
  EXPECT_LT(lm[37].y, lm[62].y);
  EXPECT_LT(lm[27].y, lm[33].y);
  // Tracking from her own landmarks is a fixed point: the box barely moves.
  const FaceBox again = predictor.boxFromLandmarks(predictor.predict(viewOf(img), refined));
  EXPECT_NEAR(again.x, refined.x, 0.03 * refined.width);
  EXPECT_NEAR(again.width, refined.width, 0.03 * refined.width);
}

TEST(ReferenceLandmarks, NoFaceInAFlatFrame) {
  const ModelPaths paths;
  CascadeDetector detector(paths.cascade);
  const cv::Mat black(480, 640, CV_8UC1, cv::Scalar(0)), white(480, 640, CV_8UC1, cv::Scalar(255));
  EXPECT_FALSE(detector.detect(viewOf(black)).has_value());
  EXPECT_FALSE(detector.detect(viewOf(white)).has_value());
  const cv::Mat tiny(1, 1, CV_8UC1, cv::Scalar(0));
  EXPECT_FALSE(detector.detect(viewOf(tiny)).has_value());
}

TEST(ReferenceLandmarks, MissingModelsGiveOneClearError) {
  try {
    DlibLandmarks p("/no/such/model.dat");
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("/no/such/model.dat"), std::string::npos);
  }
  EXPECT_THROW(CascadeDetector("/no/such/cascade.xml"), std::runtime_error);
}

}  // namespace
}  // namespace mien::reference
