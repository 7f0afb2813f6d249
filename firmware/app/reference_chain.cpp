#include "reference_chain.h"

#include <algorithm>
#include <chrono>
#include <cmath>

#include "huge_page_memory.h"

namespace mien {

namespace {

int64_t nowUs() {
  using namespace std::chrono;
  return duration_cast<microseconds>(steady_clock::now().time_since_epoch()).count();
}

// Fraction of the box's area that lies inside the frame.
double insideFraction(const reference::FaceBox& b, int w, int h) {
  const double x0 = std::max(0.0, double(b.x)), y0 = std::max(0.0, double(b.y));
  const double x1 = std::min(double(w), double(b.x + b.width));
  const double y1 = std::min(double(h), double(b.y + b.height));
  const double area = double(b.width) * b.height;
  if (area <= 0 || x1 <= x0 || y1 <= y0) return 0;
  return (x1 - x0) * (y1 - y0) / area;
}

// Grey-level standard deviation over a 16x16 grid of samples in the box.
double boxContrast(const GreyView& g, const reference::FaceBox& b) {
  double sum = 0, sum2 = 0;
  int n = 0;
  for (int j = 0; j < 16; ++j) {
    for (int i = 0; i < 16; ++i) {
      const int x = int(b.x + (i + 0.5) * b.width / 16), y = int(b.y + (j + 0.5) * b.height / 16);
      if (x < 0 || y < 0 || x >= g.width || y >= g.height) continue;
      const double v = g.at(x, y);
      sum += v;
      sum2 += v * v;
      ++n;
    }
  }
  if (n < 2) return 0;
  const double mean = sum / n;
  return std::sqrt(std::max(0.0, sum2 / n - mean * mean));
}

PixelBox pixelBox(const reference::FaceBox& b) {
  // As reference::DlibLandmarks::predict turns a box into dlib's rectangle.
  return {int32_t(std::lround(b.x)), int32_t(std::lround(b.y)),
          int32_t(std::lround(b.x + b.width)) - 1, int32_t(std::lround(b.y + b.height)) - 1};
}

reference::FaceBox faceBox(const PixelBox& b) {
  return {float(b.left), float(b.top), float(b.width()), float(b.height())};
}

// The float stages' landmarks from the core's, and back.
reference::Landmarks toFloat(const Landmarks68& lm) {
  reference::Landmarks f;
  for (int i = 0; i < kLandmarks; ++i) f[i] = {lm[i].x.toFloat(), lm[i].y.toFloat()};
  return f;
}

Landmarks68 toFixed(const reference::Landmarks& lm) {
  Landmarks68 q;
  for (int i = 0; i < kLandmarks; ++i) q[i] = {fixed::Q15_16(lm[i].x), fixed::Q15_16(lm[i].y)};
  return q;
}

}  // namespace

ModelPaths ModelPaths::fromConfigDir(const std::string& dir) {
  ModelPaths p;
  p.candide = dir + "/candide3.wfm";
  p.auMap = dir + "/candide3_aus.txt";
  p.landmarkMap = dir + "/candide3_landmarks.txt";
  p.stateModel = dir + "/states/state_model.bin";
  return p;
}

ReferenceChain::ReferenceChain(const ModelPaths& paths, const ChainOptions& options)
    : options_(options) {
  detector_ = std::make_unique<reference::FaceDetector>(paths.cascade);
  if (options.landmarks == LandmarkBackend::Dlib) {
    landmarks_ = std::make_unique<reference::DlibLandmarks>(paths.landmarkModel);
  } else {
    // The leaves on huge pages (huge_page_memory.h): 0.33 -> 0.30 ms per frame
    // for the predictor on the dev machine (bench_landmarks, its huge-pages variant).
    tracker_ = std::make_unique<track::LandmarkTracker>(
        track::loadLandmarkModel(paths.fixedLandmarkModel, hugePageMemory()));
  }
  model_ = fit::parseCandide(fit::readTextFile(paths.candide), paths.candide);
  const fit::AuBasis aus = fit::buildAuBasis(model_, fit::readTextFile(paths.auMap), paths.auMap);
  const auto map =
      fit::parseLandmarkMap(model_, fit::readTextFile(paths.landmarkMap), paths.landmarkMap);
  if (options.fit == FitBackend::Reference) {
    fit_ = std::make_unique<reference::DirectFit>(model_, aus, map, options.camera);
  } else {
    fitModel_ = fit::buildFitModel(model_, aus, map);
    fit::FitterConfig config = options.fitter;
    config.mode =
        options.fit == FitBackend::Direct ? fit::FitMode::Direct : fit::FitMode::StateAware;
    fixedFit_ = std::make_unique<fit::FaceFitter>(fitModel_, config);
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
  last_.deviceId = options.deviceId;
  last_.pose.tz = fixed::Q12_3(600.0);
}

ReferenceChain::~ReferenceChain() = default;

void ReferenceChain::calibrateNeutral(int frames) {
  if (states_) states_->calibrateNeutral(frames);
}

states::TemplateStats ReferenceChain::templateStats() const {
  return states_ ? states_->templateStats() : states::TemplateStats{};
}

void ReferenceChain::resetFace() {
  if (fit_) fit_->reset();
  if (fixedFit_) fixedFit_->reset();
  if (tracker_) tracker_->reset();
  if (states_) states_->reset();
  smoother_.reset();
}

std::optional<ReferenceChain::ChainFit> ReferenceChain::fitFromBox(const Frame& frame,
                                                                   reference::FaceBox box,
                                                                   bool refineBox) {
  const GreyView& g = frame.grey;
  if (box.width < 16 || insideFraction(box, g.width, g.height) < 0.5) return std::nullopt;
  if (boxContrast(g, box) < options_.minFaceContrast) return std::nullopt;
  int64_t t0 = nowUs();
  reference::Landmarks lm = landmarks_->predict(g, box);
  if (refineBox) {
    // A cascade box is not the box dlib's model was trained on: re-box from
    // the first landmarks and predict again.
    box = landmarks_->boxFromLandmarks(lm);
    if (box.width < 16 || insideFraction(box, g.width, g.height) < 0.5) return std::nullopt;
    lm = landmarks_->predict(g, box);
  }
  times_.landmarksUs += nowUs() - t0;
  return fitLandmarks(frame, toFixed(lm), box);
}

std::optional<ReferenceChain::ChainFit> ReferenceChain::fitLandmarks(
    const Frame& frame, const Landmarks68& lm, const reference::FaceBox& box) {
  const int width = frame.grey.width, height = frame.grey.height;
  ChainFit out;
  // Face states from the texture (§4); only confident ones steer the fit.
  uint8_t known = 0;
  if (states_) {
    const int64_t t0 = nowUs();
    const states::StateOutput so = states_->process(frame.grey, lm);
    times_.statesUs += nowUs() - t0;
    out.states = so.states;
    out.statesValid = so.allValid();
    const states::ProbQ minP(options_.minStateProbability);
    for (int s = 0; s < states::kStateCount; ++s) {
      if (!so.valid(states::StateId(s))) continue;
      const bool byTemplate = so.templateMask >> s & 1;
      states::ProbQ best{};
      for (const states::ProbQ& p : so.probs[s]) best = std::max(best, p);
      if (byTemplate || best >= minP) known |= uint8_t(1u << s);
    }
  }
  const int64_t t1 = nowUs();
  bool ok = false;
  if (fit_) {
    const reference::FitResult r = fit_->fit(toFloat(lm), box, width, height);
    bool finite = std::isfinite(r.rmsErrorRatio);
    for (double v : r.pose) finite = finite && std::isfinite(v);
    ok = finite && r.rmsErrorRatio <= options_.lostErrorRatio;
    for (size_t i = 0; i < kAuCount; ++i) out.au[i] = fixed::Q1_14(r.au[i]);
    out.pose = {fixed::Q2_13(r.pose[0]), fixed::Q2_13(r.pose[1]), fixed::Q2_13(r.pose[2]),
                fixed::Q12_3(r.pose[3]), fixed::Q12_3(r.pose[4]), fixed::Q12_3(r.pose[5])};
    out.errorRatio = r.rmsErrorRatio;
  } else {
    const double f = options_.camera.focal > 0 ? options_.camera.focal : double(width);
    const double cx = options_.camera.cx >= 0 ? options_.camera.cx : 0.5 * width;
    const double cy = options_.camera.cy >= 0 ? options_.camera.cy : 0.5 * height;
    const fit::PinholeCamera camera{fixed::Q15_16(f), fixed::Q15_16(cx), fixed::Q15_16(cy)};
    const std::optional<FaceStates> st =
        states_ ? std::optional<FaceStates>(out.states) : std::nullopt;
    const fit::FitResult r = fixedFit_->process(lm, width, height, camera, st, known);
    ok = r.status == fit::FitStatus::Ok;
    out.au = r.au;
    if (ok && options_.smoothing) smoother_.process(out.au);
    out.pose = {r.pose.rx,
                r.pose.ry,
                r.pose.rz,
                r.pose.tx.as<fixed::Q12_3>(),
                r.pose.ty.as<fixed::Q12_3>(),
                r.pose.tz.as<fixed::Q12_3>()};
    out.errorRatio =
        r.faceDiagonalPx.raw() > 0 ? r.rmsErrorPx.toDouble() / r.faceDiagonalPx.toDouble() : 1.0;
    ok = ok && out.errorRatio <= options_.lostErrorRatio;
  }
  times_.fitUs += nowUs() - t1;
  if (!ok) {
    resetFace();
    return std::nullopt;
  }
  tracked_ = toFloat(lm);
  lastFace_ = lm;
  return out;
}

std::optional<ReferenceChain::ChainFit> ReferenceChain::fixedStep(
    const Frame& frame, const std::optional<reference::FaceBox>& detected) {
  const int64_t t0 = nowUs();
  const track::TrackResult t =
      detected ? tracker_->start(frame.grey, pixelBox(*detected)) : tracker_->track(frame.grey);
  times_.landmarksUs += nowUs() - t0;
  if (!t.found) return std::nullopt;
  Landmarks68 q;
  for (int i = 0; i < kLandmarks; ++i) q[i] = {t.landmarks[i].x, t.landmarks[i].y};
  return fitLandmarks(frame, q, faceBox(t.box));
}

AuFrame ReferenceChain::process(const Frame& frame) {
  times_ = {};
  std::optional<ChainFit> r;
  if (tracked_) {
    // The fixed tracker re-boxes itself from its last landmarks (and says
    // when it lost the face); the periodic detector check stays for both.
    const reference::FaceBox box =
        tracker_ ? faceBox(tracker_->boxFromLandmarks(tracker_->lastLandmarks()))
                 : landmarks_->boxFromLandmarks(*tracked_);
    if (++framesSinceVerify_ < options_.verifyEveryFrames || verifyTracked(frame, box)) {
      r = tracker_ ? fixedStep(frame, std::nullopt) : fitFromBox(frame, box, false);
    }
  }
  if (!r) {
    framesSinceVerify_ = 0;
    tracked_.reset();
    resetFace();
    const int64_t t0 = nowUs();
    const auto box = detector_->detect(frame.grey);
    times_.detectUs = nowUs() - t0;
    ++detectorRuns_;
    if (box) r = tracker_ ? fixedStep(frame, box) : fitFromBox(frame, *box, true);
  }
  if (!r) return noFace(frame);

  AuFrame out;
  out.deviceId = options_.deviceId;
  out.captureTimeUs = frame.captureTimeUs;
  out.flags = frame_flags::kFacePresent;
  if (!fixedFit_ || fixedFit_->shapeFrozen()) out.flags |= frame_flags::kShapeFrozen;
  // Every state the stage could read goes out; one it could not (its patch
  // left the frame) is neutral, and the flag says whether all seven were read.
  out.states = r->states;
  if (r->statesValid) out.flags |= frame_flags::kStatesValid;
  out.au = r->au;
  out.pose = r->pose;
  // Confidence falls linearly from 1 at a perfect fit to 0 at the lost threshold.
  const double c = 1.0 - r->errorRatio / options_.lostErrorRatio;
  out.confidence = uint8_t(std::lround(255.0 * std::clamp(c, 0.0, 1.0)));
  last_ = out;
  return out;
}

bool ReferenceChain::verifyTracked(const Frame& frame, const reference::FaceBox& box) {
  framesSinceVerify_ = 0;
  // Search twice the box, clipped to the frame.
  const GreyView& g = frame.grey;
  const int x0 = std::clamp(int(box.x - box.width / 2), 0, g.width - 1);
  const int y0 = std::clamp(int(box.y - box.height / 2), 0, g.height - 1);
  const int x1 = std::clamp(int(box.x + 1.5 * box.width), x0 + 1, g.width);
  const int y1 = std::clamp(int(box.y + 1.5 * box.height), y0 + 1, g.height);
  const GreyView roi{g.row(y0) + x0, x1 - x0, y1 - y0, g.stride};
  const int64_t t0 = nowUs();
  const bool found = detector_->detect(roi, box.width).has_value();
  times_.detectUs += nowUs() - t0;
  ++detectorRuns_;
  return found;
}

AuFrame ReferenceChain::noFace(const Frame& frame) {
  if (states_) states_->noFace();
  AuFrame out = last_;  // keeps the last pose
  out.captureTimeUs = frame.captureTimeUs;
  out.flags = 0;
  out.states = {};
  out.confidence = 0;
  // Truncate towards zero so that the AUs do reach neutral.
  for (auto& a : out.au)
    a = fixed::Q1_14::fromRaw(int64_t(std::trunc(a.raw() * options_.noFaceRelax)));
  last_ = out;
  return out;
}

}  // namespace mien
