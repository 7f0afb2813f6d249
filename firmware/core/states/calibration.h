#pragma once
// Score -> probability (eq. 1-2): p = 1 / (1 + exp(-phi x + psi)), phi and
// psi fitted at training time by gradient descent on the histogram ratio of
// eq. 1; here a table of the sigmoid with linear interpolation. Then the
// per-class probabilities of one state set are normalised by their sum.

#include <cstdint>
#include <span>

#include "fixed/q.h"

namespace mien::states {

// Probabilities, [0, 1] in Q1_14 (raw 0..16384).
using ProbQ = fixed::Q1_14;
inline constexpr int32_t kProbOne = 1 << 14;

// Sigmoid argument: Q.12 in, clamped to [-16, 16]; 1025-entry Q.18 table at
// steps of 1/32, linear interpolation of the remaining 7 bits in int64, one
// rounding to Q1_14. Max error 0.75 LSB (Q1_14) against the double sigmoid.
ProbQ sigmoidQ12(int32_t zQ12);

// Calibration of one SVM: z = phi x - psi for the real score x. The integer
// score is x * 2^weightShift, so slope = phi / 2^weightShift and intercept =
// -psi, both in Q.24; z is computed in int64 and rounded to Q.12. Error
// against eq. 2 in double: table 0.75 LSB + argument rounding 0.5 LSB.
struct Calibration {
  int32_t slopeQ24 = 0;
  int32_t interceptQ24 = 0;
  ProbQ probability(int32_t score) const;
  // z of eq. 2 for a score, Q.12, clamped to [-16, 16]: probability(score) ==
  // sigmoidQ12(argumentQ12(score)).
  int32_t argumentQ12(int32_t score) const;
};

// Divides each entry by the sum (rounded; a zero sum gives the uniform
// distribution). Sizes 2..3.
void normalise(std::span<ProbQ> probs);

}  // namespace mien::states
