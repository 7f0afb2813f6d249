#include "states/patches.h"

#include <algorithm>

#include "fixed/fixed_math.h"

namespace mien::states {

namespace {

using fixed::detail::roundShift;

constexpr int kPixelFrac = 16;  // Q15_16
constexpr int kFaceFrac = FaceQ::kFractionBits;

// Rounded division, half away from zero, positive divisor.
int64_t roundDiv(int64_t a, int64_t b) {
  return a >= 0 ? (a + b / 2) / b : -((-a + b / 2) / b);
}

fixed::Vec2<int64_t> eyeCentre(const Landmarks68& lm, int first) {
  int64_t x = 0, y = 0;
  for (int i = first; i < first + 6; ++i) {
    x += lm[i].x.raw();
    y += lm[i].y.raw();
  }
  return {roundDiv(x, 6), roundDiv(y, 6)};
}

// One bilinear sample at (x, y) in Q.32 pixels, times 2^16 (Q.16 grey), of
// the image at `data` with rows `stride` bytes apart.
inline uint32_t bilinearQ16(const uint8_t* data, ptrdiff_t stride, int64_t x, int64_t y) {
  const int x0 = int(x >> 32), y0 = int(y >> 32);
  const uint32_t fx = uint32_t(x >> 24) & 255, fy = uint32_t(y >> 24) & 255;
  const uint8_t* r0 = data + y0 * stride + x0;
  const uint8_t* r1 = r0 + stride;
  const uint32_t top = r0[0] * (256 - fx) + r0[1] * fx;
  const uint32_t bottom = r1[0] * (256 - fx) + r1[1] * fx;
  return top * (256 - fy) + bottom * fy;
}

// The n x n patch, each pixel the rounded mean of K x K bilinear samples at
// ox + ax[ti] + bx[tj], oy + ay[ti] + by[tj] (sub-sample indices ti, tj).
// K is a template argument so that the sample loops unroll and the mean is
// a shift: (sum + 2^(s-1)) >> s with s = 16 + 2 log2 K.
template <int K>
void sampleGrid(const GreyView& frame, int n, const int64_t* ax, const int64_t* ay,
                const int64_t* bx, const int64_t* by, int64_t ox, int64_t oy, uint8_t* out) {
  constexpr int kShift = K == 1 ? 16 : 18;
  // In locals: the patch's byte stores could alias the view's fields, which
  // the compiler would then read again for every sample.
  const uint8_t* data = frame.data;
  const ptrdiff_t stride = frame.stride;
  for (int j = 0; j < n; ++j) {
    int64_t rowX[K], rowY[K];
    for (int sj = 0; sj < K; ++sj) {
      rowX[sj] = ox + bx[j * K + sj];
      rowY[sj] = oy + by[j * K + sj];
    }
    for (int i = 0; i < n; ++i) {
      uint32_t sum = 0;  // Q.16 grey, at most 4 samples * 255 * 2^16 < 2^26
      for (int sj = 0; sj < K; ++sj)
        for (int si = 0; si < K; ++si)
          sum += bilinearQ16(data, stride, rowX[sj] + ax[i * K + si], rowY[sj] + ay[i * K + si]);
      const uint32_t v = (sum + (1u << (kShift - 1))) >> kShift;
      out[j * n + i] = uint8_t(v > 255 ? 255 : v);
    }
  }
}

}  // namespace

std::array<RegionSpec, kRegionCount> defaultRegions() {
  std::array<RegionSpec, kRegionCount> r{};
  r[0] = {Region::Face, Anchor::EyeMidpoint, 44, 6, FaceQ(0.0), FaceQ(0.5), FaceQ(2.3), false};
  r[1] = {Region::Brows, Anchor::EyeMidpoint, 30, 5, FaceQ(0.0), FaceQ(-0.4), FaceQ(1.2), false};
  r[2] = {Region::EyeRight, Anchor::EyeMidpoint, 30, 5, FaceQ(-0.5), FaceQ(0.0), FaceQ(0.8), false};
  r[3] = {Region::EyeLeft, Anchor::EyeMidpoint, 30, 5, FaceQ(0.5), FaceQ(0.0), FaceQ(0.8), true};
  r[4] = {Region::Mouth, Anchor::NoseBase, 30, 5, FaceQ(0.0), FaceQ(0.45), FaceQ(1.3), false};
  return r;
}

const std::array<uint8_t, kLandmarks>& mirrorPermutation() {
  static constexpr std::array<uint8_t, kLandmarks> kPerm = [] {
    std::array<uint8_t, kLandmarks> p{};
    for (int i = 0; i < kLandmarks; ++i) p[i] = uint8_t(i);
    auto pair = [&p](int a, int b) {
      p[a] = uint8_t(b);
      p[b] = uint8_t(a);
    };
    for (int i = 0; i < 8; ++i) pair(i, 16 - i);       // jaw
    for (int i = 0; i < 5; ++i) pair(17 + i, 26 - i);  // brows
    pair(31, 35);                                      // nose base
    pair(32, 34);
    pair(36, 45);  // eyes: outer corners, upper lids, inner corners, lower lids
    pair(37, 44);
    pair(38, 43);
    pair(39, 42);
    pair(40, 47);
    pair(41, 46);
    pair(48, 54);  // outer lip
    pair(49, 53);
    pair(50, 52);
    pair(55, 59);
    pair(56, 58);
    pair(60, 64);  // inner lip
    pair(61, 63);
    pair(65, 67);
    return p;
  }();
  return kPerm;
}

FaceFrame faceFrame(const Landmarks68& lm) {
  const auto r = eyeCentre(lm, 36);
  const auto l = eyeCentre(lm, 42);
  FaceFrame f;
  f.ox = fixed::Q15_16::fromRaw(roundDiv(r.x + l.x, 2));
  f.oy = fixed::Q15_16::fromRaw(roundDiv(r.y + l.y, 2));
  f.dx = fixed::Q15_16::fromRaw(l.x - r.x);
  f.dy = fixed::Q15_16::fromRaw(l.y - r.y);
  // |d| from Q.8 components so the square stays far inside int64.
  const int64_t dx8 = roundShift(f.dx.raw(), 8), dy8 = roundShift(f.dy.raw(), 8);
  const uint64_t d2 = uint64_t(dx8 * dx8 + dy8 * dy8);  // Q.16
  f.interocular = fixed::Q15_16::fromRaw(int64_t(fixed::detail::isqrtRound(d2)) << 8);
  const FacePoints p = facePoints(lm, f, false);
  f.noseBaseB = p[33].y;
  return f;
}

FacePoints facePoints(const Landmarks68& lm, const FaceFrame& f, bool mirrored) {
  // a = (p - o).d / |d|^2, b = (p - o).perp(d) / |d|^2 with perp(d) = (-dy, dx):
  // Q.8 pixels in, int64 dot products (Q.16), Q3_12 out.
  const int64_t dx = roundShift(f.dx.raw(), 8), dy = roundShift(f.dy.raw(), 8);
  const int64_t d2 = std::max<int64_t>(1, dx * dx + dy * dy);
  const auto& perm = mirrorPermutation();
  FacePoints out{};
  for (int i = 0; i < kLandmarks; ++i) {
    const int src = mirrored ? perm[i] : i;
    const int64_t px = roundShift(int64_t(lm[src].x.raw()) - f.ox.raw(), 8);
    const int64_t py = roundShift(int64_t(lm[src].y.raw()) - f.oy.raw(), 8);
    const int64_t a = roundDiv((px * dx + py * dy) << kFaceFrac, d2);
    const int64_t b = roundDiv((py * dx - px * dy) << kFaceFrac, d2);
    out[i] = {FaceQ::fromRaw(mirrored ? -a : a), FaceQ::fromRaw(b)};
  }
  return out;
}

namespace {

// Where a region's sub-samples lie: per-axis terms in Q.32 pixels, the
// sample at (ti, tj) at ox + ax[ti] + bx[tj], oy + ay[ti] + by[tj].
struct PatchGrid {
  int k = 1;  // sub-samples per output pixel along each axis
  std::array<int64_t, kMaxPatchSize * kMaxSubsamples> ax{}, ay{}, bx{}, by{};
  int64_t ox = 0, oy = 0;
};

// The grid of spec's region, or false when the face is too small or any
// sample falls outside the frame.
bool layPatch(const GreyView& frame, const FaceFrame& face, const RegionSpec& spec,
              PatchGrid& grid) {
  const int n = spec.size;
  if (frame.empty() || n < 3 || n > kMaxPatchSize) return false;
  if (face.interocular.raw() < (int64_t{kMinInterocularPixels} << kPixelFrac)) return false;

  // Sub-samples per output pixel: source pixels per output pixel, rounded.
  const int64_t stepQ16 =
      roundDiv(int64_t(spec.side.raw()) * face.interocular.raw(), int64_t(n) << kFaceFrac);
  grid.k = int(std::clamp<int64_t>(roundShift(stepQ16, kPixelFrac), 1, kMaxSubsamples));
  const int64_t nk = int64_t(n) * grid.k;

  const int64_t ca = spec.centreA.raw();
  const int64_t cb =
      spec.centreB.raw() + (spec.anchor == Anchor::NoseBase ? face.noseBaseB.raw() : 0);
  const int64_t side = spec.side.raw();
  const int64_t dx = face.dx.raw(), dy = face.dy.raw();
  const int64_t den = 2 * nk << kFaceFrac;

  // Face-frame coordinate of sub-sample index t (0..nk-1) along one axis,
  // times 2nk (so it stays an integer): c*2nk + side*(2t + 1) - side*nk.
  auto along = [&](int64_t centre, int64_t t) { return centre * 2 * nk + side * (2 * t + 1 - nk); };
  // v * 2^16 / den, rounded down, without overflowing int64 (|v| < 2^52).
  auto scaled = [den](int64_t v) {
    const int64_t q = v >= 0 ? v / den : -((-v + den - 1) / den);
    return q * 65536 + ((v - q * den) * 65536) / den;
  };
  // Positions are affine in the sub-sample indices: per-axis terms in Q.32
  // pixels (x = ox + a dx - b dy, y = oy + a dy + b dx), computed once, so
  // the inner loop only adds.
  for (int64_t t = 0; t < nk; ++t) {
    const int64_t a2 = spec.mirrored ? along(ca, nk - 1 - t) : along(ca, t);
    const int64_t b2 = along(cb, t);
    grid.ax[size_t(t)] = scaled(a2 * dx);
    grid.ay[size_t(t)] = scaled(a2 * dy);
    grid.bx[size_t(t)] = -scaled(b2 * dy);
    grid.by[size_t(t)] = scaled(b2 * dx);
  }
  grid.ox = int64_t(face.ox.raw()) << 16;
  grid.oy = int64_t(face.oy.raw()) << 16;

  // The sampled points span a parallelogram: its four corners bound them all.
  const int64_t maxX = int64_t(frame.width - 1) << 32;
  const int64_t maxY = int64_t(frame.height - 1) << 32;
  for (int64_t ti : {int64_t{0}, nk - 1}) {
    for (int64_t tj : {int64_t{0}, nk - 1}) {
      const int64_t x = grid.ox + grid.ax[size_t(ti)] + grid.bx[size_t(tj)];
      const int64_t y = grid.oy + grid.ay[size_t(ti)] + grid.by[size_t(tj)];
      if (x < 0 || y < 0 || x >= maxX || y >= maxY) return false;
    }
  }
  return true;
}

}  // namespace

bool extractPatch(const GreyView& frame, const FaceFrame& face, const RegionSpec& spec,
                  std::span<uint8_t> out) {
  const int n = spec.size;
  if (int(out.size()) < n * n) return false;
  PatchGrid g;
  if (!layPatch(frame, face, spec, g)) return false;
  static_assert(kMaxSubsamples == 2, "sampleGrid is instantiated for k = 1 and 2");
  if (g.k == 1)
    sampleGrid<1>(frame, n, g.ax.data(), g.ay.data(), g.bx.data(), g.by.data(), g.ox, g.oy,
                  out.data());
  else
    sampleGrid<2>(frame, n, g.ax.data(), g.ay.data(), g.bx.data(), g.by.data(), g.ox, g.oy,
                  out.data());
  return true;
}

bool patchFits(const GreyView& frame, const FaceFrame& face, const RegionSpec& spec) {
  PatchGrid g;
  return layPatch(frame, face, spec, g);
}

void equaliseHistogram(std::span<uint8_t> pixels) {
  std::array<uint32_t, 256> hist{};
  for (uint8_t v : pixels) ++hist[v];
  uint32_t cdfMin = 0;
  for (uint32_t h : hist) {
    if (h) {
      cdfMin = h;
      break;
    }
  }
  const uint32_t total = uint32_t(pixels.size());
  if (total == cdfMin) return;  // flat: nothing to spread
  std::array<uint8_t, 256> lut{};
  uint32_t cdf = 0;
  const uint32_t range = total - cdfMin;
  for (int v = 0; v < 256; ++v) {
    cdf += hist[v];
    const uint32_t num = cdf > cdfMin ? (cdf - cdfMin) * 255u : 0u;
    lut[v] = uint8_t((num + range / 2) / range);
  }
  for (uint8_t& v : pixels) v = lut[v];
}

bool makePatch(const GreyView& frame, const FaceFrame& face, const RegionSpec& spec,
               std::span<uint8_t> out) {
  if (!extractPatch(frame, face, spec, out)) return false;
  equaliseHistogram(out.first(size_t(spec.size) * spec.size));
  return true;
}

}  // namespace mien::states
