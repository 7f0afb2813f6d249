#include "states/geometry.h"

#include <algorithm>
#include <utility>

#include "fixed/fixed_math.h"

namespace mien::states {

namespace {

constexpr int kShift = FaceQ::kFractionBits - kGeoFractionBits;  // Q3_12 -> Q7_8

int64_t roundDiv(int64_t a, int64_t b) {
  if (b <= 0) return 0;
  return a >= 0 ? (a + b / 2) / b : -((-a + b / 2) / b);
}

// Distance of two points, Q3_12 in, rounded isqrt of the Q.24 square, Q3_12 out.
int64_t dist(const FacePoints& p, int i, int j) {
  const int64_t da = int64_t(p[i].x.raw()) - p[j].x.raw();
  const int64_t db = int64_t(p[i].y.raw()) - p[j].y.raw();
  return int64_t(fixed::detail::isqrtRound(uint64_t(da * da + db * db)));
}

int64_t b(const FacePoints& p, int i) {
  return p[i].y.raw();
}
int64_t a(const FacePoints& p, int i) {
  return p[i].x.raw();
}

// Q3_12 length -> Q7_8.
int64_t toGeo(int64_t q12) {
  return fixed::detail::roundShift(q12, kShift);
}

// Ratio of two Q3_12 lengths in Q7_8.
int64_t ratio(int64_t num, int64_t den) {
  return roundDiv(num << kGeoFractionBits, den);
}

}  // namespace

GeoFeatures geoFeatures(const FacePoints& p) {
  std::array<int64_t, kGeoCount> g{};
  const int64_t earR = ratio(dist(p, 37, 41) + dist(p, 38, 40), 2 * dist(p, 36, 39));
  const int64_t earL = ratio(dist(p, 43, 47) + dist(p, 44, 46), 2 * dist(p, 42, 45));
  g[int(Geo::EyeAspectRight)] = earR;
  g[int(Geo::EyeAspectLeft)] = earL;
  g[int(Geo::LipGapInner)] =
      toGeo(roundDiv(dist(p, 61, 67) + dist(p, 62, 66) + dist(p, 63, 65), 3));
  g[int(Geo::LipHeightOuter)] = toGeo(dist(p, 51, 57));
  g[int(Geo::MouthWidth)] = toGeo(dist(p, 48, 54));
  g[int(Geo::CornerDrop)] = toGeo(roundDiv(b(p, 48) + b(p, 54) - b(p, 51) - b(p, 57), 2));
  g[int(Geo::CornerTilt)] = toGeo(b(p, 48) - b(p, 54));
  g[int(Geo::BrowInnerGap)] = toGeo(dist(p, 21, 22));
  int64_t right = 0, left = 0;
  for (int i = 0; i < 5; ++i) {
    right -= b(p, 17 + i);
    left -= b(p, 22 + i);
  }
  g[int(Geo::BrowHeight)] = toGeo(roundDiv(right + left, 10));
  g[int(Geo::BrowTilt)] = toGeo(roundDiv(left - right, 5));
  g[int(Geo::EyeAspectDiff)] = earR - earL;
  g[int(Geo::MouthOffset)] = toGeo(roundDiv(a(p, 48) + a(p, 54), 2) - a(p, 33));
  const int64_t corners2 = b(p, 48) + b(p, 54);  // twice the corners' mean b
  g[int(Geo::MouthWidthInner)] = toGeo(dist(p, 60, 64));
  g[int(Geo::CornerLift)] = toGeo(roundDiv(b(p, 62) + b(p, 66) - corners2, 2));
  g[int(Geo::LipRatio)] = ratio(dist(p, 51, 57), dist(p, 48, 54));
  g[int(Geo::CornerToNose)] = toGeo(roundDiv(corners2 - 2 * b(p, 33), 2));
  g[int(Geo::LowerLipDrop)] = toGeo(roundDiv(2 * b(p, 57) - corners2, 2));
  g[int(Geo::ChinRaise)] = toGeo(b(p, 8) - b(p, 57));
  g[int(Geo::BrowInnerHeight)] = toGeo(roundDiv(-b(p, 21) - b(p, 22), 2));
  g[int(Geo::BrowInnerToEye)] = toGeo(roundDiv(b(p, 39) - b(p, 21) + b(p, 42) - b(p, 22), 2));
  GeoFeatures out{};
  for (int i = 0; i < kGeoCount; ++i) {
    out[i] = int16_t(std::clamp<int64_t>(g[i], -kGeoClampRaw, kGeoClampRaw));
  }
  return out;
}

GeoFeatures mirrorGeo(const GeoFeatures& g) {
  GeoFeatures m = g;
  std::swap(m[int(Geo::EyeAspectRight)], m[int(Geo::EyeAspectLeft)]);
  for (Geo s : {Geo::CornerTilt, Geo::BrowTilt, Geo::EyeAspectDiff, Geo::MouthOffset}) {
    m[int(s)] = int16_t(-m[int(s)]);
  }
  return m;
}

}  // namespace mien::states
