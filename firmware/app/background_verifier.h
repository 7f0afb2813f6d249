#pragma once
// The re-check of a tracked face, and the search for one when none is
// tracked, off the frame path: a worker thread with a detector of its own
// (pipeline::FaceVerifier). submit() copies the region (the frame, for a
// search) into the worker's buffer and returns; the worker runs the detector
// and leaves the answer for a later frame. One check at a time: a submit()
// while one runs is refused (ticket 0) and the pipeline asks again later, so
// a slow detector delays only its own answer, never a frame. The destructor
// stops the worker (after the check it is running, if any).

#include <condition_variable>
#include <cstdint>
#include <memory>
#include <mutex>
#include <optional>
#include <thread>
#include <vector>

#include "pipeline/stages.h"

namespace mien {

class BackgroundVerifier final : public pipeline::FaceVerifier {
 public:
  // The detector is the worker's alone from here on (an OpenCV cascade is
  // not shared between threads).
  explicit BackgroundVerifier(std::unique_ptr<pipeline::FaceDetector> detector);
  ~BackgroundVerifier() override;
  BackgroundVerifier(const BackgroundVerifier&) = delete;
  BackgroundVerifier& operator=(const BackgroundVerifier&) = delete;

  uint64_t submit(const GreyView& region, int32_t expectedWidth) override;
  std::optional<pipeline::DetectorAnswer> answer(uint64_t ticket) override;

  // Checks finished so far (for statistics and tests).
  uint64_t checksDone() const;

 private:
  void run();

  std::unique_ptr<pipeline::FaceDetector> detector_;
  mutable std::mutex mutex_;
  std::condition_variable wake_;
  bool stop_ = false;
  bool busy_ = false;      // a region waits or is being checked
  bool running_ = false;   // the worker is checking it
  uint64_t ticket_ = 0;    // the last ticket handed out
  uint64_t answered_ = 0;  // the ticket whose answer is in, 0: none
  pipeline::DetectorAnswer answer_;
  uint64_t done_ = 0;
  std::vector<uint8_t> pixels_;  // the region, rows packed
  int width_ = 0, height_ = 0;
  int32_t expectedWidth_ = 0;
  std::thread worker_;  // last: starts once everything above exists
};

}  // namespace mien
