#pragma once
// The paper's §6 rig: the 11 AUs become the weights of 16 expression
// blendshapes (the 17th is the neutral face). Each bipolar AU drives two
// targets, one per direction; a negative AU drives its opposite target. All
// weights are in [0, 1]. Left and right are the person's own sides.

#include <array>
#include <cstddef>
#include <optional>
#include <string_view>

#include "fit/action_units.h"
#include "wire/au_frame.h"

namespace mien::rig {

enum class Target : int {
  BrowRaiseLeft = 0,
  BrowLowerLeft,
  BrowRaiseRight,
  BrowLowerRight,
  BrowFrownLeft,
  BrowFrownRight,
  EyeCloseLeft,
  EyeCloseRight,
  MouthStretch,
  MouthPucker,
  UpperLipRaise,
  JawOpen,
  MouthCornerUpLeft,
  MouthCornerDownLeft,
  MouthCornerUpRight,
  MouthCornerDownRight,
};

inline constexpr std::size_t kTargetCount = 16;

// The names avatars use for their morph targets (glTF extras.targetNames).
inline constexpr std::array<std::string_view, kTargetCount> kTargetNames = {
    "browRaiseLeft",     "browLowerLeft",       "browRaiseRight",     "browLowerRight",
    "browFrownLeft",     "browFrownRight",      "eyeCloseLeft",       "eyeCloseRight",
    "mouthStretch",      "mouthPucker",         "upperLipRaise",      "jawOpen",
    "mouthCornerUpLeft", "mouthCornerDownLeft", "mouthCornerUpRight", "mouthCornerDownRight"};

// Which AU drives a target and in which direction (+1: the AU's positive
// range, -1: its negative range).
struct TargetDrive {
  Au au;
  float sign;
};

inline constexpr std::array<TargetDrive, kTargetCount> kTargetDrives = {{
    {Au::LBV, 1.f},
    {Au::LBV, -1.f},
    {Au::RBV, 1.f},
    {Au::RBV, -1.f},
    {Au::LBI, 1.f},
    {Au::RBI, 1.f},
    {Au::LEC, 1.f},
    {Au::REC, 1.f},
    {Au::DCH, 1.f},
    {Au::DCH, -1.f},
    {Au::CLV, 1.f},
    {Au::CJV, 1.f},
    {Au::LCV, 1.f},
    {Au::LCV, -1.f},
    {Au::RCV, 1.f},
    {Au::RCV, -1.f},
}};

constexpr std::size_t index(Target t) {
  return static_cast<std::size_t>(t);
}
constexpr std::string_view name(Target t) {
  return kTargetNames[index(t)];
}
std::optional<Target> targetFromName(std::string_view name);

using AuValues = std::array<float, kAuCount>;
using TargetWeights = std::array<float, kTargetCount>;

// §6: beta = alpha for the AU's direction, clamped to [0, 1].
TargetWeights targetWeights(const AuValues& au);

// The AUs of a wire frame as floats.
AuValues auValues(const AuFrame& frame);

// The AUs of the person's mirror image: each left AU swapped with its right
// one (LBV/RBV, LBI/RBI, LEC/REC, LCV/RCV); the rest unchanged. For avatars
// that act as a mirror (mien-host --mirror).
AuValues mirrored(const AuValues& au);

}  // namespace mien::rig
