#include "track/ert_predictor.h"

#include <algorithm>
#include <utility>

namespace mien::track {

namespace {

// Leaves are prefetched this many trees ahead of the one being added: more
// is no faster, fewer leaves the loads waiting (measured on the bench).
constexpr int kPrefetchTrees = 4;
// The same in the runs of addLeafRun, whose first pass over a run reads
// only the start of each leaf (40 or 72 of its 136 values).
constexpr int kPrefetchRun = 8;
// The tree depth of dlib's 68-point model, walked with the depth known when
// compiling (treeLeaves<kTrees, kDepth>); other depths take the general walk.
constexpr int kModelDepth = 4;

}  // namespace

ErtPredictor::ErtPredictor(LandmarkModel model)
    : model_(std::move(model)),
      mean_(model_.meanShape.size()),
      shape_(model_.meanShape.size()),
      unitAt_(size_t(model_.featuresPerLevel)),
      pixelAt_(size_t(model_.featuresPerLevel)),
      pixels_(size_t(model_.featuresPerLevel)),
      leafIndex_(size_t(model_.treesPerLevel)),
      buckets_(size_t(kMaxLeafShift + 1) * size_t(model_.treesPerLevel)),
      leafSum_(model_.meanShape.size()) {
  for (size_t i = 0; i < mean_.size(); ++i) mean_[i] = model_.meanShape[i].raw();
  centredMean_ = CentredShape(mean_);
}

void ErtPredictor::samplePixels(const GreyView& frame, const PixelBox& box, int level,
                                Similarity t) {
  const LandmarkModel& m = model_;
  const GreyView g = frame;  // a local copy: nothing written below can alias it
  const size_t base = size_t(level) * m.featuresPerLevel;
  const uint8_t* anchors = &m.anchors[base];
  const UnitQ* deltas = &m.deltas[2 * base];
  const int n = m.featuresPerLevel;  // a local: the byte stores below could alias the model
  // The positions in the unit box, then in the frame, then all loads: a
  // tight loop of independent loads keeps many cache misses on the frame in
  // flight at once.
  WidePixelPos* unit = unitAt_.data();
  for (int i = 0; i < n; ++i) {
    const int k = anchors[i];
    const UnitPoint anchor{UnitQ::fromRaw(shape_[2 * k]), UnitQ::fromRaw(shape_[2 * k + 1])};
    unit[i] = featureInUnitBox(anchor, t, {deltas[2 * i], deltas[2 * i + 1]});
  }
  const UnitToPixels toPixels(box);
  const uint8_t** at = pixelAt_.data();
  for (int i = 0; i < n; ++i) at[i] = pixelAddressOrZero(g, toPixels.map(unit[i]));
  uint8_t* pixels = pixels_.data();
  for (int i = 0; i < n; ++i) pixels[i] = *at[i];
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
  if (m.depth == kModelDepth) {
    for (; j + kTreeBatch <= trees; j += kTreeBatch) {
      treeLeaves<kTreeBatch, kModelDepth>(m.treeSplits(firstTree + j), pixels_.data(),
                                          &leafIndex_[j]);
    }
  }
  for (; j + kTreeBatch <= trees; j += kTreeBatch) {
    treeLeaves<kTreeBatch>(m.treeSplits(firstTree + j), m.depth, pixels_.data(), &leafIndex_[j]);
  }
  for (; j < trees; ++j) {
    leafIndex_[j] = treeLeaf(m.treeSplits(firstTree + j), m.depth, pixels_.data());
  }
  // Each chosen leaf into its shift's bucket (most are 24, the finest:
  // docs/landmark-model.md), through a write cursor per bucket.
  std::array<const int16_t**, kMaxLeafShift + 1> cursor;
  for (int s = 0; s <= kMaxLeafShift; ++s)
    cursor[size_t(s)] = &buckets_[size_t(s) * m.treesPerLevel];
  for (j = 0; j < trees; ++j) {
    const int shift = m.leafShift(firstTree + j, leafIndex_[j]);
    *cursor[size_t(shift)]++ = m.treeLeaf(firstTree + j, leafIndex_[j]);
  }
  for (int s = 0; s <= kMaxLeafShift; ++s) {
    bucketCount_[size_t(s)] = int(cursor[size_t(s)] - &buckets_[size_t(s) * m.treesPerLevel]);
  }
}

void ErtPredictor::addLeaves() {
  const LandmarkModel& m = model_;
  const int values = 2 * m.parts;
  for (int shift = 0; shift <= kMaxLeafShift; ++shift) {
    const int n = bucketCount_[size_t(shift)];
    const int16_t* const* run = &buckets_[size_t(shift) * m.treesPerLevel];
    if (n == 0) continue;
    if (values == 2 * kLandmarks) {
      // The run in blocks that the 16-bit lanes can hold (addLeafRun).
      for (int j = 0; j < n; j += kMaxRunLeaves) {
        addLeafRun<2 * kLandmarks, kPrefetchRun>(shape_.data(), run + j,
                                                 std::min(kMaxRunLeaves, n - j), n - j, shift);
      }
      continue;
    }
    // Any other leaf length: the run's int32 sum, then one shift.
    for (int j = 0; j < n; ++j) {
      if (j + kPrefetchTrees < n) prefetchBytes(run[j + kPrefetchTrees], values * 2);
      accumulateLeaf(leafSum_.data(), run[j], values);
    }
    addLeafSum(shape_.data(), leafSum_.data(), values, shift);
  }
}

void ErtPredictor::predict(const GreyView& frame, const PixelBox& box, std::span<Landmark> out,
                           int treeLimit) {
  const LandmarkModel& m = model_;
  const int trees = treeLimit > 0 && treeLimit < m.treesPerLevel ? treeLimit : m.treesPerLevel;
  std::copy(mean_.begin(), mean_.end(), shape_.begin());
  for (int level = 0; level < m.levels; ++level) {
    // Feature pixels are placed relative to the current shape: the mean
    // shape's offsets turned and scaled by the similarity mean -> current.
    samplePixels(frame, box, level, similarityBetween(centredMean_, shape_));
    // Walk every tree of the level first, then add the leaves: the leaf
    // loads are independent of each other and are prefetched a few trees
    // ahead (the leaves, 32 MB, do not fit the inner caches; the walk is
    // cheap). Prefetching during the walk instead stalls the walk.
    chooseLeaves(level, trees);
    // Each shift's leaves summed, then the sum shifted into the shape once:
    // the same integers as adding every shifted leaf to the shape, with no
    // shift per leaf (ert_kernels.h: addLeafRun for 68 landmarks, else
    // accumulateLeaf and addLeafSum).
    addLeaves();
  }
  const size_t n = std::min(out.size(), size_t(m.parts));
  for (size_t i = 0; i < n; ++i) {
    out[i] = unitToPixel({UnitQ::fromRaw(shape_[2 * i]), UnitQ::fromRaw(shape_[2 * i + 1])}, box);
  }
}

}  // namespace mien::track
