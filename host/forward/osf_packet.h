#pragma once
// The per-face UDP packet of OpenSeeFace's facetracker.py (what VSeeFace and
// other OpenSeeFace receivers read on port 11573), filled from mien's own
// results. docs/forwarding.md lists each field and how it is derived; in
// short, the 2-D and 3-D points are the Candide-3 model posed with the
// frame's 11 AUs and head pose (neutral shape: the wire does not carry the
// shape units) and projected with the device's camera (its frame size and
// focal length, given to the forwarder: the wire does not carry them).
// Pose, points and features follow what facetracker.py itself sends, checked
// side by side on the same frames (tests/e2e/test_osf_reference.py).
//
// Layout (1785 bytes, little-endian, written field by field):
//   f64 time, i32 id, f32 width, f32 height, f32 right eye open, f32 left eye
//   open, u8 got 3-D, f32 fit error, f32 quaternion[4], f32 euler[3] (deg),
//   f32 translation[3], f32 confidence[68], f32 points[68][2], f32
//   points3d[70][3], f32 features[14].

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "fit/candide_model.h"
#include "wire/au_frame.h"

namespace mien::forward {

inline constexpr std::size_t kOsfPacketSize = 1785;
inline constexpr uint16_t kOsfDefaultPort = 11573;

// Byte offsets of the fields.
namespace osf_offset {
inline constexpr std::size_t kTime = 0;
inline constexpr std::size_t kId = 8;
inline constexpr std::size_t kWidth = 12;
inline constexpr std::size_t kHeight = 16;
inline constexpr std::size_t kRightEyeOpen = 20;
inline constexpr std::size_t kLeftEyeOpen = 24;
inline constexpr std::size_t kGot3d = 28;
inline constexpr std::size_t kFitError = 29;
inline constexpr std::size_t kQuaternion = 33;
inline constexpr std::size_t kEuler = 49;
inline constexpr std::size_t kTranslation = 61;
inline constexpr std::size_t kConfidence = 73;
inline constexpr std::size_t kPoints = kConfidence + 68 * 4;   // 345
inline constexpr std::size_t kPoints3d = kPoints + 68 * 8;     // 889
inline constexpr std::size_t kFeatures = kPoints3d + 70 * 12;  // 1729
}  // namespace osf_offset
static_assert(osf_offset::kFeatures + 14 * 4 == kOsfPacketSize);

// OpenSeeFace's 14 features, in its packet order.
enum class OsfFeature : int {
  EyeLeft = 0,
  EyeRight,
  EyebrowSteepnessLeft,
  EyebrowUpDownLeft,
  EyebrowQuirkLeft,
  EyebrowSteepnessRight,
  EyebrowUpDownRight,
  EyebrowQuirkRight,
  MouthCornerUpDownLeft,
  MouthCornerInOutLeft,
  MouthCornerUpDownRight,
  MouthCornerInOutRight,
  MouthOpen,
  MouthWide,
};
inline constexpr std::size_t kOsfFeatureCount = 14;

// OpenSeeFace numbers its 66 face points like iBUG/dlib's 68 except at the
// mouth (its 58 and 62 are the corners, 59-61 and 63-65 the inner lips); this
// is the dlib index of each of its points.
inline constexpr std::array<int, 66> kOsfToDlib = {
    0,  1,  2,  3,  4,  5,  6,  7,  8,  9,  10, 11, 12, 13, 14, 15, 16, 17, 18, 19, 20, 21,
    22, 23, 24, 25, 26, 27, 28, 29, 30, 31, 32, 33, 34, 35, 36, 37, 38, 39, 40, 41, 42, 43,
    44, 45, 46, 47, 49, 50, 51, 52, 53, 55, 56, 57, 58, 59, 48, 61, 62, 63, 54, 65, 66, 67};

// The camera the points are projected with: the device's frame size and
// focal length (`--forward osf:...?size=WxH&focal=PX`; focal 0 means the
// frame width, the device's default and OpenSeeFace's own camera matrix),
// principal point at the centre.
struct OsfCamera {
  int width = 640;
  int height = 480;
  double focal = 0;
  double focalPx() const { return focal > 0 ? focal : double(width); }
};

// OpenSeeFace's model (tracker.py's face_3d) against Candide-3's: a
// similarity fit of the two on the points its solvePnP uses (jaw ends, chin,
// nose: 0.916) and on all 46 mapped points (0.846), in its units per Candide
// unit. The first sets the translation's units (its distance comes from that
// fit: side by side, 4.61 of its units at 507 mm, 0.91 per 100 mm), the
// second the size of the 3-D points (it scales its points to its model).
inline constexpr double kOsfUnitsPerCandidePose = 0.916;
inline constexpr double kOsfUnitsPerCandidePoints = 0.846;

// The device's lost_error_ratio (config/mien-device.toml, its default): its
// confidence falls from 1 at a perfect fit to 0 at an RMS error of this
// fraction of the face box's diagonal, which is how the fit error is
// recovered from it.
inline constexpr double kOsfDeviceLostErrorRatio = 0.06;

// Every iBUG landmark as Candide-3 vertices with their AU displacements
// (Candide units), built once at start-up: the 46 mapped ones
// (config/candide3_landmarks.txt) and the 22 without a vertex as fixed
// blends of their mapped neighbours on the same contour.
class OsfFaceModel {
 public:
  OsfFaceModel(const fit::CandideModel& model, const fit::AuBasis& aus,
               const std::vector<fit::LandmarkVertex>& landmarks);
  // Loads config/candide3.wfm, candide3_aus.txt and candide3_landmarks.txt
  // from `configDir`; throws std::runtime_error naming the file.
  static OsfFaceModel load(const std::string& configDir);

  struct Point {
    bool mapped = false;  // a vertex of its own (else a blend of neighbours)
    fit::Vec3f mean;
    std::array<fit::Vec3f, kAuCount> au{};
  };
  const std::array<Point, fit::kLandmarkCount>& points() const { return points_; }

 private:
  std::array<Point, fit::kLandmarkCount> points_{};
};

// OpenSeeFace's features from the 11 AUs (docs/forwarding.md says why each).
std::array<float, kOsfFeatureCount> osfFeatures(const AuFrame& frame);

// Writes one packet with `timeSec` in its time field (the forwarder's clock,
// below). No allocation.
void encodeOsfPacket(const AuFrame& frame, const OsfFaceModel& model, const OsfCamera& camera,
                     double timeSec, std::span<uint8_t, kOsfPacketSize> out);

}  // namespace mien::forward
