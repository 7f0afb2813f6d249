#pragma once
// The human avatar: Candide-3 with the shape fitted to the astronaut photo's
// landmarks (the device's reference stages: cascade, dlib, Ceres direct fit),
// textured with the photo through texture coordinates from projecting each
// fitted vertex, and the rig's 16 targets from the AU basis (±).

#include <string>

#include "avatar/avatar.h"

namespace mien::tools {

struct HumanAvatarReport {
  double rmsErrorPx = 0;
  double lipShiftPx = 0;  // the farthest a lip vertex's fitted place was from its landmark
  int textureWidth = 0, textureHeight = 0;
};

// configDir holds candide3.wfm, candide3_aus.txt, candide3_landmarks.txt;
// photo is the colour image. Throws std::runtime_error with one line.
avatar::Avatar makeHumanAvatar(const std::string& configDir, const std::string& photo,
                               HumanAvatarReport& report);

}  // namespace mien::tools
