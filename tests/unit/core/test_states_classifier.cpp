// Calibration, scoring and the MAP of eq. 3-4 against double references.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

#include "states/calibration.h"
#include "states/state_model.h"
#include "states/temporal.h"

namespace mien::states {
namespace {

double sigmoid(double z) {
  return 1.0 / (1.0 + std::exp(-z));
}

TEST(StatesCalibration, SigmoidTableWithinOneLsb) {
  double maxErr = 0;
  for (int z = -80000; z <= 80000; ++z) {
    const double expected = sigmoid(std::clamp(z, -65536, 65536) / 4096.0) * 16384;
    maxErr = std::max(maxErr, std::fabs(sigmoidQ12(z).raw() - expected));
  }
  std::printf("[ measured ] sigmoidQ12: max error %.4f LSB (Q1_14)\n", maxErr);
  EXPECT_LE(maxErr, 0.75);
  EXPECT_EQ(sigmoidQ12(0).raw(), 8192);
  EXPECT_EQ(sigmoidQ12(-1 << 24).raw(), 0);
  EXPECT_EQ(sigmoidQ12(1 << 24).raw(), 16384);
}

TEST(StatesCalibration, ProbabilityFollowsEquation2) {
  // phi = 1.7, psi = -0.4, integer scores with weightShift 10.
  const double phi = 1.7, psi = -0.4;
  Calibration c{int32_t(std::lround(phi / 1024 * (1 << 24))),
                int32_t(std::lround(-psi * (1 << 24)))};
  for (int s = -20000; s <= 20000; s += 37) {
    const double expected = sigmoid(phi * (s / 1024.0) - psi) * 16384;
    // Table 0.75 LSB + Q.12 argument rounding (slope 1/4 * 2^-13 * 2^14 = 0.5 LSB).
    EXPECT_NEAR(c.probability(s).raw(), expected, 1.25) << s;
  }
}

TEST(StatesCalibration, NormaliseDividesBySum) {
  std::vector<ProbQ> p = {ProbQ(0.2), ProbQ(0.6), ProbQ(0.2)};
  normalise(p);
  EXPECT_NEAR(p[0].toDouble(), 0.2, 1e-4);
  EXPECT_NEAR(p[1].toDouble(), 0.6, 1e-4);
  std::vector<ProbQ> q = {ProbQ(0.1), ProbQ(0.1), ProbQ(0.3)};
  normalise(q);
  EXPECT_NEAR(q[2].toDouble(), 0.6, 1e-4);
  EXPECT_NEAR(q[0].toDouble(), 0.2, 1e-4);
  std::vector<ProbQ> z(3);
  normalise(z);
  for (ProbQ v : z) EXPECT_EQ(v.raw(), 5461);  // round(16384 / 3)
}

TEST(StatesClassifier, ScoreIsTheIntegerDotProduct) {
  std::mt19937 rng(5);
  std::uniform_int_distribution<int> w(-32767, 32767), x(0, 49), g(-2048, 2048);
  LinearSvm svm;
  svm.bias = -123456;
  const int n = lbpFeatureCount(6) + kGeoCount;
  svm.weights.resize(size_t(n));
  std::vector<int16_t> f(static_cast<size_t>(n));
  double expected = svm.bias;
  for (int i = 0; i < n; ++i) {
    svm.weights[size_t(i)] = int16_t(w(rng));
    // Counts of a real histogram are small; geometric features span +-2048.
    f[size_t(i)] = int16_t(i < n - kGeoCount ? (i % 59 == 0 ? x(rng) : x(rng) % 2) : g(rng));
    expected += double(svm.weights[size_t(i)]) * f[size_t(i)];
  }
  EXPECT_EQ(double(svm.score(f)), expected);
}

TEST(StatesClassifier, BinaryProbabilitiesSumToOne) {
  ClassifierModel m;
  m.classCount = 2;
  m.svms.resize(1);
  m.svms[0].weights = {100, -50};
  m.svms[0].calibration = {1 << 16, 0};  // z = score / 256
  std::vector<int16_t> f = {3, 2};       // score 200
  std::vector<ProbQ> p(2);
  m.probabilities(f, p);
  EXPECT_NEAR(p[1].raw(), sigmoid(200.0 / 256) * 16384, 1.0);
  EXPECT_EQ(p[0].raw() + p[1].raw(), 16384);
}

// eq. 4 in double: prior P_h for the previous state, (1 - P_h)/(n - 1) else.
int referenceMap(const std::vector<double>& p, int prev, double keep) {
  int best = -1;
  double bestV = -1;
  const int n = int(p.size());
  auto consider = [&](int i) {
    const double prior = prev < 0 ? 1.0 / n : (i == prev ? keep : (1 - keep) / (n - 1));
    const double v = prior * p[size_t(i)];
    if (v > bestV + 1e-12) {
      bestV = v;
      best = i;
    }
  };
  if (prev >= 0) consider(prev);
  for (int i = 0; i < n; ++i) {
    if (i != prev) consider(i);
  }
  return best;
}

TEST(StatesMap, MatchesDoubleReference) {
  std::mt19937 rng(11);
  std::uniform_int_distribution<int> raw(0, 16384);
  int disagreements = 0, changed = 0;
  for (int trial = 0; trial < 20000; ++trial) {
    const int n = 2 + trial % 2;
    std::vector<ProbQ> p(static_cast<size_t>(n));
    std::vector<double> pd(static_cast<size_t>(n));
    for (int i = 0; i < n; ++i) {
      p[size_t(i)] = ProbQ::fromRaw(raw(rng));
      pd[size_t(i)] = p[size_t(i)].toDouble();
    }
    const int prev = trial % 4 - 1;  // -1 .. 2
    if (prev >= n) continue;
    const int got = mapState(p, prev, ProbQ(kKeepProbability));
    // The Q1_14 prior is 0.600037: only near-ties may differ.
    if (got != referenceMap(pd, prev, ProbQ(kKeepProbability).toDouble())) ++disagreements;
    if (prev >= 0 && got != argmaxState(p)) ++changed;
  }
  EXPECT_EQ(disagreements, 0);
  EXPECT_GT(changed, 1000);  // the prior does keep states that argmax would flip
}

TEST(StatesMap, KeepsPreviousUnlessClearlyBeaten) {
  // Binary, P_h = 0.6: keep unless p_other > 0.6 (0.6 * (1 - p) < 0.4 * p).
  const ProbQ keep(kKeepProbability);
  std::vector<ProbQ> p = {ProbQ(0.41), ProbQ(0.59)};
  EXPECT_EQ(mapState(p, 0, keep), 0);
  EXPECT_EQ(argmaxState(p), 1);
  p = {ProbQ(0.39), ProbQ(0.61)};
  EXPECT_EQ(mapState(p, 0, keep), 1);
  // Tristate: others share 0.2 each; 0.6 * 0.24 = 0.144 < 0.2 * 0.76.
  std::vector<ProbQ> t = {ProbQ(0.24), ProbQ(0.0), ProbQ(0.76)};
  EXPECT_EQ(mapState(t, 0, keep), 2);
  t = {ProbQ(0.3), ProbQ(0.0), ProbQ(0.7)};
  EXPECT_EQ(mapState(t, 0, keep), 0);  // 0.18 > 0.14
  // No previous state: the plain argmax.
  EXPECT_EQ(mapState(t, -1, keep), 2);
  // P_h is configurable: 0.9 keeps even against 0.85.
  t = {ProbQ(0.15), ProbQ(0.0), ProbQ(0.85)};
  EXPECT_EQ(mapState(t, 0, ProbQ(0.9)), 0);
}

// The forward algorithm in double: belief b over n classes, transition
// keep on the diagonal and (1 - keep) / (n - 1) elsewhere.
int referenceFilter(const std::vector<double>& p, std::vector<double>& b, double keep) {
  const size_t n = p.size();
  std::vector<double> v(n);
  double sum = 0;
  for (size_t i = 0; i < n; ++i) {
    const double prior = keep * b[i] + (1 - keep) / double(n - 1) * (1 - b[i]);
    v[i] = prior * p[i];
    sum += v[i];
  }
  int best = 0;
  for (size_t i = 0; i < n; ++i) {
    b[i] = sum > 0 ? v[i] / sum : 1.0 / double(n);
    if (v[i] > v[size_t(best)]) best = int(i);
  }
  return best;
}

TEST(StatesFilter, MatchesDoubleReference) {
  std::mt19937 rng(12);
  std::uniform_int_distribution<int> raw(0, 16384);
  const ProbQ keep(kKeepProbability);
  int decisions = 0, disagreements = 0, unlikeMap = 0;
  double worst = 0;
  for (int seq = 0; seq < 400; ++seq) {
    const int n = 2 + seq % 2;
    std::vector<ProbQ> belief(static_cast<size_t>(n));  // all zero: uniform
    std::vector<double> bd(static_cast<size_t>(n), 1.0 / n);
    int previous = -1;
    for (int t = 0; t < 50; ++t) {
      std::vector<ProbQ> p(static_cast<size_t>(n));
      std::vector<double> pd(static_cast<size_t>(n));
      int64_t sum = 0;
      for (int i = 0; i < n; ++i) sum += (p[size_t(i)] = ProbQ::fromRaw(raw(rng))).raw();
      if (sum == 0) continue;
      normalise(p);
      for (int i = 0; i < n; ++i) pd[size_t(i)] = p[size_t(i)].toDouble();
      const std::vector<double> before = bd;
      const int want = referenceFilter(pd, bd, keep.toDouble());
      const int got = filterState(p, belief, keep);
      // Decisions may differ only on a near-tie of the double values.
      std::vector<double> v(static_cast<size_t>(n));
      for (int i = 0; i < n; ++i) {
        const double b = before[size_t(i)];
        v[size_t(i)] =
            (keep.toDouble() * b + (1 - keep.toDouble()) / (n - 1) * (1 - b)) * pd[size_t(i)];
      }
      if (got != want && std::abs(v[size_t(got)] - v[size_t(want)]) > 1e-3) ++disagreements;
      for (int i = 0; i < n; ++i)
        worst = std::max(worst, std::abs(belief[size_t(i)].toDouble() - bd[size_t(i)]));
      if (previous >= 0 && got != mapState(p, previous, keep)) ++unlikeMap;
      previous = got;
      ++decisions;
    }
  }
  EXPECT_EQ(disagreements, 0);
  // The belief is rounded to Q1.14 every frame; the filter forgets, so the
  // error stays within a few LSB instead of growing.
  EXPECT_LT(worst, 4.0 / 16384) << worst;
  EXPECT_GT(unlikeMap, decisions / 50);  // it is not eq. 4 under another name
}

TEST(StatesFilter, EntersAStateShownForTwoFramesNotForOne) {
  const ProbQ keep(kKeepProbability);
  // Tristate, neutral known for sure: the prior is (0.2, 0.6, 0.2).
  std::vector<ProbQ> belief = {ProbQ(0.0), ProbQ(1.0), ProbQ(0.0)};
  const std::vector<ProbQ> smile = {ProbQ(0.1), ProbQ(0.3), ProbQ(0.6)};
  // Frame 1: 0.2 * 0.6 = 0.12 < 0.6 * 0.3 = 0.18; eq. 4 says the same.
  EXPECT_EQ(filterState(smile, belief, keep), 1);
  EXPECT_EQ(mapState(smile, 1, keep), 1);
  // Frame 2: the belief now gives the smile 0.375, the prior 0.35 against
  // 0.425: 0.21 > 0.1275. eq. 4 would keep neutral for as long as it lasts.
  EXPECT_EQ(filterState(smile, belief, keep), 2);
  EXPECT_EQ(mapState(smile, 1, keep), 1);
  // One neutral frame after a clear smile does not flip it back.
  std::vector<ProbQ> sure = {ProbQ(0.0), ProbQ(0.0), ProbQ(1.0)};
  const std::vector<ProbQ> blip = {ProbQ(0.05), ProbQ(0.6), ProbQ(0.35)};
  EXPECT_EQ(filterState(blip, sure, keep), 2);  // 0.6 * 0.35 = 0.21 > 0.2 * 0.6
  // An all-zero belief is uniform: the first frame is the plain argmax.
  std::vector<ProbQ> none(3);
  EXPECT_EQ(filterState(smile, none, keep), 2);
  EXPECT_NEAR(none[2].toDouble(), 0.6, 1e-3);
}

TEST(StatesTemplates, MatchAddEvictAndCount) {
  TemplateSet set(16, 2, 4);  // 16 pixels, 2 templates, mean |diff| <= 4, never re-checked
  std::vector<uint8_t> a(16, 100), b(16, 200), c(16, 10);
  EXPECT_EQ(set.match(a, 1).index, -1);
  set.add(a, {1, 0, 0}, 1);
  set.add(b, {2, 1, 0}, 2);
  std::vector<uint8_t> nearA = a;
  for (int i = 0; i < 16; ++i)
    nearA[size_t(i)] = uint8_t(100 + (i % 2 ? 4 : -4));  // mean 4: matches
  const TemplateMatch hit = set.match(nearA, 3);
  ASSERT_EQ(hit.index, 0);
  EXPECT_FALSE(hit.due);
  EXPECT_EQ(set.states(hit.index)[0], 1);
  nearA[0] = 95;  // mean 4.0625: over the threshold
  EXPECT_EQ(set.match(nearA, 4).index, -1);
  // Full: adding c evicts the least recently used, b (a was used at 3).
  set.add(c, {0, 2, 1}, 5);
  EXPECT_EQ(set.size(), 2);
  EXPECT_EQ(set.match(b, 6).index, -1);
  ASSERT_GE(set.match(a, 7).index, 0);
  ASSERT_GE(set.match(c, 8).index, 0);
  EXPECT_EQ(set.states(set.match(c, 9).index)[1], 2);
  EXPECT_FALSE(set.match(c, 1000000).due);  // checkFrames 0: never due
  EXPECT_EQ(set.stats().hits, 5u);
  EXPECT_EQ(set.stats().misses, 3u);
  EXPECT_EQ(set.stats().added, 3u);
  EXPECT_EQ(set.stats().evicted, 1u);
  EXPECT_EQ(set.stats().checked, 0u);
  EXPECT_NEAR(set.stats().hitRate(), 5.0 / 8, 1e-12);
}

TEST(StatesTemplates, DueForACheckAfterCheckFramesThenConfirmedOrRefuted) {
  TemplateSet set(16, 4, 4, 10);  // re-checked after 10 frames
  std::vector<uint8_t> a(16, 100), b(16, 200);
  set.add(a, {1, 0, 0}, 5);
  set.add(b, {0, 1, 0}, 6);
  EXPECT_FALSE(set.match(a, 14).due);  // 9 frames after it was added
  const TemplateMatch dueA = set.match(a, 15);
  ASSERT_EQ(dueA.index, 0);
  EXPECT_TRUE(dueA.due);  // a check counts as a miss: the classifiers run
  EXPECT_EQ(set.stats().hits, 1u);
  EXPECT_EQ(set.stats().misses, 1u);
  EXPECT_EQ(set.stats().checked, 1u);
  // Confirmed: it answers for another 10 frames.
  set.confirm(dueA.index, 15);
  EXPECT_FALSE(set.match(a, 24).due);
  EXPECT_TRUE(set.match(a, 25).due);
  // Refuted: b, the last one, moves into a's slot, and a matches nothing.
  set.refute(0);
  EXPECT_EQ(set.size(), 1);
  EXPECT_EQ(set.match(a, 26).index, -1);
  const TemplateMatch mb = set.match(b, 27);
  ASSERT_EQ(mb.index, 0);
  EXPECT_EQ(set.states(0)[1], 1);
  EXPECT_TRUE(mb.due);  // b was added at 6 and never confirmed
  EXPECT_EQ(set.stats().refuted, 1u);
  // The freed slot takes a new template without evicting.
  set.add(a, {1, 1, 1}, 28);
  EXPECT_EQ(set.size(), 2);
  EXPECT_EQ(set.stats().evicted, 0u);
  EXPECT_FALSE(set.match(a, 29).due);
}

}  // namespace
}  // namespace mien::states
