#pragma once
// The ensemble-of-regression-trees landmark predictor in integer arithmetic:
// dlib's shape_predictor::operator() step for step (see ert_kernels.h), on an
// 8-bit grey view. Scratch space is sized at construction, so predict() does
// no heap allocation, no floating point and throws nothing.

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
  // Each of the first `trees` trees' leaf of `level` for pixels_ into leaves_
  // and shifts_.
  void chooseLeaves(int level, int trees);
  // Adds the chosen leaves of the first `trees` trees into leafSums_, each
  // into its shift's sums; returns a bit per shift used. kValues: the leaf
  // length when known at compile time (2 * 68), or 0 for `values`.
  template <int kValues>
  uint32_t sumLeaves(int trees, int values);

  LandmarkModel model_;
  std::vector<int32_t> mean_;            // raw UnitQ of model_.meanShape
  std::vector<int32_t> shape_;           // raw UnitQ, the shape being regressed
  std::vector<const uint8_t*> pixelAt_;  // where each feature pixel of a level is read,
  std::vector<uint8_t> pixels_;          // its value
  std::vector<int> leafIndex_;           // the leaf each tree of a level chose,
  std::vector<const int16_t*> leaves_;   // its values
  std::vector<uint8_t> shifts_;          // and its scale
  // Per leaf shift (0..kMaxLeafShift), the sum of the raw leaves of that
  // shift chosen in the current level; zero between levels.
  std::vector<int32_t> leafSums_;
};

}  // namespace mien::track
