#include "rig/vrm_presets.h"

namespace mien::rig {

VrmWeights vrmWeights(const TargetWeights& w) {
  VrmWeights out{};
  for (std::size_t i = 0; i < kVrmPresetCount; ++i) {
    float s = 0;
    for (const VrmTerm& t : kVrmPresets[i].terms) s += t.coefficient * w[index(t.target)];
    out[i] = s < 0 ? 0 : (s > 1 ? 1 : s);
  }
  return out;
}

}  // namespace mien::rig
