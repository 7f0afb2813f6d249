#include "states/temporal.h"

#include <algorithm>
#include <array>
#include <cstdlib>

namespace mien::states {

int argmaxState(std::span<const ProbQ> probs) {
  int best = 0;
  for (int i = 1; i < int(probs.size()); ++i) {
    if (probs[i] > probs[best]) best = i;
  }
  return best;
}

int mapState(std::span<const ProbQ> probs, int previous, ProbQ keep) {
  const int n = int(probs.size());
  if (previous < 0 || previous >= n || n < 2) return argmaxState(probs);
  // Prior: keep for the previous state, (1 - keep) / (n - 1) for the others,
  // Q.14 scaled by (n - 1) so that nothing is rounded.
  const int64_t keepScaled = int64_t(keep.raw()) * (n - 1);
  const int64_t other = int64_t(kProbOne) - keep.raw();
  int best = previous;
  int64_t bestValue = keepScaled * probs[previous].raw();
  for (int i = 0; i < n; ++i) {
    if (i == previous) continue;
    const int64_t v = other * probs[i].raw();
    if (v > bestValue) {
      best = i;
      bestValue = v;
    }
  }
  return best;
}

int filterState(std::span<const ProbQ> probs, std::span<ProbQ> belief, ProbQ keep) {
  constexpr int kMaxClasses = 3;
  const int n = int(probs.size());
  if (n < 2 || n > kMaxClasses || int(belief.size()) != n) return argmaxState(probs);
  int64_t beliefSum = 0;
  for (ProbQ b : belief) beliefSum += b.raw();
  // prior_i (n - 1) = keep (n - 1) b_i + (1 - keep) (1 - b_i): Q.28, < 2^30;
  // times p_i (Q.14) < 2^44, times 2^14 below < 2^58: no int64 overflow.
  std::array<int64_t, kMaxClasses> v{};
  int64_t sum = 0;
  for (int i = 0; i < n; ++i) {
    const int64_t b = beliefSum > 0 ? belief[size_t(i)].raw() : (kProbOne + n / 2) / n;
    const int64_t prior =
        int64_t(keep.raw()) * (n - 1) * b + (int64_t(kProbOne) - keep.raw()) * (kProbOne - b);
    v[size_t(i)] = prior * probs[size_t(i)].raw();
    sum += v[size_t(i)];
  }
  int best = 0;
  for (int i = 0; i < n; ++i) {
    belief[size_t(i)] = sum > 0 ? ProbQ::fromRaw(int32_t((v[size_t(i)] * kProbOne + sum / 2) / sum))
                                : ProbQ::fromRaw(int32_t((kProbOne + n / 2) / n));
    if (v[size_t(i)] > v[size_t(best)]) best = i;
  }
  return best;
}

TemplateSet::TemplateSet(int patchPixels, int capacity, int maxMeanL1, int checkFrames)
    : pixels_(patchPixels),
      capacity_(capacity),
      maxL1_(uint32_t(maxMeanL1) * uint32_t(patchPixels)),
      checkFrames_(checkFrames),
      store_(size_t(capacity) * size_t(patchPixels)),
      states_(size_t(capacity)),
      lastUsed_(size_t(capacity)),
      checkedAt_(size_t(capacity)) {}

TemplateMatch TemplateSet::match(std::span<const uint8_t> patch, uint64_t now) {
  int best = -1;
  uint32_t bestL1 = maxL1_ + 1;
  for (int t = 0; t < count_; ++t) {
    const uint8_t* q = store_.data() + size_t(t) * size_t(pixels_);
    uint32_t l1 = 0;
    // Rows of 30 or 44 pixels between checks keep the early exit cheap.
    for (int i = 0; i < pixels_ && l1 < bestL1; i += 32) {
      const int end = i + 32 < pixels_ ? i + 32 : pixels_;
      for (int j = i; j < end; ++j) l1 += uint32_t(std::abs(int(patch[j]) - int(q[j])));
    }
    if (l1 < bestL1) {
      bestL1 = l1;
      best = t;
    }
  }
  if (best < 0) {
    ++stats_.misses;
    return {};
  }
  lastUsed_[best] = now;
  const bool due = checkFrames_ > 0 && now - checkedAt_[best] >= uint64_t(checkFrames_);
  if (due) {
    ++stats_.misses;
    ++stats_.checked;
  } else {
    ++stats_.hits;
  }
  return {best, due};
}

void TemplateSet::confirm(int index, uint64_t now) {
  checkedAt_[size_t(index)] = now;
}

void TemplateSet::refute(int index) {
  // The last template takes the dropped one's slot; order only breaks ties.
  const int last = count_ - 1;
  if (index != last) {
    std::copy_n(store_.data() + size_t(last) * size_t(pixels_), pixels_,
                store_.data() + size_t(index) * size_t(pixels_));
    states_[size_t(index)] = states_[size_t(last)];
    lastUsed_[size_t(index)] = lastUsed_[size_t(last)];
    checkedAt_[size_t(index)] = checkedAt_[size_t(last)];
  }
  --count_;
  ++stats_.refuted;
}

void TemplateSet::add(std::span<const uint8_t> patch, const States& states, uint64_t now) {
  if (capacity_ <= 0) return;
  int slot = count_;
  if (count_ == capacity_) {
    slot = 0;
    for (int t = 1; t < count_; ++t) {
      if (lastUsed_[t] < lastUsed_[slot]) slot = t;
    }
    ++stats_.evicted;
  } else {
    ++count_;
  }
  for (int j = 0; j < pixels_; ++j) store_[size_t(slot) * size_t(pixels_) + j] = patch[j];
  states_[slot] = states;
  lastUsed_[slot] = now;
  checkedAt_[slot] = now;
  ++stats_.added;
}

void TemplateSet::clear() {
  count_ = 0;
}

}  // namespace mien::states
