#pragma once
// The rig's mapping onto Apple ARKit's 52 blendshape names (what VRoid and
// "perfect sync" avatars use). The mapping is data (config/rig/arkit.txt):
// each name is a sum of weighted rig targets, or 0 with the reason why.
// Loading throws std::runtime_error naming the file and line; apply() does
// not allocate.

#include <array>
#include <cstddef>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "rig/rig.h"

namespace mien::rig {

inline constexpr std::size_t kArkitCount = 52;

// ARKit's names, in Apple's documentation order (eyes, jaw, mouth, brows,
// cheeks, nose, tongue). Left/right are the person's own sides.
inline constexpr std::array<std::string_view, kArkitCount> kArkitNames = {
    "eyeBlinkLeft",      "eyeLookDownLeft",    "eyeLookInLeft",
    "eyeLookOutLeft",    "eyeLookUpLeft",      "eyeSquintLeft",
    "eyeWideLeft",       "eyeBlinkRight",      "eyeLookDownRight",
    "eyeLookInRight",    "eyeLookOutRight",    "eyeLookUpRight",
    "eyeSquintRight",    "eyeWideRight",       "jawForward",
    "jawLeft",           "jawRight",           "jawOpen",
    "mouthClose",        "mouthFunnel",        "mouthPucker",
    "mouthLeft",         "mouthRight",         "mouthSmileLeft",
    "mouthSmileRight",   "mouthFrownLeft",     "mouthFrownRight",
    "mouthDimpleLeft",   "mouthDimpleRight",   "mouthStretchLeft",
    "mouthStretchRight", "mouthRollLower",     "mouthRollUpper",
    "mouthShrugLower",   "mouthShrugUpper",    "mouthPressLeft",
    "mouthPressRight",   "mouthLowerDownLeft", "mouthLowerDownRight",
    "mouthUpperUpLeft",  "mouthUpperUpRight",  "browDownLeft",
    "browDownRight",     "browInnerUp",        "browOuterUpLeft",
    "browOuterUpRight",  "cheekPuff",          "cheekSquintLeft",
    "cheekSquintRight",  "noseSneerLeft",      "noseSneerRight",
    "tongueOut"};

std::optional<std::size_t> arkitIndex(std::string_view name);
// The same for an avatar's morph target, which may also carry the side as a
// suffix, as Face Cap and three.js's facecap.glb name them: "eyeBlink_L" is
// eyeBlinkLeft, "mouthSmile_R" mouthSmileRight.
std::optional<std::size_t> arkitIndexOfTarget(std::string_view name);

using ArkitWeights = std::array<float, kArkitCount>;

class ArkitMap {
 public:
  struct Term {
    Target target;
    float coefficient;
  };

  // Parses the mapping text; every one of the 52 names must appear exactly
  // once, each line with a "# reason".
  static ArkitMap parse(std::string_view text, std::string_view sourceName);
  static ArkitMap load(const std::string& path);

  // Each name's sum of terms, clamped to [0, 1].
  ArkitWeights apply(const TargetWeights& weights) const;

  const std::vector<Term>& terms(std::size_t arkit) const { return terms_[arkit]; }
  const std::string& reason(std::size_t arkit) const { return reasons_[arkit]; }

 private:
  std::array<std::vector<Term>, kArkitCount> terms_;
  std::array<std::string, kArkitCount> reasons_;
};

}  // namespace mien::rig
