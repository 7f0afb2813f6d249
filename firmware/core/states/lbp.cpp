#include "states/lbp.h"

#include <algorithm>

namespace mien::states {

namespace {

constexpr std::array<uint8_t, 256> makeBins() {
  std::array<uint8_t, 256> bins{};
  int next = 0;
  for (int code = 0; code < 256; ++code) {
    // Transitions between circularly adjacent bits: popcount(code ^ rotl(code)).
    const int rot = ((code << 1) | (code >> 7)) & 255;
    int changes = 0;
    for (int v = code ^ rot; v; v &= v - 1) ++changes;
    bins[code] = changes <= 2 ? uint8_t(next++) : uint8_t(kLbpNonUniformBin);
  }
  return bins;
}

constexpr std::array<uint8_t, 256> kBins = makeBins();
static_assert(kBins[255] == 57 && kBins[0] == 0, "58 uniform patterns");

}  // namespace

const std::array<uint8_t, 256>& lbpUniformBins() {
  return kBins;
}

uint8_t lbpCode(std::span<const uint8_t> p, int size, int x, int y) {
  const uint8_t* r0 = p.data() + (y - 1) * size + x;
  const uint8_t* r1 = r0 + size;
  const uint8_t* r2 = r1 + size;
  const uint8_t c = r1[0];
  return uint8_t((r0[-1] >= c) | (r0[0] >= c) << 1 | (r0[1] >= c) << 2 | (r1[1] >= c) << 3 |
                 (r2[1] >= c) << 4 | (r2[0] >= c) << 5 | (r2[-1] >= c) << 6 | (r1[-1] >= c) << 7);
}

int lbpCellStart(int size, int grid, int cell) {
  return 1 + cell * (size - 2) / grid;
}

void lbpGridHistogram(std::span<const uint8_t> patch, int size, int grid, std::span<int16_t> out) {
  std::fill(out.begin(), out.begin() + lbpFeatureCount(grid), int16_t{0});
  // Cell index of every interior column, computed once.
  std::array<uint8_t, 256> cellOf{};
  for (int c = 0; c < grid; ++c) {
    for (int x = lbpCellStart(size, grid, c); x < lbpCellStart(size, grid, c + 1); ++x) {
      cellOf[x] = uint8_t(c);
    }
  }
  // A row's codes at once, lbpCode's comparisons written as plain loops over
  // the row so that the compiler does them 16 pixels at a time (NEON, SSE2).
  std::array<uint8_t, 256> codes{};
  const int m = size - 2;
  for (int y = 1; y < size - 1; ++y) {
    const uint8_t* r0 = patch.data() + (y - 1) * size;
    const uint8_t* r1 = r0 + size;
    const uint8_t* r2 = r1 + size;
    uint8_t* code = codes.data();
    for (int i = 0; i < m; ++i) {
      const uint8_t c = r1[i + 1];
      code[i] = uint8_t((r0[i] >= c) | (r0[i + 1] >= c) << 1 | (r0[i + 2] >= c) << 2 |
                        (r1[i + 2] >= c) << 3 | (r2[i + 2] >= c) << 4 | (r2[i + 1] >= c) << 5 |
                        (r2[i] >= c) << 6 | (r1[i] >= c) << 7);
    }
    int16_t* rowHist = out.data() + cellOf[y] * grid * kLbpBins;
    for (int i = 0; i < m; ++i) ++rowHist[cellOf[i + 1] * kLbpBins + kBins[code[i]]];
  }
}

}  // namespace mien::states
