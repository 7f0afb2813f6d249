#pragma once
// The frame's path, in one place (DESIGN.md, "Data flow"):
//
//   process(frame)
//     tracked? trackedBox() -> every verifyEveryFrames frames detector.detect(region),
//              or, with a verifier, verifier.submit(region) and a later frame's
//              verifier.answer() (the check off the frame path)
//              landmarks.track(frame)
//     else     detector.detect(frame) -> landmarks.start(frame, box), or, with a
//              verifier, verifier.submit(frame) and, when a later frame's
//              verifier.answer() has a box, landmarks.start(that frame, box):
//              no frame waits for the search (no face until it answers)
//     states.process(frame, landmarks)     the face states, and which are sure
//     fit.fit(landmarks, states)           AUs and head pose
//     lost?    error > lostErrorPpm of the face's size: reset, no face
//     smoother.process(au)                 §6
//     -> AuFrame (face, states, AUs, pose, confidence)
//   without a face: the last pose, AUs decaying to neutral, states neutral.
//
// The stages are the app's (stages.h: the core's fixed-point ones, or the
// reference ones for comparisons); the pipeline owns the order, the
// lost-face and confidence rules (integers) and the smoother. Construction
// allocates; process() allocates nothing and throws nothing.

#include <cstdint>

#include "anim/au_smoother.h"
#include "pipeline/stages.h"
#include "states/state_recogniser.h"
#include "wire/au_frame.h"

namespace mien::pipeline {

struct PipelineOptions {
  uint16_t deviceId = 0;
  // A fit whose RMS landmark error exceeds this many millionths of the face's
  // diagonal is not on a face: tracking is lost. 60 000: 6 %.
  int32_t lostErrorPpm = 60000;
  // Without a face, the AUs shrink to this many millionths of themselves each
  // frame (truncated towards zero, so they do reach neutral).
  int32_t noFaceRelaxPpm = 800000;
  // A tracked face is re-checked by the detector this often: the landmark
  // stage alone would put a face on anything.
  int verifyEveryFrames = 15;
  // A state steers the fit only when its probability is at least this (a
  // template's answer counts as sure): a weak guess must not force an
  // expression. mien's addition to the paper, which trusts every state.
  states::ProbQ minStateProbability{0.7};
  // §6 smoothing of the fitted AUs.
  bool smoothing = true;
};

// Wall time of the stages in the last frame, microseconds (0: did not run).
struct StageTimes {
  int64_t detectUs = 0;
  int64_t landmarksUs = 0;
  int64_t statesUs = 0;
  int64_t fitUs = 0;
};

class Pipeline {
 public:
  // The stages outlive the pipeline; states may be null (the state stage
  // off). verifier: re-checks of a tracked face go to it instead of the
  // detector (null: the detector re-checks in the frame, which makes a run
  // depend on its frames only, not on timing).
  Pipeline(FaceDetector& detector, LandmarkStage& landmarks, FitStage& fit,
           states::StateRecogniser* states, const PipelineOptions& options,
           FaceVerifier* verifier = nullptr);

  // One frame in, one AuFrame out (the sequence number is the caller's).
  AuFrame process(const GreyView& frame, uint64_t captureTimeUs);

  // "This is my neutral face" for the person-relative states (no-op otherwise).
  void calibrateNeutral(int frames);

  const StageTimes& lastTimes() const { return times_; }
  uint64_t detectorRuns() const { return detectorRuns_; }
  states::TemplateStats templateStats() const;
  // The landmarks of the last frame with a face.
  const Landmarks68& lastFaceLandmarks() const { return lastFace_; }
  const PipelineOptions& options() const { return options_; }

 private:
  struct FaceFit {
    FaceStates states;
    bool statesValid = false;
    FitOutput fit;
  };
  // States and fit of one frame's landmarks; false (and the face forgotten)
  // when the fit says they are not on a face.
  bool fitFace(const GreyView& frame, const LandmarkResult& lm, FaceFit& out);
  bool verifyTracked(const GreyView& frame, const PixelBox& box);
  // The verifier's side: false when an answer says the face went.
  bool verifyInBackground(const GreyView& frame, const PixelBox& box);
  // The search for a face by the verifier: true when its answer, in by this
  // frame, led to a face in it (fitted into `out`).
  bool acquireInBackground(const GreyView& frame, FaceFit& out);
  void resetFace();
  AuFrame noFace(uint64_t captureTimeUs);

  FaceDetector& detector_;
  LandmarkStage& landmarks_;
  FitStage& fit_;
  states::StateRecogniser* states_;
  FaceVerifier* verifier_;
  uint64_t pendingCheck_ = 0;   // the verifier's re-check in flight, 0: none
  uint64_t pendingSearch_ = 0;  // its search for a face in flight, 0: none
  PipelineOptions options_;
  anim::AuSmoother smoother_;
  bool tracked_ = false;
  int framesSinceVerify_ = 0;
  uint64_t detectorRuns_ = 0;
  Landmarks68 lastFace_{};
  AuFrame last_;
  StageTimes times_;
};

}  // namespace mien::pipeline
