#pragma once
// mien-device's chain, composed: the OpenCV cascade as the pipeline's face
// detector, the landmark and fit stages the options name (the core's
// fixed-point ones, or the float reference ones for comparisons), the face
// states, and the core's Pipeline (firmware/core/pipeline), which runs them
// in their order. Construction loads every model and throws
// std::runtime_error with one clear line; process() is the pipeline's.

#include <cstdint>
#include <memory>
#include <string>

#include "camera/frame_source.h"
#include "config/data_dir.h"
#include "face_detector.h"
#include "fit/candide_model.h"
#include "fit/face_fitter.h"
#include "fit/fit_model.h"
#include "pipeline/pipeline.h"
#include "states/state_recogniser.h"
#include "track/landmark_tracker.h"

namespace mien {

// Which landmark stage: the core's fixed-point tracker (default) or dlib's
// float predictor it was converted from.
enum class LandmarkBackend { Fixed, Dlib };

// Which fit: Algorithm 1 in fixed point, its direct mode (eq. 6 alone,
// §5.2; the default, docs/state-model.md says why), or the float Ceres
// direct fit.
enum class FitBackend { StateAware, Direct, Reference };

// The state stage's variant: off, the paper's §7.1.3 classifiers (C1),
// + transition prior (C2), + online templates (C3), or the person-relative
// stage past the paper (Personal; docs/state-model.md).
enum class StatesMode { Off, C1, C2, C3, Personal };

struct ModelPaths {
  // dlib's float model (LandmarkBackend::Dlib).
  std::string landmarkModel = "/usr/share/dlib/shape_predictor_68_face_landmarks.dat";
  // The core's converted model (LandmarkBackend::Fixed), built by the
  // mien_landmark_model target into BUILD/models, installed in
  // PREFIX/share/mien/models (config/data_dir.h).
  std::string fixedLandmarkModel = config::dataDir() + "/models/landmarks68.mien";
  std::string cascade = "/usr/share/opencv4/lbpcascades/lbpcascade_frontalface_improved.xml";
  std::string candide;      // config/candide3.wfm
  std::string auMap;        // config/candide3_aus.txt
  std::string landmarkMap;  // config/candide3_landmarks.txt
  std::string stateModel;   // config/states/state_model.bin

  // Fills the config paths from a config folder.
  static ModelPaths fromConfigDir(const std::string& dir);
};

// The camera of the fit: focal length in pixels (0: the frame width) and
// principal point (negative: the frame centre).
struct CameraConfig {
  double focal = 0;
  double cx = -1;
  double cy = -1;
};

// Where a tracked face is re-checked by the detector: in the frame
// (Inline: a run depends on its frames only), on a worker thread (Background:
// no frame waits for the cascade), or Auto: inline for files and the emulated
// camera, in the background for cameras (device_main decides).
enum class VerifyMode { Auto, Inline, Background };

struct ChainOptions {
  CameraConfig camera;
  LandmarkBackend landmarks = LandmarkBackend::Fixed;
  FitBackend fit = FitBackend::Direct;
  StatesMode states = StatesMode::Personal;
  // How C2 and C3 use the transition prior (states::StatePrior).
  states::StatePrior statesPrior = states::StatePrior::Filtered;
  // A state steers the fit only when its calibrated probability is at least
  // this (PipelineOptions::minStateProbability).
  double minStateProbability = 0.7;
  // §6 smoothing after either fixed-point fit (the reference fit is never
  // smoothed).
  bool smoothing = true;
  fit::FitterConfig fitter;
  uint16_t deviceId = 0;
  // A fit whose RMS landmark error exceeds this fraction of the face box
  // diagonal means the landmarks are not on a face: tracking is lost.
  double lostErrorRatio = 0.06;
  // Without a face, AUs decay to neutral by this factor per frame.
  double noFaceRelax = 0.8;
  // A tracked face is re-checked by the detector (around its box) this often.
  int verifyEveryFrames = 15;
  VerifyMode verify = VerifyMode::Auto;  // Auto is Inline here
  // The fixed-point tracker on a tracked face walks the first this many trees
  // of each cascade level; 0: all 500 (track::TrackerOptions::trackedTrees,
  // docs/landmark-model.md: what fewer cost in accuracy).
  int trackedTrees = 0;
  // Pixels inside the face box must vary at least this much (grey-level
  // standard deviation): a flat frame has no face.
  double minFaceContrast = 6.0;
};

// Whether this build has the float reference stages (MIEN_DEVICE_REFERENCE).
bool haveReferenceStages();

class DevicePipeline {
 public:
  DevicePipeline(const ModelPaths& paths, const ChainOptions& options);
  ~DevicePipeline();

  AuFrame process(const Frame& frame) {
    return pipeline_->process(frame.grey, frame.captureTimeUs);
  }
  pipeline::Pipeline& pipeline() { return *pipeline_; }
  const pipeline::Pipeline& pipeline() const { return *pipeline_; }

 private:
  std::unique_ptr<pipeline::FaceDetector> detector_;
  std::unique_ptr<pipeline::FaceVerifier> verifier_;  // VerifyMode::Background
  std::unique_ptr<track::LandmarkTracker> tracker_;
  std::unique_ptr<pipeline::LandmarkStage> landmarks_;
  fit::CandideModel model_;
  fit::FitModel fitModel_;
  std::unique_ptr<fit::FaceFitter> fitter_;
  std::unique_ptr<pipeline::FitStage> fit_;
  std::unique_ptr<states::StateRecogniser> states_;
  std::unique_ptr<pipeline::Pipeline> pipeline_;
};

}  // namespace mien
