#include "track/ert_predictor.h"

#include <algorithm>
#include <utility>

namespace mien::track {

namespace {

// Leaves are prefetched this many trees ahead of the one being added: more
// is no faster, fewer leaves the loads waiting (measured on the bench).
constexpr int kPrefetchTrees = 4;

// A hint only: without the builtin the loads simply are not prefetched.
inline void prefetch(const int16_t* p, int count) {
#if defined(__GNUC__)
  const char* c = reinterpret_cast<const char*>(p);
  for (int offset = 0; offset < count * 2; offset += 64) __builtin_prefetch(c + offset);
#else
  (void)p;
  (void)count;
#endif
}
// The same for a count known when compiling: the loop unrolls to its loads.
template <int kCount>
inline void prefetch(const int16_t* p) {
  prefetch(p, kCount);
}

}  // namespace

ErtPredictor::ErtPredictor(LandmarkModel model)
    : model_(std::move(model)),
      mean_(model_.meanShape.size()),
      shape_(model_.meanShape.size()),
      pixelAt_(size_t(model_.featuresPerLevel)),
      pixels_(size_t(model_.featuresPerLevel)),
      leafIndex_(size_t(model_.treesPerLevel)),
      leaves_(size_t(model_.treesPerLevel)),
      shifts_(size_t(model_.treesPerLevel)),
      leafSums_(size_t(kMaxLeafShift + 1) * model_.meanShape.size()) {
  for (size_t i = 0; i < mean_.size(); ++i) mean_[i] = model_.meanShape[i].raw();
}

void ErtPredictor::samplePixels(const GreyView& frame, const PixelBox& box, int level,
                                Similarity t) {
  const LandmarkModel& m = model_;
  const GreyView g = frame;  // a local copy: nothing written below can alias it
  const size_t base = size_t(level) * m.featuresPerLevel;
  const uint8_t* anchors = &m.anchors[base];
  const UnitQ* deltas = &m.deltas[2 * base];
  // All positions first, then all loads: a tight loop of independent loads
  // keeps many cache misses on the frame in flight at once.
  for (int i = 0; i < m.featuresPerLevel; ++i) {
    const int k = anchors[i];
    const UnitPoint anchor{UnitQ::fromRaw(shape_[2 * k]), UnitQ::fromRaw(shape_[2 * k + 1])};
    pixelAt_[i] = pixelAddressOrZero(
        g, featurePositionWide(anchor, t, {deltas[2 * i], deltas[2 * i + 1]}, box));
  }
  for (int i = 0; i < m.featuresPerLevel; ++i) pixels_[i] = *pixelAt_[i];
}

// GCC's straight-line vectoriser packs the eight side-by-side walks into
// vector lanes one element at a time, which costs more instructions than the
// scalar walks it replaces (aarch64: about a third more for the walk); the
// walks are left scalar. A hint only: other compilers ignore it.
#if defined(__GNUC__) && !defined(__clang__)
__attribute__((optimize("no-tree-slp-vectorize")))
#endif
void ErtPredictor::chooseLeaves(int level, int trees) {
  const LandmarkModel& m = model_;
  const size_t firstTree = size_t(level) * m.treesPerLevel;
  int j = 0;
  for (; j + kTreeBatch <= trees; j += kTreeBatch) {
    treeLeaves<kTreeBatch>(m.treeSplits(firstTree + j), m.depth, pixels_.data(), &leafIndex_[j]);
  }
  for (; j < trees; ++j) {
    leafIndex_[j] = treeLeaf(m.treeSplits(firstTree + j), m.depth, pixels_.data());
  }
  for (j = 0; j < trees; ++j) {
    leaves_[j] = m.treeLeaf(firstTree + j, leafIndex_[j]);
    shifts_[j] = uint8_t(m.leafShift(firstTree + j, leafIndex_[j]));
  }
}

template <int kValues>
uint32_t ErtPredictor::sumLeaves(int trees, int values) {
  uint32_t usedShifts = 0;
  for (int j = 0; j < trees; ++j) {
    int32_t* sum = &leafSums_[size_t(shifts_[j]) * values];
    if constexpr (kValues > 0) {
      if (j + kPrefetchTrees < trees) prefetch<kValues>(leaves_[j + kPrefetchTrees]);
      // Two neighbouring trees with the same shift go in together.
      if (j + 1 < trees && shifts_[j + 1] == shifts_[j]) {
        if (j + 1 + kPrefetchTrees < trees) prefetch<kValues>(leaves_[j + 1 + kPrefetchTrees]);
        accumulateLeafPair<kValues>(sum, leaves_[j], leaves_[j + 1]);
        usedShifts |= uint32_t{1} << shifts_[j];
        ++j;
        continue;
      }
      accumulateLeaf<kValues>(sum, leaves_[j]);
    } else {
      if (j + kPrefetchTrees < trees) prefetch(leaves_[j + kPrefetchTrees], values);
      accumulateLeaf(sum, leaves_[j], values);
    }
    usedShifts |= uint32_t{1} << shifts_[j];
  }
  return usedShifts;
}

void ErtPredictor::predict(const GreyView& frame, const PixelBox& box, std::span<Landmark> out,
                           int treeLimit) {
  const LandmarkModel& m = model_;
  const int values = 2 * m.parts;
  const int trees = treeLimit > 0 && treeLimit < m.treesPerLevel ? treeLimit : m.treesPerLevel;
  std::copy(mean_.begin(), mean_.end(), shape_.begin());
  for (int level = 0; level < m.levels; ++level) {
    // Feature pixels are placed relative to the current shape: the mean
    // shape's offsets turned and scaled by the similarity mean -> current.
    samplePixels(frame, box, level, similarityBetween(mean_, shape_));
    // Walk every tree of the level first, then add the leaves: the leaf
    // loads are independent of each other and are prefetched a few trees
    // ahead (the leaves, 32 MB, do not fit the inner caches; the walk is
    // cheap). Prefetching during the walk instead stalls the walk.
    chooseLeaves(level, trees);
    // Leaves summed per shift, then each sum shifted into the shape once
    // (ert_kernels.h, accumulateLeaf): the same integers as adding every
    // shifted leaf to the shape, with no shift per leaf.
    const uint32_t usedShifts = values == 2 * kLandmarks ? sumLeaves<2 * kLandmarks>(trees, values)
                                                         : sumLeaves<0>(trees, values);
    for (int shift = 0; shift <= kMaxLeafShift; ++shift) {
      if (usedShifts >> shift & 1) {
        addLeafSum(shape_.data(), &leafSums_[size_t(shift) * values], values, shift);
      }
    }
  }
  const size_t n = std::min(out.size(), size_t(m.parts));
  for (size_t i = 0; i < n; ++i) {
    out[i] = unitToPixel({UnitQ::fromRaw(shape_[2 * i]), UnitQ::fromRaw(shape_[2 * i + 1])}, box);
  }
}

}  // namespace mien::track
