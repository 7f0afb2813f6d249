// The detector's re-check and search on its worker thread
// (BackgroundVerifier): a detector that does not return holds up no frame,
// tracked or searching, one check at a time, the answer (with the box a
// search found) arrives once it is done, and the worker shuts down cleanly. No timing is asserted:
// the slow detector blocks until the test lets it go, so a pipeline that waited for it could not
// finish its frames.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <mutex>
#include <thread>

#include "background_verifier.h"
#include "pipeline/pipeline.h"
#include "unit/core/pipeline_fakes.h"

namespace mien {
namespace {

// A detector that blocks in detect() until released (or 20 s pass, so that
// a broken pipeline fails the test instead of hanging it).
class BlockingDetector final : public pipeline::FaceDetector {
 public:
  struct Gate {
    std::mutex m;
    std::condition_variable cv;
    bool open = false;
    int entered = 0, left = 0;
    bool timedOut = false;
  };
  // blockSearches: a search (expectedWidth 0) blocks too, then finds the
  // face; otherwise it finds it at once. A re-check always blocks.
  explicit BlockingDetector(Gate& g, bool blockSearches = false)
      : gate_(g), blockSearches_(blockSearches) {}
  std::optional<PixelBox> detect(const GreyView&, int32_t expectedWidth) override {
    if (expectedWidth == 0 && !blockSearches_) return PixelBox{100, 80, 196, 200};
    std::unique_lock<std::mutex> lock(gate_.m);
    ++gate_.entered;
    gate_.cv.notify_all();
    if (!gate_.cv.wait_for(lock, std::chrono::seconds(20), [this] { return gate_.open; })) {
      gate_.timedOut = true;
    }
    ++gate_.left;
    if (expectedWidth == 0) return PixelBox{100, 80, 196, 200};  // the search finds it
    return std::nullopt;  // "no face": the pipeline drops it when the answer lands
  }

 private:
  Gate& gate_;
  bool blockSearches_;
};

void release(BlockingDetector::Gate& g) {
  std::lock_guard<std::mutex> lock(g.m);
  g.open = true;
  g.cv.notify_all();
}

// Waits (not a timing assertion: a bound so that a bug fails instead of hangs).
template <typename F>
bool eventually(F&& done) {
  for (int i = 0; i < 4000 && !done(); ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  return done();
}

TEST(BackgroundVerifier, OneCheckAtATimeAndTheAnswerArrivesWhenDone) {
  BlockingDetector::Gate gate;
  BackgroundVerifier v(std::make_unique<BlockingDetector>(gate));
  std::vector<uint8_t> px(64 * 48, 100);
  const GreyView region{px.data(), 64, 48, 64};
  const uint64_t t1 = v.submit(region, 30);
  ASSERT_NE(t1, 0u);
  ASSERT_TRUE(eventually([&] {
    std::lock_guard<std::mutex> l(gate.m);
    return gate.entered == 1;
  }));
  EXPECT_EQ(v.submit(region, 30), 0u);  // busy
  EXPECT_FALSE(v.answer(t1).has_value());
  release(gate);
  ASSERT_TRUE(eventually([&] { return v.checksDone() == 1; }));
  const std::optional<pipeline::DetectorAnswer> a = v.answer(t1);
  ASSERT_TRUE(a.has_value());
  EXPECT_FALSE(a->found);
  EXPECT_FALSE(v.answer(t1).has_value());  // given once
  EXPECT_FALSE(gate.timedOut);
  const uint64_t t2 = v.submit(region, 30);
  EXPECT_GT(t2, t1);
  ASSERT_TRUE(eventually([&] { return v.checksDone() == 2; }));
}

TEST(BackgroundVerifier, ASlowDetectorNeverDelaysATrackedFrame) {
  BlockingDetector::Gate gate;
  pipeline::testing::FakeDetector detector;
  pipeline::testing::FakeLandmarks landmarks;
  pipeline::testing::FakeFit fit;
  pipeline::PipelineOptions o;
  o.verifyEveryFrames = 2;
  int framesWhileBlocked = 0;
  {
    BackgroundVerifier v(std::make_unique<BlockingDetector>(gate));
    pipeline::Pipeline p(detector, landmarks, fit, nullptr, o, &v);
    std::vector<uint8_t> px(320 * 240, 128);
    const GreyView frame{px.data(), 320, 240, 320};
    // The search (which this detector answers at once) starts the face.
    EXPECT_FALSE(p.process(frame, 0).facePresent());
    ASSERT_TRUE(eventually([&] { return v.checksDone() == 1; }));
    ASSERT_TRUE(p.process(frame, 1).facePresent());
    ASSERT_TRUE(p.process(frame, 2).facePresent());
    ASSERT_TRUE(p.process(frame, 3).facePresent());  // the check goes out here
    ASSERT_TRUE(eventually([&] {
      std::lock_guard<std::mutex> l(gate.m);
      return gate.entered == 1;
    }));
    // The worker is stuck in the detector; 200 tracked frames go through.
    for (int t = 4; t < 204; ++t) {
      if (p.process(frame, uint64_t(t)).facePresent()) ++framesWhileBlocked;
    }
    {
      std::lock_guard<std::mutex> l(gate.m);
      EXPECT_EQ(gate.left, 0);  // still blocked all along
    }
    release(gate);
    ASSERT_TRUE(eventually([&] { return v.checksDone() == 2; }));
    // Its "no face" lands in the next frame: the face is dropped there and
    // the search goes to the worker, which finds it for a later frame.
    EXPECT_FALSE(p.process(frame, 204).facePresent());
    ASSERT_TRUE(eventually([&] { return v.checksDone() == 3; }));
    EXPECT_TRUE(p.process(frame, 205).facePresent());
    EXPECT_EQ(detector.searches, 0);  // the frame path's own detector never ran
  }                                   // the worker stops here (it is idle)
  EXPECT_EQ(framesWhileBlocked, 200);
  EXPECT_EQ(detector.rechecks, 0);
  EXPECT_FALSE(gate.timedOut);
}

TEST(BackgroundVerifier, ASlowSearchNeverDelaysAFrame) {
  BlockingDetector::Gate gate;
  pipeline::testing::FakeDetector detector;
  pipeline::testing::FakeLandmarks landmarks;
  pipeline::testing::FakeFit fit;
  int framesWhileBlocked = 0;
  {
    BackgroundVerifier v(std::make_unique<BlockingDetector>(gate, true));
    pipeline::Pipeline p(detector, landmarks, fit, nullptr, pipeline::PipelineOptions{}, &v);
    std::vector<uint8_t> px(320 * 240, 128);
    const GreyView frame{px.data(), 320, 240, 320};
    EXPECT_FALSE(p.process(frame, 0).facePresent());  // the search goes out
    ASSERT_TRUE(eventually([&] {
      std::lock_guard<std::mutex> l(gate.m);
      return gate.entered == 1;
    }));
    // The search is stuck; 200 frames go out without a face, none waits.
    for (int t = 1; t < 201; ++t) {
      if (!p.process(frame, uint64_t(t)).facePresent()) ++framesWhileBlocked;
    }
    release(gate);
    ASSERT_TRUE(eventually([&] { return v.checksDone() == 1; }));
    // Its box starts the face in the next frame.
    EXPECT_TRUE(p.process(frame, 201).facePresent());
    EXPECT_EQ(landmarks.starts, 1);
    EXPECT_EQ(detector.searches, 0);
  }
  EXPECT_EQ(framesWhileBlocked, 200);
  EXPECT_FALSE(gate.timedOut);
}

TEST(BackgroundVerifier, StopsWhileACheckWaitsToRun) {
  BlockingDetector::Gate gate;
  release(gate);  // the detector returns at once
  auto v = std::make_unique<BackgroundVerifier>(std::make_unique<BlockingDetector>(gate));
  std::vector<uint8_t> px(16 * 16, 1);
  v->submit(GreyView{px.data(), 16, 16, 16}, 8);
  v.reset();  // joins: must not hang or crash whether the check ran or not
  SUCCEED();
}

}  // namespace
}  // namespace mien
