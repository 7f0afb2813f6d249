#include "background_verifier.h"

#include <sys/resource.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <algorithm>
#include <cstring>

namespace mien {

BackgroundVerifier::BackgroundVerifier(std::unique_ptr<pipeline::FaceDetector> detector)
    : detector_(std::move(detector)), worker_([this] { run(); }) {}

BackgroundVerifier::~BackgroundVerifier() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stop_ = true;
  }
  wake_.notify_all();
  worker_.join();
}

uint64_t BackgroundVerifier::submit(const GreyView& region, int32_t expectedWidth) {
  if (region.empty()) return 0;
  uint64_t ticket = 0;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (busy_ || stop_) return 0;
    // The worker is idle, so the buffer is ours to fill. It grows to the
    // largest region once and is reused.
    const size_t need = size_t(region.width) * size_t(region.height);
    if (pixels_.size() < need) pixels_.resize(need);
    for (int y = 0; y < region.height; ++y) {
      std::memcpy(pixels_.data() + size_t(y) * size_t(region.width), region.row(y),
                  size_t(region.width));
    }
    width_ = region.width;
    height_ = region.height;
    expectedWidth_ = expectedWidth;
    busy_ = true;
    answered_ = 0;
    ticket = ++ticket_;
  }
  wake_.notify_one();
  return ticket;
}

std::optional<pipeline::DetectorAnswer> BackgroundVerifier::answer(uint64_t ticket) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (ticket == 0 || answered_ != ticket) return std::nullopt;
  answered_ = 0;
  return answer_;
}

uint64_t BackgroundVerifier::checksDone() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return done_;
}

void BackgroundVerifier::run() {
  // Below the frame loop: when both want a core, the frame goes first. (A
  // thread's nice value is its own on Linux; failing to set it is harmless.)
  (void)setpriority(PRIO_PROCESS, id_t(syscall(SYS_gettid)), 10);
  std::unique_lock<std::mutex> lock(mutex_);
  for (;;) {
    wake_.wait(lock, [this] { return stop_ || (busy_ && !running_); });
    if (stop_) return;
    running_ = true;
    const uint64_t ticket = ticket_;
    const GreyView region{pixels_.data(), width_, height_, width_};
    const int32_t expected = expectedWidth_;
    lock.unlock();
    // submit() leaves the buffer alone while busy_: no lock needed to read it.
    pipeline::DetectorAnswer a;
    try {
      const std::optional<PixelBox> box = detector_->detect(region, expected);
      a.found = box.has_value();
      if (box) a.box = *box;
    } catch (...) {
      // A detector that fails says nothing against a tracked face, and finds
      // none in a search.
      a.found = expected > 0;
    }
    lock.lock();
    answer_ = a;
    answered_ = ticket;
    running_ = false;
    busy_ = false;
    ++done_;
  }
}

}  // namespace mien
