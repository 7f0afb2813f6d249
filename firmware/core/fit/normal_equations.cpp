#include "fit/normal_equations.h"

#include <array>
#include <bit>
#include <cstddef>
#include <limits>

namespace mien::fit {

namespace {

constexpr int kWorkBits = 24;  // fraction bits of the scaled system
constexpr int64_t kMax = std::numeric_limits<int64_t>::max();
constexpr int64_t kMin = std::numeric_limits<int64_t>::min();

int64_t addSat(int64_t a, int64_t b) {
  int64_t r;
  if (__builtin_add_overflow(a, b, &r)) return a < 0 ? kMin : kMax;
  return r;
}

int64_t mulSat(int64_t a, int64_t b) {
  int64_t r;
  if (__builtin_mul_overflow(a, b, &r)) return (a < 0) != (b < 0) ? kMin : kMax;
  return r;
}

// v * 2^-shift, rounded half away from zero; a negative shift multiplies,
// saturating.
int64_t scale2(int64_t v, int shift) {
  if (shift <= 0) {
    if (shift < -62) return v == 0 ? 0 : (v < 0 ? kMin : kMax);
    return mulSat(v, int64_t{1} << -shift);
  }
  if (shift > 62) return 0;
  // On the magnitude in uint64, so that neither |INT64_MIN| nor adding the
  // half LSB to INT64_MAX can overflow: floor(|v| / 2^s) plus the bit below.
  const uint64_t mag = v < 0 ? uint64_t(0) - uint64_t(v) : uint64_t(v);
  const int64_t r = int64_t((mag >> shift) + ((mag >> (shift - 1)) & 1));
  return v < 0 ? -r : r;
}

int bitLength(uint64_t v) {
  return int(std::bit_width(v));  // one instruction, not a loop over the bits
}

// a * b for two kWorkBits values, rounded, saturating.
int64_t mulWork(int64_t a, int64_t b) {
  return scale2(mulSat(a, b), kWorkBits);
}

// a / b for two kWorkBits values, rounded half away from zero.
int64_t divWork(int64_t a, int64_t b) {
  const bool negative = (a < 0) != (b < 0);
  const uint64_t ua = a < 0 ? uint64_t(-(a + 1)) + 1 : uint64_t(a);
  const uint64_t ub = b < 0 ? uint64_t(-(b + 1)) + 1 : uint64_t(b);
  if (ua >= (uint64_t{1} << (63 - kWorkBits))) return negative ? kMin : kMax;
  const uint64_t q = ((ua << kWorkBits) + ub / 2) / ub;
  const int64_t r = q > uint64_t(kMax) ? kMax : int64_t(q);
  return negative ? -r : r;
}

}  // namespace

NormalEquations::NormalEquations(int params) : n_(params < kMaxParams ? params : kMaxParams) {}

void NormalEquations::clear() {
  for (auto& row : h_) row.fill(0);
  g_.fill(0);
  held_.fill(false);
  fastPairs_ = 0;
}

void NormalEquations::addResidual(const fixed::Q15_16* jacobian, fixed::Q15_16 residual) {
  fastPairs_ = 512;  // unchecked magnitudes: no exact fast path after this
  for (int i = 0; i < n_; ++i) {
    const int64_t ji = jacobian[i].raw();
    if (ji == 0) continue;
    g_[i] = addSat(g_[i], ji * residual.raw());
    for (int j = i; j < n_; ++j) h_[i][j] = addSat(h_[i][j], ji * jacobian[j].raw());
  }
}

void NormalEquations::addResidualPair(const fixed::Q15_16* ju, fixed::Q15_16 ru,
                                      const fixed::Q15_16* jv, fixed::Q15_16 rv) {
  // Fast path: with every |value| < 2^26 raw (1024 in Q15_16) a product is
  // below 2^52 and one call adds under 2^53 to an entry, so 512 such calls
  // after clear() cannot overflow int64 (2^62). Otherwise, saturate.
  constexpr int32_t kSmall = 1 << 26;
  auto small = [](int32_t v) { return v > -kSmall && v < kSmall; };
  // The parameters that move this point (for any one landmark most AUs do
  // not): only their rows and columns get a non-zero term, so the sums are
  // the same with the others skipped.
  std::array<int, kMaxParams> moved;
  int count = 0;
  bool fast = fastPairs_ < 512 && small(ru.raw()) && small(rv.raw());
  for (int i = 0; i < n_; ++i) {
    const int32_t a = ju[i].raw(), b = jv[i].raw();
    fast = fast && small(a) && small(b);
    moved[std::size_t(count)] = i;
    count += (a | b) != 0;
  }
  if (!fast) {
    fastPairs_ = 512;  // the sums may now be large: saturate from here on
    addResidual(ju, ru);
    addResidual(jv, rv);
    return;
  }
  ++fastPairs_;
  const int64_t r0 = ru.raw(), r1 = rv.raw();
  for (int p = 0; p < count; ++p) {
    const int i = moved[std::size_t(p)];
    const int64_t a = ju[i].raw(), b = jv[i].raw();
    g_[i] += a * r0 + b * r1;
    int64_t* row = h_[i].data();
    for (int q = p; q < count; ++q) {
      const int j = moved[std::size_t(q)];
      row[j] += a * ju[j].raw() + b * jv[j].raw();
    }
  }
}

void NormalEquations::addPrior(int i, fixed::Q15_16 weight, fixed::Q15_16 offset) {
  h_[i][i] = addSat(h_[i][i], int64_t(weight.raw()) << 16);
  g_[i] = addSat(g_[i], int64_t(weight.raw()) * offset.raw());
}

bool NormalEquations::solve(fixed::Q15_16* delta) const {
  const int n = n_;
  // Column scales k_j: H_jj * 2^(-2 k_j) in [1, 4). Unobserved columns drop out.
  std::array<int, kMaxParams> k{};
  std::array<bool, kMaxParams> active{};
  const int64_t minDiag = int64_t(kMinDiagonal * double(int64_t{1} << 32));
  for (int j = 0; j < n; ++j) {
    active[j] = !held_[j] && h_[j][j] > minDiag;
    if (!active[j]) continue;
    const int log2h = bitLength(uint64_t(h_[j][j])) - 33;  // floor(log2(H_jj))
    k[j] = log2h >= 0 ? log2h / 2 : -((1 - log2h) / 2);    // floor(log2h / 2)
  }
  // Scaled system in kWorkBits: A_ij = H_ij 2^(-k_i - k_j), b_i = g_i 2^(-k_i).
  // Not zeroed: every entry read below is written first (a's upper and
  // lower triangles here, l and ld column by column).
  std::array<std::array<int64_t, kMaxParams>, kMaxParams> a;
  std::array<int64_t, kMaxParams> b{};
  std::array<int, kMaxParams> idx{};
  int m = 0;
  for (int j = 0; j < n; ++j) {
    if (active[j]) idx[m++] = j;
  }
  for (int p = 0; p < m; ++p) {
    const int i = idx[p];
    b[p] = scale2(g_[i], 32 - kWorkBits + k[i]);
    for (int q = p; q < m; ++q) {
      const int j = idx[q];
      a[p][q] = scale2(h_[i][j], 32 - kWorkBits + k[i] + k[j]);
      a[q][p] = a[p][q];
    }
    a[p][p] = addSat(a[p][p], int64_t(kDamping * double(int64_t{1} << kWorkBits)));
  }
  // L D L^T: L unit lower triangular, stored below the diagonal; D on it.
  // ld holds L_it D_t, the same product for every later column j, made once
  // when L_it is known rather than for each j (the same roundings).
  std::array<int64_t, kMaxParams> d{};
  std::array<std::array<int64_t, kMaxParams>, kMaxParams> l, ld;
  for (int j = 0; j < m; ++j) {
    int64_t dj = a[j][j];
    for (int t = 0; t < j; ++t) dj = addSat(dj, -mulWork(mulWork(l[j][t], l[j][t]), d[t]));
    if (dj <= 0) {
      for (int i = 0; i < n; ++i) delta[i] = fixed::Q15_16{};
      return false;
    }
    d[j] = dj;
    for (int i = j + 1; i < m; ++i) {
      int64_t s = a[i][j];
      for (int t = 0; t < j; ++t) s = addSat(s, -mulWork(ld[i][t], l[j][t]));
      l[i][j] = divWork(s, dj);
      ld[i][j] = mulWork(l[i][j], dj);
    }
  }
  // Solve L z = -b, D w = z, L^T y = w.
  std::array<int64_t, kMaxParams> y{};
  for (int i = 0; i < m; ++i) {
    int64_t s = -b[i];
    for (int t = 0; t < i; ++t) s = addSat(s, -mulWork(l[i][t], y[t]));
    y[i] = s;
  }
  for (int i = 0; i < m; ++i) y[i] = divWork(y[i], d[i]);
  for (int i = m - 1; i >= 0; --i) {
    int64_t s = y[i];
    for (int t = i + 1; t < m; ++t) s = addSat(s, -mulWork(l[t][i], y[t]));
    y[i] = s;
  }
  for (int i = 0; i < n; ++i) delta[i] = fixed::Q15_16{};
  for (int p = 0; p < m; ++p) {
    const int j = idx[p];
    // delta_j = y_j 2^(-k_j), from kWorkBits to 16 fraction bits.
    delta[j] = fixed::Q15_16::fromRaw(scale2(y[p], kWorkBits - 16 + k[j]));
  }
  return true;
}

}  // namespace mien::fit
