#include "track/landmark_tracker.h"

#include <algorithm>
#include <stdexcept>
#include <utility>

#include "fixed/fixed_math.h"

namespace mien::track {

namespace {

constexpr int kF = fixed::Q15_16::kFractionBits;

int64_t roundShift(int64_t v, int shift) {
  return fixed::detail::roundShift(v, shift);
}

struct Px {
  int64_t x = 0, y = 0;  // F16 pixels
};

Px meanOf(const Landmarks68& p, int first, int last) {
  Px s;
  for (int i = first; i <= last; ++i) {
    s.x += p[i].x.raw();
    s.y += p[i].y.raw();
  }
  const int n = last - first + 1;
  return {divRoundSat32(s.x, n, 0), divRoundSat32(s.y, n, 0)};
}

Px midpoint(Px a, Px b) {
  return {roundShift(a.x + b.x, 1), roundShift(a.y + b.y, 1)};
}
Px at(const Landmarks68& p, int i) {
  return {p[i].x.raw(), p[i].y.raw()};
}

int meanAt(const GreyView& g, Px p, int r) {
  return patchMean(g, int(std::clamp<int64_t>(roundShift(p.x, kF), -(1 << 30), 1 << 30)),
                   int(std::clamp<int64_t>(roundShift(p.y, kF), -(1 << 30), 1 << 30)), r);
}

}  // namespace

int boxContrast(const GreyView& g, const PixelBox& b) {
  if (g.empty()) return 0;
  int64_t sum = 0, sum2 = 0, n = 0;
  const int64_t w = int64_t(b.right) - b.left + 1, h = int64_t(b.bottom) - b.top + 1;
  for (int j = 0; j < 16; ++j) {
    for (int i = 0; i < 16; ++i) {
      // Sample centres at (i + 1/2) / 16 of the box.
      const int64_t x = b.left + ((2 * i + 1) * w) / 32, y = b.top + ((2 * j + 1) * h) / 32;
      if (x < 0 || y < 0 || x >= g.width || y >= g.height) continue;
      const int v = g.at(int(x), int(y));
      sum += v;
      sum2 += v * v;
      ++n;
    }
  }
  if (n < 2) return 0;
  // Variance * n^2 = n * sum2 - sum^2, exact in int64.
  const int64_t var = n * sum2 - sum * sum;
  return int(fixed::isqrt(uint64_t(std::max<int64_t>(var, 0))) / uint64_t(n));
}

int patchMean(const GreyView& g, int x, int y, int r) {
  if (g.empty()) return -1;
  const int x0 = std::max(0, x - r), x1 = std::min(g.width - 1, x + r);
  const int y0 = std::max(0, y - r), y1 = std::min(g.height - 1, y + r);
  if (x0 > x1 || y0 > y1) return -1;
  int64_t sum = 0;
  for (int yy = y0; yy <= y1; ++yy) {
    const uint8_t* row = g.row(yy);
    for (int xx = x0; xx <= x1; ++xx) sum += row[xx];
  }
  return divRoundSat32(sum, int64_t(x1 - x0 + 1) * (y1 - y0 + 1), 0);
}

fixed::Q1_14 shapeAgreement(std::span<const int32_t> from, std::span<const int32_t> to) {
  const ShapeSums s = centredSums(from, to);
  if (s.fromNorm == 0 || s.toNorm == 0) return fixed::Q1_14(0);
  constexpr int kT = TformQ::kFractionBits;
  // R^2 = (dot / |from|^2) (dot / |to|^2) + (cross / |from|^2) (cross / |to|^2).
  const int64_t a = divRoundSat32(s.dot, s.fromNorm, kT), a2 = divRoundSat32(s.dot, s.toNorm, kT);
  const int64_t b = divRoundSat32(s.cross, s.fromNorm, kT);
  const int64_t b2 = divRoundSat32(s.cross, s.toNorm, kT);
  // Each product < 2^62; R^2 <= 1 keeps the sum in range unless saturated.
  const int64_t r2 = roundShift(a * a2, 2 * kT - 14) + roundShift(b * b2, 2 * kT - 14);
  return fixed::Q1_14::fromRaw(std::clamp<int64_t>(r2, 0, int64_t{1} << 14));
}

LandmarkTracker::LandmarkTracker(LandmarkModel model, TrackerOptions options)
    : predictor_(std::move(model)), options_(options) {
  if (predictor_.parts() != kLandmarks) {
    throw std::invalid_argument("landmark tracker needs a 68-point model");
  }
}

PixelBox LandmarkTracker::boxFromLandmarks(const Landmarks68& p) const {
  const auto& mean = predictor_.model().meanShape;
  const Px pc = meanOf(p, 0, kLandmarks - 1);
  int64_t mx = 0, my = 0;
  for (int i = 0; i < kLandmarks; ++i) {
    mx += mean[2 * i].raw();
    my += mean[2 * i + 1].raw();
  }
  mx = divRoundSat32(mx, kLandmarks, 0);  // F24
  my = divRoundSat32(my, kLandmarks, 0);
  // Mean offsets at F20 (<= 2^25), landmark offsets at F8 px (<= 2^24):
  // products < 2^49, sums < 2^57.
  int64_t num = 0, den = 0;
  for (int i = 0; i < kLandmarks; ++i) {
    const int64_t dmx = roundShift(mean[2 * i].raw() - mx, 4);
    const int64_t dmy = roundShift(mean[2 * i + 1].raw() - my, 4);
    const int64_t dpx = roundShift(p[i].x.raw() - pc.x, 8);
    const int64_t dpy = roundShift(p[i].y.raw() - pc.y, 8);
    num += dmx * dpx + dmy * dpy;  // F28 px
    den += dmx * dmx + dmy * dmy;  // F40
  }
  // Scale in px per unit, F16: num / den * 2^(16 - 28 + 40).
  const int64_t s = den > 0 ? divRoundSat32(num, den, 28) : 0;
  const int64_t x = pc.x - roundShift(s * mx, kUnitFractionBits);  // F16 px
  const int64_t y = pc.y - roundShift(s * my, kUnitFractionBits);
  auto px = [](int64_t v) {
    return int32_t(std::clamp<int64_t>(roundShift(v, kF), -(1 << 30), 1 << 30));
  };
  // One unit of the box is right - left pixels (dlib's rectangle).
  return {px(x), px(y), px(x + s), px(y + s)};
}

ConfidenceParts LandmarkTracker::assess(const GreyView& g, const PixelBox& b,
                                        const Landmarks68& p) const {
  ConfidenceParts c;
  const int64_t w = int64_t(b.right) - b.left + 1, h = int64_t(b.bottom) - b.top + 1;
  if (g.empty() || w < options_.minBoxWidth || h < options_.minBoxWidth || w > (1 << 20) ||
      h > (1 << 20)) {
    return c;
  }
  const int64_t ix = std::min<int64_t>(b.right + 1, g.width) - std::max<int64_t>(b.left, 0);
  const int64_t iy = std::min<int64_t>(b.bottom + 1, g.height) - std::max<int64_t>(b.top, 0);
  c.boxUsable = ix > 0 && iy > 0 && 2 * ix * iy >= w * h;
  if (!c.boxUsable) return c;
  c.contrast = boxContrast(g, b);
  const int r = std::max<int>(1, int(w / 24));
  const int margin = std::max(1, c.contrast / std::max(1, options_.appearanceMarginDivisor));
  // Landmark 36-41 are the person's right eye (the image's left), 42-47 the
  // left; 48 and 54 the right and left mouth corners.
  const Px eyeR = meanOf(p, 36, 41), eyeL = meanOf(p, 42, 47);
  const Px nose = at(p, 28);
  const Px mouth = midpoint(at(p, 62), at(p, 66)), chin = midpoint(at(p, 57), at(p, 8));
  const std::array<std::pair<Px, Px>, kAppearanceTests> darkerThan = {{
      {eyeR, midpoint(eyeR, at(p, 48))},
      {eyeL, midpoint(eyeL, at(p, 54))},
      {eyeR, nose},
      {eyeL, nose},
      {mouth, chin},
  }};
  for (const auto& [dark, bright] : darkerThan) {
    const int d = meanAt(g, dark, r), l = meanAt(g, bright, r);
    if (d >= 0 && l >= 0 && l - d >= margin) ++c.appearancePassed;
  }
  c.shapeAgreement = shapeAgreement(predictor_.meanShapeRaw(), predictor_.lastShapeRaw());
  return c;
}

TrackResult LandmarkTracker::predictIn(const GreyView& g, const PixelBox& box, int trees) {
  TrackResult r;
  r.box = box;
  const int64_t w = int64_t(box.right) - box.left + 1, h = int64_t(box.bottom) - box.top + 1;
  if (g.empty() || w < options_.minBoxWidth || h < options_.minBoxWidth) return r;
  predictor_.predict(g, box, r.landmarks, trees);
  const ConfidenceParts c = assess(g, box, r.landmarks);
  r.found = c.boxUsable && c.contrast >= options_.minContrast &&
            c.appearancePassed >= options_.minAppearanceTests &&
            c.shapeAgreement >= options_.minShapeAgreement;
  r.confidence = r.found ? uint8_t((255 * c.appearancePassed) / kAppearanceTests) : 0;
  return r;
}

TrackResult LandmarkTracker::start(const GreyView& g, const PixelBox& detected) {
  tracking_ = false;
  const int64_t w = int64_t(detected.right) - detected.left + 1;
  const int64_t h = int64_t(detected.bottom) - detected.top + 1;
  if (g.empty() || w < options_.minBoxWidth || h < options_.minBoxWidth) return {};
  TrackResult r = predictIn(g, detected);
  r = predictIn(g, boxFromLandmarks(r.landmarks));
  tracking_ = r.found;
  if (r.found) last_ = r.landmarks;
  return r;
}

TrackResult LandmarkTracker::track(const GreyView& g) {
  if (!tracking_) return {};
  TrackResult r = predictIn(g, boxFromLandmarks(last_), options_.trackedTrees);
  tracking_ = r.found;
  if (r.found) last_ = r.landmarks;
  return r;
}

}  // namespace mien::track
