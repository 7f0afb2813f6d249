#include "device_pipeline.h"

#include <cmath>
#include <stdexcept>

#include "background_verifier.h"
#include "huge_page_memory.h"
#if MIEN_HAVE_REFERENCE
#include "reference/reference_stages.h"
#endif

namespace mien {

namespace {

// The OpenCV cascade as the pipeline's detector, its float box as the
// core's integer one (the corners dlib's rectangle and the tracker take).
class CascadeStage final : public pipeline::FaceDetector {
 public:
  explicit CascadeStage(const std::string& path) : cascade_(path) {}
  std::optional<PixelBox> detect(const GreyView& frame, int32_t expectedWidth) override {
    const auto b = cascade_.detect(frame, float(expectedWidth));
    if (!b) return std::nullopt;
    return PixelBox{int32_t(std::lround(b->x)), int32_t(std::lround(b->y)),
                    int32_t(std::lround(b->x + b->width)) - 1,
                    int32_t(std::lround(b->y + b->height)) - 1};
  }

 private:
  CascadeDetector cascade_;
};

int32_t ppm(double fraction) {
  return int32_t(std::lround(fraction * 1e6));
}

[[noreturn, maybe_unused]] void noReference(const char* what) {
  throw std::runtime_error(std::string(what) +
                           " needs the float reference stages, which this mien-device was built "
                           "without (cmake -DMIEN_DEVICE_REFERENCE=ON)");
}

}  // namespace

bool haveReferenceStages() {
  return MIEN_HAVE_REFERENCE != 0;
}

ModelPaths ModelPaths::fromConfigDir(const std::string& dir) {
  ModelPaths p;
  p.candide = dir + "/candide3.wfm";
  p.auMap = dir + "/candide3_aus.txt";
  p.landmarkMap = dir + "/candide3_landmarks.txt";
  p.stateModel = dir + "/states/state_model.bin";
  return p;
}

DevicePipeline::DevicePipeline(const ModelPaths& paths, const ChainOptions& options) {
  detector_ = std::make_unique<CascadeStage>(paths.cascade);
  if (options.landmarks == LandmarkBackend::Dlib) {
#if MIEN_HAVE_REFERENCE
    landmarks_ = reference::makeDlibStage(paths.landmarkModel, options.minFaceContrast);
#else
    noReference("--landmarks dlib");
#endif
  } else {
    // The leaves on huge pages (huge_page_memory.h): 0.33 -> 0.30 ms per frame
    // for the predictor on the dev machine (bench_landmarks, its huge-pages variant).
    track::TrackerOptions to;
    to.trackedTrees = options.trackedTrees;
    tracker_ = std::make_unique<track::LandmarkTracker>(
        track::loadLandmarkModel(paths.fixedLandmarkModel, hugePageMemory()), to);
    landmarks_ = std::make_unique<pipeline::TrackerStage>(*tracker_);
  }
  model_ = fit::parseCandide(fit::readTextFile(paths.candide), paths.candide);
  const fit::AuBasis aus = fit::buildAuBasis(model_, fit::readTextFile(paths.auMap), paths.auMap);
  const auto map =
      fit::parseLandmarkMap(model_, fit::readTextFile(paths.landmarkMap), paths.landmarkMap);
  fit::checkLandmarkMapCoversAus(aus, map, paths.landmarkMap);
  if (options.fit == FitBackend::Reference) {
#if MIEN_HAVE_REFERENCE
    fit_ = reference::makeReferenceFitStage(
        model_, aus, map,
        reference::Camera{options.camera.focal, options.camera.cx, options.camera.cy});
#else
    noReference("--fit reference");
#endif
  } else {
    fitModel_ = fit::buildFitModel(model_, aus, map);
    fit::FitterConfig config = options.fitter;
    config.mode =
        options.fit == FitBackend::Direct ? fit::FitMode::Direct : fit::FitMode::StateAware;
    fitter_ = std::make_unique<fit::FaceFitter>(fitModel_, config);
    pipeline::CameraOptions camera;
    if (options.camera.focal > 0) camera.focal = fixed::Q15_16(options.camera.focal);
    if (options.camera.cx >= 0) camera.cx = fixed::Q15_16(options.camera.cx);
    if (options.camera.cy >= 0) camera.cy = fixed::Q15_16(options.camera.cy);
    fit_ = std::make_unique<pipeline::FitterStage>(*fitter_, camera);
  }
  if (options.states != StatesMode::Off) {
    states::StateOptions so;
    so.mode = options.states == StatesMode::C1   ? states::StateMode::Classifiers
              : options.states == StatesMode::C2 ? states::StateMode::Prior
              : options.states == StatesMode::C3 ? states::StateMode::Templates
                                                 : states::StateMode::Personal;
    so.prior = options.statesPrior;
    try {
      states_ =
          std::make_unique<states::StateRecogniser>(states::loadStateModel(paths.stateModel), so);
    } catch (const std::invalid_argument& e) {
      throw std::runtime_error("state model " + paths.stateModel + ": " + e.what());
    }
  }
  pipeline::PipelineOptions po;
  po.deviceId = options.deviceId;
  po.lostErrorPpm = ppm(options.lostErrorRatio);
  po.noFaceRelaxPpm = ppm(options.noFaceRelax);
  po.verifyEveryFrames = options.verifyEveryFrames;
  po.minStateProbability = states::ProbQ(options.minStateProbability);
  po.smoothing = options.smoothing && options.fit != FitBackend::Reference;
  if (options.verify == VerifyMode::Background) {
    verifier_ = std::make_unique<BackgroundVerifier>(std::make_unique<CascadeStage>(paths.cascade));
  }
  pipeline_ = std::make_unique<pipeline::Pipeline>(*detector_, *landmarks_, *fit_, states_.get(),
                                                   po, verifier_.get());
}

DevicePipeline::~DevicePipeline() = default;

}  // namespace mien
