#include "pipeline/pipeline.h"

#include <algorithm>
#include <chrono>

namespace mien::pipeline {

namespace {

int64_t nowUs() {
  using namespace std::chrono;
  return duration_cast<microseconds>(steady_clock::now().time_since_epoch()).count();
}

constexpr int64_t kMillion = 1000000;

// rms / diagonal <= ppm / 10^6, in int64 (Q15_16 raw lengths < 2^31). A fit
// without a size (diagonal 0) has a ratio of 1.
bool withinError(const FitOutput& f, int32_t ppm) {
  const int64_t diag = f.faceDiagonalPx.raw();
  if (diag <= 0) return ppm >= kMillion;
  return int64_t(f.rmsErrorPx.raw()) * kMillion <= int64_t(ppm) * diag;
}

// Confidence: 1 at a perfect fit, falling linearly to 0 at the lost
// threshold, as 0..255 rounded half up:
// round(255 (1 - (rms / diag) / (ppm / 10^6))) = round(255 n / d) with
// n = ppm diag - 10^6 rms, d = ppm diag (< 2^51: no overflow below).
uint8_t confidence(const FitOutput& f, int32_t ppm) {
  const int64_t diag = f.faceDiagonalPx.raw();
  const int64_t d = int64_t(ppm) * diag;
  if (diag <= 0 || d <= 0) return 0;
  const int64_t n = d - int64_t(f.rmsErrorPx.raw()) * kMillion;
  if (n <= 0) return 0;
  if (n >= d) return 255;
  return uint8_t((510 * n + d) / (2 * d));
}

}  // namespace

Pipeline::Pipeline(FaceDetector& detector, LandmarkStage& landmarks, FitStage& fit,
                   states::StateRecogniser* states, const PipelineOptions& options,
                   FaceVerifier* verifier)
    : detector_(detector),
      landmarks_(landmarks),
      fit_(fit),
      states_(states),
      verifier_(verifier),
      options_(options) {
  last_.deviceId = options_.deviceId;
  last_.pose.tz = fixed::Q12_3(600.0);
}

void Pipeline::calibrateNeutral(int frames) {
  if (states_) states_->calibrateNeutral(frames);
}

states::TemplateStats Pipeline::templateStats() const {
  return states_ ? states_->templateStats() : states::TemplateStats{};
}

void Pipeline::resetFace() {
  fit_.reset();
  landmarks_.reset();
  if (states_) states_->reset();
  smoother_.reset();
}

bool Pipeline::fitFace(const GreyView& frame, const LandmarkResult& lm, FaceFit& out) {
  // Face states from the texture (§4); only the sure ones steer the fit.
  uint8_t known = 0;
  if (states_) {
    const int64_t t0 = nowUs();
    const states::StateOutput so = states_->process(frame, lm.landmarks);
    times_.statesUs += nowUs() - t0;
    out.states = so.states;
    out.statesValid = so.allValid();
    known = so.sureMask(options_.minStateProbability);
  }
  const int64_t t1 = nowUs();
  const std::optional<FaceStates> st =
      states_ ? std::optional<FaceStates>(out.states) : std::nullopt;
  out.fit = fit_.fit(lm.landmarks, lm.box, frame.width, frame.height, st, known);
  if (out.fit.ok && options_.smoothing) smoother_.process(out.fit.au);
  const bool ok = out.fit.ok && withinError(out.fit, options_.lostErrorPpm);
  times_.fitUs += nowUs() - t1;
  if (!ok) {
    resetFace();
    return false;
  }
  tracked_ = true;
  lastFace_ = lm.landmarks;
  return true;
}

AuFrame Pipeline::process(const GreyView& frame, uint64_t captureTimeUs) {
  times_ = {};
  FaceFit r;
  bool face = false;
  if (tracked_) {
    const PixelBox box = landmarks_.trackedBox();
    const bool stillThere = verifier_ ? verifyInBackground(frame, box)
                                      : (++framesSinceVerify_ < options_.verifyEveryFrames ||
                                         verifyTracked(frame, box));
    if (stillThere) {
      const int64_t t0 = nowUs();
      const LandmarkResult lm = landmarks_.track(frame);
      times_.landmarksUs += nowUs() - t0;
      face = lm.found && fitFace(frame, lm, r);
    }
  }
  if (!face) {
    framesSinceVerify_ = 0;
    pendingCheck_ = 0;  // an answer about the face that went is not wanted
    tracked_ = false;
    resetFace();
  }
  if (!face && verifier_) {
    face = acquireInBackground(frame, r);
  } else if (!face) {
    const int64_t t0 = nowUs();
    const std::optional<PixelBox> box = detector_.detect(frame, 0);
    times_.detectUs = nowUs() - t0;
    ++detectorRuns_;
    if (box) {
      const int64_t t1 = nowUs();
      const LandmarkResult lm = landmarks_.start(frame, *box);
      times_.landmarksUs += nowUs() - t1;
      face = lm.found && fitFace(frame, lm, r);
    }
  }
  if (!face) return noFace(captureTimeUs);

  AuFrame out;
  out.deviceId = options_.deviceId;
  out.captureTimeUs = captureTimeUs;
  out.flags = frame_flags::kFacePresent;
  if (fit_.shapeFrozen()) out.flags |= frame_flags::kShapeFrozen;
  // Every state the stage could read goes out; one it could not (its patch
  // left the frame) is neutral, and the flag says whether all seven were read.
  out.states = r.states;
  if (r.statesValid) out.flags |= frame_flags::kStatesValid;
  out.au = r.fit.au;
  out.pose = r.fit.pose;
  out.confidence = confidence(r.fit, options_.lostErrorPpm);
  last_ = out;
  return out;
}

namespace {

// Where a tracked face is re-checked: twice its box (half a box on each
// side), clipped to the frame.
GreyView searchRegion(const GreyView& g, const PixelBox& box) {
  const int32_t w = box.width(), h = box.height();
  const int x0 = std::clamp((2 * box.left - w) / 2, 0, g.width - 1);
  const int y0 = std::clamp((2 * box.top - h) / 2, 0, g.height - 1);
  const int x1 = std::clamp((2 * box.left + 3 * w) / 2, x0 + 1, g.width);
  const int y1 = std::clamp((2 * box.top + 3 * h) / 2, y0 + 1, g.height);
  return GreyView{g.row(y0) + x0, x1 - x0, y1 - y0, g.stride};
}

}  // namespace

bool Pipeline::verifyInBackground(const GreyView& g, const PixelBox& box) {
  if (pendingCheck_ != 0) {
    const std::optional<DetectorAnswer> there = verifier_->answer(pendingCheck_);
    if (!there) return true;  // still running: keep tracking
    pendingCheck_ = 0;
    ++detectorRuns_;
    if (!there->found) return false;
  }
  if (++framesSinceVerify_ >= options_.verifyEveryFrames) {
    const int64_t t0 = nowUs();
    pendingCheck_ = verifier_->submit(searchRegion(g, box), box.width());
    times_.detectUs += nowUs() - t0;  // the hand-over only
    if (pendingCheck_ != 0) framesSinceVerify_ = 0;
  }
  return true;
}

bool Pipeline::acquireInBackground(const GreyView& frame, FaceFit& out) {
  bool face = false;
  if (pendingSearch_ != 0) {
    const std::optional<DetectorAnswer> a = verifier_->answer(pendingSearch_);
    if (a) {
      pendingSearch_ = 0;
      ++detectorRuns_;
      if (a->found) {
        // The box is a frame or a few old; the landmark stage re-boxes the
        // face from its own first prediction, as it does a detector's box.
        const int64_t t0 = nowUs();
        const LandmarkResult lm = landmarks_.start(frame, a->box);
        times_.landmarksUs += nowUs() - t0;
        face = lm.found && fitFace(frame, lm, out);
      }
    }
  }
  if (!face && pendingSearch_ == 0) {
    // 0 while a re-check of the face just lost still runs: the next frame
    // asks again.
    const int64_t t0 = nowUs();
    pendingSearch_ = verifier_->submit(frame, 0);
    times_.detectUs += nowUs() - t0;  // the hand-over only
  }
  if (face) framesSinceVerify_ = 0;
  return face;
}

bool Pipeline::verifyTracked(const GreyView& g, const PixelBox& box) {
  framesSinceVerify_ = 0;
  const GreyView roi = searchRegion(g, box);
  const int64_t t0 = nowUs();
  const bool found = detector_.detect(roi, box.width()).has_value();
  times_.detectUs += nowUs() - t0;
  ++detectorRuns_;
  return found;
}

AuFrame Pipeline::noFace(uint64_t captureTimeUs) {
  if (states_) states_->noFace();
  AuFrame out = last_;  // keeps the last pose
  out.captureTimeUs = captureTimeUs;
  out.flags = 0;
  out.states = {};
  out.confidence = 0;
  // Truncated towards zero, so that the AUs do reach neutral.
  for (auto& a : out.au)
    a = fixed::Q1_14::fromRaw(int32_t(int64_t(a.raw()) * options_.noFaceRelaxPpm / kMillion));
  last_ = out;
  return out;
}

}  // namespace mien::pipeline
