// The reopening decorator on a fake source and a fake clock: frames pass
// through; a failure reports the camera lost, the reopen waits 250, 500,
// 1000 ... up to 5000 ms between tries; the camera comes back; capture
// times stay monotonic when the new source starts again at 0.
#include <gtest/gtest.h>

#include <memory>
#include <string>
#include <vector>

#include "camera/reopening_source.h"

namespace mien {
namespace {

// Frames stamped 0, 40 ms, 80 ms, ...; fails after `failAfter` frames.
class FakeSource final : public FrameSource {
 public:
  explicit FakeSource(int failAfter, int endAfter = 1 << 30, uint64_t dropped = 0)
      : failAfter_(failAfter), endAfter_(endAfter), dropped_(dropped) {}
  FrameStatus next(Frame& out) override {
    if (n_ == endAfter_) return FrameStatus::End;
    if (n_ == failAfter_) {
      error_ = "unplugged";
      return FrameStatus::Error;
    }
    out.grey = {pixel_, 1, 1, 1};
    out.index = uint32_t(n_);
    out.captureTimeUs = uint64_t(n_) * 40000;
    ++n_;
    return FrameStatus::Ok;
  }
  double fps() const override { return 25; }
  std::string describe() const override { return "fake"; }
  uint64_t droppedFrames() const override { return dropped_; }

 private:
  uint8_t pixel_[1] = {0};
  int n_ = 0, failAfter_, endAfter_;
  uint64_t dropped_;
};

struct Harness {
  int64_t nowUs = 0;
  std::vector<std::string> log;
  std::vector<int64_t> tries;  // clock at each reopen attempt
  int succeedOnTry = 1 << 30;
  std::unique_ptr<ReopeningSource> source;

  explicit Harness(std::unique_ptr<FrameSource> first) {
    source = std::make_unique<ReopeningSource>(
        std::move(first),
        [this](std::string& error) -> std::unique_ptr<FrameSource> {
          tries.push_back(nowUs);
          if (int(tries.size()) >= succeedOnTry) return std::make_unique<FakeSource>(1 << 30);
          error = "no such camera";
          return nullptr;
        },
        ReopeningSource::Options{250, 5000}, [this] { return nowUs; },
        [this](const std::string& line) { log.push_back(line); });
  }
};

TEST(ReopeningSource, BacksOffThenComesBackWithMonotonicTimes) {
  Harness h(std::make_unique<FakeSource>(3, 1 << 30, 2));
  Frame f;
  for (int i = 0; i < 3; ++i) {
    ASSERT_EQ(h.source->next(f), FrameStatus::Ok);
    EXPECT_EQ(f.captureTimeUs, uint64_t(i) * 40000);
    h.nowUs += 40000;
  }
  EXPECT_EQ(h.source->next(f), FrameStatus::Error);  // unplugged
  EXPECT_TRUE(h.source->lost());
  EXPECT_EQ(h.source->error(), "unplugged");
  ASSERT_EQ(h.log.size(), 1u);
  EXPECT_EQ(h.log[0], "camera lost: unplugged; sending no-face packets, reopening with back-off");
  EXPECT_EQ(h.source->timesLost(), 1u);
  // Calls every 40 ms while lost: no try before 250 ms, then 250, 500, ... 5000 ms apart.
  const int64_t lostAt = h.nowUs;
  h.succeedOnTry = 8;
  while (h.source->next(f) == FrameStatus::Error) {
    EXPECT_GE(h.source->lostTimeUs(), 80000u);
    h.nowUs += 40000;
    ASSERT_LT(h.nowUs, lostAt + 60'000'000) << "never came back";
  }
  ASSERT_EQ(h.tries.size(), 8u);
  const int64_t expectGap[] = {250, 250, 500, 1000, 2000, 4000, 5000, 5000};
  int64_t prev = lostAt;
  for (size_t i = 0; i < h.tries.size(); ++i) {
    EXPECT_GE(h.tries[i] - prev, expectGap[i] * 1000) << "try " << i;
    EXPECT_LT(h.tries[i] - prev, expectGap[i] * 1000 + 40000) << "try " << i;
    prev = h.tries[i];
  }
  // One "still no camera" for one reason, then "camera back".
  ASSERT_EQ(h.log.size(), 3u);
  EXPECT_EQ(h.log[1], "still no camera: no such camera (retrying, up to every 5000 ms)");
  EXPECT_EQ(h.log[2], "camera back: fake");
  EXPECT_EQ(h.source->timesReopened(), 1u);
  EXPECT_FALSE(h.source->lost());
  // The new source starts again at 0: its times go on after the outage.
  const uint64_t first = f.captureTimeUs;
  EXPECT_GE(first, uint64_t(h.tries.back() - lostAt) + 80000);
  ASSERT_EQ(h.source->next(f), FrameStatus::Ok);
  EXPECT_EQ(f.captureTimeUs, first + 40000);
  EXPECT_EQ(h.source->droppedFrames(), 2u);  // the first source's, kept
}

TEST(ReopeningSource, TheEndOfAFilePassesThrough) {
  Harness h(std::make_unique<FakeSource>(1 << 30, 2));
  Frame f;
  EXPECT_EQ(h.source->next(f), FrameStatus::Ok);
  EXPECT_EQ(h.source->next(f), FrameStatus::Ok);
  EXPECT_EQ(h.source->next(f), FrameStatus::End);
  EXPECT_TRUE(h.log.empty());
  EXPECT_TRUE(h.tries.empty());
  EXPECT_EQ(h.source->describe(), "fake");
  EXPECT_DOUBLE_EQ(h.source->fps(), 25);
}

}  // namespace
}  // namespace mien
