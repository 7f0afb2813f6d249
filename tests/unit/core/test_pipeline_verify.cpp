// The pipeline's re-check of a tracked face and its search for one, in the
// frame (the detector) and off it (a FaceVerifier whose answers come in
// later frames): when checks go out, that no frame waits for a check or a
// search, that a "gone" answer drops the face in the frame it arrives, that
// a search's box starts tracking in the frame it arrives, and that an answer
// about a face that was already lost is not applied to the next one.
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
  // The search goes to the verifier: frame 0 goes out at once, without a face.
  EXPECT_FALSE(p.process(r.frame, 0).facePresent());
  EXPECT_EQ(v.searches, 1);
  EXPECT_EQ(r.detector.searches, 0);
  // Its box arrives by frame 1, which is tracked from it.
  v.give(true);
  EXPECT_TRUE(p.process(r.frame, 1).facePresent());
  EXPECT_EQ(r.landmarks.starts, 1);
  for (int t = 2; t < 12; ++t) EXPECT_TRUE(p.process(r.frame, uint64_t(t)).facePresent()) << t;
  // One check went out at frame 4 and is still unanswered: the frames went
  // on, nothing else was submitted, and the detector ran for nothing.
  EXPECT_EQ(v.tickets, 2u);
  EXPECT_EQ(v.rechecks, 1);
  EXPECT_EQ(v.refused, 0);
  EXPECT_EQ(r.detector.rechecks, 0);
  EXPECT_EQ(r.detector.searches, 0);
  ASSERT_EQ(v.regions.size(), 2u);
  EXPECT_EQ(v.regions[0], 320);  // the search: the whole frame
  EXPECT_EQ(v.regions[1], 194);  // the check: twice the 97 px box, the same region as inline
  // "Still there": tracking goes on and the next check goes out 3 frames on.
  v.give(true);
  for (int t = 12; t < 15; ++t) EXPECT_TRUE(p.process(r.frame, uint64_t(t)).facePresent()) << t;
  EXPECT_EQ(v.tickets, 3u);
  EXPECT_EQ(p.detectorRuns(), 2u);  // the search and one answered check
  // "Gone": the face is dropped in the frame the answer arrives, and a new
  // search goes to the verifier in that frame.
  v.give(false);
  EXPECT_FALSE(p.process(r.frame, 15).facePresent());
  EXPECT_EQ(v.searches, 2);
  EXPECT_EQ(r.detector.searches, 0);
  // A search that finds nothing: no face, and the next search goes out.
  v.give(false);
  EXPECT_FALSE(p.process(r.frame, 16).facePresent());
  EXPECT_EQ(v.searches, 3);
}

// Frames 0-5: the search finds the face, which is tracked from frame 1; the
// re-check sent at frame 4 is still in flight.
void trackWithACheckInFlight(Rig& r, HeldVerifier& v, Pipeline& p) {
  p.process(r.frame, 0);
  v.give(true);
  for (int t = 1; t < 6; ++t) EXPECT_TRUE(p.process(r.frame, uint64_t(t)).facePresent()) << t;
  ASSERT_EQ(v.rechecks, 1);
}

TEST(PipelineVerify, ASearchWaitsForTheCheckOfTheFaceJustLost) {
  Rig r;
  HeldVerifier v;
  Pipeline p(r.detector, r.landmarks, r.fit, nullptr, r.options(), &v);
  trackWithACheckInFlight(r, v, p);
  // The tracker loses the face: the verifier is still busy with the check,
  // so the search is refused and asked again in the next frames.
  r.landmarks.lose = true;
  EXPECT_FALSE(p.process(r.frame, 6).facePresent());
  EXPECT_EQ(v.refused, 1);
  r.landmarks.lose = false;
  // The old check ends with "gone": it is about the lost face, not read. The
  // search goes out, and its box starts the new face.
  v.give(false);
  EXPECT_FALSE(p.process(r.frame, 7).facePresent());
  EXPECT_EQ(v.searches, 2);
  v.give(true);
  const int starts = r.landmarks.starts;
  for (int t = 8; t < 11; ++t) EXPECT_TRUE(p.process(r.frame, uint64_t(t)).facePresent()) << t;
  EXPECT_EQ(r.landmarks.starts, starts + 1);
}

TEST(PipelineVerify, AnAnswerAboutALostFaceIsNotAppliedToTheNextOne) {
  Rig r;
  HeldVerifier v;
  Pipeline p(r.detector, r.landmarks, r.fit, nullptr, r.options(), &v);
  trackWithACheckInFlight(r, v, p);
  // The tracker loses the face; the check about it answers "there" late,
  // after a search found the face again.
  r.landmarks.lose = true;
  p.process(r.frame, 6);
  r.landmarks.lose = false;
  v.give(true);           // the old check: not read
  p.process(r.frame, 7);  // the search goes out
  v.give(true);           // and finds the face
  EXPECT_TRUE(p.process(r.frame, 8).facePresent());
  const int starts = r.landmarks.starts;
  // The new face is tracked from its own start, and its own first check
  // goes out three frames on (not counted from the old face's).
  for (int t = 9; t < 11; ++t) EXPECT_TRUE(p.process(r.frame, uint64_t(t)).facePresent()) << t;
  EXPECT_EQ(v.rechecks, 1);
  EXPECT_TRUE(p.process(r.frame, 11).facePresent());
  EXPECT_EQ(v.rechecks, 2);
  EXPECT_EQ(r.landmarks.starts, starts);
}

}  // namespace
}  // namespace mien::pipeline
