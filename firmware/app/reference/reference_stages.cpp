#include "reference/reference_stages.h"

#include <algorithm>
#include <cmath>
#include <optional>

#include "reference/dlib_landmarks.h"

namespace mien::reference {

namespace {

// Fraction of the box's area that lies inside the frame.
double insideFraction(const FaceBox& b, int w, int h) {
  const double x0 = std::max(0.0, double(b.x)), y0 = std::max(0.0, double(b.y));
  const double x1 = std::min(double(w), double(b.x + b.width));
  const double y1 = std::min(double(h), double(b.y + b.height));
  const double area = double(b.width) * b.height;
  if (area <= 0 || x1 <= x0 || y1 <= y0) return 0;
  return (x1 - x0) * (y1 - y0) / area;
}

// Grey-level standard deviation over a 16x16 grid of samples in the box.
double boxContrast(const GreyView& g, const FaceBox& b) {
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

// dlib's rectangle of a float box (as DlibLandmarks::predict makes it), and back.
PixelBox pixelBox(const FaceBox& b) {
  return {int32_t(std::lround(b.x)), int32_t(std::lround(b.y)),
          int32_t(std::lround(b.x + b.width)) - 1, int32_t(std::lround(b.y + b.height)) - 1};
}

FaceBox faceBox(const PixelBox& b) {
  return {float(b.left), float(b.top), float(b.width()), float(b.height())};
}

Landmarks68 toFixed(const Landmarks& lm) {
  Landmarks68 q;
  for (int i = 0; i < kLandmarks; ++i) q[i] = {fixed::Q15_16(lm[i].x), fixed::Q15_16(lm[i].y)};
  return q;
}

Landmarks toFloat(const Landmarks68& lm) {
  Landmarks f;
  for (int i = 0; i < kLandmarks; ++i) f[i] = {lm[i].x.toFloat(), lm[i].y.toFloat()};
  return f;
}

class DlibStage final : public pipeline::LandmarkStage {
 public:
  DlibStage(const std::string& modelPath, double minContrast)
      : dlib_(modelPath), minContrast_(minContrast) {}

  pipeline::LandmarkResult start(const GreyView& frame, const PixelBox& detected) override {
    return predict(frame, faceBox(detected), true);
  }
  pipeline::LandmarkResult track(const GreyView& frame) override {
    if (!last_) return {};
    return predict(frame, dlib_.boxFromLandmarks(*last_), false);
  }
  PixelBox trackedBox() const override {
    return last_ ? pixelBox(dlib_.boxFromLandmarks(*last_)) : PixelBox{};
  }
  void reset() override { last_.reset(); }

 private:
  bool usable(const GreyView& g, const FaceBox& box) const {
    return box.width >= 16 && insideFraction(box, g.width, g.height) >= 0.5;
  }

  // From a box: predict; a detector's box is not the box dlib's model was
  // trained on, so then re-box from the first landmarks and predict again.
  pipeline::LandmarkResult predict(const GreyView& g, FaceBox box, bool refine) {
    last_.reset();
    if (!usable(g, box) || boxContrast(g, box) < minContrast_) return {};
    Landmarks lm = dlib_.predict(g, box);
    if (refine) {
      box = dlib_.boxFromLandmarks(lm);
      if (!usable(g, box)) return {};
      lm = dlib_.predict(g, box);
    }
    pipeline::LandmarkResult out{true, toFixed(lm), pixelBox(box)};
    // Tracking goes on from the landmarks the rest of the chain saw.
    last_ = toFloat(out.landmarks);
    return out;
  }

  DlibLandmarks dlib_;
  double minContrast_;
  std::optional<Landmarks> last_;
};

class CeresFitStage final : public pipeline::FitStage {
 public:
  CeresFitStage(const fit::CandideModel& model, const fit::AuBasis& aus,
                const std::vector<fit::LandmarkVertex>& map, Camera camera)
      : fit_(model, aus, map, camera) {}

  pipeline::FitOutput fit(const Landmarks68& lm, const PixelBox& box, int width, int height,
                          const std::optional<FaceStates>&, uint8_t) override {
    const FaceBox b = faceBox(box);
    const FitResult r = fit_.fit(toFloat(lm), b, width, height);
    pipeline::FitOutput out;
    bool finite = std::isfinite(r.rmsErrorRatio);
    for (double v : r.pose) finite = finite && std::isfinite(v);
    out.ok = finite;
    for (size_t i = 0; i < kAuCount; ++i) out.au[i] = fixed::Q1_14(r.au[i]);
    out.pose = {fixed::Q2_13(r.pose[0]), fixed::Q2_13(r.pose[1]), fixed::Q2_13(r.pose[2]),
                fixed::Q12_3(r.pose[3]), fixed::Q12_3(r.pose[4]), fixed::Q12_3(r.pose[5])};
    if (finite) {
      out.rmsErrorPx = fixed::Q15_16(r.rmsErrorPx);
      out.faceDiagonalPx = fixed::Q15_16(double(b.diagonal()));
    }
    return out;
  }
  void reset() override { fit_.reset(); }
  // The flag says the shape is fixed for the rest of the face: here from its
  // first frame on.
  bool shapeFrozen() const override { return true; }

 private:
  DirectFit fit_;
};

}  // namespace

std::unique_ptr<pipeline::LandmarkStage> makeDlibStage(const std::string& modelPath,
                                                       double minContrast) {
  return std::make_unique<DlibStage>(modelPath, minContrast);
}

std::unique_ptr<pipeline::FitStage> makeReferenceFitStage(
    const fit::CandideModel& model, const fit::AuBasis& aus,
    const std::vector<fit::LandmarkVertex>& landmarkMap, Camera camera) {
  return std::make_unique<CeresFitStage>(model, aus, landmarkMap, camera);
}

}  // namespace mien::reference
