#include "rig/rig.h"

#include <algorithm>

namespace mien::rig {

std::optional<Target> targetFromName(std::string_view n) {
  for (std::size_t i = 0; i < kTargetCount; ++i) {
    if (kTargetNames[i] == n) return static_cast<Target>(i);
  }
  return std::nullopt;
}

TargetWeights targetWeights(const AuValues& au) {
  TargetWeights w{};
  for (std::size_t i = 0; i < kTargetCount; ++i) {
    const TargetDrive d = kTargetDrives[i];
    w[i] = std::clamp(d.sign * au[index(d.au)], 0.f, 1.f);
  }
  return w;
}

AuValues auValues(const AuFrame& frame) {
  AuValues v{};
  for (std::size_t i = 0; i < kAuCount; ++i) v[i] = frame.au[i].toFloat();
  return v;
}

AuValues mirrored(const AuValues& au) {
  AuValues m = au;
  for (auto [l, r] : {std::pair{Au::LBV, Au::RBV}, std::pair{Au::LBI, Au::RBI},
                      std::pair{Au::LEC, Au::REC}, std::pair{Au::LCV, Au::RCV}}) {
    std::swap(m[index(l)], m[index(r)]);
  }
  return m;
}

}  // namespace mien::rig
