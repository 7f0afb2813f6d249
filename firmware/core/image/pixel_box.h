#pragma once
// The core's face box: integer pixel corners, both inclusive (dlib's
// rectangle). The tracker's unit box maps (0, 0) to (left, top) and (1, 1)
// to (right, bottom), so one unit is right - left pixels.

#include <cstdint>

namespace mien {

struct PixelBox {
  int32_t left = 0, top = 0, right = -1, bottom = -1;
  int32_t width() const { return right - left + 1; }
  int32_t height() const { return bottom - top + 1; }
  friend bool operator==(const PixelBox&, const PixelBox&) = default;
};

}  // namespace mien
