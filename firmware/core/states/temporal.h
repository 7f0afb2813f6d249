#pragma once
// Temporal reasoning of §4.2.2-4.3: the MAP estimate with a transition prior
// (eq. 3-4) and the online templates (L1 distance on patch intensities).

#include <cstdint>
#include <span>
#include <vector>

#include "states/calibration.h"

namespace mien::states {

// P_h of §4.2.2: the prior probability of keeping the last observed state;
// the other states share 1 - P_h equally.
inline constexpr double kKeepProbability = 0.6;

// eq. 4: argmax_i P(s_i | previous) * probs[i]. previous < 0 (no observed
// state yet) gives the uniform prior, i.e. argmax probs. Prior in Q1_14,
// products in int64; on a tie the previous state wins, then the lower index.
int mapState(std::span<const ProbQ> probs, int previous, ProbQ keepProbability);

// The index of the largest probability (C1: classifiers alone); ties go to
// the lower index.
int argmaxState(std::span<const ProbQ> probs);

// Past the paper: the forward algorithm under the same transition prior.
// eq. 4 conditions on the last decided state alone, so a state whose
// calibrated probability stays below keep / (keep + (1 - keep) / (n - 1))
// (0.75 for three classes, 0.6 for two, at P_h 0.6) is never entered,
// however many frames show it. Filtering keeps the belief over the classes
// given every frame so far instead:
//   prior_i = P_h b_i + (1 - P_h) / (n - 1) (1 - b_i),  b'_i ∝ prior_i p_i,
// and answers argmax b' (ties to the lower index). A state shown clearly
// for a few frames is entered; a one-frame blip still is not. belief: Q1.14
// in and out (an all-zero belief is uniform); the prior times (n - 1) is
// exact in Q.28, its products with p in int64, and b' is rounded by one
// integer division per class, so the result is the same on every
// architecture.
int filterState(std::span<const ProbQ> probs, std::span<ProbQ> belief, ProbQ keepProbability);

inline constexpr int kMaxTemplateStates = 3;  // states decided by one patch (the mouth's)

struct TemplateStats {
  uint64_t hits = 0;     // patches answered by a template
  uint64_t misses = 0;   // patches that went to the classifiers (checks included)
  uint64_t added = 0;    // templates stored
  uint64_t evicted = 0;  // templates dropped to make room (least recently used)
  uint64_t checked = 0;  // matches re-decided by the classifiers (due for a check)
  uint64_t refuted = 0;  // templates dropped because the classifiers disagreed

  double hitRate() const { return hits + misses ? double(hits) / double(hits + misses) : 0.0; }
  TemplateStats& operator+=(const TemplateStats& o) {
    hits += o.hits;
    misses += o.misses;
    added += o.added;
    evicted += o.evicted;
    checked += o.checked;
    refuted += o.refuted;
    return *this;
  }
};

// The result of a template lookup.
struct TemplateMatch {
  int index = -1;    // the closest template within the threshold; -1: none
  bool due = false;  // its states must be re-decided by the classifiers first
};

// Online templates of one patch region: up to `capacity` stored patches with
// the states the classifiers gave them. Memory is capacity * patch pixels,
// allocated at construction; nothing is allocated per frame.
//
// Past the paper: a template's states are re-checked by the classifiers once
// it has answered for `checkFrames` frames since it was added or last
// confirmed. A template stored with a wrong state would otherwise hold that
// state for as long as the face looks alike (a still face matches its own
// templates frame after frame), because a hit never reaches the classifiers.
class TemplateSet {
 public:
  using States = std::array<int8_t, kMaxTemplateStates>;

  TemplateSet() = default;
  // maxMeanL1: largest mean absolute grey difference per pixel for a match.
  // checkFrames <= 0: never re-checked (the paper's templates).
  TemplateSet(int patchPixels, int capacity, int maxMeanL1, int checkFrames = 0);

  // The stored template closest in L1 distance (uint32 sum of |p - q|,
  // early exit once over the best so far), if within the threshold; it
  // becomes the most recently used. Counts a hit, or a miss when there is
  // no match or the match is due for a check (the classifiers run then).
  TemplateMatch match(std::span<const uint8_t> patch, uint64_t now);
  const States& states(int index) const { return states_[size_t(index)]; }
  // After a check: the classifiers agreed (answers again until the next
  // check), or disagreed (the template is dropped).
  void confirm(int index, uint64_t now);
  void refute(int index);
  // Stores a patch, evicting the least recently used template when full.
  void add(std::span<const uint8_t> patch, const States& states, uint64_t now);
  void clear();

  int size() const { return count_; }
  TemplateStats& stats() { return stats_; }
  const TemplateStats& stats() const { return stats_; }

 private:
  int pixels_ = 0;
  int capacity_ = 0;
  uint32_t maxL1_ = 0;
  int checkFrames_ = 0;
  int count_ = 0;
  std::vector<uint8_t> store_;       // capacity * pixels
  std::vector<States> states_;       // capacity
  std::vector<uint64_t> lastUsed_;   // capacity
  std::vector<uint64_t> checkedAt_;  // capacity: frame it was added or confirmed
  TemplateStats stats_;
};

}  // namespace mien::states
