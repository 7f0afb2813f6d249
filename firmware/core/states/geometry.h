#pragma once
// Continuous measures of the landmarks that the classifiers see beside the
// LBP texture (the shared data's README: texture alone misses what the
// landmarks measure well, e.g. eye aspect ratio or lip gap). All in
// face-frame units (interocular distances), so they do not change with roll
// or scale. Q7_8 raw values, clamped to [-8, 8] (raw +-2048).

#include <array>
#include <cstdint>

#include "states/patches.h"

namespace mien::states {

enum class Geo : uint8_t {
  EyeAspectRight = 0,  // (|37-41| + |38-40|) / (2 |36-39|)
  EyeAspectLeft,       // the same for 42-47
  LipGapInner,         // mean of |61-67|, |62-66|, |63-65|
  LipHeightOuter,      // |51-57|
  MouthWidth,          // |48-54|
  CornerDrop,          // corners' mean b minus lip centre's (51, 57) mean b; > 0: corners down
  CornerTilt,          // b48 - b54: > 0 when the person's left corner is the higher one
  BrowInnerGap,        // |21-22|
  BrowHeight,          // mean height of both brows above the eye line
  BrowTilt,            // left brow height minus right
  EyeAspectDiff,       // right minus left eye aspect ratio
  MouthOffset,         // a of the corners' midpoint minus a of the nose base (33)
  // Past the paper's Table III, for the person-relative stage (issue 15):
  MouthWidthInner,  // |60-64|
  CornerLift,       // lip midpoint b (62, 66) minus the corners' mean b: > 0 corners up
  LipRatio,         // |51-57| / |48-54|: a pout is thick and narrow
  CornerToNose,     // the corners' mean b minus b of the nose base (33)
  LowerLipDrop,     // b57 minus the corners' mean b
  ChinRaise,        // b8 - b57
  BrowInnerHeight,  // the inner brow ends (21, 22) above the eye line: -mean b
  BrowInnerToEye,   // mean of b39 - b21 and b42 - b22: inner brow above the inner eye corner
};
inline constexpr int kGeoCount = 20;
inline constexpr int kGeoClampRaw = 2048;
inline constexpr int kGeoFractionBits = 8;

using GeoFeatures = std::array<int16_t, kGeoCount>;

// From face-frame points (facePoints(); mirrored points give the mirrored
// measures, which the left-eye patch uses).
GeoFeatures geoFeatures(const FacePoints& points);

// The measures of the mirrored face from those of the face: the two eyes'
// aspect ratios swap, the left-minus-right measures (corner and brow tilt,
// eye-aspect difference) and the mouth offset change sign. Equals
// geoFeatures() of the mirrored points exactly (every measure is symmetric
// in its rounding), so it also mirrors a difference or a median of measures.
GeoFeatures mirrorGeo(const GeoFeatures& g);

}  // namespace mien::states
