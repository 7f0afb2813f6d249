// The neutral-face model against an independent reference (a plain list of
// the samples kept, sorted for the median, the blend in double), and its
// gates, sampling, ring, calibration and reset; no heap per frame.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "states/neutral_model.h"
#include "unit/core/allocation_counter.h"

namespace mien::states {
namespace {

// What the model should hold for one group, written the plain way.
struct Reference {
  NeutralOptions o;
  GeoFeatures prior{};
  std::vector<std::vector<int>> samples;  // per measure, in arrival order (oldest first)
  long seen = 0;
  bool calibrated = false;

  void add(const GeoFeatures& g, NeutralGroup group) {
    const long s = seen++;
    const bool take = s < o.densePhase || (s - o.densePhase + 1) % o.samplePeriod == 0;
    if (!take) return;
    for (int m = 0; m < kGeoCount; ++m) {
      if (neutralGroup(Geo(m)) != group) continue;
      auto& v = samples[size_t(m)];
      v.push_back(g[size_t(m)]);
      if (int(v.size()) > o.capacity) v.erase(v.begin());
    }
  }
  int estimate(int m) const {
    const auto& v = samples[size_t(m)];
    if (v.empty()) return prior[size_t(m)];
    std::vector<int> s = v;
    std::sort(s.begin(), s.end());
    const double med = s[(s.size() - 1) / 2];  // the lower median
    const double n = double(s.size()), n0 = calibrated ? 0 : o.priorWeight;
    const double e = (n * med + n0 * prior[size_t(m)]) / (n + n0);
    return int(e >= 0 ? std::floor(e + 0.5) : -std::floor(-e + 0.5));
  }
};

GeoFeatures randomGeo(std::mt19937& rng, int centre, int spread) {
  std::uniform_int_distribution<int> d(-spread, spread);
  GeoFeatures g{};
  for (int16_t& v : g) v = int16_t(centre + d(rng));
  return g;
}

TEST(StatesNeutral, StartsAtThePriorAndFollowsTheGatedMedian) {
  NeutralOptions o;
  o.capacity = 20;
  o.densePhase = 8;
  o.samplePeriod = 3;
  o.priorWeight = 5;
  GeoFeatures prior{};
  for (int m = 0; m < kGeoCount; ++m) prior[size_t(m)] = int16_t(50 + 7 * m);
  NeutralModel model(prior, o);
  EXPECT_EQ(model.estimate(), prior);
  std::array<Reference, kNeutralGroupCount> ref;
  for (auto& r : ref) r = {o, prior, std::vector<std::vector<int>>(kGeoCount), 0, false};
  std::mt19937 rng(5);
  for (int t = 0; t < 300; ++t) {
    // Drifting values, gates on and off per group.
    const GeoFeatures g = randomGeo(rng, 100 + t / 3, 40);
    const uint8_t mask = uint8_t(rng() % 32);
    model.update(g, mask);
    for (int gi = 0; gi < kNeutralGroupCount; ++gi) {
      if (mask >> gi & 1) ref[size_t(gi)].add(g, NeutralGroup(gi));
    }
    for (int m = 0; m < kGeoCount; ++m) {
      const Reference& r = ref[size_t(neutralGroup(Geo(m)))];
      ASSERT_EQ(model.estimate()[size_t(m)], r.estimate(m)) << "frame " << t << " measure " << m;
    }
  }
  EXPECT_GT(model.samplesSeen(NeutralGroup::Mouth), 100u);
}

TEST(StatesNeutral, AGroupWhoseGateIsShutKeepsItsEstimate) {
  NeutralModel model(GeoFeatures{}, NeutralOptions{});
  GeoFeatures g{};
  g.fill(300);
  for (int t = 0; t < 50; ++t) model.update(g, 1u << int(NeutralGroup::RightEye));
  EXPECT_NE(model.estimate()[size_t(Geo::EyeAspectRight)], 0);
  EXPECT_EQ(model.estimate()[size_t(Geo::EyeAspectLeft)], 0);  // a wink: the other eye's shut
  EXPECT_EQ(model.estimate()[size_t(Geo::MouthWidth)], 0);     // mouth gate never passed
  EXPECT_EQ(model.estimate()[size_t(Geo::BrowInnerGap)], 0);   // nor the brows'
  EXPECT_EQ(model.samplesSeen(NeutralGroup::Mouth), 0u);
}

TEST(StatesNeutral, AnExpressionShortOfHalfTheWindowDoesNotMoveTheMedian) {
  NeutralOptions o;  // the defaults the model ships with
  GeoFeatures rest{}, smile{};
  rest.fill(200);
  smile.fill(260);
  NeutralModel model(rest, o);
  for (int t = 0; t < 400; ++t) model.update(rest, kAllNeutralGroups);
  // An ungated smile (its classifiers missed it) held for 5 s at 30 fps.
  for (int t = 0; t < 150; ++t) model.update(smile, kAllNeutralGroups);
  EXPECT_EQ(model.estimate()[size_t(Geo::MouthWidth)], 200);
}

TEST(StatesNeutral, CalibrationTakesEveryFrameThenDropsThePrior) {
  GeoFeatures prior{}, me{};
  prior.fill(100);
  me.fill(180);
  NeutralModel model(prior, NeutralOptions{});
  model.calibrate(10);
  EXPECT_TRUE(model.calibrating());
  for (int t = 0; t < 9; ++t) model.update(me, 0);  // gates shut: taken all the same
  // Still blended with the prior (9 samples, n0 = 10) while calibrating...
  EXPECT_LT(model.estimate()[0], 180);
  model.update(me, 0);
  EXPECT_FALSE(model.calibrating());
  // ...and the samples alone once it has ended.
  model.update(me, kAllNeutralGroups);
  EXPECT_EQ(model.estimate()[0], 180);
  model.reset();
  EXPECT_EQ(model.estimate(), prior);
  EXPECT_EQ(model.samplesSeen(NeutralGroup::RightEye), 0u);
}

TEST(StatesNeutral, NoHeapPerFrame) {
  NeutralModel model(GeoFeatures{}, NeutralOptions{});
  std::mt19937 rng(1);
  std::vector<GeoFeatures> frames;
  for (int t = 0; t < 500; ++t) frames.push_back(randomGeo(rng, 0, 500));
  const long before = gAllocations.load();
  for (const GeoFeatures& g : frames) model.update(g, kAllNeutralGroups);
  EXPECT_EQ(gAllocations.load(), before);
}

IdentityMeasures face(int scale) {
  // A face's proportions; scale (percent) stretches all but the last.
  return {int16_t(100 * scale / 100), int16_t(60 * scale / 100), int16_t(450 * scale / 100),
          int16_t(70 * scale / 100), 150};
}

TEST(StatesIdentity, TheSameFaceComesBackAnotherOneIsNew) {
  IdentityCheck id;
  using V = IdentityCheck::Verdict;
  for (int t = 0; t < 40; ++t) EXPECT_EQ(id.observe(face(100)), V::Same);
  id.lost();
  // The same person, 5 % off (a turned head): the same after the probe.
  for (int t = 0; t + 1 < kIdentityProbeFrames; ++t) EXPECT_EQ(id.observe(face(105)), V::Undecided);
  EXPECT_EQ(id.observe(face(105)), V::Same);
  id.lost();
  // Another person, 20 % larger proportions.
  for (int t = 0; t + 1 < kIdentityProbeFrames; ++t) id.observe(face(120));
  EXPECT_EQ(id.observe(face(120)), V::Other);
  // ...who is then the one compared with: losing and finding them again is the same.
  for (int t = 0; t < 40; ++t) id.observe(face(120));
  id.lost();
  for (int t = 0; t + 1 < kIdentityProbeFrames; ++t) id.observe(face(121));
  EXPECT_EQ(id.observe(face(121)), V::Same);
  // Nothing to compare with after a reset: the first face is the person.
  id.reset();
  id.lost();
  EXPECT_EQ(id.observe(face(80)), V::Same);
}

}  // namespace
}  // namespace mien::states
