// The fixed-point Algorithm 1 (firmware/core/fit/face_fitter.h) against the
// same energies solved in double by Ceres (reference/state_aware_reference.h),
// on landmark sequences: synthetic with noise, and dlib's landmarks on real
// faces (the bundled astronaut photo moved about; the shared videos when
// present). Tolerances in AU units, stated below.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>
#include <random>

#include "fit/face_fitter.h"
#include "reference/candide_scene.h"
#include "reference/dlib_landmarks.h"
#include "face_detector.h"
#include "reference/state_aware_reference.h"
#include "device_pipeline.h"

namespace mien {
namespace {

using fixed::Q15_16;

// The fixed-point fit runs a few Gauss-Newton iterations per step, Ceres
// runs to convergence: they agree to within this, per AU and frame...
constexpr double kMaxAuDifference = 0.06;
// ...and on average over a sequence to within this.
constexpr double kMeanAuDifference = 0.005;

struct Comparison {
  double maxAu = 0, meanAu = 0, maxAngle = 0;
  int frames = 0;
};

class FixedVsCeres : public ::testing::Test {
 protected:
  FixedVsCeres()
      : scene_(std::string(MIEN_SOURCE_DIR) + "/config"),
        model_(fit::buildFitModel(scene_.model(), scene_.aus(), scene_.map())) {}

  Comparison compare(const std::vector<reference::Landmarks>& sequence,
                     const std::vector<std::optional<FaceStates>>& states, int width, int height) {
    fit::FitterConfig config;
    fit::FaceFitter fixedFit(model_, config);
    reference::StateAwareReference ceresFit(scene_.model(), scene_.aus(), scene_.map(), config);
    const double focal = width;
    const fit::PinholeCamera camera{Q15_16(focal), Q15_16(width / 2.0), Q15_16(height / 2.0)};
    Comparison c;
    double sum = 0;
    for (size_t t = 0; t < sequence.size(); ++t) {
      Landmarks68 q;
      for (int i = 0; i < 68; ++i) q[i] = {Q15_16(sequence[t][i].x), Q15_16(sequence[t][i].y)};
      const auto st = states.empty() ? std::nullopt : states[t];
      const fit::FitResult a = fixedFit.process(q, width, height, camera, st);
      const reference::ReferenceFit b =
          ceresFit.process(sequence[t], focal, width / 2.0, height / 2.0, st);
      EXPECT_EQ(a.status, fit::FitStatus::Ok) << "frame " << t;
      EXPECT_TRUE(b.ok);
      for (size_t k = 0; k < kAuCount; ++k) {
        const double d = std::fabs(a.au[k].toDouble() - b.au[k]);
        c.maxAu = std::max(c.maxAu, d);
        sum += d;
      }
      for (int k = 0; k < 3; ++k) {
        const double pa = (k == 0 ? a.pose.rx : k == 1 ? a.pose.ry : a.pose.rz).toDouble();
        c.maxAngle = std::max(c.maxAngle, std::fabs(pa - b.pose[k]));
      }
      ++c.frames;
    }
    c.meanAu = sum / (kAuCount * std::max(1, c.frames));
    std::printf("    %d frames: AU difference max %.4f mean %.4f, angle max %.4f rad\n", c.frames,
                c.maxAu, c.meanAu, c.maxAngle);
    return c;
  }

  void expectAgreement(const Comparison& c) {
    EXPECT_GT(c.frames, 0);
    EXPECT_LE(c.maxAu, kMaxAuDifference);
    EXPECT_LE(c.meanAu, kMeanAuDifference);
    EXPECT_LE(c.maxAngle, 0.02);
  }

  testref::CandideScene scene_;
  fit::FitModel model_;
};

TEST_F(FixedVsCeres, SyntheticSequenceWithNoiseAndStates) {
  std::mt19937 rng(7);
  std::normal_distribution<double> noise(0.0, 0.7);
  std::vector<reference::Landmarks> seq;
  std::vector<std::optional<FaceStates>> states;
  for (int t = 0; t < 40; ++t) {
    testref::Scene s;
    s.ry = 0.3 * std::sin(t * 0.15);
    s.rx = 0.1 * std::sin(t * 0.1);
    s.tz = 600 + 50 * std::sin(t * 0.05);
    s.sigma[0] = 0.2;
    s.au[index(Au::CJV)] = 0.3 + 0.3 * std::sin(t * 0.3);
    s.au[index(Au::LCV)] = s.au[index(Au::RCV)] = 0.4 * std::sin(t * 0.2);
    s.au[index(Au::LBV)] = s.au[index(Au::RBV)] = 0.3 * std::cos(t * 0.25);
    const auto lm = scene_.landmarks(s);
    reference::Landmarks out;
    for (int i = 0; i < 68; ++i)
      out[i] = {float(lm[i].u + noise(rng)), float(lm[i].v + noise(rng))};
    seq.push_back(out);
    FaceStates st;
    st.mouthEmotion = t % 20 < 10 ? Tristate::Positive : Tristate::Neutral;
    st.mouthClosed = t % 13 < 4;
    st.mouthShape = t % 17 < 5 ? Tristate::Negative : Tristate::Neutral;
    states.push_back(t < 20 ? std::optional<FaceStates>{} : std::optional<FaceStates>{st});
  }
  expectAgreement(compare(seq, states, 640, 480));
}

// dlib landmarks on frames; the reference detector finds the face once.
std::vector<reference::Landmarks> dlibSequence(const std::vector<cv::Mat>& frames) {
  const ModelPaths paths;
  CascadeDetector detector(paths.cascade);
  reference::DlibLandmarks predictor(paths.landmarkModel);
  std::vector<reference::Landmarks> out;
  std::optional<reference::FaceBox> box;
  for (const cv::Mat& f : frames) {
    const GreyView v{f.data, f.cols, f.rows, int(f.step[0])};
    if (!box) box = detector.detect(v);
    if (!box) continue;
    reference::Landmarks lm = predictor.predict(v, *box);
    box = predictor.boxFromLandmarks(lm);
    lm = predictor.predict(v, *box);
    out.push_back(lm);
  }
  return out;
}

TEST_F(FixedVsCeres, DlibLandmarksOnTheAstronaut) {
  const cv::Mat img = cv::imread(std::string(MIEN_SOURCE_DIR) + "/config/samples/astronaut.png",
                                 cv::IMREAD_GRAYSCALE);
  ASSERT_FALSE(img.empty());
  std::vector<cv::Mat> frames;
  for (int t = 0; t < 20; ++t) {
    cv::Mat m = cv::getRotationMatrix2D(cv::Point2f(256, 256), 4.0 * std::sin(t * 0.4),
                                        1.0 + 0.05 * std::sin(t * 0.3));
    m.at<double>(0, 2) += 10 * std::sin(t * 0.5);
    cv::Mat f;
    cv::warpAffine(img, f, m, img.size());
    frames.push_back(f);
  }
  const auto seq = dlibSequence(frames);
  ASSERT_EQ(seq.size(), frames.size());
  expectAgreement(compare(seq, {}, img.cols, img.rows));
}

TEST_F(FixedVsCeres, DlibLandmarksOnSharedVideos) {
  const std::string dir = std::string(MIEN_SHARED_DATA) + "/videos";
  if (!std::filesystem::exists(dir + "/d10.mp4")) GTEST_SKIP() << "no shared videos in " << dir;
  for (const char* clip : {"d10.mp4", "d20.mp4"}) {
    cv::VideoCapture cap(dir + "/" + clip);
    std::vector<cv::Mat> frames;
    cv::Mat f, g;
    while (frames.size() < 60 && cap.read(f)) {
      cv::cvtColor(f, g, cv::COLOR_BGR2GRAY);
      frames.push_back(g.clone());
    }
    const auto seq = dlibSequence(frames);
    ASSERT_GT(seq.size(), 50u) << clip;
    std::printf("  %s\n", clip);
    expectAgreement(compare(seq, {}, frames[0].cols, frames[0].rows));
  }
}

}  // namespace
}  // namespace mien
