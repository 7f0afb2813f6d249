#pragma once
// Reads a recorded landmark sequence (tests/data/landmarks/*.txt): one frame
// per line, the frame number, then 68 x/y pairs as raw Q15_16 pixels. Lines
// that do not hold all 68 pairs are skipped.

#include <cstdint>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "image/landmarks.h"

namespace mien::testing {

inline std::vector<Landmarks68> readRecordedLandmarks(const std::string& path) {
  std::ifstream in(path);
  std::vector<Landmarks68> seq;
  std::string line;
  while (std::getline(in, line)) {
    std::istringstream s(line);
    int frame;
    s >> frame;
    Landmarks68 lm;
    for (auto& p : lm) {
      int64_t x, y;
      s >> x >> y;
      p = {fixed::Q15_16::fromRaw(x), fixed::Q15_16::fromRaw(y)};
    }
    if (s) seq.push_back(lm);
  }
  return seq;
}

}  // namespace mien::testing
