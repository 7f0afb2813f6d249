#pragma once
// Stand-in stages for the pipeline's own tests: a detector that finds a face
// unless told not to (and counts its full-frame searches and re-checks),
// landmarks that are always there unless lost, a fit that always fits, and a
// verifier whose answers the test hands out. None of them reads the frame.

#include <optional>
#include <vector>

#include "pipeline/stages.h"

namespace mien::pipeline::testing {

inline Landmarks68 squareFace() {
  Landmarks68 lm{};
  for (int i = 0; i < kLandmarks; ++i) {
    lm[size_t(i)] = {fixed::Q15_16(100.0 + (i % 9) * 12.0), fixed::Q15_16(80.0 + (i / 9) * 15.0)};
  }
  return lm;
}

class FakeDetector final : public FaceDetector {
 public:
  std::optional<PixelBox> detect(const GreyView&, int32_t expectedWidth) override {
    ++(expectedWidth > 0 ? rechecks : searches);
    if (!face) return std::nullopt;
    return PixelBox{100, 80, 196, 200};
  }
  bool face = true;
  int searches = 0, rechecks = 0;
};

class FakeLandmarks final : public LandmarkStage {
 public:
  LandmarkResult start(const GreyView&, const PixelBox& box) override {
    ++starts;
    return {true, squareFace(), box};
  }
  LandmarkResult track(const GreyView&) override {
    ++tracks;
    if (lose) return {};
    return {true, squareFace(), PixelBox{100, 80, 196, 200}};
  }
  PixelBox trackedBox() const override { return {100, 80, 196, 200}; }
  void reset() override {}
  bool lose = false;
  int starts = 0, tracks = 0;
};

class FakeFit final : public FitStage {
 public:
  FitOutput fit(const Landmarks68&, const PixelBox&, int, int, const std::optional<FaceStates>&,
                uint8_t) override {
    FitOutput f;
    f.ok = true;
    f.rmsErrorPx = fixed::Q15_16(1.0);
    f.faceDiagonalPx = fixed::Q15_16(150.0);
    return f;
  }
  void reset() override {}
  bool shapeFrozen() const override { return false; }
};

// Answers only when the test says: give(answer) answers the check or search
// in flight (a search's face is at `box`).
class HeldVerifier final : public FaceVerifier {
 public:
  uint64_t submit(const GreyView& region, int32_t expectedWidth) override {
    if (pending != 0) {
      ++refused;
      return 0;
    }
    regions.push_back(region.width);
    ++(expectedWidth > 0 ? rechecks : searches);
    pending = ++tickets;
    return pending;
  }
  std::optional<DetectorAnswer> answer(uint64_t ticket) override {
    if (ticket != answered || ticket == 0) return std::nullopt;
    answered = 0;
    return DetectorAnswer{result, box};
  }
  void give(bool faceThere) {
    answered = pending;
    result = faceThere;
    pending = 0;
  }
  uint64_t tickets = 0, pending = 0, answered = 0;
  bool result = true;
  PixelBox box{100, 80, 196, 200};
  int refused = 0, searches = 0, rechecks = 0;
  std::vector<int> regions;  // widths of the regions submitted
};

}  // namespace mien::pipeline::testing
