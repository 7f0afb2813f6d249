#include "states/state_recogniser.h"

#include <algorithm>
#include <stdexcept>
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
  if (options_.mode == StateMode::Personal) {
    if (!model_.hasPerson) {
      throw std::invalid_argument(
          "the state model has no person-relative stage (train it with tools/states/train.py)");
    }
    neutral_ = NeutralModel(model_.person.neutralPrior, model_.person.neutral);
    // The face region's texture (the asymmetry SVM's slots) reaches a state
    // only through the fused asymmetry score, which the tilt rule replaces,
    // or through another fused score that weighs those slots.
    bool weighed = false;
    for (int c = 0; c < kClassifierCount; ++c) {
      if (Classifier(c) == Classifier::Asymmetry) continue;
      for (const FusionScore& f : model_.person.fused[size_t(c)].scores) {
        for (int k = int(TextureSlot::AsymmetryRight); k <= int(TextureSlot::AsymmetryLeft); ++k)
          weighed = weighed || f.weights[size_t(k)] != 0;
      }
    }
    faceTextureUnused_ = options_.asymmetryTiltQ8 > 0 && !options_.allTexture && !weighed;
  }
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

void StateRecogniser::forgetPerson() {
  reset();
  neutral_.reset();
  identity_.reset();
}

void StateRecogniser::noFace() {
  if (framesWithoutFace_ == 0) {
    reset();
    identity_.lost();
  }
  if (++framesWithoutFace_ == options_.forgetPersonFrames) {
    neutral_.reset();
    identity_.reset();
  }
}

void StateRecogniser::calibrateNeutral(int frames) {
  if (options_.mode == StateMode::Personal) neutral_.calibrate(frames);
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
  const std::span<const int16_t> features = patchFeatures(spec, patch, geo);
  TemplateSet::States decided{};
  bool confident = true;
  for (int i = 0; i < rs.count; ++i) {
    const ClassifierModel& cm = model_.classifier(rs.classifiers[i]);
    const size_t state = size_t(rs.states[i]);
    std::array<ProbQ, 3>& probs = out.probs[state];
    const std::span<ProbQ> p(probs.data(), size_t(cm.classCount));
    cm.probabilities(features, p);
    const int c = decide(rs.states[i], p);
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

int StateRecogniser::decide(StateId id, std::span<ProbQ> p) {
  const size_t state = size_t(id);
  if (options_.mode == StateMode::Classifiers) return argmaxState(p);
  if (options_.prior == StatePrior::Filtered) {
    return filterState(p, std::span<ProbQ>(belief_[state].data(), p.size()),
                       options_.keepProbability);
  }
  return mapState(p, previous_[state], options_.keepProbability);
}

std::span<const int16_t> StateRecogniser::patchFeatures(const RegionSpec& spec,
                                                        std::span<const uint8_t> patch,
                                                        const GeoFeatures& geo) {
  // LBP grid histograms of the patch, then the geometric measures.
  const int lbpCount = lbpFeatureCount(spec.grid);
  const std::span<int16_t> out(features_.data(), size_t(lbpCount + kGeoCount));
  lbpGridHistogram(patch, spec.size, spec.grid, out);
  std::copy(geo.begin(), geo.end(), out.begin() + lbpCount);
  return out;
}

namespace {

// Where a classifier's SVM arguments go among the texture slots (the eye's:
// the person's right eye; the left eye's go to EyeOther).
TextureSlot firstSlot(Classifier c) {
  switch (c) {
    case Classifier::Brow:
      return TextureSlot::Brow;
    case Classifier::Eye:
      return TextureSlot::EyeOwn;
    case Classifier::MouthEmotion:
      return TextureSlot::EmotionDown;
    case Classifier::MouthShape:
      return TextureSlot::ShapePouty;
    case Classifier::MouthClosed:
      return TextureSlot::MouthClosed;
    case Classifier::Asymmetry:
      return TextureSlot::AsymmetryRight;
  }
  return TextureSlot::Brow;
}

bool belowGate(const std::array<ProbQ, 3>& p, int classCount, ProbQ gate) {
  // Binary: class 1 is the expression; three classes: -1 and 1 are.
  if (classCount == 2) return p[1] < gate;
  return p[0] < gate && p[2] < gate;
}

}  // namespace

StateOutput StateRecogniser::processPersonal(const GreyView& frame, const Landmarks68& landmarks) {
  StateOutput out;
  PersonFrame& pf = person_;
  pf = {};
  const FaceFrame face = faceFrame(landmarks);
  const FacePoints points = facePoints(landmarks, face, false);
  // Another person after a loss starts from the population's neutral face.
  if (identity_.observe(identityMeasures(points)) == IdentityCheck::Verdict::Other) {
    neutral_.reset();
    ++personChanges_;
  }
  pf.geo = geoFeatures(points);
  const GeoFeatures geoMirrored = mirrorGeo(pf.geo);
  // The classifiers' absolute evidence: SVM arguments and probabilities.
  std::array<std::array<ProbQ, 3>, kClassifierCount> absolute{};
  std::array<ProbQ, 3> leftEye{};
  std::array<int32_t, 3> z{};
  for (int r = 0; r < kRegionCount; ++r) {
    const Region region = Region(r);
    const RegionSpec& spec = model_.region(region);
    if (region == Region::Face && faceTextureUnused_) {
      // Its state (asymmetry) is valid when the patch would be cropped.
      if (patchFits(frame, face, spec)) pf.regionMask |= uint8_t(1u << r);
      continue;
    }
    const std::span<uint8_t> patch(patch_.data(), size_t(spec.size) * spec.size);
    if (!makePatch(frame, face, spec, patch)) continue;
    const std::span<const int16_t> features =
        patchFeatures(spec, patch, region == Region::EyeLeft ? geoMirrored : pf.geo);
    pf.regionMask |= uint8_t(1u << r);
    const RegionStates rs = statesOf(region);
    for (int i = 0; i < rs.count; ++i) {
      const Classifier c = rs.classifiers[i];
      const ClassifierModel& cm = model_.classifier(c);
      std::array<ProbQ, 3>& p = region == Region::EyeLeft ? leftEye : absolute[size_t(c)];
      cm.evaluate(features, z, std::span<ProbQ>(p.data(), size_t(cm.classCount)));
      const int slot = region == Region::EyeLeft ? int(TextureSlot::EyeOther) : int(firstSlot(c));
      for (size_t k = 0; k < cm.svms.size(); ++k) pf.texture[size_t(slot) + k] = z[k];
    }
  }
  // Gates: a part of the face goes into the neutral estimate only when the
  // classifiers see no expression there.
  const PersonModel& pm = model_.person;
  const ProbQ gate = pm.gateProbability;
  auto has = [&pf](Region r) { return (pf.regionMask >> int(r) & 1) != 0; };
  const bool rightOpen =
      has(Region::EyeRight) && belowGate(absolute[size_t(Classifier::Eye)], 2, gate);
  const bool leftOpen = has(Region::EyeLeft) && belowGate(leftEye, 2, gate);
  if (rightOpen) pf.gateMask |= uint8_t(1u << int(NeutralGroup::RightEye));
  if (leftOpen) pf.gateMask |= uint8_t(1u << int(NeutralGroup::LeftEye));
  if (rightOpen && leftOpen) pf.gateMask |= uint8_t(1u << int(NeutralGroup::BothEyes));
  if (has(Region::Mouth) && belowGate(absolute[size_t(Classifier::MouthEmotion)], 3, gate) &&
      belowGate(absolute[size_t(Classifier::MouthShape)], 3, gate)) {
    pf.gateMask |= uint8_t(1u << int(NeutralGroup::Mouth));
  }
  if (has(Region::Brows) && belowGate(absolute[size_t(Classifier::Brow)], 2, gate)) {
    pf.gateMask |= uint8_t(1u << int(NeutralGroup::Brows));
  }
  pf.neutral = neutral_.estimate();  // judged against the estimate so far
  neutral_.update(pf.geo, pf.gateMask);

  // The fused features, as the person's right eye (and every other state)
  // reads them, then mirrored for the left eye.
  FusionFeatures x{};
  std::copy(pf.texture.begin(), pf.texture.end(), x.begin());
  for (int m = 0; m < kGeoCount; ++m) {
    x[size_t(kFusionGeoOffset + m)] = pf.geo[size_t(m)];
    x[size_t(kFusionRelativeOffset + m)] = int32_t(pf.geo[size_t(m)]) - pf.neutral[size_t(m)];
  }
  FusionFeatures xLeft = x;
  std::swap(xLeft[size_t(TextureSlot::EyeOwn)], xLeft[size_t(TextureSlot::EyeOther)]);
  const GeoFeatures neutralMirrored = mirrorGeo(pf.neutral);
  for (int m = 0; m < kGeoCount; ++m) {
    xLeft[size_t(kFusionGeoOffset + m)] = geoMirrored[size_t(m)];
    xLeft[size_t(kFusionRelativeOffset + m)] =
        int32_t(geoMirrored[size_t(m)]) - neutralMirrored[size_t(m)];
  }
  for (int s = 0; s < kStateCount; ++s) {
    const StateId id = StateId(s);
    const Region region = id == StateId::BrowFrown        ? Region::Brows
                          : id == StateId::EyeClosedLeft  ? Region::EyeLeft
                          : id == StateId::EyeClosedRight ? Region::EyeRight
                          : id == StateId::Asymmetry      ? Region::Face
                                                          : Region::Mouth;
    if (!has(region)) {
      previous_[size_t(s)] = -1;
      belief_[size_t(s)] = {};
      continue;
    }
    const Classifier c = id == StateId::BrowFrown ? Classifier::Brow
                         : id == StateId::EyeClosedLeft || id == StateId::EyeClosedRight
                             ? Classifier::Eye
                         : id == StateId::MouthEmotion ? Classifier::MouthEmotion
                         : id == StateId::MouthShape   ? Classifier::MouthShape
                         : id == StateId::MouthClosed  ? Classifier::MouthClosed
                                                       : Classifier::Asymmetry;
    const FusedClassifier& fc = pm.fused[size_t(c)];
    std::array<ProbQ, 3>& probs = out.probs[size_t(s)];
    if (id == StateId::Asymmetry && options_.asymmetryTiltQ8 > 0) {
      // Too few askew mouths were labelled (29 frames of 3 people) to train a
      // fused score; the corners' tilt against the person's own is the rule.
      // Its answer is a rule's, not a probability: half for the class it
      // chose, a quarter for each other, never sure enough to steer the fit
      // (on the clips, steering the corners by it gave the state-aware fit
      // more wrong expressions: 36.9 -> 40.2 % of the labelled frames).
      const int32_t tilt = x[size_t(kFusionRelativeOffset + int(Geo::CornerTilt))];
      const int32_t t = options_.asymmetryTiltQ8;
      const int cls = tilt > t ? 2 : tilt < -t ? 0 : 1;
      probs.fill(ProbQ(0.25));
      probs[size_t(cls)] = ProbQ(0.5);
      setState(id, cls, out);
      continue;
    }
    const std::span<ProbQ> p(probs.data(), size_t(fc.classCount));
    fc.probabilities(id == StateId::EyeClosedLeft ? xLeft : x, p);
    // No transition prior: the person's neutral face already steadies the
    // decision, and on the clips the prior (P_h 0.6) lost a third of the
    // pouts (docs/state-model.md).
    int cls = argmaxState(p);
    if (id == StateId::MouthEmotion && cls == 0 && p[0] <= options_.cornersDownProbability) {
      cls = 1;  // a weak "corners down" is a neutral mouth
    }
    setState(id, cls, out);
  }
  return out;
}

StateOutput StateRecogniser::process(const GreyView& frame, const Landmarks68& landmarks) {
  ++frameCount_;
  framesWithoutFace_ = 0;
  if (options_.mode == StateMode::Personal) return processPersonal(frame, landmarks);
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
