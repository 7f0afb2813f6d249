#include "states/neutral_model.h"

#include <algorithm>
#include <cstdlib>

#include "fixed/fixed_math.h"

namespace mien::states {

NeutralGroup neutralGroup(Geo g) {
  switch (g) {
    case Geo::EyeAspectRight:
      return NeutralGroup::RightEye;
    case Geo::EyeAspectLeft:
      return NeutralGroup::LeftEye;
    case Geo::EyeAspectDiff:
      return NeutralGroup::BothEyes;
    case Geo::BrowInnerGap:
    case Geo::BrowHeight:
    case Geo::BrowTilt:
    case Geo::BrowInnerHeight:
    case Geo::BrowInnerToEye:
      return NeutralGroup::Brows;
    default:
      return NeutralGroup::Mouth;
  }
}

NeutralModel::NeutralModel(const GeoFeatures& prior, const NeutralOptions& options)
    : prior_(prior), options_(options) {
  options_.capacity = std::clamp(options_.capacity, 1, kMaxNeutralSamples);
  options_.densePhase = std::max(options_.densePhase, 0);
  options_.samplePeriod = std::max(options_.samplePeriod, 1);
  options_.priorWeight = std::max(options_.priorWeight, 0);
  reset();
}

void NeutralModel::reset() {
  groups_ = {};
  estimate_ = prior_;
  calibrationLeft_ = 0;
  calibrated_ = false;
}

void NeutralModel::calibrate(int frames) {
  reset();
  calibrationLeft_ = std::max(frames, 0);
}

void NeutralModel::update(const GeoFeatures& geo, uint8_t groupMask) {
  if (calibrationLeft_ > 0) {
    groupMask = kAllNeutralGroups;
    if (--calibrationLeft_ == 0) calibrated_ = true;
  }
  for (int gi = 0; gi < kNeutralGroupCount; ++gi) {
    if (!(groupMask >> gi & 1)) continue;
    Group& g = groups_[size_t(gi)];
    const uint32_t seen = g.seen++;
    // Dense at first, then one gated frame in samplePeriod (counted from the
    // end of the dense phase, so that the first sparse one is a period later).
    const bool take =
        seen < uint32_t(options_.densePhase) ||
        (seen - uint32_t(options_.densePhase) + 1) % uint32_t(options_.samplePeriod) == 0;
    if (!take) continue;
    GeoFeatures& row = samples_[size_t(g.next)];
    for (int m = 0; m < kGeoCount; ++m) {
      if (int(neutralGroup(Geo(m))) == gi) row[size_t(m)] = geo[size_t(m)];
    }
    g.next = (g.next + 1) % options_.capacity;
    g.count = std::min(g.count + 1, options_.capacity);
    refresh(NeutralGroup(gi));
  }
}

void NeutralModel::refresh(NeutralGroup group) {
  const Group& g = groups_[size_t(group)];
  const int n = g.count;
  // The prior's weight: n0, or none once an explicit calibration has ended.
  const int64_t n0 = calibrated_ ? 0 : options_.priorWeight;
  std::array<int16_t, kMaxNeutralSamples> column{};
  for (int m = 0; m < kGeoCount; ++m) {
    if (neutralGroup(Geo(m)) != group) continue;
    for (int i = 0; i < n; ++i) column[size_t(i)] = samples_[size_t(i)][size_t(m)];
    // The lower median: unique whatever the selection algorithm does.
    const auto mid = column.begin() + (n - 1) / 2;
    std::nth_element(column.begin(), mid, column.begin() + n);
    const int64_t num = int64_t(n) * *mid + n0 * prior_[size_t(m)];
    const int64_t den = int64_t(n) + n0;
    // Rounded half away from zero (den > 0: n >= 1).
    const int64_t v = num >= 0 ? (num + den / 2) / den : -((-num + den / 2) / den);
    estimate_[size_t(m)] = int16_t(v);
  }
}

namespace {

int64_t distQ12(const FacePoints& p, int i, int j) {
  const int64_t da = int64_t(p[i].x.raw()) - p[j].x.raw();
  const int64_t db = int64_t(p[i].y.raw()) - p[j].y.raw();
  return int64_t(fixed::detail::isqrtRound(uint64_t(da * da + db * db)));
}

int16_t toQ78(int64_t q12) {
  return int16_t(std::clamp<int64_t>(fixed::detail::roundShift(q12, 4), -32767, 32767));
}

}  // namespace

IdentityMeasures identityMeasures(const FacePoints& p) {
  return {toQ78(distQ12(p, 27, 33)), toQ78((distQ12(p, 36, 39) + distQ12(p, 42, 45) + 1) / 2),
          toQ78(distQ12(p, 0, 16)), toQ78(distQ12(p, 31, 35)), toQ78(p[33].y.raw())};
}

IdentityMeasures IdentityCheck::median(
    const std::array<IdentityMeasures, kIdentityHistoryFrames>& rows, int n) {
  IdentityMeasures out{};
  std::array<int16_t, kIdentityHistoryFrames> column{};
  for (int m = 0; m < kIdentityMeasures; ++m) {
    for (int i = 0; i < n; ++i) column[size_t(i)] = rows[size_t(i)][size_t(m)];
    const auto mid = column.begin() + (n - 1) / 2;
    std::nth_element(column.begin(), mid, column.begin() + n);
    out[size_t(m)] = *mid;
  }
  return out;
}

void IdentityCheck::reset() {
  historyCount_ = historyNext_ = probeCount_ = 0;
  probing_ = false;
}

void IdentityCheck::lost() {
  if (historyCount_ > 0) {
    probing_ = true;
    probeCount_ = 0;
  }
}

IdentityCheck::Verdict IdentityCheck::observe(const IdentityMeasures& m) {
  if (probing_) {
    probe_[size_t(probeCount_++)] = m;
    if (probeCount_ < kIdentityProbeFrames) return Verdict::Undecided;
    probing_ = false;
    const IdentityMeasures before = median(history_, historyCount_);
    const IdentityMeasures now = median(probe_, probeCount_);
    bool other = false;
    for (int i = 0; i < kIdentityMeasures; ++i) {
      const int64_t b = before[size_t(i)], d = std::abs(int64_t(now[size_t(i)]) - b);
      other = other || d * 100 > int64_t(kIdentityTolerancePercent) * std::abs(b);
    }
    if (other) historyCount_ = historyNext_ = 0;
    // The probe's frames join the history of whoever this is.
    for (int i = 0; i < probeCount_; ++i) {
      history_[size_t(historyNext_)] = probe_[size_t(i)];
      historyNext_ = (historyNext_ + 1) % kIdentityHistoryFrames;
      historyCount_ = std::min(historyCount_ + 1, kIdentityHistoryFrames);
    }
    return other ? Verdict::Other : Verdict::Same;
  }
  history_[size_t(historyNext_)] = m;
  historyNext_ = (historyNext_ + 1) % kIdentityHistoryFrames;
  historyCount_ = std::min(historyCount_ + 1, kIdentityHistoryFrames);
  return Verdict::Same;
}

}  // namespace mien::states
