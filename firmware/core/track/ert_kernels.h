#pragma once
// The integer kernels of the ERT landmark predictor, one per step of dlib's
// shape_predictor::operator() (dlib/image_processing/shape_predictor.h). Each
// states its formats CMSIS-style: input, accumulator, output, what saturates.
// Shapes are raw UnitQ values (int32, 24 fraction bits), x then y per point:
// the leaf sums run over a million of them per frame and must vectorise.

#include <algorithm>
#include <bit>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <limits>
#include <span>
#include <vector>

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

// The same with `from` centred once, for a shape that is the `from` of
// many similarities (the predictor's mean shape, every level of every
// frame): its centred coordinates (as centredSums rounds and clamps them)
// and |from|^2. The same results as similarityBetween(from, to), with half
// the per-point work (a `to` of another length than `from` takes
// similarityBetween itself).
struct CentredShape {
  CentredShape() = default;
  explicit CentredShape(std::span<const int32_t> shapeRaw);
  std::vector<int32_t> raw;     // the shape, raw UnitQ
  std::vector<int64_t> coords;  // centred, F20, x then y per point
  int64_t norm = 0;             // |from|^2, F40
};
Similarity similarityBetween(const CentredShape& from, std::span<const int32_t> toRaw);

// round(v * 2^-shift), ties away from zero (fixed::detail::roundShift), for
// 0 < shift < 63 and |v| < 2^62, without a branch: floor((v + half - [v < 0])
// * 2^-shift), because -floor((|v| + half) / 2^s) == floor((v + half - 1) / 2^s).
inline int64_t roundShiftSmall(int64_t v, int shift) {
  return (v + (int64_t{1} << (shift - 1)) - int64_t(v < 0)) >> shift;
}

// Where a feature pixel lands: anchor + T * delta in the unit box, mapped to
// pixels and rounded as dlib rounds (floor(x + 0.5)). UnitQ and Q3.28 in;
// int64 accumulator (F52 products rounded to F24, times the box size in px);
// int64 pixels out, |p| < 2^38 (nothing saturates). In two steps, which the
// predictor runs as two loops over a level's features (fewer values live at
// once: on x86-64 the one loop spilled registers):
//   featureInUnitBox: anchor + round(T * delta), F24 (|u| < 2^33);
//   UnitToPixels::map: box corner + floor(u * side + 0.5), with the corner
//   folded into the rounding constant (exact: corner * 2^24 is a multiple
//   of the shift's divisor).
struct WidePixelPos {
  int64_t x = 0, y = 0;
};
inline WidePixelPos featureInUnitBox(UnitPoint anchor, Similarity t, UnitPoint delta) {
  constexpr int kT = TformQ::kFractionBits;
  const int64_t a = t.a.raw(), b = t.b.raw(), dx = delta.x.raw(), dy = delta.y.raw();
  // |a|, |b| < 2^31 and |d| <= 2^28 (loader bound): each product < 2^59.
  return {anchor.x.raw() + roundShiftSmall(a * dx - b * dy, kT),
          anchor.y.raw() + roundShiftSmall(b * dx + a * dy, kT)};
}
struct UnitToPixels {
  int64_t w = 0, h = 0;          // box sides, clamped to +-2^28
  int64_t biasX = 0, biasY = 0;  // corner * 2^24 + 2^23

  explicit UnitToPixels(const PixelBox& box) {
    constexpr int64_t kSide = int64_t{1} << 28;
    constexpr int64_t kHalf = int64_t{1} << (kUnitFractionBits - 1);
    // |u| < 2^33, box side < 2^32: clamp the side so the product stays
    // < 2^61, and the corner (|.| < 2^31) shifted adds < 2^55.
    w = std::clamp<int64_t>(int64_t(box.right) - box.left, -kSide, kSide);
    h = std::clamp<int64_t>(int64_t(box.bottom) - box.top, -kSide, kSide);
    biasX = int64_t(box.left) * (int64_t{1} << kUnitFractionBits) + kHalf;
    biasY = int64_t(box.top) * (int64_t{1} << kUnitFractionBits) + kHalf;
  }
  // floor(x + 0.5): arithmetic right shift floors negative values too.
  WidePixelPos map(WidePixelPos u) const {
    return {(u.x * w + biasX) >> kUnitFractionBits, (u.y * h + biasY) >> kUnitFractionBits};
  }
};
inline WidePixelPos featurePositionWide(UnitPoint anchor, Similarity t, UnitPoint delta,
                                        const PixelBox& box) {
  return UnitToPixels(box).map(featureInUnitBox(anchor, t, delta));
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
// The same for a depth known when compiling (dlib's model: 4), whose tree
// offsets become the loads' immediates and whose steps unroll.
template <int kTrees, int kDepth>
inline void treeLeaves(const SplitFeature* splits, const uint8_t* pixels, int* leaves) {
  constexpr int kCount = (1 << kDepth) - 1;
  // Pointer-wide nodes: the index needs no sign extension per step, and
  // tree k's offset folds into the loads' displacement.
  std::ptrdiff_t node[kTrees] = {};
  for (int step = 0; step < kDepth; ++step) {
    for (int k = 0; k < kTrees; ++k) {
      const SplitFeature& s = splits[k * kCount + node[k]];
      node[k] =
          2 * node[k] + 1 + std::ptrdiff_t(int(pixels[s.idx1]) - int(pixels[s.idx2]) <= s.thresh);
    }
  }
  for (int k = 0; k < kTrees; ++k) leaves[k] = int(node[k] - kCount);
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
// A run of n <= kMaxRunLeaves leaves of one shift, added into the shape at
// once: shape += (sum of the raw leaves) << (24 - shift). The same integers
// as accumulateLeaf of each and one addLeafSum, with the run's sums kept in
// registers: eight 16-bit lanes a step and several steps of each leaf per
// pass over the run, so one pointer load serves them all (on SSE2 the
// int32 sums in memory cost twelve instructions per eight values per leaf,
// here about five). Each raw value v splits exactly as
// v = 256 * (v >> 8) + (v & 255), arithmetic shift; over the run the lanes
// add
//   lo = the sum of v modulo 2^16, and
//   hi = the sum of (v >> 8), exact: |hi| <= 128 * 255 < 2^15,
// then the sum of (v & 255) = (lo - 256 * hi) modulo 2^16, exact because it
// lies in [0, 255 * 255], and the run's sum is 256 * hi + that. kCount: the
// leaf length (136: 68 landmarks), a multiple of 8. The first pass over the
// run prefetches the whole leaf kAhead entries on, while that entry is below
// prefetchEnd (entries past n may be the next block's of the same run).
inline constexpr int kMaxRunLeaves = 255;

// Prefetches `bytes` from p, a cache line at a time. A hint only: without
// the builtin the loads simply are not prefetched.
inline void prefetchBytes(const void* p, int bytes) {
#if defined(__GNUC__)
  const char* c = static_cast<const char*>(p);
  for (int offset = 0; offset < bytes; offset += 64) __builtin_prefetch(c + offset);
#else
  (void)p;
  (void)bytes;
#endif
}

// The vector path of addLeafRun: GCC 12+ or Clang (vector extensions and
// __builtin_shufflevector), little-endian lanes; elsewhere the plain loops.
#if defined(__GNUC__) && defined(__has_builtin)
#if __has_builtin(__builtin_shufflevector) && __BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__
#define MIEN_ERT_VECTOR_RUNS 1
#endif
#endif

namespace detail {

// The sums of run values [kOffset, kOffset + 8 * kSteps) added into the
// shape's same values (one of addLeafRun's passes; offsets known when
// compiling become the loads' immediates).
template <int kCount, int kAhead, int kOffset, int kSteps, bool kPrefetch>
inline void addLeafRunPass(int32_t* shapeRaw, const int16_t* const* leaves, int n, int prefetchEnd,
                           int up) {
#if defined(MIEN_ERT_VECTOR_RUNS)
  // GCC's and Clang's vector extensions (no header): one SSE2 or NEON
  // register of eight lanes; memcpy is an unaligned load or store.
  using I16x8 = int16_t __attribute__((vector_size(16)));
  using U16x8 = uint16_t __attribute__((vector_size(16)));
  using I32x4 = int32_t __attribute__((vector_size(16)));
  using U32x4 = uint32_t __attribute__((vector_size(16)));
  I16x8 hi[kSteps] = {};
  U16x8 lo[kSteps] = {};
  // Two leaves an iteration: half the loop's own instructions per leaf.
#pragma GCC unroll 2
  for (int j = 0; j < n; ++j) {
    if (kPrefetch && j + kAhead < prefetchEnd) prefetchBytes(leaves[j + kAhead], kCount * 2);
    const int16_t* leaf = leaves[j] + kOffset;
    for (int k = 0; k < kSteps; ++k) {
      I16x8 v;
      std::memcpy(&v, leaf + 8 * k, sizeof v);
      lo[k] += std::bit_cast<U16x8>(v);
      hi[k] += v >> 8;
    }
  }
  const I16x8 zero = {};
  const U16x8 zeroU = {};
  for (int k = 0; k < kSteps; ++k) {
    const U16x8 low = lo[k] - (std::bit_cast<U16x8>(hi[k]) << 8);
    // Little-endian int32 lanes from pairs of int16 lanes: (0, hi) is
    // hi * 2^16, shifted down 8 (arithmetic) to hi * 256; (low, 0) is low.
    const I32x4 sums[2] = {
        (std::bit_cast<I32x4>(__builtin_shufflevector(zero, hi[k], 0, 8, 1, 9, 2, 10, 3, 11)) >>
         8) +
            std::bit_cast<I32x4>(__builtin_shufflevector(low, zeroU, 0, 8, 1, 9, 2, 10, 3, 11)),
        (std::bit_cast<I32x4>(__builtin_shufflevector(zero, hi[k], 4, 12, 5, 13, 6, 14, 7, 15)) >>
         8) +
            std::bit_cast<I32x4>(__builtin_shufflevector(low, zeroU, 4, 12, 5, 13, 6, 14, 7, 15))};
    for (int half = 0; half < 2; ++half) {
      int32_t* out = shapeRaw + kOffset + 8 * k + 4 * half;
      U32x4 shape;
      std::memcpy(&shape, out, sizeof shape);
      shape += std::bit_cast<U32x4>(sums[half]) << up;
      std::memcpy(out, &shape, sizeof shape);
    }
  }
#else
  (void)prefetchEnd;
  for (int i = kOffset; i < kOffset + 8 * kSteps; ++i) {
    uint16_t lo = 0;
    int16_t hi = 0;
    for (int j = 0; j < n; ++j) {
      lo = uint16_t(lo + uint16_t(leaves[j][i]));
      hi = int16_t(hi + (leaves[j][i] >> 8));
    }
    const uint16_t low = uint16_t(lo - uint16_t(uint32_t(hi) << 8));
    const int32_t sum = int32_t(hi) * 256 + int32_t(low);
    shapeRaw[i] = int32_t(uint32_t(shapeRaw[i]) + (uint32_t(sum) << up));
  }
#endif
}

// Steps per pass over the run at most: on NEON as many as its 32 registers
// hold (two sums each and a load: 15); on x86-64 five, since six or seven
// (within SSE2's 16 registers) made GCC spill and cost more (callgrind, d10:
// 0.72 -> 0.77 M a frame).
#if defined(__aarch64__)
inline constexpr int kRunPassSteps = 15;
#else
inline constexpr int kRunPassSteps = 5;
#endif

// The passes from step kStep on: as few as kRunPassSteps allows, of nearly
// equal lengths (136 values: 17 steps = 5 + 4 + 4 + 4 on x86-64, 9 + 8
// on aarch64), the first prefetching.
template <int kCount, int kAhead, int kStep>
inline void addLeafRunFrom(int32_t* shapeRaw, const int16_t* const* leaves, int n, int prefetchEnd,
                           int up) {
  constexpr int kSteps = kCount / 8;
  if constexpr (kStep < kSteps) {
    constexpr int kPasses = (kSteps + kRunPassSteps - 1) / kRunPassSteps;
    constexpr int kLong = kSteps / kPasses + 1;  // the first kSteps % kPasses passes
    constexpr int kLongEnd = kLong * (kSteps % kPasses);
    constexpr int kLen = kStep < kLongEnd ? kLong : kLong - 1;
    addLeafRunPass<kCount, kAhead, 8 * kStep, kLen, kStep == 0>(shapeRaw, leaves, n, prefetchEnd,
                                                                up);
    addLeafRunFrom<kCount, kAhead, kStep + kLen>(shapeRaw, leaves, n, prefetchEnd, up);
  }
}

}  // namespace detail

template <int kCount, int kAhead>
inline void addLeafRun(int32_t* shapeRaw, const int16_t* const* leaves, int n, int prefetchEnd,
                       int shift) {
  static_assert(kCount % 8 == 0, "eight lanes a step");
  detail::addLeafRunFrom<kCount, kAhead, 0>(shapeRaw, leaves, n, prefetchEnd,
                                            kUnitFractionBits - shift);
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
