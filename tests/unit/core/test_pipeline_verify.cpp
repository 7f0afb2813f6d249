// The pipeline's re-check of a tracked face, in the frame (the detector) and
// off it (a FaceVerifier whose answers come in later frames): when checks
// go out, that a tracked frame never waits for one, that a "gone" answer
// drops the face in the frame it arrives, and that an answer about a face
// that was already lost is not applied to the next one.
#include <gtest/gtest.h>

#include <vector>

#include "pipeline/pipeline.h"
#include "unit/core/pipeline_fakes.h"

namespace mien::pipeline {
namespace {

using testing::FakeDetector;
using testing::FakeFit;
using testing::FakeLandmarks;
using testing::HeldVerifier;

struct Rig {
  FakeDetector detector;
  FakeLandmarks landmarks;
  FakeFit fit;
  std::vector<uint8_t> pixels = std::vector<uint8_t>(320 * 240, 128);
  GreyView frame{pixels.data(), 320, 240, 320};
  PipelineOptions options() const {
    PipelineOptions o;
    o.verifyEveryFrames = 3;
    return o;
  }
};

TEST(PipelineVerify, InlineRechecksEveryFewFramesAndDropsAGoneFace) {
  Rig r;
  Pipeline p(r.detector, r.landmarks, r.fit, nullptr, r.options());
  for (int t = 0; t < 7; ++t) EXPECT_TRUE(p.process(r.frame, uint64_t(t)).facePresent()) << t;
  EXPECT_EQ(r.detector.searches, 1);
  EXPECT_EQ(r.detector.rechecks, 2);  // frames 3 and 6
  r.detector.face = false;
  // Frame 9's re-check finds nothing: the face goes in that frame.
  EXPECT_TRUE(p.process(r.frame, 7).facePresent());
  EXPECT_TRUE(p.process(r.frame, 8).facePresent());
  EXPECT_FALSE(p.process(r.frame, 9).facePresent());
}

TEST(PipelineVerify, BackgroundChecksNeverHoldUpAFrameAndAGoneAnswerDropsTheFace) {
  Rig r;
  HeldVerifier v;
  Pipeline p(r.detector, r.landmarks, r.fit, nullptr, r.options(), &v);
  EXPECT_TRUE(p.process(r.frame, 0).facePresent());  // found by the detector
  for (int t = 1; t < 12; ++t) EXPECT_TRUE(p.process(r.frame, uint64_t(t)).facePresent()) << t;
  // One check went out at frame 3 and is still unanswered: the frames went
  // on, nothing else was submitted, and the detector re-checked nothing.
  EXPECT_EQ(v.tickets, 1u);
  EXPECT_EQ(v.refused, 0);
  EXPECT_EQ(r.detector.rechecks, 0);
  EXPECT_EQ(r.detector.searches, 1);
  ASSERT_EQ(v.regions.size(), 1u);
  EXPECT_EQ(v.regions[0], 194);  // twice the 97 px box: the same region as inline
  // "Still there": tracking goes on and the next check goes out 3 frames on.
  v.give(true);
  for (int t = 12; t < 15; ++t) EXPECT_TRUE(p.process(r.frame, uint64_t(t)).facePresent()) << t;
  EXPECT_EQ(v.tickets, 2u);
  EXPECT_EQ(p.detectorRuns(), 2u);  // the search and one answered check
  // "Gone": the face is dropped in the frame the answer arrives; the detector
  // searches the whole frame and, finding none, reports no face.
  r.detector.face = false;
  v.give(false);
  EXPECT_FALSE(p.process(r.frame, 15).facePresent());
  EXPECT_EQ(r.detector.searches, 2);
}

TEST(PipelineVerify, AnAnswerAboutALostFaceIsNotAppliedToTheNextOne) {
  Rig r;
  HeldVerifier v;
  Pipeline p(r.detector, r.landmarks, r.fit, nullptr, r.options(), &v);
  for (int t = 0; t < 5; ++t) p.process(r.frame, uint64_t(t));
  ASSERT_EQ(v.tickets, 1u);  // in flight since frame 3
  // The tracker loses the face; the detector finds it again at once.
  r.landmarks.lose = true;
  EXPECT_TRUE(p.process(r.frame, 5).facePresent());
  r.landmarks.lose = false;
  const int starts = r.landmarks.starts;
  // The old check now says "gone": it was about the lost face, so the new
  // one is kept.
  v.give(false);
  for (int t = 6; t < 8; ++t) EXPECT_TRUE(p.process(r.frame, uint64_t(t)).facePresent()) << t;
  EXPECT_EQ(r.landmarks.starts, starts);
}

}  // namespace
}  // namespace mien::pipeline
