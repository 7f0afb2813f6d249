#pragma once
// Float types shared by the reference stages of mien-device.

#include <array>
#include <cmath>

namespace mien::reference {

struct Point2f {
  float x = 0, y = 0;
};

// An axis-aligned face box in pixels.
struct FaceBox {
  float x = 0, y = 0, width = 0, height = 0;
  float diagonal() const { return std::sqrt(width * width + height * height); }
};

using Landmarks = std::array<Point2f, 68>;

}  // namespace mien::reference
