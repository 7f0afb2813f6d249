#include "camera/reopening_source.h"

#include <algorithm>

namespace mien {

ReopeningSource::ReopeningSource(std::unique_ptr<FrameSource> first, Opener reopen, Options options,
                                 Clock now, Log log)
    : source_(std::move(first)),
      reopen_(std::move(reopen)),
      options_(options),
      now_(std::move(now)),
      log_(std::move(log)) {
  fps_ = source_->fps();
  describe_ = source_->describe();
  backoffMs_ = options_.minMs;
}

uint64_t ReopeningSource::droppedFrames() const {
  return droppedBefore_ + (source_ ? source_->droppedFrames() : 0);
}

uint64_t ReopeningSource::lostTimeUs() const {
  return lastTimeUs_ + uint64_t(std::max<int64_t>(0, now_() - lastAtUs_));
}

FrameStatus ReopeningSource::next(Frame& out) {
  if (!source_) {
    const int64_t now = now_();
    if (now < nextReopenUs_) return FrameStatus::Error;
    std::string error;
    source_ = reopen_(error);
    if (!source_) {
      if (error != lastReopenError_) {
        log_("still no camera: " + error + " (retrying, up to every " +
             std::to_string(options_.maxMs) + " ms)");
      }
      lastReopenError_ = error;
      nextReopenUs_ = now + int64_t(backoffMs_) * 1000;
      backoffMs_ = std::min(backoffMs_ * 2, options_.maxMs);
      return FrameStatus::Error;
    }
    ++timesReopened_;
    backoffMs_ = options_.minMs;
    lastReopenError_.clear();
    fps_ = source_->fps();
    describe_ = source_->describe();
    checkOffset_ = delivered_;
    log_("camera back: " + describe_);
  }
  const FrameStatus st = source_->next(out);
  if (st == FrameStatus::End) return st;
  if (st == FrameStatus::Error) {
    error_ = source_->error();
    log_("camera lost: " + error_ + "; sending no-face packets, reopening with back-off");
    droppedBefore_ += source_->droppedFrames();
    source_.reset();
    ++timesLost_;
    backoffMs_ = options_.minMs;
    nextReopenUs_ = now_() + int64_t(backoffMs_) * 1000;
    lastReopenError_.clear();
    return FrameStatus::Error;
  }
  if (checkOffset_) {
    // The first frame after a reopen: never before what was handed out.
    checkOffset_ = false;
    const uint64_t floor = std::max(lastTimeUs_ + 1, lostTimeUs());
    offsetUs_ = out.captureTimeUs < floor ? int64_t(floor - out.captureTimeUs) : 0;
  }
  out.captureTimeUs += uint64_t(offsetUs_);
  delivered_ = true;
  lastTimeUs_ = out.captureTimeUs;
  lastAtUs_ = now_();
  return FrameStatus::Ok;
}

}  // namespace mien
