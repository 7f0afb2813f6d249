#include "states/state_model.h"

#include <algorithm>
#include <climits>
#include <cstring>
#include <fstream>
#include <iterator>
#include <stdexcept>

#include "wire/packet.h"

namespace mien::states {

namespace {

constexpr size_t kHeaderBytes = 16;
constexpr size_t kRegionBytes = 12;
constexpr size_t kClassifierHeaderBytes = 8;
constexpr size_t kSvmHeaderBytes = 16;
constexpr size_t kPersonHeaderBytes = 12;

[[noreturn]] void fail(std::string_view name, const std::string& what) {
  throw std::runtime_error("state model " + std::string(name) + ": " + what);
}

class Reader {
 public:
  Reader(std::span<const uint8_t> b, std::string_view name) : b_(b), name_(name) {}
  void need(size_t n, const char* what) {
    if (pos_ + n > b_.size()) {
      fail(name_, "truncated in " + std::string(what) + " at byte " + std::to_string(pos_) +
                      " (file has " + std::to_string(b_.size()) + ")");
    }
  }
  uint8_t u8() { return b_[pos_++]; }
  uint16_t u16() {
    const uint16_t v = uint16_t(b_[pos_] | b_[pos_ + 1] << 8);
    pos_ += 2;
    return v;
  }
  uint32_t u32() {
    const uint32_t v = uint32_t(b_[pos_]) | uint32_t(b_[pos_ + 1]) << 8 |
                       uint32_t(b_[pos_ + 2]) << 16 | uint32_t(b_[pos_ + 3]) << 24;
    pos_ += 4;
    return v;
  }
  int16_t i16() { return int16_t(u16()); }
  int32_t i32() { return int32_t(u32()); }
  size_t pos() const { return pos_; }

 private:
  std::span<const uint8_t> b_;
  std::string_view name_;
  size_t pos_ = 0;
};

class Writer {
 public:
  void u8(uint8_t v) { out.push_back(v); }
  void u16(uint16_t v) {
    u8(uint8_t(v));
    u8(uint8_t(v >> 8));
  }
  void u32(uint32_t v) {
    for (int i = 0; i < 4; ++i) u8(uint8_t(v >> (8 * i)));
  }
  std::vector<uint8_t> out;
};

// One linear score as the file holds it, an SVM's or a fused one: i32 bias,
// i8 weightShift, u8[3] 0, i32 slope (Q.24), i32 intercept (Q.24), then the
// i16 weights (their count sized by the caller).
template <class Score>
void readScore(Reader& r, Score& s) {
  s.bias = r.i32();
  s.weightShift = int8_t(r.u8());
  r.u8();
  r.u8();
  r.u8();
  s.calibration.slopeQ24 = r.i32();
  s.calibration.interceptQ24 = r.i32();
  for (int16_t& x : s.weights) x = r.i16();
}

template <class Score>
void writeScore(Writer& w, const Score& s) {
  w.u32(uint32_t(s.bias));
  w.u8(uint8_t(s.weightShift));
  w.u8(0);
  w.u8(0);
  w.u8(0);
  w.u32(uint32_t(s.calibration.slopeQ24));
  w.u32(uint32_t(s.calibration.interceptQ24));
  for (int16_t x : s.weights) w.u16(uint16_t(x));
}

}  // namespace

Region classifierRegion(Classifier c) {
  switch (c) {
    case Classifier::Brow:
      return Region::Brows;
    case Classifier::Eye:
      return Region::EyeRight;
    case Classifier::MouthEmotion:
    case Classifier::MouthShape:
    case Classifier::MouthClosed:
      return Region::Mouth;
    case Classifier::Asymmetry:
      return Region::Face;
  }
  return Region::Face;
}

int classifierClassCount(Classifier c) {
  switch (c) {
    case Classifier::Brow:
    case Classifier::Eye:
    case Classifier::MouthClosed:
      return 2;
    default:
      return 3;
  }
}

const char* classifierName(Classifier c) {
  switch (c) {
    case Classifier::Brow:
      return "brow_frown";
    case Classifier::Eye:
      return "eye_closed";
    case Classifier::MouthEmotion:
      return "mouth_emotion";
    case Classifier::MouthShape:
      return "mouth_shape";
    case Classifier::MouthClosed:
      return "mouth_closed";
    case Classifier::Asymmetry:
      return "asymmetry";
  }
  return "?";
}

int32_t LinearSvm::score(std::span<const int16_t> x) const {
  // int32 accumulator: bounded as the header says.
  int32_t s = bias;
  const size_t n = weights.size() < x.size() ? weights.size() : x.size();
  for (size_t i = 0; i < n; ++i) s += int32_t(weights[i]) * x[i];
  return s;
}

void ClassifierModel::evaluate(std::span<const int16_t> features, std::span<int32_t> z,
                               std::span<ProbQ> probs) const {
  for (size_t k = 0; k < svms.size(); ++k) {
    z[k] = svms[k].calibration.argumentQ12(svms[k].score(features));
  }
  if (classCount == 2) {
    probs[1] = sigmoidQ12(z[0]);
    probs[0] = ProbQ::fromRaw(kProbOne - probs[1].raw());
    return;
  }
  for (int c = 0; c < classCount; ++c) probs[c] = sigmoidQ12(z[size_t(c)]);
  normalise(probs.first(size_t(classCount)));
}

int32_t FusionScore::score(const FusionFeatures& x) const {
  int64_t s = bias;
  for (int i = 0; i < kFusionFeatureCount; ++i) s += int64_t(weights[size_t(i)]) * x[size_t(i)];
  return int32_t(std::clamp<int64_t>(s, INT32_MIN, INT32_MAX));
}

void FusedClassifier::probabilities(const FusionFeatures& x, std::span<ProbQ> probs) const {
  if (classCount == 2) {
    const ProbQ p = scores[0].calibration.probability(scores[0].score(x));
    probs[1] = p;
    probs[0] = ProbQ::fromRaw(kProbOne - p.raw());
    return;
  }
  for (int c = 0; c < classCount; ++c) {
    probs[c] = scores[size_t(c)].calibration.probability(scores[size_t(c)].score(x));
  }
  normalise(probs.first(size_t(classCount)));
}

void ClassifierModel::probabilities(std::span<const int16_t> features,
                                    std::span<ProbQ> probs) const {
  if (classCount == 2) {
    const ProbQ p = svms[0].calibration.probability(svms[0].score(features));
    probs[1] = p;
    probs[0] = ProbQ::fromRaw(kProbOne - p.raw());
    return;
  }
  for (int c = 0; c < classCount; ++c) {
    probs[c] = svms[c].calibration.probability(svms[c].score(features));
  }
  normalise(probs.first(size_t(classCount)));
}

namespace {

void parsePerson(Reader& r, std::string_view name, StateModel& m) {
  r.need(4, "person model flag");
  const uint8_t present = r.u8();
  r.u8();
  r.u8();
  r.u8();
  if (present > 1) fail(name, "bad person model flag");
  m.hasPerson = present == 1;
  if (!m.hasPerson) return;
  PersonModel& p = m.person;
  r.need(kPersonHeaderBytes + 2 * kGeoCount, "person model header");
  p.neutral.capacity = r.u16();
  p.neutral.densePhase = r.u16();
  p.neutral.samplePeriod = r.u16();
  p.neutral.priorWeight = r.u16();
  p.gateProbability = ProbQ::fromRaw(r.i16());
  const uint16_t dim = r.u16();
  if (p.neutral.capacity < 1 || p.neutral.capacity > kMaxNeutralSamples ||
      p.neutral.samplePeriod < 1 || p.gateProbability.raw() < 0 ||
      p.gateProbability.raw() > kProbOne) {
    fail(name, "person model has bad neutral-model settings");
  }
  if (dim != kFusionFeatureCount) {
    fail(name, "person model has " + std::to_string(dim) + " fused features, this build " +
                   std::to_string(kFusionFeatureCount));
  }
  for (int16_t& v : p.neutralPrior) v = r.i16();
  for (int i = 0; i < kClassifierCount; ++i) {
    r.need(4, "fused classifier header");
    FusedClassifier& f = p.fused[size_t(i)];
    const uint8_t id = r.u8(), classCount = r.u8(), scoreCount = r.u8();
    r.u8();
    const Classifier c = Classifier(i);
    if (id != i || classCount != classifierClassCount(c) ||
        scoreCount != (classCount == 2 ? 1 : classCount)) {
      fail(name, std::string("fused classifier ") + std::to_string(i) + " (" + classifierName(c) +
                     ") does not match this build's layout");
    }
    f.classCount = classCount;
    for (int k = 0; k < scoreCount; ++k) {
      r.need(kSvmHeaderBytes + 2 * size_t(kFusionFeatureCount), classifierName(c));
      readScore(r, f.scores[size_t(k)]);
    }
  }
}

void writePerson(Writer& w, const StateModel& m) {
  w.u8(m.hasPerson ? 1 : 0);
  w.u8(0);
  w.u8(0);
  w.u8(0);
  if (!m.hasPerson) return;
  const PersonModel& p = m.person;
  w.u16(uint16_t(p.neutral.capacity));
  w.u16(uint16_t(p.neutral.densePhase));
  w.u16(uint16_t(p.neutral.samplePeriod));
  w.u16(uint16_t(p.neutral.priorWeight));
  w.u16(uint16_t(p.gateProbability.raw()));
  w.u16(kFusionFeatureCount);
  for (int16_t v : p.neutralPrior) w.u16(uint16_t(v));
  for (int i = 0; i < kClassifierCount; ++i) {
    const FusedClassifier& f = p.fused[size_t(i)];
    const int scoreCount = f.classCount == 2 ? 1 : f.classCount;
    w.u8(uint8_t(i));
    w.u8(uint8_t(f.classCount));
    w.u8(uint8_t(scoreCount));
    w.u8(0);
    for (int k = 0; k < scoreCount; ++k) writeScore(w, f.scores[size_t(k)]);
  }
}

}  // namespace

StateModel parseStateModel(std::span<const uint8_t> bytes, std::string_view name) {
  Reader r(bytes, name);
  r.need(kHeaderBytes + 4, "header");
  if (std::memcmp(bytes.data(), kStateModelMagic, 8) != 0)
    fail(name, "not a state model (bad magic)");
  // A newer file says so by its version; after that the CRC, so that
  // corruption anywhere reads as corruption, not as a puzzling dimension.
  const size_t body = bytes.size() - 4;
  Reader tail(bytes.subspan(body), name);
  const uint32_t stored = tail.u32();
  const uint32_t actual = wire::crc32(bytes.first(body));
  for (int i = 0; i < 8; ++i) r.u8();
  const uint16_t version = r.u16();
  if (version != kStateModelVersion) {
    fail(name, "version " + std::to_string(version) + ", this build reads version " +
                   std::to_string(kStateModelVersion));
  }
  if (stored != actual) fail(name, "CRC mismatch (file corrupted or truncated)");
  const uint16_t regions = r.u16(), classifiers = r.u16(), geo = r.u16();
  if (regions != kRegionCount || classifiers != kClassifierCount || geo != kGeoCount) {
    fail(name, "has " + std::to_string(regions) + " regions, " + std::to_string(classifiers) +
                   " classifiers, " + std::to_string(geo) + " geometric features; expected " +
                   std::to_string(kRegionCount) + ", " + std::to_string(kClassifierCount) + ", " +
                   std::to_string(kGeoCount));
  }
  StateModel m;
  for (int i = 0; i < kRegionCount; ++i) {
    r.need(kRegionBytes, "region table");
    RegionSpec& s = m.regions[i];
    const uint8_t id = r.u8(), anchor = r.u8();
    s.size = r.u8();
    s.grid = r.u8();
    const uint8_t mirrored = r.u8();
    r.u8();
    s.centreA = FaceQ::fromRaw(r.i16());
    s.centreB = FaceQ::fromRaw(r.i16());
    s.side = FaceQ::fromRaw(r.i16());
    if (id != i || anchor > 1 || mirrored > 1 || s.size < 8 || s.size > kMaxPatchSize ||
        s.grid < 1 || s.grid > s.size - 2 || s.grid > kMaxLbpGrid || s.side.raw() <= 0) {
      fail(name, "region " + std::to_string(i) + " has a bad layout");
    }
    s.region = Region(id);
    s.anchor = Anchor(anchor);
    s.mirrored = mirrored != 0;
  }
  if (m.regions[size_t(Region::EyeLeft)].size != m.regions[size_t(Region::EyeRight)].size ||
      m.regions[size_t(Region::EyeLeft)].grid != m.regions[size_t(Region::EyeRight)].grid) {
    fail(name, "left and right eye patches differ in size (one classifier serves both)");
  }
  for (int i = 0; i < kClassifierCount; ++i) {
    r.need(kClassifierHeaderBytes, "classifier header");
    ClassifierModel& c = m.classifiers[i];
    const uint8_t id = r.u8(), region = r.u8(), classCount = r.u8(), svmCount = r.u8();
    const uint32_t dim = r.u32();
    c.id = Classifier(i);
    if (id != i || region != uint8_t(classifierRegion(c.id)) ||
        classCount != classifierClassCount(c.id) ||
        svmCount != (classCount == 2 ? 1 : classCount)) {
      fail(name, std::string("classifier ") + std::to_string(i) + " (" + classifierName(c.id) +
                     ") does not match this build's layout");
    }
    const uint32_t expected = uint32_t(featureCount(m.region(Region(region))));
    if (dim != expected) {
      fail(name, std::string(classifierName(c.id)) + " has " + std::to_string(dim) +
                     " features, its patch layout gives " + std::to_string(expected));
    }
    c.classCount = classCount;
    c.svms.resize(svmCount);
    for (LinearSvm& s : c.svms) {
      r.need(kSvmHeaderBytes + 2 * size_t(dim), classifierName(c.id));
      s.weights.resize(dim);
      readScore(r, s);
      if (s.bias <= -(1 << 29) || s.bias >= (1 << 29)) {
        fail(name, std::string(classifierName(c.id)) + " bias out of range");
      }
    }
  }
  parsePerson(r, name, m);
  if (r.pos() != body) {
    fail(name, std::to_string(body - r.pos()) + " unexpected bytes after the person model");
  }
  return m;
}

std::vector<uint8_t> serialiseStateModel(const StateModel& m) {
  Writer w;
  for (char ch : kStateModelMagic) w.u8(uint8_t(ch));
  w.u16(kStateModelVersion);
  w.u16(kRegionCount);
  w.u16(kClassifierCount);
  w.u16(kGeoCount);
  for (const RegionSpec& s : m.regions) {
    w.u8(uint8_t(s.region));
    w.u8(uint8_t(s.anchor));
    w.u8(s.size);
    w.u8(s.grid);
    w.u8(s.mirrored ? 1 : 0);
    w.u8(0);
    w.u16(uint16_t(s.centreA.raw()));
    w.u16(uint16_t(s.centreB.raw()));
    w.u16(uint16_t(s.side.raw()));
  }
  for (const ClassifierModel& c : m.classifiers) {
    const uint32_t dim = c.svms.empty() ? 0 : uint32_t(c.svms[0].weights.size());
    w.u8(uint8_t(c.id));
    w.u8(uint8_t(classifierRegion(c.id)));
    w.u8(uint8_t(c.classCount));
    w.u8(uint8_t(c.svms.size()));
    w.u32(dim);
    for (const LinearSvm& s : c.svms) writeScore(w, s);
  }
  writePerson(w, m);
  w.u32(wire::crc32(w.out));
  return w.out;
}

StateModel loadStateModel(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error("state model " + path + ": cannot open");
  const std::vector<uint8_t> bytes{std::istreambuf_iterator<char>(in),
                                   std::istreambuf_iterator<char>()};
  return parseStateModel(bytes, path);
}

}  // namespace mien::states
