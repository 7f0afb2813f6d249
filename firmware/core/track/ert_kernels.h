#pragma once
// The integer kernels of the ERT landmark predictor, one per step of dlib's
// shape_predictor::operator() (dlib/image_processing/shape_predictor.h). Each
// states its formats CMSIS-style: input, accumulator, output, what saturates.
// Shapes are raw UnitQ values (int32, 24 fraction bits), x then y per point:
// the leaf sums run over a million of them per frame and must vectorise.

#include <algorithm>
#include <cstdint>
#include <limits>
#include <span>

#include "fixed/q.h"
#include "image/grey_view.h"
#include "image/landmarks.h"
#include "image/pixel_box.h"
#include "track/landmark_model.h"

namespace mien::track {

struct UnitPoint {
  UnitQ x, y;
};

// A landmark in image pixels is mien::Landmark (Q15_16: [-32768, 32768),
// LSB 1.5e-5 px); a box, mien::PixelBox.

// Rotation and scale [a -b; b a]: [-8, 8), LSB 3.7e-9.
using TformQ = fixed::Q<3, 28>;
struct Similarity {
  TformQ a, b;
};

struct PixelPos {
  int32_t x = 0, y = 0;
};

// round(num * 2^shift / den) for den > 0, half away from zero. int64 in, the
// divisor normalised below 2^31 first (relative error < 2^-30, taken from the
// shift, so num is rounded only when shift is too small); saturates to int32.
int32_t divRoundSat32(int64_t num, int64_t den, int shift);

// Sums over the centred shapes (coordinates rounded to 20 fraction bits and
// clamped to +-64 units, products F40): from.to, from x to, |from|^2, |to|^2.
struct ShapeSums {
  int64_t dot = 0, cross = 0, fromNorm = 0, toNorm = 0;
};
ShapeSums centredSums(std::span<const int32_t> fromRaw, std::span<const int32_t> toRaw);

// The least-squares similarity taking the centred `from` shape onto the
// centred `to` shape (dlib's find_tform_between_shapes(from, to).get_m(),
// Umeyama's closed form in 2-D). UnitQ in; centred coordinates rounded to
// 20 fraction bits and clamped to +-64 units, int64 sums of their F40
// products; Q3.28 out, saturating at |a|, |b| >= 8. A degenerate `from` (all
// points equal) gives the identity.
Similarity similarityBetween(std::span<const int32_t> fromRaw, std::span<const int32_t> toRaw);

// round(v * 2^-shift), ties away from zero (fixed::detail::roundShift), for
// 0 < shift < 63 and |v| < 2^62, without a branch: floor((v + half - [v < 0])
// * 2^-shift), because -floor((|v| + half) / 2^s) == floor((v + half - 1) / 2^s).
inline int64_t roundShiftSmall(int64_t v, int shift) {
  return (v + (int64_t{1} << (shift - 1)) - int64_t(v < 0)) >> shift;
}

// Where a feature pixel lands: anchor + T * delta in the unit box, mapped to
// pixels and rounded as dlib rounds (floor(x + 0.5)). UnitQ and Q3.28 in;
// int64 accumulator (F52 products rounded to F24, times the box size in px);
// int64 pixels out, |p| < 2^38 (nothing saturates). Inline: the predictor
// calls it for every feature pixel of every level.
struct WidePixelPos {
  int64_t x = 0, y = 0;
};
inline WidePixelPos featurePositionWide(UnitPoint anchor, Similarity t, UnitPoint delta,
                                        const PixelBox& box) {
  constexpr int kT = TformQ::kFractionBits;
  constexpr int64_t kSide = int64_t{1} << 28;
  const int64_t a = t.a.raw(), b = t.b.raw(), dx = delta.x.raw(), dy = delta.y.raw();
  // |a|, |b| < 2^31 and |d| <= 2^28 (loader bound): each product < 2^59.
  const int64_t ux = anchor.x.raw() + roundShiftSmall(a * dx - b * dy, kT);
  const int64_t uy = anchor.y.raw() + roundShiftSmall(b * dx + a * dy, kT);
  // |u| < 2^33, box side < 2^32: clamp the side so the product stays < 2^63.
  const int64_t w = std::clamp<int64_t>(int64_t(box.right) - box.left, -kSide, kSide);
  const int64_t h = std::clamp<int64_t>(int64_t(box.bottom) - box.top, -kSide, kSide);
  constexpr int64_t kHalf = int64_t{1} << (kUnitFractionBits - 1);
  // floor(x + 0.5): arithmetic right shift floors negative values too.
  return {int64_t(box.left) + ((ux * w + kHalf) >> kUnitFractionBits),
          int64_t(box.top) + ((uy * h + kHalf) >> kUnitFractionBits)};
}

// The same position clamped to the int32 range.
inline PixelPos featurePosition(UnitPoint anchor, Similarity t, UnitPoint delta,
                                const PixelBox& box) {
  constexpr int64_t kMin = std::numeric_limits<int32_t>::min();
  constexpr int64_t kMax = std::numeric_limits<int32_t>::max();
  const WidePixelPos p = featurePositionWide(anchor, t, delta, box);
  return {int32_t(std::clamp(p.x, kMin, kMax)), int32_t(std::clamp(p.y, kMin, kMax))};
}

// Where the grey value at p is read: its address in the frame, or a zero
// byte outside it (dlib's rule: a feature pixel off the frame reads 0). The
// compares are unsigned, so a negative coordinate is outside too.
inline const uint8_t* pixelAddressOrZero(const GreyView& g, WidePixelPos p) {
  static constexpr uint8_t kOutside = 0;
  const bool inside =
      !g.empty() && uint64_t(p.x) < uint64_t(g.width) && uint64_t(p.y) < uint64_t(g.height);
  return inside ? g.row(int(p.y)) + p.x : &kOutside;
}

// Walks one full tree of (2^depth - 1) splits over the feature pixels and
// returns the leaf index. uint8 pixels, int differences; exact. The step is
// branch-free: the decisions are data-dependent coin flips that a branch
// predictor would miss half the time.
inline int treeLeaf(const SplitFeature* splits, int depth, const uint8_t* pixels) {
  const int count = (1 << depth) - 1;
  int i = 0;
  while (i < count) {
    const SplitFeature& s = splits[i];
    // Left child 2i+1 when the difference exceeds thresh, else right 2i+2.
    i = 2 * i + 1 + int(int(pixels[s.idx1]) - int(pixels[s.idx2]) <= s.thresh);
  }
  return i - count;
}

// treeLeaf for kTrees trees stored one after the other (tree k's splits at
// splits + k * (2^depth - 1)), leaf indices into leaves[0 .. kTrees-1]. The
// walks are independent; stepping them side by side lets the CPU overlap
// their loads instead of waiting on one walk's chain. Exact, as treeLeaf.
template <int kTrees>
inline void treeLeaves(const SplitFeature* splits, int depth, const uint8_t* pixels, int* leaves) {
  const int count = (1 << depth) - 1;
  int node[kTrees] = {};
  for (int step = 0; step < depth; ++step) {
    for (int k = 0; k < kTrees; ++k) {
      const SplitFeature& s = splits[k * count + node[k]];
      node[k] = 2 * node[k] + 1 + int(int(pixels[s.idx1]) - int(pixels[s.idx2]) <= s.thresh);
    }
  }
  for (int k = 0; k < kTrees; ++k) leaves[k] = node[k] - count;
}

// shape += leaf * 2^-shift. Raw UnitQ (int32, F24) shape, int16 leaf raw
// shifted left by 24 - shift (exact); nothing saturates, because the loader
// refuses models whose leaf sums could leave the UnitQ range.
inline void addLeaf(int32_t* shapeRaw, const int16_t* leaf, int count, int shift) {
  // One shift count for the whole leaf: a single vector shift per lane group.
  const int up = kUnitFractionBits - shift;
  for (int i = 0; i < count; ++i) shapeRaw[i] += int32_t(leaf[i]) << up;
}

// The same sum in two steps, for many leaves at once: a leaf's raw values
// are added into the int32 sums of its shift (sum[i] += leaf[i], a widening
// add: one NEON saddw per four values, no shift per leaf), and once per
// cascade level each shift's sums go into the shape, shifted up by
// 24 - shift, and are cleared. Exact: sum << up is the sum of the shifted
// leaves (the loader bounds every partial sum of shifted leaves inside the
// UnitQ range, and 500 int16 leaves fit int32 before the shift).
inline void accumulateLeaf(int32_t* sum, const int16_t* leaf, int count) {
  for (int i = 0; i < count; ++i) sum[i] += int32_t(leaf[i]);
}
// The same for a count known when compiling (136: 68 landmarks), which
// spares the vector loop its remainder and its trip-count checks.
template <int kCount>
inline void accumulateLeaf(int32_t* sum, const int16_t* leaf) {
  for (int i = 0; i < kCount; ++i) sum[i] += int32_t(leaf[i]);
}
// Two leaves of the same shift at once: sum += a + b, the pair added in
// 32 bits first (exact: |a + b| < 2^16), so each sum is loaded and stored
// once for two leaves. The same integers as two accumulateLeaf calls
// (integer addition is associative, wrapping included).
template <int kCount>
inline void accumulateLeafPair(int32_t* sum, const int16_t* a, const int16_t* b) {
  for (int i = 0; i < kCount; ++i) sum[i] += int32_t(a[i]) + int32_t(b[i]);
}
inline void addLeafSum(int32_t* shapeRaw, int32_t* sum, int count, int shift) {
  const int up = kUnitFractionBits - shift;
  for (int i = 0; i < count; ++i) {
    shapeRaw[i] += int32_t(uint32_t(sum[i]) << up);
    sum[i] = 0;
  }
}

// A unit-box point in image pixels: left + u * (right - left). UnitQ in,
// int64 accumulator F24; Q15.16 out, saturating outside +-32768 px.
Landmark unitToPixel(UnitPoint u, const PixelBox& box);

}  // namespace mien::track
