#pragma once
// The trained face-state classifiers: linear one-vs-all SVMs on LBP-u2 grid
// histograms plus the geometric measures, with quantised weights and their
// calibration. The binary file format is written down in docs/state-model.md;
// tools/states/ trains and writes it. Loading throws std::runtime_error with
// one line naming the file; it is not on the per-frame path.

#include <array>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "states/calibration.h"
#include "states/geometry.h"
#include "states/lbp.h"
#include "states/neutral_model.h"
#include "states/patches.h"

namespace mien::states {

// The six classifiers of Table III (the eye classifier serves both eyes).
enum class Classifier : uint8_t {
  Brow = 0,          // F: not frown / frown
  Eye = 1,           // E: open / closed
  MouthEmotion = 2,  // M_emo: -1 / 0 / 1
  MouthShape = 3,    // M_shp: -1 / 0 / 1
  MouthClosed = 4,   // M_clo: open / closed
  Asymmetry = 5,     // S: -1 / 0 / 1
};
inline constexpr int kClassifierCount = 6;

// Version 2 (issue 15): 20 geometric measures instead of 12, and the
// person-relative stage (PersonModel) after the classifiers.
inline constexpr uint16_t kStateModelVersion = 2;
inline constexpr char kStateModelMagic[8] = {'M', 'I', 'E', 'N', 'S', 'T', 'A', 'T'};

// The patch each classifier reads and how many classes it has (class index
// c is state c for binary sets and state c - 1 for the -1/0/1 sets).
Region classifierRegion(Classifier c);
int classifierClassCount(Classifier c);
const char* classifierName(Classifier c);

// One linear SVM: score = bias + sum(weights[i] * features[i]) in int32, which
// is the float SVM's decision value times 2^weightShift. Features are the
// grid*grid*59 LBP counts then the kGeoCount geometric measures (Q7_8 raw).
// |weights| <= 32767, counts sum to at most 42^2 and |geo| <= 2048, so
// |score| <= 32767 * (1764 + 20 * 2048) < 2^31 - |bias| whenever |bias| < 2^29.
struct LinearSvm {
  int32_t bias = 0;
  int8_t weightShift = 0;
  Calibration calibration;
  std::vector<int16_t> weights;

  int32_t score(std::span<const int16_t> features) const;
};

struct ClassifierModel {
  Classifier id = Classifier::Brow;
  int classCount = 2;
  // One SVM for a binary set (its probability is that of class 1), one per
  // class for the -1/0/1 sets.
  std::vector<LinearSvm> svms;

  // Calibrated class probabilities, normalised to sum 1 (probs.size() ==
  // classCount).
  void probabilities(std::span<const int16_t> features, std::span<ProbQ> probs) const;
  // The same, and each SVM's calibrated argument z (Calibration::argumentQ12)
  // into z (size classCount == 2 ? 1 : classCount).
  void evaluate(std::span<const int16_t> features, std::span<int32_t> z,
                std::span<ProbQ> probs) const;
};

// ---- The person-relative stage (issue 15; docs/state-model.md) -------------

// The texture evidence the fused classifiers read: every SVM's calibrated
// argument z (Q.12, clamped to +-16), one slot each. For an eye, "own" is the
// eye whose state is decided and "other" the other eye.
enum class TextureSlot : uint8_t {
  Brow = 0,
  EyeOwn,
  EyeOther,
  EmotionDown,
  EmotionNeutral,
  EmotionUp,
  ShapePouty,
  ShapeNormal,
  ShapeStretched,
  MouthClosed,
  AsymmetryRight,
  AsymmetryNone,
  AsymmetryLeft,
};
inline constexpr int kTextureSlots = 13;
// Fused features: the texture slots, the measures (Q7_8), and the measures
// minus the person's neutral estimate (NeutralModel; Q7_8, |.| <= 4096).
// The left eye reads the mirrored measures and neutral (mirrorGeo).
inline constexpr int kFusionFeatureCount = kTextureSlots + 2 * kGeoCount;
inline constexpr int kFusionGeoOffset = kTextureSlots;
inline constexpr int kFusionRelativeOffset = kTextureSlots + kGeoCount;
using FusionFeatures = std::array<int32_t, kFusionFeatureCount>;

// One linear score of the fused features: bias + sum(w_i x_i) in an int64
// accumulator, saturated to int32 (|x| <= 2^16, 53 features: the sum fits
// int64 with room to spare), then calibrated as an SVM score is (eq. 1-2).
struct FusionScore {
  int32_t bias = 0;
  int8_t weightShift = 0;
  Calibration calibration;
  std::array<int16_t, kFusionFeatureCount> weights{};

  int32_t score(const FusionFeatures& x) const;
};

// One state set's fused decision: one score for a binary set (probability
// of class 1), one per class for the -1/0/1 sets, normalised.
struct FusedClassifier {
  int classCount = 2;
  std::array<FusionScore, 3> scores{};

  void probabilities(const FusionFeatures& x, std::span<ProbQ> probs) const;
};

struct PersonModel {
  NeutralOptions neutral;
  GeoFeatures neutralPrior{};  // the population's neutral measures
  // A group's gate passes (its measures go into the neutral estimate) when
  // every non-neutral class of its classifiers has a probability below this.
  ProbQ gateProbability{0.5};
  std::array<FusedClassifier, kClassifierCount> fused{};  // by Classifier; the eye one serves both
};

struct StateModel {
  std::array<RegionSpec, kRegionCount> regions = defaultRegions();
  std::array<ClassifierModel, kClassifierCount> classifiers;
  // Absent in hand-made test models; a trained file always has one.
  bool hasPerson = false;
  PersonModel person;

  const RegionSpec& region(Region r) const { return regions[size_t(r)]; }
  const ClassifierModel& classifier(Classifier c) const { return classifiers[size_t(c)]; }
};

inline constexpr int featureCount(const RegionSpec& r) {
  return lbpFeatureCount(r.grid) + kGeoCount;
}
// The largest feature vector a model may ask for (a 6x6 grid).
inline constexpr int kMaxLbpGrid = 6;
inline constexpr int kMaxFeatureCount = lbpFeatureCount(kMaxLbpGrid) + kGeoCount;

// Parses a model file's bytes; sourceName names it in the error message.
// Refuses (std::runtime_error, one line) a bad magic, another version (an
// older file says which it is and which this build reads), a truncated or
// over-long file, dimensions that do not match the layout, and a CRC-32
// that does not match.
StateModel parseStateModel(std::span<const uint8_t> bytes, std::string_view sourceName);

// Serialises in the same format (parseStateModel(serialiseStateModel(m)) == m).
std::vector<uint8_t> serialiseStateModel(const StateModel& model);

// Reads and parses a file; throws with the path on failure.
StateModel loadStateModel(const std::string& path);

}  // namespace mien::states
