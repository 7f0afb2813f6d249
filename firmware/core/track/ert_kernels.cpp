#include "track/ert_kernels.h"

#include <algorithm>
#include <bit>
#include <limits>

namespace mien::track {

namespace {

constexpr int kCentredBits = 20;  // fraction bits of centred shape coordinates
constexpr int64_t kInt32Max = std::numeric_limits<int32_t>::max();
constexpr int64_t kInt32Min = std::numeric_limits<int32_t>::min();

int64_t roundShift(int64_t v, int shift) {
  return fixed::detail::roundShift(v, shift);
}

int32_t clamp32(int64_t v) {
  return int32_t(std::clamp(v, kInt32Min, kInt32Max));
}

// Centroid of n points (x or y, stride 2) in raw F24, rounded.
int64_t centroid(std::span<const int32_t> s, int axis) {
  int64_t sum = 0;
  const size_t n = s.size() / 2;
  for (size_t i = 0; i < n; ++i) sum += s[2 * i + axis];
  return divRoundSat32(sum, int64_t(n), 0);
}

}  // namespace

int32_t divRoundSat32(int64_t num, int64_t den, int shift) {
  if (den <= 0) return num > 0 ? int32_t(kInt32Max) : (num < 0 ? int32_t(kInt32Min) : 0);
  const int excess = std::bit_width(uint64_t(den)) - 31;
  if (excess > 0) {
    // num * 2^shift / den == num * 2^(shift - excess) / (den / 2^excess):
    // take the excess from the shift first, from num only when it runs out.
    den = roundShift(den, excess);
    const int fromNum = std::max(0, excess - shift);
    num = roundShift(num, fromNum);
    shift -= excess - fromNum;
  }
  const bool negative = num < 0;
  uint64_t mag = negative ? 0 - uint64_t(num) : uint64_t(num);
  // A result that fits int32 has |num| * 2^shift < 2^31 * den < 2^62.
  if (shift >= 62 || mag >= (uint64_t{1} << (62 - shift))) {
    return negative ? int32_t(kInt32Min) : int32_t(kInt32Max);
  }
  mag <<= shift;
  const uint64_t d = uint64_t(den);
  const int64_t q = int64_t((mag + d / 2) / d);
  return clamp32(negative ? -q : q);
}

namespace {

// Clamped to 2^26 at F20 (64 units), products stay below 2^52 and the sums
// below 2^61 for up to 255 points.
constexpr int kDrop = kUnitFractionBits - kCentredBits;
constexpr int64_t kLimit = int64_t{1} << 26;
int64_t centred(int64_t v, int64_t c) {
  return std::clamp(roundShift(v - c, kDrop), -kLimit, kLimit);
}

// The similarity from the centred shapes' sums (a degenerate `from`: the
// identity).
Similarity similarityFromSums(int64_t dot, int64_t cross, int64_t fromNorm) {
  if (fromNorm == 0) return {TformQ(1), TformQ(0)};
  return {TformQ::fromRaw(divRoundSat32(dot, fromNorm, TformQ::kFractionBits)),
          TformQ::fromRaw(divRoundSat32(cross, fromNorm, TformQ::kFractionBits))};
}

}  // namespace

ShapeSums centredSums(std::span<const int32_t> from, std::span<const int32_t> to) {
  const size_t n = std::min(from.size(), to.size()) / 2;
  const int64_t fx = centroid(from.first(2 * n), 0), fy = centroid(from.first(2 * n), 1);
  const int64_t tx = centroid(to.first(2 * n), 0), ty = centroid(to.first(2 * n), 1);
  ShapeSums s;
  for (size_t i = 0; i < n; ++i) {
    const int64_t mx = centred(from[2 * i], fx), my = centred(from[2 * i + 1], fy);
    const int64_t cx = centred(to[2 * i], tx), cy = centred(to[2 * i + 1], ty);
    s.dot += mx * cx + my * cy;
    s.cross += mx * cy - my * cx;
    s.fromNorm += mx * mx + my * my;
    s.toNorm += cx * cx + cy * cy;
  }
  return s;
}

Similarity similarityBetween(std::span<const int32_t> from, std::span<const int32_t> to) {
  const ShapeSums s = centredSums(from, to);
  return similarityFromSums(s.dot, s.cross, s.fromNorm);
}

CentredShape::CentredShape(std::span<const int32_t> shape)
    : raw(shape.begin(), shape.end()), coords(shape.size() / 2 * 2) {
  const size_t n = coords.size() / 2;
  const int64_t cx = centroid(shape.first(2 * n), 0), cy = centroid(shape.first(2 * n), 1);
  for (size_t i = 0; i < n; ++i) {
    coords[2 * i] = centred(shape[2 * i], cx);
    coords[2 * i + 1] = centred(shape[2 * i + 1], cy);
    norm += coords[2 * i] * coords[2 * i] + coords[2 * i + 1] * coords[2 * i + 1];
  }
}

Similarity similarityBetween(const CentredShape& from, std::span<const int32_t> to) {
  const size_t n = std::min(from.coords.size(), to.size()) / 2;
  if (n * 2 != from.coords.size()) return similarityBetween(from.raw, to);
  if (from.norm == 0) return {TformQ(1), TformQ(0)};
  const int64_t tx = centroid(to.first(2 * n), 0), ty = centroid(to.first(2 * n), 1);
  int64_t dot = 0, cross = 0;
  for (size_t i = 0; i < n; ++i) {
    const int64_t mx = from.coords[2 * i], my = from.coords[2 * i + 1];
    const int64_t cx = centred(to[2 * i], tx), cy = centred(to[2 * i + 1], ty);
    dot += mx * cx + my * cy;
    cross += mx * cy - my * cx;
  }
  return similarityFromSums(dot, cross, from.norm);
}

Landmark unitToPixel(UnitPoint u, const PixelBox& box) {
  constexpr int kDrop = kUnitFractionBits - fixed::Q15_16::kFractionBits;
  const int64_t w = std::clamp<int64_t>(int64_t(box.right) - box.left, -(1 << 28), 1 << 28);
  const int64_t h = std::clamp<int64_t>(int64_t(box.bottom) - box.top, -(1 << 28), 1 << 28);
  const int64_t x = (int64_t(box.left) << fixed::Q15_16::kFractionBits) +
                    roundShift(int64_t(u.x.raw()) * w, kDrop);
  const int64_t y = (int64_t(box.top) << fixed::Q15_16::kFractionBits) +
                    roundShift(int64_t(u.y.raw()) * h, kDrop);
  return {fixed::Q15_16::fromRaw(x), fixed::Q15_16::fromRaw(y)};
}

}  // namespace mien::track
