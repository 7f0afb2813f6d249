#pragma once
// An avatar with its rig binding: AUs in, the avatar's morph-target weights
// out (its own target order). Targets named after the rig's 16 take the rig
// weights, ARKit-named targets the ARKit mapping, and a VRM avatar's
// expressions drive the targets they bind (render/expression_driver.h);
// others stay at 0. The one place where AUs meet an avatar, for mien-host,
// the emulated camera and tools.

#include <span>
#include <string>
#include <vector>

#include "avatar/avatar.h"
#include "config/data_dir.h"
#include "render/expression_driver.h"
#include "rig/arkit_map.h"
#include "rig/rig.h"
#include "rig/target_binding.h"

namespace mien::render {

class Puppet {
 public:
  // Throws std::runtime_error (one line) when the avatar has no target the
  // rig or its expressions can drive: such a file would render a frozen face.
  Puppet(avatar::Avatar avatar, rig::ArkitMap arkit);

  // Loads the avatar and the ARKit mapping (DATA/rig/arkit.txt by default, config/data_dir.h).
  static Puppet load(const std::string& avatarPath,
                     const std::string& arkitPath = config::dataDir() + "/rig/arkit.txt");

  // No allocation; the span stays valid until the next call.
  std::span<const float> weights(const rig::AuValues& au);
  std::span<const float> weights(const rig::TargetWeights& rigWeights);
  // Per glTF material, its texture transform after the last weights() call
  // (DrawParams::uvTransforms): the base transform moved toward each VRM 1.0
  // textureTransformBind by its expression's weight, as UniVRM sums them.
  std::span<const glm::vec4> uvTransforms() const { return uv_; }

  const avatar::Avatar& avatar() const { return avatar_; }
  const rig::TargetBinding& binding() const { return binding_; }
  const rig::ArkitMap& arkit() const { return arkit_; }
  const ExpressionDriver& expressions() const { return expressions_; }

 private:
  avatar::Avatar avatar_;
  rig::ArkitMap arkit_;
  rig::TargetBinding binding_;
  ExpressionDriver expressions_;
  std::vector<glm::vec4> baseUv_, uv_;  // per glTF material
  std::vector<float> weights_;
};

}  // namespace mien::render
