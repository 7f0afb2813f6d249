// The ERT kernels against double-precision references written here from
// dlib's formulas (never calling the code under test), plus corner cases.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include "track/ert_kernels.h"
#include "track/landmark_tracker.h"

namespace mien::track {
namespace {

constexpr double kUnitLsb = 1.0 / (1 << 24);

uint32_t rng(uint32_t& s) {
  s ^= s << 13;
  s ^= s >> 17;
  s ^= s << 5;
  return s;
}
double uniform(uint32_t& s, double lo, double hi) {
  return lo + (hi - lo) * (rng(s) / 4294967296.0);
}

std::vector<int32_t> rawShape(const std::vector<double>& v) {
  std::vector<int32_t> out;
  for (double x : v) out.push_back(int32_t(std::lround(x * (1 << 24))));
  return out;
}

TEST(TrackKernels, DivRoundMatchesDouble) {
  uint32_t s = 7;
  for (int i = 0; i < 20000; ++i) {
    const int64_t num = int64_t(rng(s)) * int64_t(rng(s) % 4096) - (int64_t{1} << 40);
    const int64_t den = 1 + int64_t(rng(s)) * int64_t(1 + rng(s) % 1024);
    const int shift = int(rng(s) % 30);
    const double exact = std::ldexp(double(num), shift) / double(den);
    const int32_t got = divRoundSat32(num, den, shift);
    if (exact >= 2147483647.0) {
      EXPECT_EQ(got, std::numeric_limits<int32_t>::max());
    } else if (exact <= -2147483648.0) {
      EXPECT_EQ(got, std::numeric_limits<int32_t>::min());
    } else {
      // Half an LSB of rounding plus the divisor normalisation (< 2^-30 relative).
      EXPECT_LE(std::fabs(got - exact), 0.5 + std::fabs(exact) * 1e-9 + 1e-9) << num << "/" << den;
    }
  }
  EXPECT_EQ(divRoundSat32(5, 2, 0), 3);  // ties away from zero
  EXPECT_EQ(divRoundSat32(-5, 2, 0), -3);
  EXPECT_EQ(divRoundSat32(1, 0, 0), std::numeric_limits<int32_t>::max());
  EXPECT_EQ(divRoundSat32(0, 0, 0), 0);
  EXPECT_EQ(divRoundSat32(std::numeric_limits<int64_t>::max(), 1, 20),
            std::numeric_limits<int32_t>::max());
}

// Umeyama's 2-D closed form in double: [a -b; b a] minimising
// sum |T (m_i - m) - (c_i - c)|^2.
void referenceSimilarity(const std::vector<double>& m, const std::vector<double>& c, double& a,
                         double& b) {
  const size_t n = m.size() / 2;
  double mx = 0, my = 0, cx = 0, cy = 0;
  for (size_t i = 0; i < n; ++i) {
    mx += m[2 * i] / n;
    my += m[2 * i + 1] / n;
    cx += c[2 * i] / n;
    cy += c[2 * i + 1] / n;
  }
  double dot = 0, cross = 0, norm = 0;
  for (size_t i = 0; i < n; ++i) {
    const double px = m[2 * i] - mx, py = m[2 * i + 1] - my, qx = c[2 * i] - cx,
                 qy = c[2 * i + 1] - cy;
    dot += px * qx + py * qy;
    cross += px * qy - py * qx;
    norm += px * px + py * py;
  }
  a = dot / norm;
  b = cross / norm;
}

TEST(TrackKernels, SimilarityMatchesDouble) {
  uint32_t s = 11;
  double worst = 0;
  for (int trial = 0; trial < 500; ++trial) {
    std::vector<double> m(136), c(136);
    for (auto& v : m) v = uniform(s, 0.0, 1.0);
    // A known rotation, scale and shift plus noise.
    const double angle = uniform(s, -0.8, 0.8), scale = uniform(s, 0.5, 2.0);
    const double ca = scale * std::cos(angle), sa = scale * std::sin(angle);
    const double tx = uniform(s, -1, 1), ty = uniform(s, -1, 1);
    for (int i = 0; i < 68; ++i) {
      c[2 * i] = ca * m[2 * i] - sa * m[2 * i + 1] + tx + uniform(s, -0.02, 0.02);
      c[2 * i + 1] = sa * m[2 * i] + ca * m[2 * i + 1] + ty + uniform(s, -0.02, 0.02);
    }
    double a = 0, b = 0;
    // The reference sees the same (rounded) inputs as the kernel.
    const auto mr = rawShape(m), cr = rawShape(c);
    std::vector<double> mq(136), cq(136);
    for (int i = 0; i < 136; ++i) {
      mq[i] = mr[i] * kUnitLsb;
      cq[i] = cr[i] * kUnitLsb;
    }
    referenceSimilarity(mq, cq, a, b);
    const Similarity t = similarityBetween(mr, cr);
    worst = std::max({worst, std::fabs(t.a.toDouble() - a), std::fabs(t.b.toDouble() - b)});
    // The mean centred once (the predictor's way) gives the same integers.
    const Similarity once = similarityBetween(CentredShape(mr), cr);
    EXPECT_EQ(once.a.raw(), t.a.raw());
    EXPECT_EQ(once.b.raw(), t.b.raw());
  }
  // Centred coordinates are rounded to 2^-20: a few 1e-7 in the transform.
  EXPECT_LT(worst, 1e-6);
  // Identity and degenerate shapes.
  const std::vector<int32_t> same = rawShape({0.1, 0.2, 0.7, 0.3, 0.4, 0.9});
  EXPECT_EQ(similarityBetween(same, same).a.raw(), 1 << 28);
  EXPECT_EQ(similarityBetween(same, same).b.raw(), 0);
  const std::vector<int32_t> point(6, 1 << 23);
  EXPECT_EQ(similarityBetween(point, same).a.raw(), 1 << 28);
  // A 90-degree turn: b = 1.
  const std::vector<int32_t> turned = rawShape({-0.2, 0.1, -0.3, 0.7, -0.9, 0.4});
  EXPECT_EQ(similarityBetween(same, turned).a.raw(), 0);
  EXPECT_EQ(similarityBetween(same, turned).b.raw(), 1 << 28);
  // Centred once: the same, degenerate and shorter shapes included.
  const std::vector<int32_t> shorter(same.begin(), same.begin() + 4);
  for (const auto& [from, to] : {std::pair{same, turned}, std::pair{point, same},
                                 std::pair{same, shorter}, std::pair{shorter, same}}) {
    EXPECT_EQ(similarityBetween(CentredShape(from), to).a.raw(),
              similarityBetween(from, to).a.raw());
    EXPECT_EQ(similarityBetween(CentredShape(from), to).b.raw(),
              similarityBetween(from, to).b.raw());
  }
}

TEST(TrackKernels, RoundShiftSmallRoundsAsRoundShift) {
  // The branch-free rounding must give fixed::detail::roundShift's result,
  // ties away from zero, for both signs.
  uint32_t s = 13;
  for (int i = 0; i < 200000; ++i) {
    const int shift = 1 + int(rng(s) % 40);
    const int64_t v = (int64_t(rng(s)) << 29 ^ int64_t(rng(s))) >> int(rng(s) % 60);
    for (const int64_t x : {v, -v}) {
      EXPECT_EQ(roundShiftSmall(x, shift), fixed::detail::roundShift(x, shift))
          << x << " " << shift;
    }
  }
  EXPECT_EQ(roundShiftSmall(3, 1), 2);  // 1.5 -> 2
  EXPECT_EQ(roundShiftSmall(-3, 1), -2);
  EXPECT_EQ(roundShiftSmall(-1, 1), -1);  // -0.5 -> -1
  EXPECT_EQ(roundShiftSmall(-5, 2), -1);  // -1.25 -> -1
  EXPECT_EQ(roundShiftSmall(-6, 2), -2);  // -1.5 -> -2
  EXPECT_EQ(roundShiftSmall(int64_t{1} << 61, 61), 1);
}

TEST(TrackKernels, FeaturePositionMatchesDouble) {
  uint32_t s = 5;
  for (int i = 0; i < 100000; ++i) {
    const double ax = uniform(s, -0.5, 1.5), ay = uniform(s, -0.5, 1.5);
    const double dx = uniform(s, -0.4, 0.4), dy = uniform(s, -0.4, 0.4);
    const double a = uniform(s, 0.3, 3), b = uniform(s, -1, 1);
    const PixelBox box{int32_t(rng(s) % 2000) - 500, int32_t(rng(s) % 2000) - 500, 0, 0};
    const PixelBox full{box.left, box.top, box.left + 20 + int32_t(rng(s) % 3000),
                        box.top + 20 + int32_t(rng(s) % 3000)};
    const UnitPoint anchor{UnitQ(ax), UnitQ(ay)}, delta{UnitQ(dx), UnitQ(dy)};
    const Similarity t{TformQ(a), TformQ(b)};
    // dlib: p = left + (anchor + T delta) * (right - left), rounded floor(x + 0.5),
    // on the quantised inputs.
    const double qa = t.a.toDouble(), qb = t.b.toDouble();
    const double ux = anchor.x.toDouble() + qa * delta.x.toDouble() - qb * delta.y.toDouble();
    const double uy = anchor.y.toDouble() + qb * delta.x.toDouble() + qa * delta.y.toDouble();
    const double px = full.left + ux * (full.right - full.left);
    const double py = full.top + uy * (full.bottom - full.top);
    const PixelPos p = featurePosition(anchor, t, delta, full);
    const long ex = long(std::floor(px + 0.5)), ey = long(std::floor(py + 0.5));
    if (p.x != ex || p.y != ey) {
      // Only next to a tie, within the kernel's rounding of T * delta to one
      // unit LSB (times the box size in px).
      const double near = std::max(full.right - full.left, full.bottom - full.top) * kUnitLsb;
      EXPECT_LE(
          std::min(std::fabs(px - std::floor(px) - 0.5), std::fabs(py - std::floor(py) - 0.5)),
          near);
      EXPECT_LE(std::abs(p.x - ex) + std::abs(p.y - ey), 1);
    }
  }
  // Corner cases: the box's own corners.
  const PixelBox box{10, 20, 110, 220};
  const Similarity id{TformQ(1), TformQ(0)};
  const UnitPoint zero{UnitQ(0), UnitQ(0)};
  EXPECT_EQ(featurePosition(zero, id, zero, box).x, 10);
  EXPECT_EQ(featurePosition(zero, id, zero, box).y, 20);
  EXPECT_EQ(featurePosition({UnitQ(1), UnitQ(1)}, id, zero, box).x, 110);
  EXPECT_EQ(featurePosition({UnitQ(1), UnitQ(1)}, id, zero, box).y, 220);
  // Half a pixel rounds up, as floor(x + 0.5) does, also for negative x
  // (a 128 px box: 1/256 of it is exactly half a pixel).
  const PixelBox box128{10, 20, 138, 148};
  EXPECT_EQ(featurePosition({UnitQ(1.0 / 256), UnitQ(0)}, id, zero, box128).x, 11);
  EXPECT_EQ(featurePosition({UnitQ(-10.5 / 128), UnitQ(0)}, id, zero, box128).x, 0);
  EXPECT_EQ(featurePosition({UnitQ(-11.5 / 128), UnitQ(0)}, id, zero, box128).x, -1);
  // Far outside the frame, no overflow.
  const PixelBox huge{-(1 << 30), -(1 << 30), 1 << 30, 1 << 30};
  const PixelPos far = featurePosition({UnitQ(100), UnitQ(-100)}, {TformQ(7.9), TformQ(7.9)},
                                       {UnitQ(15), UnitQ(-15)}, huge);
  EXPECT_EQ(far.x, std::numeric_limits<int32_t>::max());
  EXPECT_EQ(far.y, std::numeric_limits<int32_t>::min());
}

TEST(TrackKernels, PixelOrZeroOutside) {
  const uint8_t data[6] = {1, 2, 3, 4, 5, 6};
  const GreyView g{data, 2, 2, 3};
  auto pixelOrZero = [](const GreyView& v, WidePixelPos p) { return *pixelAddressOrZero(v, p); };
  EXPECT_EQ(pixelOrZero(g, {1, 1}), 5);
  EXPECT_EQ(pixelOrZero(g, {2, 0}), 0);  // the stride's padding is not the image
  EXPECT_EQ(pixelOrZero(g, {-1, 0}), 0);
  EXPECT_EQ(pixelOrZero(g, {0, 2}), 0);
  EXPECT_EQ(pixelOrZero(GreyView{}, {0, 0}), 0);
}

TEST(TrackKernels, TreeLeafMatchesRecursiveWalk) {
  uint32_t s = 3;
  for (int trial = 0; trial < 2000; ++trial) {
    const int depth = 1 + int(rng(s) % 5);
    std::vector<SplitFeature> splits((1 << depth) - 1);
    for (auto& f : splits) {
      f = {uint16_t(rng(s) % 32), uint16_t(rng(s) % 32), int16_t(int(rng(s) % 101) - 50)};
    }
    std::vector<uint8_t> px(32);
    for (auto& p : px) p = uint8_t(rng(s));
    // dlib: left child 2i+1 when (float)p1 - (float)p2 > thresh, leaf = i - splits.
    size_t i = 0;
    while (i < splits.size()) {
      const float d = float(px[splits[i].idx1]) - float(px[splits[i].idx2]);
      i = d > float(splits[i].thresh) ? 2 * i + 1 : 2 * i + 2;
    }
    EXPECT_EQ(treeLeaf(splits.data(), depth, px.data()), int(i - splits.size()));
  }
  // Equal difference and threshold goes right.
  const SplitFeature one{0, 1, 10};
  const uint8_t eq[2] = {20, 10}, gt[2] = {21, 10};
  EXPECT_EQ(treeLeaf(&one, 1, eq), 1);
  EXPECT_EQ(treeLeaf(&one, 1, gt), 0);
}

TEST(TrackKernels, TreeLeavesWalksEachTreeAsTreeLeafDoes) {
  // Eight trees stored one after the other, walked side by side: each must
  // reach the leaf its own recursive walk reaches.
  uint32_t s = 11;
  for (int trial = 0; trial < 500; ++trial) {
    const int depth = 1 + int(rng(s) % 6), count = (1 << depth) - 1;
    std::vector<SplitFeature> splits(size_t(8) * count);
    for (auto& f : splits) {
      f = {uint16_t(rng(s) % 40), uint16_t(rng(s) % 40), int16_t(int(rng(s) % 201) - 100)};
    }
    std::vector<uint8_t> px(40);
    for (auto& p : px) p = uint8_t(rng(s));
    int leaves[8] = {-1, -1, -1, -1, -1, -1, -1, -1};
    treeLeaves<8>(splits.data(), depth, px.data(), leaves);
    for (int k = 0; k < 8; ++k) {
      const SplitFeature* tree = &splits[size_t(k) * count];
      size_t i = 0;
      while (i < size_t(count)) {
        const int d = int(px[tree[i].idx1]) - int(px[tree[i].idx2]);
        i = d > tree[i].thresh ? 2 * i + 1 : 2 * i + 2;
      }
      EXPECT_EQ(leaves[k], int(i) - count) << "trial " << trial << " tree " << k;
    }
  }
  // Ties go right in every tree, as in treeLeaf.
  const SplitFeature two[2] = {{0, 1, 10}, {0, 1, 9}};
  const uint8_t eq[2] = {20, 10};
  int leaves[2];
  treeLeaves<2>(two, 1, eq, leaves);
  EXPECT_EQ(leaves[0], 1);
  EXPECT_EQ(leaves[1], 0);
}

TEST(TrackKernels, AddLeafIsExact) {
  std::vector<int32_t> shape = {0, 1 << 24, -(1 << 20), 5};
  const int16_t leaf[4] = {32767, -32768, 1, -1};
  addLeaf(shape.data(), leaf, 4, 20);
  const double expect[4] = {32767.0 / (1 << 20), 1 - 32768.0 / (1 << 20),
                            -1.0 / 16 + 1.0 / (1 << 20), 5.0 / (1 << 24) - 1.0 / (1 << 20)};
  for (int i = 0; i < 4; ++i) EXPECT_EQ(shape[i] * kUnitLsb, expect[i]) << i;
  std::vector<int32_t> s2 = {7};
  const int16_t l2[1] = {-3};
  addLeaf(s2.data(), l2, 1, 24);  // shift 24: one LSB each
  EXPECT_EQ(s2[0], 4);
}

TEST(TrackKernels, LeafSumsPerShiftEqualAddingEveryShiftedLeaf) {
  // 500 trees' leaves of 136 values with shifts 18..24 (every partial sum
  // stays inside int32, as the loader guarantees for a model), as the
  // predictor sums them (per shift, then one shift into the shape) against
  // addLeaf each.
  constexpr int kValues = 136, kTrees = 500;
  uint32_t s = 21;
  std::vector<int16_t> leaves(size_t(kTrees) * kValues);
  std::vector<int> shifts(kTrees);
  for (auto& v : leaves) v = int16_t(int32_t(rng(s) % 65536) - 32768);
  for (auto& sh : shifts) sh = 18 + int(rng(s) % 7);
  std::vector<int32_t> expect(kValues), got(kValues);
  for (int i = 0; i < kValues; ++i) expect[i] = got[i] = int32_t(rng(s) % 2000000) - 1000000;
  for (int t = 0; t < kTrees; ++t)
    addLeaf(expect.data(), &leaves[size_t(t) * kValues], kValues, shifts[t]);
  std::vector<int32_t> sums(size_t(kMaxLeafShift + 1) * kValues);
  for (int t = 0; t < kTrees; ++t) {
    accumulateLeaf(&sums[size_t(shifts[t]) * kValues], &leaves[size_t(t) * kValues], kValues);
  }
  for (int sh = 0; sh <= kMaxLeafShift; ++sh) {
    addLeafSum(got.data(), &sums[size_t(sh) * kValues], kValues, sh);
  }
  EXPECT_EQ(got, expect);
  for (int32_t v : sums) ASSERT_EQ(v, 0);  // cleared for the next level
}

TEST(TrackKernels, LeafRunsInSixteenBitLanesEqualAddingEveryShiftedLeaf) {
  // addLeafRun against addLeaf of each leaf: random leaves, runs of every
  // length up to the 255 the lanes allow, and the extremes that fill them
  // (255 leaves of 32767 or of -32768: the high parts' sum at +-2^15, the
  // low parts' at 255 * 255).
  constexpr int kValues = 136;
  uint32_t s = 23;
  auto check = [&](const std::vector<int16_t>& leaves, int n, int shift) {
    std::vector<const int16_t*> run;
    for (int t = 0; t < n; ++t) run.push_back(&leaves[size_t(t) * kValues]);
    std::vector<int32_t> expect(kValues), got(kValues);
    for (int i = 0; i < kValues; ++i) expect[i] = got[i] = int32_t(rng(s) % 2000000) - 1000000;
    for (int t = 0; t < n; ++t) addLeaf(expect.data(), run[size_t(t)], kValues, shift);
    addLeafRun<kValues, 8>(got.data(), run.data(), n, n, shift);
    return got == expect;
  };
  for (int n : {0, 1, 2, 7, 100, 254, 255}) {
    std::vector<int16_t> leaves(size_t(std::max(n, 1)) * kValues);
    for (auto& v : leaves) v = int16_t(int32_t(rng(s) % 65536) - 32768);
    EXPECT_TRUE(check(leaves, n, 24)) << n;
    // Shift 19: 2^5 * 255 * 32768 < 2^31, inside the shape's range as the
    // loader guarantees.
    EXPECT_TRUE(check(leaves, n, 19)) << n;
  }
  for (int16_t extreme : {int16_t(32767), int16_t(-32768), int16_t(255), int16_t(-256)}) {
    const std::vector<int16_t> leaves(size_t(kMaxRunLeaves) * kValues, extreme);
    EXPECT_TRUE(check(leaves, kMaxRunLeaves, 24)) << extreme;
  }
}

TEST(TrackKernels, UnitToPixelMatchesDouble) {
  uint32_t s = 9;
  for (int i = 0; i < 20000; ++i) {
    const PixelBox b{int32_t(rng(s) % 4000) - 2000, int32_t(rng(s) % 4000) - 2000, 0, 0};
    const PixelBox box{b.left, b.top, b.left + int32_t(rng(s) % 4000),
                       b.top + int32_t(rng(s) % 4000)};
    const UnitPoint u{UnitQ(uniform(s, -1, 2)), UnitQ(uniform(s, -1, 2))};
    const double x = box.left + u.x.toDouble() * (box.right - box.left);
    const double y = box.top + u.y.toDouble() * (box.bottom - box.top);
    const Landmark p = unitToPixel(u, box);
    EXPECT_LE(std::fabs(p.x.toDouble() - x), 0.5 / 65536 + 1e-12);
    EXPECT_LE(std::fabs(p.y.toDouble() - y), 0.5 / 65536 + 1e-12);
  }
  const Landmark sat = unitToPixel({UnitQ(100), UnitQ(-100)}, {0, 0, 1000, 1000});
  EXPECT_EQ(sat.x, fixed::Q15_16::max());
  EXPECT_EQ(sat.y, fixed::Q15_16::min());
}

TEST(TrackKernels, PatchMeanAndContrastMatchDouble) {
  uint32_t s = 13;
  std::vector<uint8_t> img(57 * 41);
  for (auto& p : img) p = uint8_t(rng(s));
  const GreyView g{img.data(), 50, 41, 57};
  for (int t = 0; t < 500; ++t) {
    const int x = int(rng(s) % 80) - 15, y = int(rng(s) % 70) - 15, r = int(rng(s) % 6);
    double sum = 0;
    int n = 0;
    for (int yy = y - r; yy <= y + r; ++yy)
      for (int xx = x - r; xx <= x + r; ++xx)
        if (xx >= 0 && yy >= 0 && xx < 50 && yy < 41) {
          sum += img[yy * 57 + xx];
          ++n;
        }
    if (n == 0) {
      EXPECT_EQ(patchMean(g, x, y, r), -1);
    } else {
      EXPECT_LE(std::fabs(patchMean(g, x, y, r) - sum / n), 0.5);
    }
  }
  for (int t = 0; t < 200; ++t) {
    const PixelBox b{int(rng(s) % 60) - 20, int(rng(s) % 60) - 20, 0, 0};
    const PixelBox box{b.left, b.top, b.left + 1 + int(rng(s) % 60), b.top + 1 + int(rng(s) % 60)};
    const double w = box.right - box.left + 1, h = box.bottom - box.top + 1;
    double sum = 0, sum2 = 0;
    int n = 0;
    for (int j = 0; j < 16; ++j)
      for (int i = 0; i < 16; ++i) {
        const int x = box.left + int(std::floor((i + 0.5) * w / 16));
        const int y = box.top + int(std::floor((j + 0.5) * h / 16));
        if (x < 0 || y < 0 || x >= 50 || y >= 41) continue;
        sum += img[y * 57 + x];
        sum2 += double(img[y * 57 + x]) * img[y * 57 + x];
        ++n;
      }
    const double sd = n < 2 ? 0 : std::sqrt(std::max(0.0, sum2 / n - (sum / n) * (sum / n)));
    EXPECT_LE(std::fabs(boxContrast(g, box) - sd), 1.0) << t;  // floor of the deviation
  }
  const std::vector<uint8_t> flat(100, 200);
  EXPECT_EQ(boxContrast({flat.data(), 10, 10, 10}, {0, 0, 9, 9}), 0);
  EXPECT_EQ(boxContrast({flat.data(), 10, 10, 10}, {20, 20, 29, 29}), 0);
}

TEST(TrackKernels, ShapeAgreementMatchesDouble) {
  uint32_t s = 17;
  for (int t = 0; t < 300; ++t) {
    std::vector<double> m(136), c(136);
    for (auto& v : m) v = uniform(s, 0, 1);
    const double noise = uniform(s, 0, 0.5);
    for (int i = 0; i < 136; ++i)
      c[i] = 1.3 * m[i ^ 1] * (i % 2 ? 1 : -1) + uniform(s, -noise, noise);
    const auto mr = rawShape(m), cr = rawShape(c);
    double mx = 0, my = 0, cx = 0, cy = 0;
    for (int i = 0; i < 68; ++i) {
      mx += mr[2 * i] * kUnitLsb / 68;
      my += mr[2 * i + 1] * kUnitLsb / 68;
      cx += cr[2 * i] * kUnitLsb / 68;
      cy += cr[2 * i + 1] * kUnitLsb / 68;
    }
    double dot = 0, cross = 0, nm = 0, nc = 0;
    for (int i = 0; i < 68; ++i) {
      const double px = mr[2 * i] * kUnitLsb - mx, py = mr[2 * i + 1] * kUnitLsb - my;
      const double qx = cr[2 * i] * kUnitLsb - cx, qy = cr[2 * i + 1] * kUnitLsb - cy;
      dot += px * qx + py * qy;
      cross += px * qy - py * qx;
      nm += px * px + py * py;
      nc += qx * qx + qy * qy;
    }
    const double r2 = (dot * dot + cross * cross) / (nm * nc);
    EXPECT_LE(std::fabs(shapeAgreement(mr, cr).toDouble() - r2), 1.5 / (1 << 14));
  }
  const auto m = rawShape({0.1, 0.2, 0.7, 0.3, 0.4, 0.9});
  EXPECT_EQ(shapeAgreement(m, m).raw(), 1 << 14);
  EXPECT_EQ(shapeAgreement(m, std::vector<int32_t>(6, 0)).raw(), 0);
}

}  // namespace
}  // namespace mien::track
