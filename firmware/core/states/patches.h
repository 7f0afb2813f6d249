#pragma once
// Patch extraction (§7.1.1, Figure 3(b)): square grey patches cropped from the
// frame in a face frame set by the eye line, so that a patch is the same under
// head roll and scale. Face-frame coordinates (a, b) are in units of the
// interocular distance D: a along the line from the person's right eye centre
// to their left eye centre, b perpendicular to it, down the face; (0, 0) is
// the midpoint of the two eye centres (means of landmarks 36-41 and 42-47).

#include <array>
#include <cstdint>
#include <span>

#include "fixed/q.h"
#include "image/grey_view.h"
#include "image/landmarks.h"

namespace mien::states {

// Face-frame units: Q3_12 = [-8, 8) interocular distances, LSB 2.4e-4 D.
using FaceQ = fixed::Q<3, 12>;

enum class Region : uint8_t { Face = 0, Brows = 1, EyeRight = 2, EyeLeft = 3, Mouth = 4 };
inline constexpr int kRegionCount = 5;
inline constexpr int kMaxPatchSize = 44;
inline constexpr int kMaxPatchPixels = kMaxPatchSize * kMaxPatchSize;

// Where a region's centre is measured from.
enum class Anchor : uint8_t {
  EyeMidpoint = 0,  // (0, 0)
  NoseBase = 1,     // (0, b of landmark 33): the mouth follows the nose, not the eyes
};

struct RegionSpec {
  Region region = Region::Face;
  Anchor anchor = Anchor::EyeMidpoint;
  uint8_t size = 30;                 // output patch is size x size pixels
  uint8_t grid = 5;                  // LBP grid cells per side
  FaceQ centreA{0.0}, centreB{0.0};  // centre relative to the anchor
  FaceQ side{1.0};                   // side of the square, face-frame units
  // The person's left eye is cropped mirrored (and flipped back to look
  // like a right eye) so that one eye classifier serves both.
  bool mirrored = false;

  friend bool operator==(const RegionSpec&, const RegionSpec&) = default;
};

// The default layout (whole face 44x44 with a 6x6 grid, the rest 30x30 with
// 5x5, as §7.1.1). Sides are chosen so a wide smile or a raised brow stays
// inside its patch.
std::array<RegionSpec, kRegionCount> defaultRegions();

// The eye-line face frame of one set of landmarks, in Q15_16 pixels.
struct FaceFrame {
  fixed::Q15_16 ox, oy;       // eye midpoint
  fixed::Q15_16 dx, dy;       // right eye centre -> left eye centre (length D)
  fixed::Q15_16 interocular;  // D, pixels
  FaceQ noseBaseB;            // b of landmark 33
};

FaceFrame faceFrame(const Landmarks68& landmarks);

// Face-frame coordinates of every landmark (Q3_12 of D); mirrored swaps the
// person's sides (iBUG flip permutation) and negates a.
using FacePoints = std::array<fixed::Vec2<FaceQ>, kLandmarks>;
FacePoints facePoints(const Landmarks68& landmarks, const FaceFrame& frame, bool mirrored);

// iBUG 68-point left/right permutation: index of the same point on the
// other side of the face.
const std::array<uint8_t, kLandmarks>& mirrorPermutation();

// Faces whose eyes are closer than this (pixels) are too small for a patch.
inline constexpr int kMinInterocularPixels = 12;

// At most k x k sub-samples per patch pixel. 2 rather than 4: a large face
// (k = 4 would be 16 bilinear samples per pixel) is then sampled at every
// other source pixel, which keeps the state stage a small part of the
// per-frame budget; trained and measured with this value.
inline constexpr int kMaxSubsamples = 2;

// Crops one region into out (size*size bytes, row-major), bilinear with
// k x k sub-samples per output pixel (k = round(source pixels per output
// pixel), 1..kMaxSubsamples) so that a large face is area-averaged. Returns
// false, leaving out unspecified, when the face is too small or any part of
// the region falls outside the frame. Positions Q.32 pixels in int64 (per-axis
// terms computed once, then only added), bilinear weights 8 bits, sums in
// uint32, one rounding per output pixel.
bool extractPatch(const GreyView& frame, const FaceFrame& face, const RegionSpec& spec,
                  std::span<uint8_t> out);
// Whether extractPatch would crop the region (the face large enough, every
// sample inside the frame), without sampling it.
bool patchFits(const GreyView& frame, const FaceFrame& face, const RegionSpec& spec);

// In-place histogram equalisation (the usual cdf mapping, as OpenCV's
// equalizeHist): lut[v] = round((cdf(v) - cdf_min) * 255 / (n - cdf_min)).
// A flat patch is left as is.
void equaliseHistogram(std::span<uint8_t> pixels);

// Grey patch that a StateRecogniser sees for one region: cropped, then
// equalised. Returns false as extractPatch does.
bool makePatch(const GreyView& frame, const FaceFrame& face, const RegionSpec& spec,
               std::span<uint8_t> out);

}  // namespace mien::states
