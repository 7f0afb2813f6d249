// Patch extraction, equalisation and the face frame against double
// references, and the stability the eye-line alignment is for: the same face
// rolled and scaled gives the same patch.

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <random>
#include <vector>

#include "states/geometry.h"
#include "states/patches.h"
#include "unit/core/test_states_face.h"

namespace mien::states {
namespace {

double bilinear(const Image& img, double x, double y) {
  const int x0 = int(std::floor(x)), y0 = int(std::floor(y));
  const double fx = x - x0, fy = y - y0;
  auto at = [&img](int xx, int yy) { return double(img.px[size_t(yy * img.w + xx)]); };
  return (at(x0, y0) * (1 - fx) + at(x0 + 1, y0) * fx) * (1 - fy) +
         (at(x0, y0 + 1) * (1 - fx) + at(x0 + 1, y0 + 1) * fx) * fy;
}

// The documented sampling, in double, from the true (unrounded) face frame.
std::vector<uint8_t> referencePatch(const Image& img, const Pose& pose, const RegionSpec& s,
                                    double noseB) {
  const int n = s.size;
  const double side = s.side.toDouble();
  const int k = std::clamp(int(std::lround(side * pose.d / n)), 1, kMaxSubsamples);
  const double ca = s.centreA.toDouble();
  const double cb = s.centreB.toDouble() + (s.anchor == Anchor::NoseBase ? noseB : 0);
  std::vector<uint8_t> out(size_t(n * n));
  for (int j = 0; j < n; ++j) {
    for (int i = 0; i < n; ++i) {
      double sum = 0;
      for (int sj = 0; sj < k; ++sj) {
        for (int si = 0; si < k; ++si) {
          double ti = (i * k + si + 0.5) / (n * k);
          if (s.mirrored) ti = 1 - ti;
          const double tj = (j * k + sj + 0.5) / (n * k);
          const P p = pose.toPixel({ca + side * (ti - 0.5), cb + side * (tj - 0.5)});
          sum += bilinear(img, p.x, p.y);
        }
      }
      out[size_t(j * n + i)] = uint8_t(std::lround(sum / (k * k)));
    }
  }
  return out;
}

TEST(StatesPatches, FaceFrameMatchesDouble) {
  const Pose pose{321.7, 240.2, 97.3, 0.31};
  const FaceFrame f = faceFrame(landmarksAt(pose));
  EXPECT_NEAR(f.ox.toDouble(), pose.cx, 1e-4);
  EXPECT_NEAR(f.oy.toDouble(), pose.cy, 1e-4);
  EXPECT_NEAR(f.interocular.toDouble(), pose.d, 5e-3);
  EXPECT_NEAR(f.dx.toDouble(), pose.d * std::cos(pose.roll), 1e-4);
  EXPECT_NEAR(f.dy.toDouble(), pose.d * std::sin(pose.roll), 1e-4);
  EXPECT_NEAR(f.noseBaseB.toDouble(), 0.6, 3e-4);
  const FacePoints pts = facePoints(landmarksAt(pose), f, false);
  const auto canon = canonicalFace();
  for (int i = 0; i < kLandmarks; ++i) {
    EXPECT_NEAR(pts[i].x.toDouble(), canon[i].x, 3e-4) << i;
    EXPECT_NEAR(pts[i].y.toDouble(), canon[i].y, 3e-4) << i;
  }
}

TEST(StatesPatches, MirrorPermutationIsAnInvolutionAndMirroredPointsFlip) {
  const auto& perm = mirrorPermutation();
  for (int i = 0; i < kLandmarks; ++i) EXPECT_EQ(perm[perm[i]], i);
  EXPECT_EQ(perm[36], 45);
  EXPECT_EQ(perm[48], 54);
  EXPECT_EQ(perm[62], 62);
  // The canonical face is symmetric: mirrored points equal the plain ones.
  const Landmarks68 lm = landmarksAt({200, 200, 80, -0.2});
  const FaceFrame f = faceFrame(lm);
  const FacePoints a = facePoints(lm, f, false), b = facePoints(lm, f, true);
  for (int i = 0; i < kLandmarks; ++i) {
    EXPECT_NEAR(a[i].x.toDouble(), b[i].x.toDouble(), 5e-4) << i;
    EXPECT_NEAR(a[i].y.toDouble(), b[i].y.toDouble(), 5e-4) << i;
  }
}

TEST(StatesPatches, ExtractionMatchesDoubleReference) {
  for (const Pose pose : {Pose{200, 180, 60, 0.0}, Pose{210.3, 170.8, 97, 0.4},
                          Pose{190, 160, 31, -0.7}, Pose{230.1, 150.2, 140, 0.05}}) {
    const Image img = render(pose, 480, 480);
    const FaceFrame f = faceFrame(landmarksAt(pose));
    for (const RegionSpec& spec : defaultRegions()) {
      std::vector<uint8_t> out(size_t(spec.size * spec.size));
      ASSERT_TRUE(extractPatch(img.view(), f, spec, out));
      const auto ref = referencePatch(img, pose, spec, 0.6);
      int maxErr = 0;
      double sumErr = 0;
      for (size_t i = 0; i < out.size(); ++i) {
        const int e = std::abs(int(out[i]) - int(ref[i]));
        maxErr = std::max(maxErr, e);
        sumErr += e;
      }
      // 8-bit bilinear weights and Q15_16 positions: at most one grey level.
      EXPECT_LE(maxErr, 1) << "region " << int(spec.region) << " d " << pose.d;
      EXPECT_LT(sumErr / double(out.size()), 0.2);
    }
  }
}

TEST(StatesPatches, StableUnderRollAndScale) {
  const Pose base{240, 200, 70, 0.0};
  const Image ref = render(base, 480, 480);
  for (const Pose pose :
       {Pose{250, 210, 70, 0.35}, Pose{230, 190, 120, -0.3}, Pose{240, 220, 45, 0.6}}) {
    const Image img = render(pose, 480, 480);
    for (const RegionSpec& spec : defaultRegions()) {
      std::vector<uint8_t> a(size_t(spec.size * spec.size)), b(a.size());
      ASSERT_TRUE(extractPatch(ref.view(), faceFrame(landmarksAt(base)), spec, a));
      ASSERT_TRUE(extractPatch(img.view(), faceFrame(landmarksAt(pose)), spec, b));
      double diff = 0;
      for (size_t i = 0; i < a.size(); ++i) diff += std::abs(int(a[i]) - int(b[i]));
      // Resampling a differently rendered image: a few grey levels on average.
      EXPECT_LT(diff / double(a.size()), 4.0) << "region " << int(spec.region);
    }
  }
}

TEST(StatesPatches, LeftEyeIsCroppedMirrored) {
  // A texture odd in a (T(a) = -T(-a) around 128) makes the mirrored left
  // eye the photographic negative of the right eye.
  const Pose pose{240, 200, 80, 0.1};
  Image img{480, 480, std::vector<uint8_t>(480 * 480)};
  for (int y = 0; y < 480; ++y) {
    for (int x = 0; x < 480; ++x) {
      const P a = pose.toFace({double(x), double(y)});
      img.px[size_t(y * 480 + x)] =
          uint8_t(std::lround(128 + 100 * std::sin(6 * a.x) * std::cos(5 * a.y)));
    }
  }
  const auto regions = defaultRegions();
  const FaceFrame f = faceFrame(landmarksAt(pose));
  std::vector<uint8_t> r(900), l(900);
  ASSERT_TRUE(extractPatch(img.view(), f, regions[size_t(Region::EyeRight)], r));
  ASSERT_TRUE(extractPatch(img.view(), f, regions[size_t(Region::EyeLeft)], l));
  double diff = 0;
  for (size_t i = 0; i < r.size(); ++i) diff += std::abs(int(r[i]) + int(l[i]) - 256);
  EXPECT_LT(diff / 900, 2.0);
}

TEST(StatesPatches, RefusesFacesOffTheFrameOrTooSmall) {
  const auto regions = defaultRegions();
  std::vector<uint8_t> out(kMaxPatchPixels);
  // Eye midpoint 20 px from the top: the brows patch leaves the frame.
  {
    const Pose pose{240, 20, 60, 0};
    const Image img = render(pose, 480, 480);
    const FaceFrame f = faceFrame(landmarksAt(pose));
    EXPECT_FALSE(extractPatch(img.view(), f, regions[size_t(Region::Brows)], out));
    EXPECT_TRUE(extractPatch(img.view(), f, regions[size_t(Region::Mouth)], out));
  }
  // Near the right edge: the left eye (image right) fails, the right eye not.
  {
    const Pose pose{440, 200, 60, 0};
    const Image img = render(pose, 480, 480);
    const FaceFrame f = faceFrame(landmarksAt(pose));
    EXPECT_FALSE(extractPatch(img.view(), f, regions[size_t(Region::EyeLeft)], out));
    EXPECT_TRUE(extractPatch(img.view(), f, regions[size_t(Region::EyeRight)], out));
  }
  // Interocular distance below kMinInterocularPixels.
  {
    const Pose pose{240, 200, kMinInterocularPixels - 1.0, 0};
    const Image img = render(pose, 480, 480);
    EXPECT_FALSE(extractPatch(img.view(), faceFrame(landmarksAt(pose)), regions[0], out));
  }
  EXPECT_FALSE(
      extractPatch(GreyView{}, faceFrame(landmarksAt({240, 200, 60, 0})), regions[0], out));
}

TEST(StatesPatches, EqualisationMatchesReference) {
  std::mt19937 rng(7);
  for (int trial = 0; trial < 100; ++trial) {
    std::normal_distribution<double> g(100 + trial, 10 + trial % 30);
    std::vector<uint8_t> p(900);
    for (auto& v : p) v = uint8_t(std::clamp(std::lround(g(rng)), 0L, 255L));
    std::vector<double> hist(256, 0);
    for (uint8_t v : p) hist[v]++;
    double cdfMin = 0;
    for (double h : hist) {
      if (h > 0) {
        cdfMin = h;
        break;
      }
    }
    std::vector<uint8_t> expected(p.size());
    for (size_t i = 0; i < p.size(); ++i) {
      double cdf = 0;
      for (int v = 0; v <= p[i]; ++v) cdf += hist[v];
      expected[i] = uint8_t(std::lround((cdf - cdfMin) * 255.0 / (900 - cdfMin)));
    }
    equaliseHistogram(p);
    ASSERT_EQ(p, expected) << trial;
  }
  std::vector<uint8_t> flat(900, 42);
  equaliseHistogram(flat);
  EXPECT_EQ(flat, std::vector<uint8_t>(900, 42));
}

TEST(StatesGeometry, MatchesDoubleReference) {
  const Pose pose{240, 200, 90, 0.25};
  // Perturb the canonical face so that every measure is non-trivial.
  auto face = canonicalFace();
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-0.04, 0.04);
  for (auto& p : face) p = {p.x + u(rng), p.y + u(rng)};
  Landmarks68 lm{};
  for (int i = 0; i < kLandmarks; ++i) {
    const P p = pose.toPixel(face[i]);
    lm[i] = {fixed::Q15_16(p.x), fixed::Q15_16(p.y)};
  }
  // Reference face frame from the landmarks' own eye centres, in double.
  P r{0, 0}, l{0, 0};
  for (int i = 0; i < 6; ++i) {
    r = {r.x + face[36 + i].x / 6, r.y + face[36 + i].y / 6};
    l = {l.x + face[42 + i].x / 6, l.y + face[42 + i].y / 6};
  }
  const double dx = l.x - r.x, dy = l.y - r.y, d2 = dx * dx + dy * dy;
  std::array<P, kLandmarks> q{};
  for (int i = 0; i < kLandmarks; ++i) {
    const double x = face[i].x - (r.x + l.x) / 2, y = face[i].y - (r.y + l.y) / 2;
    q[i] = {(x * dx + y * dy) / d2, (y * dx - x * dy) / d2};
  }
  auto dist = [&q](int i, int j) { return std::hypot(q[i].x - q[j].x, q[i].y - q[j].y); };
  std::array<double, kGeoCount> e{};
  e[0] = (dist(37, 41) + dist(38, 40)) / (2 * dist(36, 39));
  e[1] = (dist(43, 47) + dist(44, 46)) / (2 * dist(42, 45));
  e[2] = (dist(61, 67) + dist(62, 66) + dist(63, 65)) / 3;
  e[3] = dist(51, 57);
  e[4] = dist(48, 54);
  e[5] = (q[48].y + q[54].y - q[51].y - q[57].y) / 2;
  e[6] = q[48].y - q[54].y;
  e[7] = dist(21, 22);
  double rb = 0, lb = 0;
  for (int i = 0; i < 5; ++i) {
    rb -= q[17 + i].y / 5;
    lb -= q[22 + i].y / 5;
  }
  e[8] = (rb + lb) / 2;
  e[9] = lb - rb;
  e[10] = e[0] - e[1];
  e[11] = (q[48].x + q[54].x) / 2 - q[33].x;
  const double corners = (q[48].y + q[54].y) / 2;
  e[12] = dist(60, 64);
  e[13] = (q[62].y + q[66].y) / 2 - corners;
  e[14] = dist(51, 57) / dist(48, 54);
  e[15] = corners - q[33].y;
  e[16] = q[57].y - corners;
  e[17] = q[8].y - q[57].y;
  e[18] = -(q[21].y + q[22].y) / 2;
  e[19] = (q[39].y - q[21].y + q[42].y - q[22].y) / 2;
  const GeoFeatures g = geoFeatures(facePoints(lm, faceFrame(lm), false));
  for (int i = 0; i < kGeoCount; ++i) {
    // Q7_8 output: within 1.5 LSB (ratios of rounded lengths add a little).
    EXPECT_NEAR(g[i] / 256.0, e[i], 1.5 / 256) << "measure " << i;
  }
}

TEST(StatesGeometry, MirroredMeasuresAreTheMeasuresOfTheMirroredFace) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-0.08, 0.08), roll(-0.4, 0.4);
  for (int trial = 0; trial < 50; ++trial) {
    const Pose pose{200 + 40 * u(rng), 180 + 40 * u(rng), 60 + 200 * std::abs(u(rng)), roll(rng)};
    auto face = canonicalFace();
    for (auto& p : face) p = {p.x + u(rng), p.y + u(rng)};
    Landmarks68 lm{};
    for (int i = 0; i < kLandmarks; ++i) {
      const P p = pose.toPixel(face[i]);
      lm[i] = {fixed::Q15_16(p.x), fixed::Q15_16(p.y)};
    }
    const FaceFrame f = faceFrame(lm);
    // Exactly: the person-relative stage mirrors medians and differences with it.
    EXPECT_EQ(mirrorGeo(geoFeatures(facePoints(lm, f, false))),
              geoFeatures(facePoints(lm, f, true)))
        << trial;
  }
}

}  // namespace
}  // namespace mien::states
