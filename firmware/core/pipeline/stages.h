#pragma once
// The stages the Pipeline runs, seen through the few calls it makes of them.
// The core's own fixed-point stages implement them below; the app plugs in
// what the core cannot hold through the same interfaces: the face detector
// (an OpenCV cascade) and, for comparisons, the float reference stages
// (dlib's landmarks, the Ceres fit).

#include <array>
#include <cstdint>
#include <optional>

#include "fit/face_fitter.h"
#include "image/grey_view.h"
#include "image/landmarks.h"
#include "image/pixel_box.h"
#include "states/face_states.h"
#include "track/landmark_tracker.h"
#include "wire/au_frame.h"

namespace mien::pipeline {

// Finds a face when the pipeline has none, and re-checks a tracked one.
class FaceDetector {
 public:
  virtual ~FaceDetector() = default;
  // The largest face in `frame`, or none. expectedWidth > 0: a face about that
  // wide is re-checked, and `frame` is the region around it.
  virtual std::optional<PixelBox> detect(const GreyView& frame, int32_t expectedWidth) = 0;
};

// Re-checks a tracked face, and searches for one when none is tracked, off
// the frame path (in mien-device, a worker thread with its own cascade):
// submit() hands a region over and returns at once; the answer comes in a
// later frame. The pipeline keeps at most one check or search in flight, so
// a slow detector never holds up a frame.
struct DetectorAnswer {
  bool found = false;  // a face is there
  PixelBox box;        // where, in the submitted region's pixels (found only)
};

class FaceVerifier {
 public:
  virtual ~FaceVerifier() = default;
  // Starts a re-check for a face about expectedWidth wide in `region`, or
  // with expectedWidth 0 a search of the whole region (the frame) for the
  // largest face; the verifier copies the region before returning. A ticket
  // (> 0), or 0 when a check is still running (ask again in a later frame).
  virtual uint64_t submit(const GreyView& region, int32_t expectedWidth) = 0;
  // The answer for `ticket` once it is in, then forgotten; none while the
  // check runs.
  virtual std::optional<DetectorAnswer> answer(uint64_t ticket) = 0;
};

struct LandmarkResult {
  bool found = false;
  Landmarks68 landmarks{};
  PixelBox box;  // where they were predicted
};

// 68 landmarks a frame: from a detector's box, then from the last frame's.
class LandmarkStage {
 public:
  virtual ~LandmarkStage() = default;
  virtual LandmarkResult start(const GreyView& frame, const PixelBox& detected) = 0;
  // Not found when the face is lost (then nothing is tracked until start()).
  virtual LandmarkResult track(const GreyView& frame) = 0;
  // The box of the last landmarks: where the detector re-checks the face.
  virtual PixelBox trackedBox() const = 0;
  virtual void reset() = 0;
};

struct FitOutput {
  bool ok = false;  // false: the fit says these landmarks are not a face
  std::array<fixed::Q1_14, kAuCount> au{};
  HeadPose pose;
  fixed::Q15_16 rmsErrorPx;      // landmark error of the fit
  fixed::Q15_16 faceDiagonalPx;  // the face's size it is measured against
};

// Candide-3 to the landmarks: AUs and head pose.
class FitStage {
 public:
  virtual ~FitStage() = default;
  // states: the face states, or none when the state stage is off; known:
  // the states sure enough to steer the fit (state_bits).
  virtual FitOutput fit(const Landmarks68& landmarks, const PixelBox& box, int width, int height,
                        const std::optional<FaceStates>& states, uint8_t known) = 0;
  // The face was lost: shape units are fitted anew when one comes back.
  virtual void reset() = 0;
  virtual bool shapeFrozen() const = 0;
};

// The core's fixed-point tracker as a LandmarkStage.
class TrackerStage final : public LandmarkStage {
 public:
  explicit TrackerStage(track::LandmarkTracker& tracker) : tracker_(tracker) {}
  LandmarkResult start(const GreyView& frame, const PixelBox& detected) override;
  LandmarkResult track(const GreyView& frame) override;
  PixelBox trackedBox() const override;
  void reset() override { tracker_.reset(); }

 private:
  track::LandmarkTracker& tracker_;
};

// The pinhole camera of the fixed-point fit: focal length and principal
// point in pixels; zero focal: the frame's width; a negative centre: the
// frame's centre.
struct CameraOptions {
  fixed::Q15_16 focal{0.0};
  fixed::Q15_16 cx{-1.0};
  fixed::Q15_16 cy{-1.0};
};

// The core's fixed-point fit (Algorithm 1, or its direct mode) as a FitStage.
class FitterStage final : public FitStage {
 public:
  FitterStage(fit::FaceFitter& fitter, const CameraOptions& camera)
      : fitter_(fitter), camera_(camera) {}
  FitOutput fit(const Landmarks68& landmarks, const PixelBox& box, int width, int height,
                const std::optional<FaceStates>& states, uint8_t known) override;
  void reset() override { fitter_.reset(); }
  bool shapeFrozen() const override { return fitter_.shapeFrozen(); }

 private:
  fit::FaceFitter& fitter_;
  CameraOptions camera_;
};

}  // namespace mien::pipeline
