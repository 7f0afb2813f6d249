#include "states/state_recogniser.h"

#include <algorithm>
#include <utility>

namespace mien::states {

namespace {

struct RegionStates {
  std::array<Classifier, kMaxTemplateStates> classifiers;
  std::array<StateId, kMaxTemplateStates> states;
  int count;
};

RegionStates statesOf(Region r) {
  switch (r) {
    case Region::Brows:
      return {{Classifier::Brow}, {StateId::BrowFrown}, 1};
    case Region::EyeRight:
      return {{Classifier::Eye}, {StateId::EyeClosedRight}, 1};
    case Region::EyeLeft:
      return {{Classifier::Eye}, {StateId::EyeClosedLeft}, 1};
    case Region::Mouth:
      return {{Classifier::MouthEmotion, Classifier::MouthShape, Classifier::MouthClosed},
              {StateId::MouthEmotion, StateId::MouthShape, StateId::MouthClosed},
              3};
    case Region::Face:
      return {{Classifier::Asymmetry}, {StateId::Asymmetry}, 1};
  }
  return {{}, {}, 0};
}

Tristate tristate(int classIndex) {
  return Tristate(int8_t(classIndex - 1));
}

}  // namespace

StateRecogniser::StateRecogniser(StateModel model, const StateOptions& options)
    : model_(std::move(model)), options_(options) {
  const int capacity = options_.mode == StateMode::Templates ? options_.templateCapacity : 0;
  for (int r = 0; r < kRegionCount; ++r) {
    const int n = model_.regions[r].size;
    templates_[r] =
        TemplateSet(n * n, capacity, options_.templateMaxMeanL1, options_.templateCheckFrames);
  }
  previous_.fill(-1);
}

void StateRecogniser::reset() {
  previous_.fill(-1);
  belief_ = {};
  for (TemplateSet& t : templates_) t.clear();
}

TemplateStats StateRecogniser::templateStats() const {
  TemplateStats total;
  for (const TemplateSet& t : templates_) total += t.stats();
  return total;
}

void StateRecogniser::setState(StateId id, int c, StateOutput& out) {
  FaceStates& s = out.states;
  switch (id) {
    case StateId::BrowFrown:
      s.browFrown = c == 1;
      break;
    case StateId::EyeClosedLeft:
      s.eyeClosedLeft = c == 1;
      break;
    case StateId::EyeClosedRight:
      s.eyeClosedRight = c == 1;
      break;
    case StateId::MouthEmotion:
      s.mouthEmotion = tristate(c);
      break;
    case StateId::MouthShape:
      s.mouthShape = tristate(c);
      break;
    case StateId::MouthClosed:
      s.mouthClosed = c == 1;
      break;
    case StateId::Asymmetry:
      s.asymmetry = tristate(c);
      break;
  }
  out.validMask |= uint8_t(1u << int(id));
  previous_[size_t(id)] = int8_t(c);
}

bool StateRecogniser::processRegion(Region region, const GreyView& frame, const FaceFrame& face,
                                    const GeoFeatures& geo, StateOutput& out) {
  const RegionSpec& spec = model_.region(region);
  const RegionStates rs = statesOf(region);
  const size_t pixels = size_t(spec.size) * spec.size;
  const std::span<uint8_t> patch(patch_.data(), pixels);
  if (!makePatch(frame, face, spec, patch)) {
    for (int i = 0; i < rs.count; ++i) {
      previous_[size_t(rs.states[i])] = -1;
      belief_[size_t(rs.states[i])] = {};
    }
    return false;
  }
  TemplateSet& templates = templates_[size_t(region)];
  const bool useTemplates = options_.mode == StateMode::Templates;
  TemplateMatch match;
  if (useTemplates) {
    match = templates.match(patch, frameCount_);
    if (match.index >= 0 && !match.due) {
      const TemplateSet::States& hit = templates.states(match.index);
      for (int i = 0; i < rs.count; ++i) {
        setState(rs.states[i], hit[i], out);
        out.templateMask |= uint8_t(1u << int(rs.states[i]));
        // A template's state counts as observed for sure.
        std::array<ProbQ, 3>& b = belief_[size_t(rs.states[i])];
        b = {};
        b[size_t(hit[i])] = ProbQ::fromRaw(kProbOne);
      }
      return true;
    }
  }
  // Features: LBP grid histograms of the patch, then the geometric measures.
  const int lbpCount = lbpFeatureCount(spec.grid);
  const std::span<int16_t> features(features_.data(), size_t(lbpCount + kGeoCount));
  lbpGridHistogram(patch, spec.size, spec.grid, features);
  std::copy(geo.begin(), geo.end(), features.begin() + lbpCount);

  TemplateSet::States decided{};
  bool confident = true;
  for (int i = 0; i < rs.count; ++i) {
    const ClassifierModel& cm = model_.classifier(rs.classifiers[i]);
    const size_t state = size_t(rs.states[i]);
    std::array<ProbQ, 3>& probs = out.probs[state];
    const std::span<ProbQ> p(probs.data(), size_t(cm.classCount));
    cm.probabilities(features, p);
    const int c =
        options_.mode == StateMode::Classifiers ? argmaxState(p)
        : options_.prior == StatePrior::Filtered
            ? filterState(p, std::span<ProbQ>(belief_[state].data(), size_t(cm.classCount)),
                          options_.keepProbability)
            : mapState(p, previous_[state], options_.keepProbability);
    setState(rs.states[i], c, out);
    decided[i] = int8_t(c);
    confident = confident && p[c] >= options_.templateAddProbability;
  }
  if (match.index >= 0) {  // a check of a template that was due
    if (decided == templates.states(match.index)) {
      templates.confirm(match.index, frameCount_);
      return true;
    }
    templates.refute(match.index);
  }
  if (useTemplates && confident) templates.add(patch, decided, frameCount_);
  return true;
}

StateOutput StateRecogniser::process(const GreyView& frame, const Landmarks68& landmarks) {
  ++frameCount_;
  StateOutput out;
  const FaceFrame face = faceFrame(landmarks);
  const GeoFeatures geo = geoFeatures(facePoints(landmarks, face, false));
  const GeoFeatures geoMirrored = geoFeatures(facePoints(landmarks, face, true));
  for (int r = 0; r < kRegionCount; ++r) {
    const Region region = Region(r);
    processRegion(region, frame, face, region == Region::EyeLeft ? geoMirrored : geo, out);
  }
  return out;
}

}  // namespace mien::states
