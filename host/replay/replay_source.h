#pragma once
// A recording (JSON lines, firmware/core/wire/recording.h) read back for
// replay. Everything is parsed at open(), so a bad line fails at start-up
// with its line number; next() then only hands out frames.
//
// Timing: each frame is due at its capture time relative to its device's
// first frame (device clocks are unrelated, so each device keeps its own
// base), divided by the speed. A capture time that goes back (the device
// restarted) continues from the previous frame's due time.

#include <cstddef>
#include <memory>
#include <string>
#include <vector>

#include "wire/au_frame.h"

namespace mien::replay {

class ReplaySource {
 public:
  // nullptr with one line in `error` ("FILE:LINE: missing key: pose.tz").
  static std::unique_ptr<ReplaySource> open(const std::string& path, std::string& error);
  static std::unique_ptr<ReplaySource> fromText(const std::string& text, const std::string& name,
                                                std::string& error);

  // Not empty when the last line was torn and skipped (one line, FILE:LINE).
  const std::string& warning() const { return warning_; }
  std::size_t size() const { return frames_.size(); }
  bool done() const { return next_ == frames_.size(); }
  // Seconds after the start of the replay, at speed 1, when frame i is due.
  double dueSeconds(std::size_t i) const { return due_[i]; }
  std::size_t position() const { return next_; }
  const AuFrame& frame(std::size_t i) const { return frames_[i]; }
  // The next frame (call only when !done()).
  const AuFrame& next() { return frames_[next_++]; }

 private:
  std::vector<AuFrame> frames_;
  std::vector<double> due_;
  std::size_t next_ = 0;
  std::string warning_;
};

}  // namespace mien::replay
