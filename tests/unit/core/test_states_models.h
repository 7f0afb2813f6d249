#pragma once
// Hand-made state models for the tests: every classifier with its class
// count and its SVMs, weights sized for its region's features, each SVM then
// filled by the test.

#include <cstddef>

#include "states/state_model.h"

namespace mien::states {

// fill(LinearSvm&, const ClassifierModel&, size_t svmIndex, int featureCount)
// sets the bias, shift, calibration and weights (already sized, all zero).
template <class Fill>
StateModel makeModel(Fill fill) {
  StateModel m;
  for (int c = 0; c < kClassifierCount; ++c) {
    ClassifierModel& cm = m.classifiers[size_t(c)];
    cm.id = Classifier(c);
    cm.classCount = classifierClassCount(cm.id);
    cm.svms.resize(cm.classCount == 2 ? 1 : size_t(cm.classCount));
    const int n = featureCount(m.region(classifierRegion(cm.id)));
    for (size_t s = 0; s < cm.svms.size(); ++s) {
      cm.svms[s].weights.assign(size_t(n), 0);
      fill(cm.svms[s], cm, s, n);
    }
  }
  return m;
}

}  // namespace mien::states
