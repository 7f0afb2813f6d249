#include "rig/target_binding.h"

namespace mien::rig {

TargetBinding::TargetBinding(const std::vector<std::string>& names) {
  slots_.reserve(names.size());
  for (const std::string& n : names) {
    Slot s;
    if (const auto t = targetFromName(n)) {
      s = {Source::Rig, index(*t)};
      ++rigBound_;
    } else if (const auto a = arkitIndexOfTarget(n)) {
      s = {Source::Arkit, *a};
      ++arkitBound_;
    }
    slots_.push_back(s);
  }
}

void TargetBinding::apply(const TargetWeights& rigWeights, const ArkitWeights& arkitWeights,
                          std::span<float> out) const {
  for (std::size_t i = 0; i < slots_.size() && i < out.size(); ++i) {
    const Slot& s = slots_[i];
    out[i] = s.source == Source::Rig     ? rigWeights[s.index]
             : s.source == Source::Arkit ? arkitWeights[s.index]
                                         : 0.f;
  }
}

}  // namespace mien::rig
