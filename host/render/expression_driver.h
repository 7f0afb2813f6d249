#pragma once
// Drives a VRM avatar's expressions (avatar::Expression) from the rig:
// VRM's presets from rig::vrmWeights (rig/vrm_presets.h: blink per side,
// happy, angry, sad, relaxed, the five vowels), "blink" for both eyes closed
// together, "surprised" from raised brows with an open jaw, and in a
// "perfect sync" avatar (expressions named after ARKit's 52 blendshapes)
// those from the ARKit mapping instead of the presets. Then VRM's rules:
// isBinary expressions snap to 0 or 1 at 0.5, and an expression that is on
// blocks or blends down the blink, look and mouth expressions by its
// override settings. Finally each morph target's weight is the sum of its
// binds, clamped to [0, 1]. docs/avatars.md has the table. Built once at
// load; apply() does not allocate.

#include <cstddef>
#include <span>
#include <vector>

#include "avatar/avatar.h"
#include "rig/arkit_map.h"
#include "rig/rig.h"

namespace mien::render {

class ExpressionDriver {
 public:
  // Left and right are the person's own (the avatar copies the person side
  // for side); an avatar that acts as a mirror gets mirrored AUs
  // (rig::mirrored), which swap everything downstream at once.
  explicit ExpressionDriver(const std::vector<avatar::Expression>& expressions);

  bool empty() const { return exprs_.empty(); }
  // Expressions that mien drives and that move a morph target or a texture
  // (not neutral, look or an unknown custom one, nor one that binds nothing).
  std::size_t driven() const { return driven_; }
  bool perfectSync() const { return perfectSync_; }

  // Adds the expressions' target weights into `targets` (one per avatar
  // target; the caller's other sources may already be in it) and clamps
  // every touched target to [0, 1].
  void apply(const rig::TargetWeights& rig, const rig::ArkitWeights& arkit,
             std::span<float> targets);

  // The weight each expression got in the last apply() (after the rules).
  std::span<const float> expressionWeights() const { return weights_; }

 private:
  enum class Source {
    None,    // neutral, look*, unknown custom: 0
    Preset,  // rig::kVrmPresets[index]
    Blink,   // both eyes: the smaller closure
    Surprised,
    Arkit,  // rig::kArkitNames[index] (perfect sync)
  };
  enum class Group { Other, Blink, LookAt, Mouth };
  struct Expr {
    const avatar::Expression* e;
    Source source = Source::None;
    std::size_t index = 0;
    Group group = Group::Other;
  };
  std::vector<Expr> exprs_;
  std::vector<float> weights_;
  std::size_t driven_ = 0;
  bool perfectSync_ = false;
  bool splitBlink_ = false;  // blink, blinkLeft and blinkRight all present
};

}  // namespace mien::render
