#pragma once
// The Candide-3 face model (eq. 5: g = g_mean + S·sigma + A·alpha) as read
// from its .wfm text file, plus the two mappings mien adds as data: the 11 AUs
// of Table I built from Candide's units, and the 68-landmark correspondence.
// Loading throws std::runtime_error naming the file and line; it is not on the
// per-frame path.

#include <array>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "fit/action_units.h"

namespace mien::fit {

struct Vec3f {
  float x = 0, y = 0, z = 0;
};

struct VertexDelta {
  int vertex;
  Vec3f delta;
};

// One animation or shape unit of the file: sparse per-vertex displacements.
struct ModelUnit {
  std::string name;  // "AUV5", "FAP31", or a shape unit's title ("Head height")
  std::vector<VertexDelta> deltas;
};

struct CandideModel {
  std::vector<Vec3f> vertices;
  std::vector<std::array<int, 3>> triangles;
  std::vector<ModelUnit> animationUnits;  // the file's AUVs then FAPs
  std::vector<ModelUnit> shapeUnits;

  const ModelUnit* findAnimationUnit(std::string_view name) const;
};

// Parses a .wfm file's text. sourceName is used in error messages only.
CandideModel parseCandide(std::string_view text, std::string_view sourceName);

// The 11 AUs as dense per-vertex displacement fields (one Vec3f per vertex).
struct AuBasis {
  std::array<std::vector<Vec3f>, kAuCount> au;
};

// Builds the AUs from a mapping text (config/candide3_aus.txt format).
AuBasis buildAuBasis(const CandideModel& model, std::string_view mapText,
                     std::string_view sourceName);

// One used landmark: dlib/iBUG index, Candide vertex, fitting weight.
struct LandmarkVertex {
  int landmark;
  int vertex;
  float weight;
};

inline constexpr int kLandmarkCount = 68;

// Parses config/candide3_landmarks.txt.
std::vector<LandmarkVertex> parseLandmarkMap(const CandideModel& model, std::string_view text,
                                             std::string_view sourceName);

// What the fit needs of a landmark map: every AU must move at least two of
// the mapped vertices by a tenth of its largest displacement or more, or it
// could not be fitted (a map cut short, a map for another model). Throws
// std::runtime_error naming the file and the first AU it leaves blind.
void checkLandmarkMapCoversAus(const AuBasis& aus, const std::vector<LandmarkVertex>& map,
                               std::string_view sourceName);

// Reads a whole file; throws with the path on failure.
std::string readTextFile(const std::string& path);

}  // namespace mien::fit
