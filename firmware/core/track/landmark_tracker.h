#pragma once
// 68-landmark tracking: the ERT predictor started from a detector box, then
// run each frame in the box of the last frame's landmarks, with a confidence
// that says when the face is lost (so the caller runs the detector only then).
// Integer arithmetic throughout; no heap allocation per frame.

#include <array>
#include <cstdint>

#include "fixed/q.h"
#include "image/grey_view.h"
#include "track/ert_predictor.h"
#include "track/landmark_model.h"

namespace mien::track {

struct TrackerOptions {
  int minBoxWidth = 16;  // px: smaller faces are not tracked
  // Grey-level standard deviation over the box below this: a flat frame, no face.
  int minContrast = 6;
  // Of the appearance tests (eyes darker than cheeks and nose, mouth darker
  // than chin) at least this many must pass.
  int minAppearanceTests = 3;
  // A darker region must be darker by at least contrast / this.
  int appearanceMarginDivisor = 16;
  // Fraction of the landmarks' spread a similarity of the mean shape explains
  // (R^2): faces stay far above it, shapes pushed by clutter fall below.
  fixed::Q1_14 minShapeAgreement = fixed::Q1_14(0.85);
  // While a face is tracked, walk only the first trackedTrees trees of each
  // cascade level (fewer instructions, a less exact cascade; the table in
  // docs/landmark-model.md); 0: all of them, as at acquisition.
  int trackedTrees = 0;
};

struct TrackResult {
  bool found = false;
  uint8_t confidence = 0;  // 0..255 for [0, 1], as AuFrame::confidence
  PixelBox box;            // where the landmarks were predicted
  Landmarks68 landmarks{};
};

// What the confidence is made of, for tests and logs.
struct ConfidenceParts {
  bool boxUsable = false;  // big enough, at least half inside the frame
  int contrast = 0;        // grey-level standard deviation over the box
  int appearancePassed = 0;
  fixed::Q1_14 shapeAgreement;
};

inline constexpr int kAppearanceTests = 5;

class LandmarkTracker {
 public:
  // Throws std::invalid_argument when the model has not 68 landmarks.
  explicit LandmarkTracker(LandmarkModel model, TrackerOptions options = {});

  // From a detector box: predict, re-box from those landmarks (a detector's
  // box is not the box the model was trained on) and predict again.
  TrackResult start(const GreyView& frame, const PixelBox& detected);
  // From the last frame's landmarks; not found when there are none or the
  // face is lost (then tracking() is false until the next start()).
  TrackResult track(const GreyView& frame);
  bool tracking() const { return tracking_; }
  // The landmarks tracking continues from (valid while tracking()).
  const Landmarks68& lastLandmarks() const { return last_; }
  void reset() { tracking_ = false; }
  // Track on from these landmarks (another tracker's, for comparisons).
  void continueFrom(const Landmarks68& landmarks) {
    last_ = landmarks;
    tracking_ = true;
  }

  // The box the model expects for these landmarks: least-squares scale and
  // shift of the mean shape onto them (Q15.16 px in, int64 sums, px out).
  PixelBox boxFromLandmarks(const Landmarks68& landmarks) const;
  // The parts of the confidence of the last prediction in `box`.
  ConfidenceParts assess(const GreyView& frame, const PixelBox& box,
                         const Landmarks68& landmarks) const;
  const ErtPredictor& predictor() const { return predictor_; }

 private:
  TrackResult predictIn(const GreyView& frame, const PixelBox& box, int trees = 0);

  ErtPredictor predictor_;
  TrackerOptions options_;
  Landmarks68 last_{};
  bool tracking_ = false;
};

// Kernels of the confidence (exposed for their reference tests).
// Grey-level standard deviation over a 16x16 grid of samples in the box (only
// those inside the frame): uint8 in, int64 sums, integer out (floor).
int boxContrast(const GreyView& frame, const PixelBox& box);
// Mean grey level of the (2r+1)^2 square around (x, y), clipped to the frame;
// -1 when it lies wholly outside. uint8 in, int64 sum, rounded integer out.
int patchMean(const GreyView& frame, int x, int y, int r);
// R^2 of the least-squares similarity from `fromRaw` onto `toRaw` (raw UnitQ
// shapes): (dot^2 + cross^2) / (|from|^2 |to|^2) of the centred shapes. Int64
// sums of F40 products, quotients in Q3.28; Q1.14 out in [0, 1].
fixed::Q1_14 shapeAgreement(std::span<const int32_t> fromRaw, std::span<const int32_t> toRaw);

}  // namespace mien::track
