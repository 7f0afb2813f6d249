#include "render/puppet.h"

#include <stdexcept>

namespace mien::render {

Puppet::Puppet(avatar::Avatar avatar, rig::ArkitMap arkit)
    : avatar_(std::move(avatar)),
      arkit_(std::move(arkit)),
      binding_(avatar_.targetNames),
      expressions_(avatar_.expressions),
      weights_(avatar_.targetNames.size(), 0.f) {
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
  if (!expressions_.empty()) expressions_.apply(w, a, weights_);
  return weights_;
}

std::span<const float> Puppet::weights(const rig::AuValues& au) {
  return weights(rig::targetWeights(au));
}

}  // namespace mien::render
