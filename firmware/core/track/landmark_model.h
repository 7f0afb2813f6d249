#pragma once
// The core's landmark model: an ensemble of regression trees (Kazemi and
// Sullivan's cascade, as dlib trains it) in integer form. The file format is
// written down in docs/landmark-model.md; tools/landmark_model converts dlib's
// float model into it at build time. Loading throws std::runtime_error with
// one line naming the file; it is not on the per-frame path.

#include <cstddef>
#include <cstdint>
#include <memory_resource>
#include <span>
#include <string>
#include <vector>

#include "fixed/q.h"

namespace mien::track {

// Coordinates normalised to the face box (0 = left/top corner, 1 = right/bottom
// corner), as dlib's model stores its mean shape, pixel offsets and leaves:
// [-128, 128), LSB 6.0e-8 (about 1e-5 px for a 200 px box).
using UnitQ = fixed::Q<7, 24>;
inline constexpr int kUnitFractionBits = UnitQ::kFractionBits;

// One split of a tree: go to the left child when the feature pixel difference
// pixels[idx1] - pixels[idx2] (an integer in [-255, 255]) exceeds thresh.
// dlib's float threshold t becomes floor(t): for an integer difference d,
// d > t <=> d > floor(t), so the decision is exact.
struct SplitFeature {
  uint16_t idx1 = 0;
  uint16_t idx2 = 0;
  int16_t thresh = 0;
};

struct LandmarkModel {
  LandmarkModel() = default;
  // Places the leaf array (32 MB for dlib's model, read at random every
  // frame) in `leafMemory`, which must outlive the model: the app backs it
  // with huge pages (firmware/app/huge_page_memory.h), which the std-only core
  // cannot ask for. Moving the model keeps the leaves where they are; a copy,
  // or moving into an existing model, puts them in the default resource.
  explicit LandmarkModel(std::pmr::memory_resource* leafMemory) : leaves(leafMemory) {}

  int parts = 0;             // landmarks (68)
  int levels = 0;            // cascade levels (dlib: 15)
  int treesPerLevel = 0;     // (500)
  int featuresPerLevel = 0;  // feature pixels sampled per level (500)
  int depth = 0;             // splits on every root-to-leaf path (4)

  std::vector<UnitQ> meanShape;  // 2 * parts, x then y per landmark
  // Feature pixels, per level: the landmark each is anchored to and its offset
  // from it in the mean shape (rotated and scaled with the current shape).
  std::vector<uint8_t> anchors;      // levels * featuresPerLevel
  std::vector<UnitQ> deltas;         // levels * featuresPerLevel * 2
  std::vector<SplitFeature> splits;  // levels * treesPerLevel * splitsPerTree()
  // Leaves are block-scaled int16: value = raw * 2^-shift of that leaf, with
  // the shift (0..24) chosen per leaf as the largest that fits its biggest
  // value, so the error is at most 2^-(shift+1) per value. (One shift per
  // tree was 3x worse against dlib: early trees' leaves differ in size.)
  std::vector<uint8_t> leafShifts;   // levels * treesPerLevel * leavesPerTree()
  std::pmr::vector<int16_t> leaves;  // levels * treesPerLevel * leavesPerTree() * 2 * parts

  int splitsPerTree() const { return (1 << depth) - 1; }
  int leavesPerTree() const { return 1 << depth; }
  size_t treeCount() const { return size_t(levels) * size_t(treesPerLevel); }
  // Tree t (0 .. treeCount()-1, level-major).
  const SplitFeature* treeSplits(size_t t) const { return &splits[t * size_t(splitsPerTree())]; }
  int leafShift(size_t t, int leaf) const {
    return leafShifts[t * size_t(leavesPerTree()) + size_t(leaf)];
  }
  const int16_t* treeLeaf(size_t t, int leaf) const {
    return &leaves[(t * size_t(leavesPerTree()) + size_t(leaf)) * 2 * size_t(parts)];
  }
};

// Limits the parser enforces (a model outside them is refused).
inline constexpr int kMaxParts = 255;
inline constexpr int kMaxLevels = 64;
inline constexpr int kMaxTreesPerLevel = 4096;
inline constexpr int kMaxFeaturesPerLevel = 4096;
inline constexpr int kMaxDepth = 8;
inline constexpr int kMaxLeafShift = kUnitFractionBits;
// Mean shape and offsets stay within this many box widths of the box.
inline constexpr int kMaxUnitMagnitude = 16;

// The file's bytes (see docs/landmark-model.md); the last 4 are a CRC-32 of
// the rest. Throws std::runtime_error("landmark model <name>: <why>") on a
// truncated, altered or inconsistent file. The leaves are allocated from
// `leafMemory` (see LandmarkModel(leafMemory)); the default is operator new.
LandmarkModel parseLandmarkModel(
    std::span<const uint8_t> bytes, const std::string& name,
    std::pmr::memory_resource* leafMemory = std::pmr::get_default_resource());
LandmarkModel loadLandmarkModel(const std::string& path, std::pmr::memory_resource* leafMemory =
                                                             std::pmr::get_default_resource());
// The inverse of parseLandmarkModel (the converter and tests write with it).
std::vector<uint8_t> serializeLandmarkModel(const LandmarkModel& model);

}  // namespace mien::track
