// The state model file: round trip, and refusal (one clear line) of every
// truncation, corruption and mismatch; the committed model loads.

#include <gtest/gtest.h>

#include <cstdint>
#include <fstream>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "states/state_model.h"
#include "unit/core/test_states_models.h"
#include "wire/packet.h"

namespace mien::states {
namespace {

StateModel randomModel(uint32_t seed, bool withPerson = true) {
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> w(-32767, 32767), b(-1000000, 1000000);
  StateModel m = makeModel([&](LinearSvm& s, const ClassifierModel& cm, size_t, int) {
    s.bias = b(rng);
    s.weightShift = int8_t(10 + int(cm.id));
    s.calibration = {w(rng), b(rng)};
    for (int16_t& x : s.weights) x = int16_t(w(rng));
  });
  m.hasPerson = withPerson;
  PersonModel& p = m.person;
  p.neutral = {64, 20, 3, 7};
  p.gateProbability = ProbQ::fromRaw(9000);
  for (int16_t& v : p.neutralPrior) v = int16_t(w(rng) / 16);
  for (int c = 0; c < kClassifierCount; ++c) {
    FusedClassifier& f = p.fused[size_t(c)];
    f.classCount = classifierClassCount(Classifier(c));
    for (FusionScore& s : f.scores) {
      s.bias = b(rng);
      s.weightShift = int8_t(c + 4);
      s.calibration = {w(rng), b(rng)};
      for (int16_t& x : s.weights) x = int16_t(w(rng));
    }
  }
  return m;
}

bool sameScore(const FusionScore& p, const FusionScore& q) {
  return p.bias == q.bias && p.weightShift == q.weightShift && p.weights == q.weights &&
         p.calibration.slopeQ24 == q.calibration.slopeQ24 &&
         p.calibration.interceptQ24 == q.calibration.interceptQ24;
}

bool samePerson(const StateModel& a, const StateModel& b) {
  if (a.hasPerson != b.hasPerson) return false;
  if (!a.hasPerson) return true;
  const PersonModel &p = a.person, &q = b.person;
  if (!(p.neutral == q.neutral) || p.gateProbability != q.gateProbability ||
      p.neutralPrior != q.neutralPrior) {
    return false;
  }
  for (int c = 0; c < kClassifierCount; ++c) {
    const FusedClassifier &x = p.fused[size_t(c)], &y = q.fused[size_t(c)];
    if (x.classCount != y.classCount) return false;
    for (int k = 0; k < (x.classCount == 2 ? 1 : x.classCount); ++k) {
      if (!sameScore(x.scores[size_t(k)], y.scores[size_t(k)])) return false;
    }
  }
  return true;
}

bool sameModel(const StateModel& a, const StateModel& b) {
  if (a.regions != b.regions || !samePerson(a, b)) return false;
  for (int c = 0; c < kClassifierCount; ++c) {
    const auto &x = a.classifiers[size_t(c)], &y = b.classifiers[size_t(c)];
    if (x.id != y.id || x.classCount != y.classCount || x.svms.size() != y.svms.size())
      return false;
    for (size_t s = 0; s < x.svms.size(); ++s) {
      const auto &p = x.svms[s], &q = y.svms[s];
      if (p.bias != q.bias || p.weightShift != q.weightShift || p.weights != q.weights ||
          p.calibration.slopeQ24 != q.calibration.slopeQ24 ||
          p.calibration.interceptQ24 != q.calibration.interceptQ24) {
        return false;
      }
    }
  }
  return true;
}

std::string refusal(const std::vector<uint8_t>& bytes) {
  try {
    parseStateModel(bytes, "m.bin");
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "";
}

// Re-computes the trailing CRC after an edit, so that the edit itself is
// what the parser must catch.
void fixCrc(std::vector<uint8_t>& b) {
  const uint32_t crc = wire::crc32(std::span<const uint8_t>(b.data(), b.size() - 4));
  for (int i = 0; i < 4; ++i) b[b.size() - 4 + size_t(i)] = uint8_t(crc >> (8 * i));
}

TEST(StatesModel, RoundTrip) {
  const StateModel m = randomModel(1);
  const std::vector<uint8_t> bytes = serialiseStateModel(m);
  // 16 header + 5 * 12 regions + 6 * 8 classifier headers + 4 CRC, then per
  // SVM 16 + 2 * features: 9 SVMs of 1495 (30x30) + 3 of 2144 (44x44); the
  // person section: 4 flag + 12 settings + 2 * 20 prior + 6 * 4 headers, then
  // 12 fused scores of 16 + 2 * 53.
  const size_t person = 4 + 12 + 40 + 24 + 12 * (16 + 2 * 53);
  EXPECT_EQ(bytes.size(), 16u + 60 + 48 + 4 + 9 * (16 + 2 * 1495) + 3 * (16 + 2 * 2144) + person);
  EXPECT_TRUE(sameModel(parseStateModel(bytes, "m.bin"), m));
  // Without a person section: the flag alone.
  const StateModel bare = randomModel(1, false);
  const std::vector<uint8_t> bareBytes = serialiseStateModel(bare);
  EXPECT_EQ(bareBytes.size(), bytes.size() - person + 4);
  EXPECT_TRUE(sameModel(parseStateModel(bareBytes, "m.bin"), bare));
}

TEST(StatesModel, RefusesEveryTruncation) {
  const std::vector<uint8_t> bytes = serialiseStateModel(randomModel(2));
  for (size_t n = 0; n < bytes.size(); n += (n < 200 ? 1 : 97)) {
    const std::vector<uint8_t> cut(bytes.begin(), bytes.begin() + long(n));
    const std::string why = refusal(cut);
    ASSERT_FALSE(why.empty()) << n;
    EXPECT_EQ(why.find('\n'), std::string::npos);
    EXPECT_EQ(why.rfind("state model m.bin: ", 0), 0u) << why;
  }
}

TEST(StatesModel, RefusesCorruption) {
  const std::vector<uint8_t> bytes = serialiseStateModel(randomModel(3));
  std::mt19937 rng(9);
  for (int trial = 0; trial < 200; ++trial) {
    std::vector<uint8_t> b = bytes;
    b[std::uniform_int_distribution<size_t>(0, b.size() - 1)(rng)] ^= uint8_t(1 + trial % 255);
    EXPECT_FALSE(refusal(b).empty()) << trial;
  }
  std::vector<uint8_t> longer = bytes;
  longer.insert(longer.end() - 4, {0, 0});
  fixCrc(longer);
  EXPECT_NE(refusal(longer).find("unexpected bytes"), std::string::npos) << refusal(longer);
}

TEST(StatesModel, RefusesOtherVersionsAndDimensions) {
  const std::vector<uint8_t> bytes = serialiseStateModel(randomModel(4));
  // A file of the previous format (version 1: 12 measures, no person model)
  // says so, naming the file, before anything else is read.
  std::vector<uint8_t> v1 = bytes;
  v1[8] = 1;
  fixCrc(v1);
  EXPECT_EQ(refusal(v1), "state model m.bin: version 1, this build reads version 2");
  std::vector<uint8_t> v3 = bytes;
  v3[8] = 3;
  EXPECT_NE(refusal(v3).find("version 3, this build reads version 2"), std::string::npos)
      << refusal(v3);
  std::vector<uint8_t> magic = bytes;
  magic[0] = 'X';
  EXPECT_NE(refusal(magic).find("bad magic"), std::string::npos);
  std::vector<uint8_t> grid = bytes;
  grid[16 + 4 * 12 + 3] = 4;  // mouth patch grid 5 -> 4: the SVMs no longer fit
  fixCrc(grid);
  EXPECT_NE(refusal(grid).find("features, its patch layout gives"), std::string::npos)
      << refusal(grid);
  std::vector<uint8_t> geo = bytes;
  geo[14] = 12;
  fixCrc(geo);
  EXPECT_NE(refusal(geo).find("geometric features"), std::string::npos) << refusal(geo);
}

TEST(StatesModel, RefusesABadPersonSection) {
  const std::vector<uint8_t> bytes = serialiseStateModel(randomModel(5));
  // The person section starts right after the last SVM.
  const size_t person = bytes.size() - 4 - (4 + 12 + 40 + 24 + 12 * (16 + 2 * 53));
  ASSERT_EQ(bytes[person], 1);
  std::vector<uint8_t> flag = bytes;
  flag[person] = 2;
  fixCrc(flag);
  EXPECT_NE(refusal(flag).find("bad person model flag"), std::string::npos) << refusal(flag);
  std::vector<uint8_t> capacity = bytes;
  capacity[person + 4] = 0;  // capacity 0 (little-endian u16: low byte first)
  capacity[person + 5] = 0;
  fixCrc(capacity);
  EXPECT_NE(refusal(capacity).find("bad neutral-model settings"), std::string::npos)
      << refusal(capacity);
  std::vector<uint8_t> dim = bytes;
  dim[person + 14] = 52;
  fixCrc(dim);
  EXPECT_NE(refusal(dim).find("52 fused features"), std::string::npos) << refusal(dim);
}

TEST(StatesModel, CommittedModelLoads) {
  const std::string path = std::string(MIEN_SOURCE_DIR) + "/config/states/state_model.bin";
  if (!std::ifstream(path)) GTEST_SKIP() << "no trained model at " << path;
  const StateModel m = loadStateModel(path);
  EXPECT_EQ(m.regions, defaultRegions());
  EXPECT_TRUE(m.hasPerson);
  for (const ClassifierModel& c : m.classifiers) {
    for (const LinearSvm& s : c.svms) {
      // Quantised to use the int16 range: the largest weight is near full scale.
      int maxW = 0;
      for (int16_t w : s.weights) maxW = std::max(maxW, std::abs(int(w)));
      EXPECT_GT(maxW, 16384) << classifierName(c.id);
    }
  }
  EXPECT_THROW(loadStateModel(path + ".missing"), std::runtime_error);
}

}  // namespace
}  // namespace mien::states
