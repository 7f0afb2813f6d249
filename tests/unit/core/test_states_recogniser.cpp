// The StateRecogniser stage on a synthetic face with a hand-made model whose
// eye classifier reads the eye aspect ratio: left/right, validity at the
// frame edge, the variants C1-C3, templates, and no heap use per frame.

#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <new>
#include <set>
#include <stdexcept>

#include "states/state_recogniser.h"
#include "unit/core/fnv1a.h"
#include "unit/core/test_states_face.h"
#include "unit/core/test_states_models.h"

// Counts allocations so that a test can check that process() makes none.
#include "unit/core/allocation_counter.h"

namespace mien::states {
namespace {

// Eye closed when EAR < 0.2: score = 256 * (0.2 - EAR) in Q7_8 units, so a
// real score of (0.2 - EAR) * 256 * 256 / 2^8; slope 1/16 per unit. Other
// classifiers: no weights, bias towards their neutral class.
StateModel handModel() {
  StateModel m = makeModel([](LinearSvm& svm, const ClassifierModel& cm, size_t s, int) {
    svm.calibration = {1 << 20, 0};  // z = score / 16
    // Binary: class 1 unlikely; tristate: class 0 (index 1) likely.
    svm.bias = (cm.classCount == 2 || s != 1) ? -16 * 256 * 4 : 16 * 256 * 4;
  });
  LinearSvm& eye = m.classifiers[size_t(Classifier::Eye)].svms[0];
  const int n = featureCount(m.region(Region::EyeRight));
  eye.weights[size_t(n - kGeoCount + int(Geo::EyeAspectRight))] = -256;
  eye.bias = 256 * 51;  // 0.2 * 256 = 51.2
  return m;
}

std::array<P, kLandmarks> closeLeftEye(std::array<P, kLandmarks> f) {
  for (int i : {43, 44, 46, 47}) f[size_t(i)].y = 0.0;  // lids meet: EAR 0
  return f;
}

// The canonical face's eye aspect ratio is 0.4 (lids +-0.1 on an eye 0.5
// wide). The person model's prior says 0.55, so a stranger's 0.4 first
// reads as half shut; its fused eye classifier says closed when the eye is
// more than 0.1 below the neutral estimate:
// score = -256 * (rel + 0.1 * 256) -> z = score / 4096.
StateModel personModel() {
  StateModel m = handModel();
  m.hasPerson = true;
  PersonModel& p = m.person;
  const Pose pose{240, 200, 70, 0.0};
  const Landmarks68 lm = landmarksAt(pose);
  p.neutralPrior = geoFeatures(facePoints(lm, faceFrame(lm), false));
  p.neutralPrior[size_t(Geo::EyeAspectRight)] = int16_t(std::lround(0.55 * 256));
  p.neutralPrior[size_t(Geo::EyeAspectLeft)] = int16_t(std::lround(0.55 * 256));
  for (int c = 0; c < kClassifierCount; ++c) {
    FusedClassifier& f = p.fused[size_t(c)];
    f.classCount = classifierClassCount(Classifier(c));
    for (int k = 0; k < 3; ++k) {
      FusionScore& s = f.scores[size_t(k)];
      s.calibration = {1 << 20, 0};  // z = score / 16
      s.bias = (f.classCount == 2 || k != 1) ? -16 * 256 * 4 : 16 * 256 * 4;
    }
  }
  FusionScore& eye = p.fused[size_t(Classifier::Eye)].scores[0];
  eye.calibration = {4096, 0};
  eye.weights[size_t(kFusionRelativeOffset + int(Geo::EyeAspectRight))] = -256;
  eye.bias = -256 * 26;
  return m;
}

TEST(StatesRecogniser, ReadsEachEyeOnItsOwnSide) {
  const Pose pose{240, 200, 70, 0.15};
  const Image img = render(pose, 480, 480);
  StateRecogniser rec(handModel(), StateOptions{StateMode::Classifiers});
  const StateOutput open = rec.process(img.view(), landmarksAt(pose));
  EXPECT_TRUE(open.allValid());
  EXPECT_FALSE(open.states.eyeClosedLeft);
  EXPECT_FALSE(open.states.eyeClosedRight);
  EXPECT_EQ(open.states.mouthEmotion, Tristate::Neutral);
  const StateOutput wink =
      rec.process(img.view(), landmarksAt(pose, closeLeftEye(canonicalFace())));
  EXPECT_TRUE(wink.states.eyeClosedLeft);  // landmarks 42-47: the person's left
  EXPECT_FALSE(wink.states.eyeClosedRight);
  const auto& p = wink.probs[size_t(StateId::EyeClosedLeft)];
  EXPECT_GT(p[1].raw(), 16000);
  EXPECT_EQ(p[0].raw() + p[1].raw(), 16384);
}

TEST(StatesRecogniser, PatchOffTheFrameGivesUnknownNotGarbage) {
  const Pose pose{240, 40, 70, 0.0};  // brows and face patch reach above the frame
  const Image img = render(pose, 480, 480);
  StateModel m = handModel();
  // A brow classifier that would say "frown" on anything it saw.
  m.classifiers[size_t(Classifier::Brow)].svms[0].bias = 1 << 20;
  StateRecogniser rec(m, StateOptions{StateMode::Prior});
  const StateOutput o = rec.process(img.view(), landmarksAt(pose));
  EXPECT_FALSE(o.valid(StateId::BrowFrown));
  EXPECT_FALSE(o.states.browFrown);
  EXPECT_FALSE(o.valid(StateId::Asymmetry));
  EXPECT_TRUE(o.valid(StateId::EyeClosedLeft));
  EXPECT_TRUE(o.valid(StateId::MouthClosed));
  EXPECT_FALSE(o.allValid());
  // A face too small for any patch: nothing valid.
  const Pose tiny{240, 200, 8, 0.0};
  const StateOutput none = rec.process(render(tiny, 480, 480).view(), landmarksAt(tiny));
  EXPECT_EQ(none.validMask, 0);
  EXPECT_EQ(none.states, FaceStates{});
}

TEST(StatesRecogniser, TemplatesAnswerARepeatedFace) {
  const Pose pose{240, 200, 70, 0.0};
  const Image img = render(pose, 480, 480);
  StateOptions opt;  // C3
  opt.templateAddProbability = ProbQ(0.9);
  StateRecogniser rec(handModel(), opt);
  const StateOutput first = rec.process(img.view(), landmarksAt(pose));
  EXPECT_EQ(first.templateMask, 0);
  EXPECT_EQ(rec.templateStats().misses, 5u);  // five patch regions
  EXPECT_EQ(rec.templateStats().added, 5u);   // all confident
  const StateOutput second = rec.process(img.view(), landmarksAt(pose));
  EXPECT_EQ(second.templateMask, (1u << kStateCount) - 1);
  EXPECT_EQ(second.states, first.states);
  EXPECT_EQ(rec.templateStats().hits, 5u);
  // A closed eye looks different (a dark lid where the eye was): the left
  // eye patch misses and is classified; the right eye still hits.
  Image winkImg = img;
  for (int y = 0; y < winkImg.h; ++y) {
    for (int x = 0; x < winkImg.w; ++x) {
      const P a = pose.toFace({double(x), double(y)});
      if (std::abs(a.x - 0.5) < 0.3 && std::abs(a.y) < 0.12) winkImg.px[size_t(y * img.w + x)] = 20;
    }
  }
  const uint64_t hitsBefore = rec.templateStats().hits;
  const StateOutput wink =
      rec.process(winkImg.view(), landmarksAt(pose, closeLeftEye(canonicalFace())));
  EXPECT_TRUE(wink.states.eyeClosedLeft);
  EXPECT_FALSE(wink.templateMask >> int(StateId::EyeClosedLeft) & 1);
  EXPECT_TRUE(wink.templateMask >> int(StateId::EyeClosedRight) & 1);
  EXPECT_GT(rec.templateStats().hits, hitsBefore);
  // After reset() nothing is remembered: every region misses again.
  rec.reset();
  const uint64_t misses = rec.templateStats().misses;
  EXPECT_EQ(rec.process(img.view(), landmarksAt(pose)).templateMask, 0);
  EXPECT_EQ(rec.templateStats().misses, misses + 5);
}

// A template stored with one state keeps answering while the patch looks
// alike. Here the pixels stay those of an open eye while the landmarks (which
// the hand model's eye classifier reads) close it: the paper's templates
// (templateCheckFrames 0) never let the classifiers see it; the re-check
// hands the eye to them within templateCheckFrames frames and drops the
// template.
TEST(StatesRecogniser, ATemplateIsCheckedAgainAndDroppedWhenTheClassifiersDisagree) {
  const Pose pose{240, 200, 70, 0.0};
  const Image img = render(pose, 480, 480);
  const auto open = landmarksAt(pose);
  const auto closed = landmarksAt(pose, closeLeftEye(canonicalFace()));
  for (int check : {0, 15}) {
    StateOptions opt;  // C3
    opt.templateAddProbability = ProbQ(0.9);
    opt.templateCheckFrames = check;
    StateRecogniser rec(handModel(), opt);
    ASSERT_FALSE(rec.process(img.view(), open).states.eyeClosedLeft);
    ASSERT_EQ(rec.templateStats(Region::EyeLeft).added, 1u);
    int firstClosed = -1;
    for (int k = 1; k <= 40 && firstClosed < 0; ++k) {
      const StateOutput o = rec.process(img.view(), closed);
      if (o.states.eyeClosedLeft) firstClosed = k;
    }
    const TemplateStats& t = rec.templateStats(Region::EyeLeft);
    if (check == 0) {
      EXPECT_EQ(firstClosed, -1) << "the template held the open eye";
      EXPECT_EQ(t.checked, 0u);
    } else {
      EXPECT_GT(firstClosed, 1) << "the template answered first";
      EXPECT_LE(firstClosed, check);
      EXPECT_EQ(t.refuted, 1u);
    }
  }
}

TEST(StatesRecogniser, PriorHoldsAStateThatC1Flips) {
  const Pose pose{240, 200, 70, 0.0};
  const Image img = render(pose, 480, 480);
  // Eye score = 98 - EAR (Q7_8), z = score / 16: the open eye (EAR 0.4, raw
  // ~102) gives z ~ -0.25, p(closed) ~ 0.44; the closed eye z ~ 6, p ~ 1.
  StateModel m = handModel();
  LinearSvm& eye = m.classifiers[size_t(Classifier::Eye)].svms[0];
  const int n = featureCount(m.region(Region::EyeRight));
  eye.weights[size_t(n - kGeoCount + int(Geo::EyeAspectRight))] = -1;
  eye.bias = 98;
  StateRecogniser c1(m, StateOptions{StateMode::Classifiers});
  StateRecogniser c2(m, StateOptions{StateMode::Prior});
  const Landmarks68 wink = landmarksAt(pose, closeLeftEye(canonicalFace()));
  EXPECT_TRUE(c1.process(img.view(), wink).states.eyeClosedLeft);
  EXPECT_TRUE(c2.process(img.view(), wink).states.eyeClosedLeft);
  const StateOutput o1 = c1.process(img.view(), landmarksAt(pose));
  const StateOutput o2 = c2.process(img.view(), landmarksAt(pose));
  const int pClosed = o1.probs[size_t(StateId::EyeClosedLeft)][1].raw();
  EXPECT_GT(pClosed, int(0.4 * 16384));  // inside the band the prior holds
  EXPECT_LT(pClosed, int(0.5 * 16384));
  EXPECT_FALSE(o1.states.eyeClosedLeft);  // C1 flips
  EXPECT_TRUE(o2.states.eyeClosedLeft);   // C2 keeps (0.6 * p > 0.4 * (1 - p))
  // With P_h = 0.5 the prior is uniform and C2 flips like C1.
  StateOptions half{StateMode::Prior};
  half.keepProbability = ProbQ(0.5);
  StateRecogniser c2half(m, half);
  c2half.process(img.view(), wink);
  EXPECT_FALSE(c2half.process(img.view(), landmarksAt(pose)).states.eyeClosedLeft);
}

TEST(StatesRecogniser, PersonalStageLearnsThePersonsOwnOpenEye) {
  const Pose pose{240, 200, 70, 0.1};
  const Image img = render(pose, 480, 480);
  const Landmarks68 open = landmarksAt(pose),
                    wink = landmarksAt(pose, closeLeftEye(canonicalFace()));
  StateRecogniser rec(personModel(), StateOptions{StateMode::Personal});
  // Judged against the prior: 0.15 below the population's open eye.
  StateOutput o = rec.process(img.view(), open);
  EXPECT_TRUE(o.allValid());
  EXPECT_TRUE(o.states.eyeClosedRight);
  EXPECT_TRUE(o.states.eyeClosedLeft);
  for (int t = 0; t < 40; ++t) o = rec.process(img.view(), open);
  // The neutral estimate has moved to this person's 0.4: open.
  EXPECT_FALSE(o.states.eyeClosedRight);
  EXPECT_FALSE(o.states.eyeClosedLeft);
  EXPECT_LT(rec.neutral().estimate()[size_t(Geo::EyeAspectRight)], std::lround(0.44 * 256));
  // A wink, held: the absolute classifier sees the closed eye, so its
  // neutral is left alone and the wink stays a wink; the open eye still learns.
  for (int t = 0; t < 200; ++t) o = rec.process(img.view(), wink);
  EXPECT_TRUE(o.states.eyeClosedLeft);
  EXPECT_FALSE(o.states.eyeClosedRight);
  EXPECT_GT(rec.lastPersonFrame().gateMask & (1u << int(NeutralGroup::RightEye)), 0);
  EXPECT_EQ(rec.lastPersonFrame().gateMask & (1u << int(NeutralGroup::LeftEye)), 0);
  // A short absence keeps the person; a long one forgets them.
  for (int t = 0; t < 10; ++t) rec.noFace();
  EXPECT_FALSE(rec.process(img.view(), open).states.eyeClosedRight);
  for (int t = 0; t < StateOptions{}.forgetPersonFrames; ++t) rec.noFace();
  EXPECT_EQ(rec.neutral().estimate(), rec.model().person.neutralPrior);
  EXPECT_TRUE(rec.process(img.view(), open).states.eyeClosedRight);
}

TEST(StatesRecogniser, PersonalStageReadsAskewCornersAgainstThePersonsOwnTilt) {
  // The person's resting mouth is a little tilted (one corner 0.03 D higher
  // than the other, under the 0.043 D threshold): calibrated on it, it reads
  // level; a corner raised 0.05 D further reads askew, to that corner's side
  // (CornerTilt > 0: the person's left corner higher); lowered, to the other.
  const Pose pose{240, 200, 70, 0.0};
  const Image img = render(pose, 480, 480);
  auto withCorners = [&](double left, double right) {
    std::array<P, kLandmarks> f = canonicalFace();
    f[54].y -= left;  // face-frame b grows downwards: raising is -b
    f[48].y -= right;
    return landmarksAt(pose, f);
  };
  StateRecogniser rec(personModel(), StateOptions{StateMode::Personal});
  const Landmarks68 rest = withCorners(0.03, 0.0);
  rec.calibrateNeutral(5);
  for (int t = 0; t < 5; ++t) rec.process(img.view(), rest);
  EXPECT_EQ(rec.process(img.view(), rest).states.asymmetry, Tristate::Neutral);
  const StateOutput up = rec.process(img.view(), withCorners(0.08, 0.0));
  EXPECT_EQ(up.states.asymmetry, Tristate::Positive);
  // A rule's answer, never sure enough to steer the fit.
  EXPECT_EQ(up.probs[size_t(StateId::Asymmetry)][2], ProbQ(0.5));
  EXPECT_EQ(up.sureMask(ProbQ(0.7)) & (1u << int(StateId::Asymmetry)), 0);
  EXPECT_EQ(rec.process(img.view(), withCorners(-0.02, 0.0)).states.asymmetry, Tristate::Negative);
  // The same faces against a stranger's level neutral read askew at rest.
  StateOptions fused{StateMode::Personal};
  fused.asymmetryTiltQ8 = 0;  // 0: the SVM's evidence, here always level
  StateRecogniser svm(personModel(), fused);
  EXPECT_EQ(svm.process(img.view(), withCorners(0.08, 0.0)).states.asymmetry, Tristate::Neutral);
}

TEST(StatesRecogniser, PersonalStageCallsWeakCornersDownNeutral) {
  // The fused emotion score made to say corners down most, but weakly
  // (normalised probability 0.52) or strongly (0.79). z = score / 16 here.
  const Pose pose{240, 200, 70, 0.0};
  const Image img = render(pose, 480, 480);
  auto emotionSays = [](double zDown, double zNeutral, double zUp) {
    StateModel m = personModel();
    auto& scores = m.person.fused[size_t(Classifier::MouthEmotion)].scores;
    scores[0].bias = int32_t(std::lround(zDown * 16));
    scores[1].bias = int32_t(std::lround(zNeutral * 16));
    scores[2].bias = int32_t(std::lround(zUp * 16));
    return m;
  };
  auto emotion = [&](const StateModel& m, const StateOptions& o) {
    StateRecogniser rec(m, o);
    const StateOutput out = rec.process(img.view(), landmarksAt(pose));
    EXPECT_TRUE(out.valid(StateId::MouthEmotion));
    return out.states.mouthEmotion;
  };
  const StateOptions personal{StateMode::Personal};
  StateOptions argmax = personal;
  argmax.cornersDownProbability = ProbQ(0.0);
  const StateModel weak = emotionSays(0.0, -0.6, -2.0), strong = emotionSays(2.0, -2.0, -2.0);
  EXPECT_EQ(emotion(weak, personal), Tristate::Neutral);
  EXPECT_EQ(emotion(weak, argmax), Tristate::Negative);
  EXPECT_EQ(emotion(strong, personal), Tristate::Negative);
}

TEST(StatesRecogniser, PersonalStageCalibratesOnRequest) {
  const Pose pose{240, 200, 70, 0.0};
  const Image img = render(pose, 480, 480);
  StateRecogniser rec(personModel(), StateOptions{StateMode::Personal});
  rec.calibrateNeutral(5);
  for (int t = 0; t < 5; ++t) rec.process(img.view(), landmarksAt(pose));
  // Five frames, no prior left in the estimate: exactly this face's measures.
  const Landmarks68 lm = landmarksAt(pose);
  EXPECT_EQ(rec.neutral().estimate(), geoFeatures(facePoints(lm, faceFrame(lm), false)));
  EXPECT_FALSE(rec.process(img.view(), lm).states.eyeClosedRight);
}

TEST(StatesRecogniser, PersonalStageNeedsAPersonModelAndReportsCropFailures) {
  EXPECT_THROW(StateRecogniser(handModel(), StateOptions{StateMode::Personal}),
               std::invalid_argument);
  // Half the face out of the frame: those states are not valid, not guessed.
  const Pose pose{20, 200, 70, 0.0};
  const Image img = render(pose, 480, 480);
  StateRecogniser rec(personModel(), StateOptions{StateMode::Personal});
  const StateOutput o = rec.process(img.view(), landmarksAt(pose));
  EXPECT_FALSE(o.valid(StateId::EyeClosedRight));
  EXPECT_FALSE(o.allValid());
  EXPECT_FALSE(o.states.eyeClosedRight);
  // Too small a face: nothing valid.
  const Pose tiny{240, 200, 8, 0.0};
  const Image small = render(tiny, 480, 480);
  EXPECT_EQ(rec.process(small.view(), landmarksAt(tiny)).validMask, 0);
}

TEST(StatesRecogniser, NoHeapPerFrame) {
  const Pose pose{240, 200, 70, 0.1};
  const Image img = render(pose, 480, 480);
  const Landmarks68 lm = landmarksAt(pose);
  for (StateMode mode :
       {StateMode::Classifiers, StateMode::Prior, StateMode::Templates, StateMode::Personal}) {
    StateRecogniser rec(personModel(), StateOptions{mode});
    rec.process(img.view(), lm);
    const long before = gAllocations.load();
    for (int i = 0; i < 20; ++i)
      rec.process(img.view(), i % 2 ? lm : landmarksAt({241, 201, 71, 0.1}));
    // landmarksAt itself allocates nothing either (std::array only).
    EXPECT_EQ(gAllocations.load(), before) << int(mode);
  }
}

// The whole state stage (patches, LBP, SVMs, calibration, MAP, templates) on
// a sequence built with integer arithmetic only (Pythagorean-triple rolls,
// an integer texture, pseudo-random integer weights), hashed: the aarch64
// build runs this under qemu and must give the value recorded on x86-64.
struct IntPose {
  int cx, cy, d, c, s, h;  // eye midpoint and interocular pixels; roll cos = c/h, sin = s/h
};

// Face point a (1/256 interocular units) -> pixel, Q16.16 raw, exact integers.
fixed::Vec2<fixed::Q15_16> intPixel(const IntPose& p, int64_t ax, int64_t ay) {
  const int64_t den = int64_t(256) * p.h;
  const int64_t x = (int64_t(p.cx) << 16) + ((p.c * ax - p.s * ay) * p.d << 16) / den;
  const int64_t y = (int64_t(p.cy) << 16) + ((p.s * ax + p.c * ay) * p.d << 16) / den;
  return {fixed::Q15_16::fromRaw(int32_t(x)), fixed::Q15_16::fromRaw(int32_t(y))};
}

struct IntFrame {
  std::vector<uint8_t> px;
  Landmarks68 lm;
};

IntFrame intFrame(const IntPose& p, bool leftEyeClosed, bool smile) {
  constexpr int W = 320, H = 240;
  std::array<std::array<int64_t, 2>, kLandmarks> f{};
  const auto canon = canonicalFace();
  for (int i = 0; i < kLandmarks; ++i)
    f[size_t(i)] = {std::lround(canon[size_t(i)].x * 256), std::lround(canon[size_t(i)].y * 256)};
  if (leftEyeClosed)
    for (int i : {43, 44, 46, 47}) f[size_t(i)][1] = 0;
  if (smile) {
    f[48][1] -= 30;
    f[54][1] -= 30;
  }
  IntFrame out;
  for (int i = 0; i < kLandmarks; ++i)
    out.lm[size_t(i)] = intPixel(p, f[size_t(i)][0], f[size_t(i)][1]);
  out.px.resize(size_t(W) * H);
  for (int y = 0; y < H; ++y) {
    for (int x = 0; x < W; ++x) {
      // Face coordinates in 1/256 interocular units (inverse rotation).
      const int64_t dx = x - p.cx, dy = y - p.cy, den = int64_t(p.d) * p.h;
      const int64_t a = (p.c * dx + p.s * dy) * 256 / den, b = (-p.s * dx + p.c * dy) * 256 / den;
      int v = int(96 + ((a * a / 64 + 3 * b + (a ^ b)) & 63));
      const bool eye =
          (a - 128) * (a - 128) / 4 + b * b < 1600 || (a + 128) * (a + 128) / 4 + b * b < 1600;
      if (eye) v = (leftEyeClosed && a > 0) ? 150 : 40;
      if ((a * a) / 9 + (b - 256) * (b - 256) < (smile ? 1200 : 700)) v = 60;
      out.px[size_t(y) * W + x] = uint8_t(v);
    }
  }
  return out;
}

StateModel pseudoRandomModel(uint32_t seed) {
  uint32_t r = seed;
  auto next = [&r] {
    r ^= r << 13;
    r ^= r >> 17;
    r ^= r << 5;
    return r;
  };
  StateModel m = makeModel([&next](LinearSvm& svm, const ClassifierModel&, size_t, int n) {
    for (int i = 0; i < n; ++i)
      svm.weights[size_t(i)] =
          i < n - kGeoCount ? int16_t(int(next() % 17) - 8) : int16_t(int(next() % 65) - 32);
    svm.bias = int32_t(next() % 2001) - 1000;
    svm.calibration = {int32_t(8000 + next() % 8000), int32_t(next() % (1 << 25)) - (1 << 24)};
  });
  // The eye classifier reads the eye aspect ratio as in handModel(), so that
  // the closed-eye frames change a state.
  m.classifiers[size_t(Classifier::Eye)] = handModel().classifiers[size_t(Classifier::Eye)];
  return m;
}

using mien::testing::Fnv1a;

uint32_t stateWord(const FaceStates& st) {
  return uint32_t(st.browFrown) | uint32_t(st.eyeClosedLeft) << 1 |
         uint32_t(st.eyeClosedRight) << 2 | uint32_t(int(st.mouthEmotion) + 1) << 3 |
         uint32_t(int(st.mouthShape) + 1) << 5 | uint32_t(st.mouthClosed) << 7 |
         uint32_t(int(st.asymmetry) + 1) << 8;
}

TEST(StatesRecogniser, PersonalStageSkipsTheFacePatchNoStateReads) {
  // With the asymmetry rule and no other fused score weighing the face
  // patch's slots, the face patch is only checked to lie in the frame: the
  // same outputs as cropping and scoring it (allTexture), frame by frame,
  // including poses where it leaves the frame while the other regions stay.
  const StateModel m = personModel();
  StateOptions skip{StateMode::Personal};
  StateOptions all = skip;
  all.allTexture = true;
  StateRecogniser a(m, skip), b(m, all);
  int faceOut = 0;
  for (const Pose& pose :
       {Pose{240, 200, 70, 0.0}, Pose{240, 80, 70, 0.1}, Pose{240, 200, 90, -0.2},
        Pose{240, 40, 70, 0.0}, Pose{240, 200, 70, 0.0}}) {
    const Image img = render(pose, 480, 480);
    const Landmarks68 lm = landmarksAt(pose);
    const StateOutput oa = a.process(img.view(), lm), ob = b.process(img.view(), lm);
    EXPECT_EQ(oa.validMask, ob.validMask);
    EXPECT_EQ(stateWord(oa.states), stateWord(ob.states));
    for (int s = 0; s < kStateCount; ++s)
      for (int k = 0; k < 3; ++k)
        EXPECT_EQ(oa.probs[size_t(s)][size_t(k)], ob.probs[size_t(s)][size_t(k)]);
    const PersonFrame &pa = a.lastPersonFrame(), &pb = b.lastPersonFrame();
    EXPECT_EQ(pa.regionMask, pb.regionMask);
    EXPECT_EQ(pa.gateMask, pb.gateMask);
    const bool faceIn = pb.regionMask >> int(Region::Face) & 1;
    if (!faceIn) ++faceOut;
    for (int k = int(TextureSlot::AsymmetryRight); k <= int(TextureSlot::AsymmetryLeft); ++k) {
      EXPECT_EQ(pa.texture[size_t(k)], 0);              // not scored
      if (faceIn) EXPECT_NE(pb.texture[size_t(k)], 0);  // handModel's biases
    }
  }
  EXPECT_GT(faceOut, 0);  // the poses did take the face patch off the frame
  // A fused score that weighs those slots needs the patch: nothing skipped.
  StateModel weighed = m;
  weighed.person.fused[size_t(Classifier::MouthEmotion)]
      .scores[0]
      .weights[size_t(TextureSlot::AsymmetryLeft)] = 3;
  StateRecogniser c(weighed, skip);
  const Pose pose{240, 200, 70, 0.0};
  c.process(render(pose, 480, 480).view(), landmarksAt(pose));
  EXPECT_NE(c.lastPersonFrame().texture[size_t(TextureSlot::AsymmetryLeft)], 0);
}

TEST(StatesRecogniser, SequenceHashIsTheSameOnEveryArchitecture) {
  const IntPose poses[] = {{160, 100, 60, 1, 0, 1},   {163, 102, 62, 24, 7, 25},
                           {158, 99, 58, 12, -5, 13}, {160, 101, 66, 4, 3, 5},
                           {160, 100, 60, 1, 0, 1},   {150, 96, 54, 24, -7, 25}};
  StateOptions opt{StateMode::Templates};
  opt.templateAddProbability = ProbQ(0.7);
  StateRecogniser rec(pseudoRandomModel(2463534242u), opt);
  Fnv1a h;
  std::set<uint32_t> stateWords;
  for (int k = 0; k < 36; ++k) {
    const IntFrame f = intFrame(poses[k % 6], k % 5 == 2, k % 7 >= 4);
    const StateOutput o = rec.process(GreyView{f.px.data(), 320, 240, 320}, f.lm);
    const uint32_t word = stateWord(o.states);
    stateWords.insert(word);
    h.add(word);
    h.add(o.validMask);
    h.add(o.templateMask);
    for (const auto& p : o.probs)
      for (ProbQ q : p) h.add(q.raw());
  }
  const TemplateStats& t = rec.templateStats();
  h.add(int64_t(t.hits));
  h.add(int64_t(t.misses));
  h.add(int64_t(t.added));
  h.add(int64_t(t.evicted));
  h.add(int64_t(t.checked));
  h.add(int64_t(t.refuted));
  std::printf(
      "state-stage hash: 0x%016llx (%zu state words, templates %llu hits %llu misses %llu "
      "checked)\n",
      (unsigned long long)h.value, stateWords.size(), (unsigned long long)t.hits,
      (unsigned long long)t.misses, (unsigned long long)t.checked);
  // The sequence exercises what it hashes: several state combinations, and
  // patches answered both by templates and by the classifiers, and templates
  // re-checked.
  EXPECT_GE(stateWords.size(), 2u);
  EXPECT_GT(t.hits, 0u);
  EXPECT_GT(t.misses, 0u);
  EXPECT_GT(t.checked, 0u);
  EXPECT_EQ(h.value, 0xeae0a45bbd50956aull) << std::hex << "got 0x" << h.value;
}

// The person-relative stage on the same integer sequence, with pseudo-random
// fused weights: texture slots, measures, the neutral estimate (gates,
// median, blend), the identity check after a lost face, the fused scores
// and the prior, hashed for the same cross-architecture check.
TEST(StatesRecogniser, PersonalSequenceHashIsTheSameOnEveryArchitecture) {
  const IntPose poses[] = {{160, 100, 60, 1, 0, 1},   {163, 102, 62, 24, 7, 25},
                           {158, 99, 58, 12, -5, 13}, {160, 101, 66, 4, 3, 5},
                           {160, 100, 60, 1, 0, 1},   {150, 96, 54, 24, -7, 25}};
  StateModel model = pseudoRandomModel(2463534242u);
  uint32_t r = 88172645u;
  auto next = [&r] {
    r ^= r << 13;
    r ^= r >> 17;
    r ^= r << 5;
    return r;
  };
  model.hasPerson = true;
  PersonModel& pm = model.person;
  pm.neutral = {24, 6, 2, 5};
  // The mouth's SVMs say "neutral" so that its gate opens and the neutral
  // estimate moves; the other gates follow the pseudo-random SVMs.
  for (Classifier c : {Classifier::MouthEmotion, Classifier::MouthShape})
    model.classifiers[size_t(c)] = handModel().classifiers[size_t(c)];
  for (int16_t& v : pm.neutralPrior) v = int16_t(int(next() % 201) - 100);
  for (int c = 0; c < kClassifierCount; ++c) {
    FusedClassifier& f = pm.fused[size_t(c)];
    f.classCount = classifierClassCount(Classifier(c));
    for (FusionScore& s : f.scores) {
      for (int i = 0; i < kFusionFeatureCount; ++i)
        s.weights[size_t(i)] =
            i < kTextureSlots ? int16_t(int(next() % 9) - 4) : int16_t(int(next() % 801) - 400);
      s.bias = int32_t(next() % 200001) - 100000;
      s.calibration = {int32_t(64 + next() % 64), int32_t(next() % (1 << 23)) - (1 << 22)};
    }
  }
  // The fused score for every state, asymmetry's too (the default reads
  // asymmetry by the corners' tilt, which PipelineRecorded's hash covers).
  StateOptions options{StateMode::Personal};
  options.asymmetryTiltQ8 = 0;
  StateRecogniser rec(model, options);
  Fnv1a h;
  std::set<uint32_t> stateWords;
  for (int k = 0; k < 60; ++k) {
    if (k == 40) {
      for (int t = 0; t < 5; ++t) rec.noFace();  // lost, then found again
    }
    const IntFrame f = intFrame(poses[k % 6], k % 5 == 2, k % 7 >= 4);
    const StateOutput o = rec.process(GreyView{f.px.data(), 320, 240, 320}, f.lm);
    const uint32_t word = stateWord(o.states);
    stateWords.insert(word);
    h.add(word);
    h.add(o.validMask);
    for (const auto& p : o.probs)
      for (ProbQ q : p) h.add(q.raw());
    const PersonFrame& pf = rec.lastPersonFrame();
    for (int32_t z : pf.texture) h.add(z);
    for (int16_t g : pf.neutral) h.add(g);
    h.add(pf.gateMask);
  }
  std::printf("personal-stage hash: 0x%016llx (%zu state words, %u mouth samples)\n",
              (unsigned long long)h.value, stateWords.size(),
              unsigned(rec.neutral().samplesSeen(NeutralGroup::Mouth)));
  EXPECT_GE(stateWords.size(), 2u);
  EXPECT_GT(rec.neutral().samplesSeen(NeutralGroup::Mouth), 0u);
  EXPECT_EQ(h.value, 0x59faeed8b5605160ull) << std::hex << "got 0x" << h.value;
}

}  // namespace
}  // namespace mien::states
