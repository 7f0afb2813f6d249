#pragma once
// The face-state stage (§4): per frame, five patches from the landmarks,
// LBP-u2 + geometric features, calibrated one-vs-all SVMs, the MAP with the
// transition prior, and the online templates (the paper's C1-C3); or, past
// the paper, the person-relative stage: the same SVMs' evidence fused with
// the measures and the measures relative to the person's own neutral face
// (NeutralModel), one calibrated decision per state. Construction allocates
// everything; process() allocates nothing and throws nothing.

#include <algorithm>
#include <array>
#include <cstdint>

#include "image/grey_view.h"
#include "image/landmarks.h"
#include "states/face_states.h"
#include "states/neutral_model.h"
#include "states/state_model.h"
#include "states/temporal.h"

namespace mien::states {

// The paper's three variants (§7.1.3).
enum class StateMode : uint8_t {
  Classifiers = 1,  // C1: argmax of the calibrated probabilities
  Prior = 2,        // C2: C1 + MAP with the transition prior (eq. 3-4)
  Templates = 3,    // C3: C2 + online templates (§4.3)
  Personal = 4,     // past the paper: person-relative fused decisions (issue 15; no prior)
};

// How C2 and C3 use the transition prior.
enum class StatePrior : uint8_t {
  Observed = 0,  // eq. 4 as written: conditioned on the last decided state
  Filtered = 1,  // the forward algorithm over every frame so far (filterState)
};

struct StateOptions {
  StateMode mode = StateMode::Templates;
  StatePrior prior = StatePrior::Filtered;
  ProbQ keepProbability{kKeepProbability};  // P_h, eq. 4
  int templateCapacity = 16;                // per patch region
  // A patch matches a template when the mean |difference| of the equalised
  // grey levels is at most this.
  int templateMaxMeanL1 = 12;
  // A classified patch becomes a template when every state read from it has
  // a normalised probability at least this high.
  ProbQ templateAddProbability{0.9};
  // A template that has answered for this many frames since it was added or
  // last confirmed is checked by the classifiers again, and dropped if they
  // disagree (TemplateSet); 0: never (the paper's templates).
  int templateCheckFrames = 15;
  // StateMode::Personal: after this many frames in a row without a face
  // (noFace()), the person's neutral face is forgotten; a shorter absence
  // (a look away, a missed detection) keeps it. 2 s at 30 fps.
  int forgetPersonFrames = 60;
  // StateMode::Personal: the mouth is askew when its corners' tilt (Geo::
  // CornerTilt, D units) differs from the person's neutral tilt by more than
  // this, Q7_8 raw: 11 = 0.043 D, the smallest tilt at which no more than
  // 5 % of the labelled clips' level mouths read askew (docs/state-model.md,
  // "Asymmetry"). 0: the asymmetry SVM's own evidence, as C1 reads it.
  int16_t asymmetryTiltQ8 = 11;
  // StateMode::Personal: the mouth's corners are down only when that class
  // is the most probable and its probability is above this; otherwise the
  // mouth is neutral. 0.57: the lowest at which at most 5 % of the labelled
  // clips' neutral mouths read corners down (docs/state-model.md, "Corners
  // down"); 0: the most probable class, as for the other states.
  ProbQ cornersDownProbability{0.57};
  // StateMode::Personal: crop and score every region, also one whose
  // texture no state reads. With the asymmetry rule above, the face patch
  // (the asymmetry SVM's, 35 % of the pixels cropped) feeds no decision when
  // no fused score weighs its slots (true of the trained model), and is only
  // checked to lie in the frame; its PersonFrame slots then stay 0. The
  // training tools set this to read those slots.
  bool allTexture = false;
};

// The seven states, in FaceStates order; bit i of the masks below.
enum class StateId : uint8_t {
  BrowFrown = 0,
  EyeClosedLeft,
  EyeClosedRight,
  MouthEmotion,
  MouthShape,
  MouthClosed,
  Asymmetry
};
inline constexpr int kStateCount = 7;

struct StateOutput {
  // States whose patch could not be cropped (face too small, too close to
  // the frame edge) are neutral here and their valid bit is clear.
  FaceStates states;
  uint8_t validMask = 0;
  uint8_t templateMask = 0;  // states answered by a template this frame
  // Normalised classifier probabilities of this frame, class order (binary:
  // no/yes; tristate: -1/0/1); zero where a template answered or invalid.
  std::array<std::array<ProbQ, 3>, kStateCount> probs{};

  bool valid(StateId s) const { return validMask >> int(s) & 1; }
  bool allValid() const { return validMask == (1u << kStateCount) - 1; }
  // The states sure enough to steer the fit (state_bits): valid, and
  // answered by a template or with a class probability of at least
  // minProbability.
  uint8_t sureMask(ProbQ minProbability) const {
    uint8_t sure = 0;
    for (int s = 0; s < kStateCount; ++s) {
      if (!valid(StateId(s))) continue;
      ProbQ best{};
      for (const ProbQ& p : probs[size_t(s)]) best = std::max(best, p);
      if ((templateMask >> s & 1) || best >= minProbability) sure |= uint8_t(1u << s);
    }
    return sure;
  }
};

// What the person-relative stage saw in the last frame (StateMode::Personal),
// for training tools and tests: texture slots with the person's right eye as
// "own", the measures, the neutral estimate this frame was judged against,
// the gates that passed (bit per NeutralGroup) and the valid regions.
struct PersonFrame {
  std::array<int32_t, kTextureSlots> texture{};
  GeoFeatures geo{};
  GeoFeatures neutral{};
  uint8_t gateMask = 0;
  uint8_t regionMask = 0;  // bit per Region whose patch was cropped
};

class StateRecogniser {
 public:
  // Throws std::invalid_argument when options ask for StateMode::Personal and
  // the model has no person model.
  explicit StateRecogniser(StateModel model, const StateOptions& options = {});

  StateOutput process(const GreyView& frame, const Landmarks68& landmarks);

  // Forgets the observed states and the templates (the face was lost); the
  // neutral face is kept, since the same person is the likely one to come
  // back (forgetPerson() drops it).
  void reset();
  // Forgets the person's neutral face as well (another person, or a long
  // absence).
  void forgetPerson();
  // A frame without a face: the first one reset()s and has the face that
  // comes back checked (IdentityCheck: another person starts from the
  // prior); forgetPersonFrames of them in a row forgetPerson().
  void noFace();
  // "This is my neutral face": the next `frames` frames set the neutral
  // estimate whatever the gates say (StateMode::Personal; no-op otherwise).
  void calibrateNeutral(int frames);
  const NeutralModel& neutral() const { return neutral_; }
  // Faces that came back after a loss and were another person (their
  // neutral face started again from the prior).
  uint64_t personChanges() const { return personChanges_; }
  const PersonFrame& lastPersonFrame() const { return person_; }

  // Template hits and misses over all regions since construction.
  TemplateStats templateStats() const;
  const TemplateStats& templateStats(Region r) const { return templates_[size_t(r)].stats(); }
  const StateOptions& options() const { return options_; }
  const StateModel& model() const { return model_; }

 private:
  // Classifies one region's patch into its states; returns false when the
  // patch cannot be cropped.
  bool processRegion(Region region, const GreyView& frame, const FaceFrame& face,
                     const GeoFeatures& geo, StateOutput& out);
  void setState(StateId id, int classIndex, StateOutput& out);
  // The classes of one state from its probabilities, as the mode says.
  int decide(StateId id, std::span<ProbQ> probs);
  // StateMode::Personal's process().
  StateOutput processPersonal(const GreyView& frame, const Landmarks68& landmarks);
  // The LBP + measure features of one region's patch, in features_.
  std::span<const int16_t> patchFeatures(const RegionSpec& spec, std::span<const uint8_t> patch,
                                         const GeoFeatures& geo);

  StateModel model_;
  StateOptions options_;
  std::array<TemplateSet, kRegionCount> templates_;
  std::array<int8_t, kStateCount> previous_{};  // class index, -1: none observed
  // StatePrior::Filtered: the belief over each state's classes (all zero:
  // nothing observed, uniform).
  std::array<std::array<ProbQ, 3>, kStateCount> belief_{};
  uint64_t frameCount_ = 0;
  int framesWithoutFace_ = 0;
  std::array<uint8_t, kMaxPatchPixels> patch_{};
  std::array<int16_t, kMaxFeatureCount> features_{};
  NeutralModel neutral_;
  IdentityCheck identity_;
  uint64_t personChanges_ = 0;
  PersonFrame person_;
  // StateMode::Personal: the face patch is only checked, not cropped
  // (StateOptions::allTexture).
  bool faceTextureUnused_ = false;
};

}  // namespace mien::states
