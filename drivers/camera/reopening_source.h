#pragma once
// A camera that goes away and comes back. Wraps a source and the way to open
// it again: when the source fails, next() says so (FrameStatus::Error, with
// error()) and keeps saying so at once on every call while the camera is
// lost, so that the caller can keep its link alive with a no-face packet a
// frame period; meanwhile the source is reopened with back-off (the first
// try after minMs, then each wait doubled up to maxMs), and once it is back
// next() hands out its frames again. End (a file that has ended) passes
// through.
//
// Capture times stay monotonic across a reopen: a reopened source that
// starts again at 0 (a file) is shifted to go on after the last time handed
// out, or the time that has passed since (lostTimeUs()), whichever is later.

#include <cstdint>
#include <functional>
#include <memory>
#include <string>

#include "camera/frame_source.h"

namespace mien {

class ReopeningSource final : public FrameSource {
 public:
  using Opener = std::function<std::unique_ptr<FrameSource>(std::string& error)>;
  using Clock = std::function<int64_t()>;  // monotonic microseconds
  using Log = std::function<void(const std::string&)>;
  struct Options {
    int minMs = 250;
    int maxMs = 5000;
  };

  // first: the source as opened (not null); log: one line per event (lost,
  // still no camera when the reason changes, back).
  ReopeningSource(std::unique_ptr<FrameSource> first, Opener reopen, Options options, Clock now,
                  Log log);

  FrameStatus next(Frame& out) override;
  double fps() const override { return fps_; }
  std::string describe() const override { return describe_; }
  uint64_t droppedFrames() const override;
  std::vector<std::string> takeWarnings() override {
    return source_ ? source_->takeWarnings() : std::vector<std::string>{};
  }
  bool monotonicTimestamps() const override {
    return source_ && source_->monotonicTimestamps() && offsetUs_ == 0;
  }

  bool lost() const { return !source_; }
  // While lost: the capture time that now is (the last frame's time plus
  // the time since it), for the no-face packets.
  uint64_t lostTimeUs() const;
  uint64_t timesLost() const { return timesLost_; }
  uint64_t timesReopened() const { return timesReopened_; }

 private:
  std::unique_ptr<FrameSource> source_;
  Opener reopen_;
  Options options_;
  Clock now_;
  Log log_;
  double fps_ = 0;
  std::string describe_;
  int backoffMs_ = 0;
  int64_t nextReopenUs_ = 0;
  std::string lastReopenError_;
  uint64_t droppedBefore_ = 0;
  uint64_t timesLost_ = 0, timesReopened_ = 0;
  bool delivered_ = false;
  uint64_t lastTimeUs_ = 0;  // the last capture time handed out
  int64_t lastAtUs_ = 0;     // when (on the clock)
  int64_t offsetUs_ = 0;     // added to the current source's capture times
  bool checkOffset_ = false;
};

}  // namespace mien
