#pragma once
// mien-device's --stats: per-stage timings kept without allocating per frame,
// counts, and the summary lines it prints.

#include <cstdint>
#include <vector>

#include "states/temporal.h"

namespace mien {

// The last kCapacity samples of one timing, allocated once at start-up so
// that recording a sample never allocates.
class Samples {
 public:
  static constexpr size_t kCapacity = 1 << 15;
  Samples() { v_.reserve(kCapacity); }
  void add(int64_t us);
  size_t count() const { return v_.size(); }
  // Quantile in ms (0.5: median); 0 without samples. Allocates: reporting only.
  double quantileMs(double q) const;

 private:
  std::vector<int64_t> v_;
  size_t next_ = 0;
};

struct DeviceStats {
  uint64_t captured = 0, processed = 0, faces = 0, linkErrors = 0;
  uint64_t cameraLost = 0, reopened = 0, noFacePackets = 0, dropped = 0;
  uint64_t detectorRuns = 0;
  states::TemplateStats templates;
  Samples captureUs, detectUs, landmarksUs, statesUs, fitUs, sendUs, latencyUs;
  Samples pipelineUs;  // the whole pipeline per frame: what the frame loop waits for
};

// The three --stats lines (at exit, or every N seconds).
void printStats(const DeviceStats& s, double seconds, bool final);
// The one-line summary at exit (without --quiet).
void printSummary(const DeviceStats& s, uint32_t frames, bool stoppedBySignal);

}  // namespace mien
