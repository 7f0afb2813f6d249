#pragma once
// The ensemble-of-regression-trees landmark predictor in integer arithmetic:
// dlib's shape_predictor::operator() step for step (see ert_kernels.h), on an
// 8-bit grey view. Scratch space is sized at construction, so predict() does
// no heap allocation, no floating point and throws nothing.

#include <array>
#include <span>
#include <vector>

#include "image/grey_view.h"
#include "track/ert_kernels.h"
#include "track/landmark_model.h"

namespace mien::track {

class ErtPredictor {
 public:
  explicit ErtPredictor(LandmarkModel model);

  int parts() const { return model_.parts; }
  const LandmarkModel& model() const { return model_; }

  // The landmarks of the face in `box`, in image pixels; out.size() must be
  // parts() (extra entries are left alone, missing ones are not written).
  // Pixels outside the frame read as 0, as in dlib. trees > 0: only the first
  // `trees` trees of each level are walked (a cheaper, less exact cascade;
  // docs/landmark-model.md measures it); 0: all of them.
  void predict(const GreyView& frame, const PixelBox& box, std::span<Landmark> out, int trees = 0);

  std::span<const int32_t> meanShapeRaw() const { return mean_; }
  // The last prediction in unit-box coordinates, raw UnitQ (x, y per point).
  std::span<const int32_t> lastShapeRaw() const { return shape_; }

 private:
  // Trees walked side by side (treeLeaves): enough independent walks for the
  // CPU to overlap their loads (8 and 16 were best on the bench, 32 or a whole
  // level slower).
  static constexpr int kTreeBatch = 8;

  // The feature pixels of `level` into pixels_, placed by the similarity t.
  void samplePixels(const GreyView& frame, const PixelBox& box, int level, Similarity t);
  // Each of the first `trees` trees' leaf of `level` for pixels_, filed
  // under its shift in buckets_.
  void chooseLeaves(int level, int trees);
  // The chosen leaves added into the shape, a shift's bucket at a time.
  void addLeaves();

  LandmarkModel model_;
  std::vector<int32_t> mean_;            // raw UnitQ of model_.meanShape
  CentredShape centredMean_;             // mean_ centred: every level's similarity is from it
  std::vector<int32_t> shape_;           // raw UnitQ, the shape being regressed
  std::vector<WidePixelPos> unitAt_;     // each feature pixel of a level in the unit box,
  std::vector<const uint8_t*> pixelAt_;  // where it is read,
  std::vector<uint8_t> pixels_;          // its value
  std::vector<int> leafIndex_;           // the leaf each tree of a level chose
  // Per leaf shift (0..kMaxLeafShift), the chosen leaves of that shift in
  // the current level: bucketCount_[s] of them from buckets_[s * treesPerLevel].
  std::vector<const int16_t*> buckets_;
  std::array<int, kMaxLeafShift + 1> bucketCount_{};
  // A bucket's int32 sum, for leaf lengths other than 136; zero between
  // buckets (addLeafSum clears it).
  std::vector<int32_t> leafSum_;
};

}  // namespace mien::track
