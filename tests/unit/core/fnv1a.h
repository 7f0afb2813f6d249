#pragma once
// 64-bit FNV-1a over the eight little-endian bytes of each value: the hash of
// the cross-architecture golden tests (the same on x86-64 and aarch64).

#include <cstdint>

namespace mien::testing {

struct Fnv1a {
  uint64_t value = 14695981039346656037ull;
  void add(int64_t v) {
    for (int i = 0; i < 8; ++i) {
      value ^= uint64_t(v >> (8 * i)) & 0xff;
      value *= 1099511628211ull;
    }
  }
};

}  // namespace mien::testing
