#pragma once
// The neutral face of the person in front of the camera (docs/state-model.md,
// "The person's neutral face"): a causal, robust running estimate of the
// geometric measures (states/geometry.h) of that person's face at rest, so
// that the person-relative stage can read a frown as "brows lower than this
// person's", not "lower than strangers' in photos".
//
// Per measure group (each eye, the two eyes together, the mouth, the brows),
// a frame is taken only when its gate passes (the texture classifiers see no
// expression in that part of the face), so a held smile, frown or wink that
// the classifiers see does not become the neutral. The estimate is the median of the samples kept,
// shrunk toward a population prior while there are few: (n * median + n0 * prior) / (n + n0). The
// first `densePhase` gated frames are all kept (the first second), then one in `samplePeriod`, into
// a ring of `capacity` samples, so the estimate follows a change of the person's rest face over
// some ten seconds but an expression held for a few seconds moves it little.
//
// All integer (Q7_8 raw measures, as GeoFeatures); memory is fixed at
// construction (kMaxNeutralSamples rows); update() neither allocates nor
// throws.

#include <array>
#include <cstdint>

#include "states/geometry.h"
#include "states/patches.h"

namespace mien::states {

// The parts of the face whose measures are gated together: each eye's
// aspect ratio on its own (a wink must not stop the other eye's), their
// difference when both are open, the mouth, the brows.
enum class NeutralGroup : uint8_t { RightEye = 0, LeftEye = 1, BothEyes = 2, Mouth = 3, Brows = 4 };
inline constexpr int kNeutralGroupCount = 5;
inline constexpr uint8_t kAllNeutralGroups = 0x1f;

// The group a measure belongs to.
NeutralGroup neutralGroup(Geo g);

inline constexpr int kMaxNeutralSamples = 128;

struct NeutralOptions {
  int capacity = 96;     // samples kept per group, <= kMaxNeutralSamples
  int densePhase = 32;   // the first this many gated frames are all kept
  int samplePeriod = 4;  // then one gated frame in this many
  int priorWeight = 10;  // n0: the prior counts as this many samples

  friend bool operator==(const NeutralOptions&, const NeutralOptions&) = default;
};

class NeutralModel {
 public:
  NeutralModel() = default;
  NeutralModel(const GeoFeatures& prior, const NeutralOptions& options);

  // One frame's measures; groupMask bit g set where group g's gate passed.
  // The estimate this frame uses is the one from before the call (causal:
  // estimate() then update()).
  void update(const GeoFeatures& geo, uint8_t groupMask);

  // The current estimate of every measure (the prior before any sample).
  const GeoFeatures& estimate() const { return estimate_; }

  // Forgets the person: back to the prior.
  void reset();

  // "This is my neutral face": forgets the samples, then takes the next
  // `frames` frames whatever their gates say, and from then on trusts the
  // samples alone (no prior) until the next reset().
  void calibrate(int frames);
  bool calibrating() const { return calibrationLeft_ > 0; }

  // Samples seen in a group since the last reset (not capped).
  uint32_t samplesSeen(NeutralGroup g) const { return groups_[size_t(g)].seen; }
  const NeutralOptions& options() const { return options_; }
  const GeoFeatures& prior() const { return prior_; }

 private:
  struct Group {
    uint32_t seen = 0;  // gated frames since the reset
    int count = 0;      // samples in the ring
    int next = 0;       // ring position of the next sample
  };
  void refresh(NeutralGroup g);

  GeoFeatures prior_{};
  NeutralOptions options_{};
  std::array<Group, kNeutralGroupCount> groups_{};
  std::array<GeoFeatures, kMaxNeutralSamples> samples_{};  // [ring slot][measure]
  GeoFeatures estimate_{};
  int calibrationLeft_ = 0;
  bool calibrated_ = false;
};

// Who is in front of the camera: five proportions of a face that
// expressions barely move (face-frame units, Q7_8 raw): the nose's length
// |27-33|, the eyes' mean width, the face's width |0-16|, the nose's width
// |31-35| and the nose base's height below the eyes. On this project's clips
// of 31 people, one person's frames stay within 2 % of their median (90 %
// of frames within 4-6 %) while two people differ by 5-11 %.
inline constexpr int kIdentityMeasures = 5;
using IdentityMeasures = std::array<int16_t, kIdentityMeasures>;
IdentityMeasures identityMeasures(const FacePoints& points);

// Tells a face that comes back after a loss from another person: the median
// of the tracked person's last frames against the median of the first
// kIdentityProbeFrames after the loss. Another person when any measure
// differs by more than kIdentityTolerancePercent (chosen on the clips above:
// the first frames of a clip against the rest of the same clip stay within
// it for 90 % of the people, 79 % of the other people's medians are beyond
// it). Fixed memory, integer only.
inline constexpr int kIdentityHistoryFrames = 32;
inline constexpr int kIdentityProbeFrames = 8;
inline constexpr int kIdentityTolerancePercent = 12;

class IdentityCheck {
 public:
  enum class Verdict : uint8_t { Same, Other, Undecided };
  // A frame of the tracked face; after lost(), the first frames are the
  // probe, and the verdict comes with the last of them (Undecided before;
  // Same while there is nothing to compare with).
  Verdict observe(const IdentityMeasures& m);
  // The face was lost: the next frames are checked.
  void lost();
  void reset();

 private:
  static IdentityMeasures median(const std::array<IdentityMeasures, kIdentityHistoryFrames>& rows,
                                 int n);
  std::array<IdentityMeasures, kIdentityHistoryFrames> history_{};
  int historyCount_ = 0;
  int historyNext_ = 0;
  std::array<IdentityMeasures, kIdentityHistoryFrames> probe_{};
  int probeCount_ = 0;
  bool probing_ = false;
};

}  // namespace mien::states
