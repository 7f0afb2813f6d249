#pragma once
// The rig's 16 targets mapped onto VRM's expression presets (what VRoid
// avatars without "perfect sync" have): VRM 0.x's names, with VRM 1.0's
// beside them. Each preset is a sum of weighted rig targets, clamped to
// [0, 1], with the reason beside it. Left and right are the person's own
// sides, as in VRM (Blink_L closes the avatar's left eye). Used by the VMC
// output (the names sent) and by VRM avatars (host/render/puppet.h).

#include <array>
#include <cstddef>
#include <string_view>

#include "rig/rig.h"

namespace mien::rig {

inline constexpr std::size_t kVrmPresetCount = 11;

struct VrmTerm {
  rig::Target target;
  float coefficient;
};

struct VrmPreset {
  std::string_view name;         // VRM 0.x's preset (the VMC output's name)
  std::string_view name10;       // VRM 1.0's
  std::array<VrmTerm, 2> terms;  // coefficient 0: unused slot
};

inline constexpr std::array<VrmPreset, kVrmPresetCount> kVrmPresets = {{
    // LEC (AU43), the left lids closing.
    {"Blink_L", "blinkLeft", {{{Target::EyeCloseLeft, 1.f}, {Target::EyeCloseLeft, 0.f}}}},
    // REC (AU43), right lids.
    {"Blink_R", "blinkRight", {{{Target::EyeCloseRight, 1.f}, {Target::EyeCloseRight, 0.f}}}},
    // Joy is VRM's smile: both corner pullers (AU12), the mean of the two sides.
    {"Joy", "happy", {{{Target::MouthCornerUpLeft, 0.5f}, {Target::MouthCornerUpRight, 0.5f}}}},
    // Angry is the frown: both brow frowns (LBI/RBI, AU4), the mean.
    {"Angry", "angry", {{{Target::BrowFrownLeft, 0.5f}, {Target::BrowFrownRight, 0.5f}}}},
    // Sorrow is the corners turned down (AU15), the mean of the two sides.
    {"Sorrow",
     "sad",
     {{{Target::MouthCornerDownLeft, 0.5f}, {Target::MouthCornerDownRight, 0.5f}}}},
    // Fun (a playful grin with open eyes) has no AU of its own in Table I: 0,
    // so that Joy alone carries the smile and the two never add up.
    {"Fun", "relaxed", {{{Target::JawOpen, 0.f}, {Target::JawOpen, 0.f}}}},
    // Viseme A: the jaw drop (CJV, AU26/27).
    {"A", "aa", {{{Target::JawOpen, 1.f}, {Target::JawOpen, 0.f}}}},
    // Viseme I: the lips spread wide (DCH>0, AU20).
    {"I", "ih", {{{Target::MouthStretch, 1.f}, {Target::MouthStretch, 0.f}}}},
    // Viseme U: the lips rounded forward (DCH<0, AU18).
    {"U", "ou", {{{Target::MouthPucker, 1.f}, {Target::MouthPucker, 0.f}}}},
    // Viseme E: half open and spread; the upper lip raiser (CLV, AU10) opens it.
    {"E", "ee", {{{Target::MouthStretch, 0.5f}, {Target::UpperLipRaise, 0.5f}}}},
    // Viseme O: rounded and open, half pucker and half jaw drop.
    {"O", "oh", {{{Target::MouthPucker, 0.5f}, {Target::JawOpen, 0.5f}}}},
}};

using VrmWeights = std::array<float, kVrmPresetCount>;

// Each preset's sum of terms, clamped to [0, 1]. No allocation.
VrmWeights vrmWeights(const TargetWeights& weights);

}  // namespace mien::rig
