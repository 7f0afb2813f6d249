// Fuzzes the avatar loader (host/avatar: glTF 2.0 through tinygltf, and the
// VRM 0.x / 1.0 expression readers) with arbitrary bytes: any input is
// either refused with one line (std::runtime_error) or gives an avatar whose
// indices are all valid: triangles within their primitive's vertices, every
// target's deltas as long as the vertices, every expression bind on a target.
#include <cstdint>
#include <cstdlib>
#include <stdexcept>
#include <string>

#include "avatar/avatar.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  try {
    const mien::avatar::Avatar a = mien::avatar::loadAvatarFromMemory(data, size, "fuzz.vrm");
    for (const auto& p : a.primitives) {
      const std::size_t n = p.positions.size();
      if (p.indices.size() % 3 != 0) std::abort();
      for (uint32_t i : p.indices) {
        if (i >= n) std::abort();
      }
      if (p.targetPositions.size() != a.targetNames.size()) std::abort();
      for (const auto& t : p.targetPositions) {
        if (!t.empty() && t.size() != n) std::abort();
      }
      if (p.texture >= int(a.images.size())) std::abort();
    }
    for (const auto& e : a.expressions) {
      for (const auto& b : e.binds) {
        if (b.target >= a.targetNames.size() || !(b.weight >= 0.f && b.weight <= 1.f)) {
          std::abort();
        }
      }
    }
  } catch (const std::runtime_error& e) {
    if (std::string(e.what()).find('\n') != std::string::npos) std::abort();
  }
  return 0;
}
