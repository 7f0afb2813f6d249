#pragma once
// The chain from a grey frame to an AuFrame: the OpenCV cascade (only when
// tracking has no face), landmarks (the core's fixed-point tracker, or
// dlib's float predictor), face states (the core's LBP + SVM stage), and the
// Candide-3 fit (the core's fixed-point state-aware Algorithm 1 with §6
// smoothing, its direct mode, or the float Ceres direct fit it is checked
// against). The float stages stay selectable for tests and comparisons.

#include <cstdint>
#include <memory>
#include <optional>
#include <string>

#include "anim/au_smoother.h"
#include "camera/frame_source.h"
#include "fit/face_fitter.h"
#include "reference/direct_fit.h"
#include "reference/dlib_landmarks.h"
#include "reference/face_detector.h"
#include "states/state_recogniser.h"
#include "track/landmark_tracker.h"
#include "wire/au_frame.h"

namespace mien {

// Which landmark stage the chain runs: the fixed-point core tracker (default)
// or dlib's float predictor it was converted from.
enum class LandmarkBackend { Fixed, Dlib };

// Which fit: Algorithm 1 in fixed point, its direct mode (eq. 6 alone, §5.2;
// the default for now), or the float Ceres direct fit of the first chain.
// State-aware fitting is only as good as the states that steer it; until the
// state classifiers reach the paper's accuracy on real faces (issue 4), the
// direct mode gives the smaller AU error (docs/emulated-camera.md).
enum class FitBackend { StateAware, Direct, Reference };

// The state stage's variant: off, the paper's §7.1.3 classifiers (C1),
// + transition prior (C2), + online templates (C3), or the person-relative
// stage past the paper (Personal; docs/state-model.md).
enum class StatesMode { Off, C1, C2, C3, Personal };

struct ModelPaths {
  // dlib's float model (LandmarkBackend::Dlib).
  std::string landmarkModel = "/usr/share/dlib/shape_predictor_68_face_landmarks.dat";
  // The core's converted model (LandmarkBackend::Fixed), built by the
  // mien_landmark_model target into the build tree.
  std::string fixedLandmarkModel = MIEN_DEFAULT_LANDMARK_MODEL;
  std::string cascade = "/usr/share/opencv4/lbpcascades/lbpcascade_frontalface_improved.xml";
  std::string candide;      // config/candide3.wfm
  std::string auMap;        // config/candide3_aus.txt
  std::string landmarkMap;  // config/candide3_landmarks.txt
  std::string stateModel;   // config/states/state_model.bin

  // Fills the config paths from a config folder.
  static ModelPaths fromConfigDir(const std::string& dir);
};

struct ChainOptions {
  reference::Camera camera;
  LandmarkBackend landmarks = LandmarkBackend::Fixed;
  FitBackend fit = FitBackend::Direct;
  StatesMode states = StatesMode::Personal;
  // How C2 and C3 use the transition prior (states::StatePrior).
  states::StatePrior statesPrior = states::StatePrior::Filtered;
  // A state steers the fit only when its calibrated probability is at least
  // this (a template answer counts as sure): a weak guess must not force an
  // expression. mien's addition to the paper, which trusts every state.
  double minStateProbability = 0.7;
  // §6 smoothing after either fixed-point fit.
  bool smoothing = true;
  fit::FitterConfig fitter;
  uint16_t deviceId = 0;
  // A fit whose RMS landmark error exceeds this fraction of the face box
  // diagonal means the landmarks are not on a face: tracking is lost.
  double lostErrorRatio = 0.06;
  // Without a face, AUs decay to neutral by this factor per frame.
  double noFaceRelax = 0.8;
  // A tracked face is re-checked by the detector (around its box) this often;
  // the landmark predictor alone puts a face on anything.
  int verifyEveryFrames = 15;
  // Pixels inside the face box must vary at least this much (grey-level
  // standard deviation): a flat frame has no face.
  double minFaceContrast = 6.0;
};

// Per-stage wall time of the last frame, microseconds (0: stage did not run).
struct StageTimes {
  int64_t detectUs = 0;
  int64_t landmarksUs = 0;
  int64_t fitUs = 0;
  int64_t statesUs = 0;
};

class ReferenceChain {
 public:
  // Loads every model; throws std::runtime_error with one clear line.
  ReferenceChain(const ModelPaths& paths, const ChainOptions& options);
  ~ReferenceChain();

  // One frame in, one AuFrame out (sequence numbering is the caller's).
  AuFrame process(const Frame& frame);

  const StageTimes& lastTimes() const { return times_; }
  uint64_t detectorRuns() const { return detectorRuns_; }
  // Template hits and misses of the state stage (all zero when it is off).
  states::TemplateStats templateStats() const;
  // "This is my neutral face": the next `frames` frames with a face set the
  // person-relative stage's neutral estimate (no-op for the other modes).
  void calibrateNeutral(int frames);
  const std::optional<reference::Landmarks>& lastLandmarks() const { return tracked_; }
  // The landmarks the state stage and the fit saw in the last frame with a
  // face, exactly (the float copy above rounds large coordinates).
  const Landmarks68& lastFaceLandmarks() const { return lastFace_; }

 private:
  // What a frame's landmarks gave: the AUs, pose and states to send.
  struct ChainFit {
    HeadPose pose;
    std::array<fixed::Q1_14, kAuCount> au{};
    FaceStates states;
    bool statesValid = false;
    double errorRatio = 0;  // RMS landmark error / face box diagonal
  };

  // Landmarks + fit from a box; nullopt when the fit says it is not a face.
  std::optional<ChainFit> fitFromBox(const Frame& frame, reference::FaceBox box, bool refineBox);
  // The fixed-point tracker's step: track, or start from a detector box.
  std::optional<ChainFit> fixedStep(const Frame& frame,
                                    const std::optional<reference::FaceBox>& detected);
  // States and fit of landmarks found in `box`; nullopt (and tracking reset)
  // when the fit says they are not on a face.
  std::optional<ChainFit> fitLandmarks(const Frame& frame, const Landmarks68& lm,
                                       const reference::FaceBox& box);
  void resetFace();
  AuFrame noFace(const Frame& frame);
  // True when the detector still finds a face around the tracked box.
  bool verifyTracked(const Frame& frame, const reference::FaceBox& box);

  ChainOptions options_;
  std::unique_ptr<reference::FaceDetector> detector_;
  std::unique_ptr<reference::DlibLandmarks> landmarks_;  // LandmarkBackend::Dlib
  std::unique_ptr<track::LandmarkTracker> tracker_;      // LandmarkBackend::Fixed
  fit::CandideModel model_;
  std::unique_ptr<reference::DirectFit> fit_;  // FitBackend::Reference
  fit::FitModel fitModel_;
  std::unique_ptr<fit::FaceFitter> fixedFit_;  // StateAware, Direct
  anim::AuSmoother smoother_;
  std::unique_ptr<states::StateRecogniser> states_;  // StatesMode != Off
  std::optional<reference::Landmarks> tracked_;
  Landmarks68 lastFace_{};
  AuFrame last_;
  StageTimes times_;
  uint64_t detectorRuns_ = 0;
  int framesSinceVerify_ = 0;
};

}  // namespace mien
