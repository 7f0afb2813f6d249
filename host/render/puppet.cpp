#include "render/puppet.h"

#include <algorithm>
#include <stdexcept>

namespace mien::render {

Puppet::Puppet(avatar::Avatar avatar, rig::ArkitMap arkit)
    : avatar_(std::move(avatar)),
      arkit_(std::move(arkit)),
      binding_(avatar_.targetNames),
      expressions_(avatar_.expressions),
      weights_(avatar_.targetNames.size(), 0.f) {
  // Each material's base transform (its primitives share it), and room for
  // every material a texture bind names.
  std::size_t materials = 0;
  for (const auto& p : avatar_.primitives)
    materials = std::max(materials, std::size_t(p.material + 1));
  for (const auto& e : avatar_.expressions) {
    for (const auto& t : e.textureBinds) materials = std::max(materials, t.material + 1);
  }
  baseUv_.assign(materials, glm::vec4(1.f, 1.f, 0.f, 0.f));
  for (const auto& p : avatar_.primitives) {
    if (p.material >= 0) baseUv_[std::size_t(p.material)] = p.uvTransform;
  }
  uv_ = baseUv_;
  if (binding_.rigBound() + binding_.arkitBound() + expressions_.driven() == 0) {
    if (!avatar_.vrm.empty()) {
      throw std::runtime_error("VRM " + avatar_.vrm + " avatar has " +
                               std::to_string(avatar_.expressions.size()) +
                               " expressions but none that mien drives with a morph target "
                               "(see docs/avatars.md)");
    }
    throw std::runtime_error("avatar has " + std::to_string(avatar_.targetNames.size()) +
                             " morph targets but none named after the rig's or ARKit's "
                             "blendshapes (see docs/avatars.md)");
  }
}

Puppet Puppet::load(const std::string& avatarPath, const std::string& arkitPath) {
  rig::ArkitMap arkit = rig::ArkitMap::load(arkitPath);
  avatar::Avatar a = avatar::loadAvatar(avatarPath);
  try {
    return Puppet(std::move(a), std::move(arkit));
  } catch (const std::exception& e) {
    throw std::runtime_error(avatarPath + ": " + e.what());
  }
}

std::span<const float> Puppet::weights(const rig::TargetWeights& w) {
  const rig::ArkitWeights a = arkit_.apply(w);
  binding_.apply(w, a, weights_);
  if (!expressions_.empty()) {
    expressions_.apply(w, a, weights_);
    std::copy(baseUv_.begin(), baseUv_.end(), uv_.begin());
    const auto ew = expressions_.expressionWeights();
    for (std::size_t i = 0; i < avatar_.expressions.size() && i < ew.size(); ++i) {
      for (const auto& t : avatar_.expressions[i].textureBinds) {
        uv_[t.material] += ew[i] * (t.transform - baseUv_[t.material]);
      }
    }
  }
  return weights_;
}

std::span<const float> Puppet::weights(const rig::AuValues& au) {
  return weights(rig::targetWeights(au));
}

}  // namespace mien::render
