#include "track/landmark_model.h"

#include <algorithm>
#include <array>
#include <bit>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iterator>
#include <stdexcept>
#include <utility>

#include "wire/packet.h"

namespace mien::track {

namespace {

constexpr std::array<uint8_t, 8> kMagic = {'M', 'I', 'E', 'N', 'E', 'R', 'T', '\n'};
constexpr uint16_t kVersion = 1;
constexpr size_t kHeaderBytes = 20;
constexpr size_t kSplitBytes = 6;

class Reader {
 public:
  explicit Reader(std::span<const uint8_t> b) : b_(b) {}
  uint8_t u8() { return b_[pos_++]; }
  uint16_t u16() {
    const uint16_t v = uint16_t(b_[pos_] | (b_[pos_ + 1] << 8));
    pos_ += 2;
    return v;
  }
  int16_t i16() { return int16_t(u16()); }
  // n little-endian int16 into out.
  void i16s(int16_t* out, size_t n) {
    if constexpr (std::endian::native == std::endian::little) {
      std::memcpy(out, b_.data() + pos_, n * 2);
      pos_ += n * 2;
    } else {
      for (size_t i = 0; i < n; ++i) out[i] = i16();
    }
  }
  uint32_t u32() {
    const uint32_t v = uint32_t(b_[pos_]) | (uint32_t(b_[pos_ + 1]) << 8) |
                       (uint32_t(b_[pos_ + 2]) << 16) | (uint32_t(b_[pos_ + 3]) << 24);
    pos_ += 4;
    return v;
  }
  int32_t i32() { return int32_t(u32()); }
  size_t pos() const { return pos_; }

 private:
  std::span<const uint8_t> b_;
  size_t pos_ = 0;
};

class Writer {
 public:
  void u8(uint8_t v) { out.push_back(v); }
  void u16(uint16_t v) {
    out.push_back(uint8_t(v));
    out.push_back(uint8_t(v >> 8));
  }
  void u32(uint32_t v) {
    for (int i = 0; i < 4; ++i) out.push_back(uint8_t(v >> (8 * i)));
  }
  std::vector<uint8_t> out;
};

// Bytes the payload (header to CRC, exclusive) must have for these counts.
size_t expectedSize(const LandmarkModel& m) {
  const size_t trees = m.treeCount();
  const size_t perLevelFeatures = size_t(m.featuresPerLevel) * (1 + 8);
  const size_t perTree =
      size_t(m.splitsPerTree()) * kSplitBytes + size_t(m.leavesPerTree()) * (1 + 2 * m.parts * 2);
  return kHeaderBytes + size_t(m.parts) * 2 * 4 + size_t(m.levels) * perLevelFeatures +
         trees * perTree;
}

[[noreturn]] void fail(const std::string& name, const std::string& why) {
  throw std::runtime_error("landmark model " + name + ": " + why);
}

}  // namespace

LandmarkModel parseLandmarkModel(std::span<const uint8_t> bytes, const std::string& name,
                                 std::pmr::memory_resource* leafMemory) {
  if (bytes.size() < kHeaderBytes + 4) fail(name, "truncated (no header)");
  for (size_t i = 0; i < kMagic.size(); ++i) {
    if (bytes[i] != kMagic[i]) fail(name, "not a mien landmark model (bad magic)");
  }
  Reader r(bytes.subspan(kMagic.size()));
  const uint16_t version = r.u16();
  if (version != kVersion) fail(name, "unsupported version " + std::to_string(version));
  LandmarkModel m(leafMemory);
  m.parts = r.u16();
  m.levels = r.u16();
  m.treesPerLevel = r.u16();
  m.featuresPerLevel = r.u16();
  m.depth = r.u8();
  const int fractionBits = r.u8();
  if (fractionBits != kUnitFractionBits) fail(name, "unsupported coordinate format");
  if (m.parts < 1 || m.parts > kMaxParts || m.levels < 1 || m.levels > kMaxLevels ||
      m.treesPerLevel < 1 || m.treesPerLevel > kMaxTreesPerLevel || m.featuresPerLevel < 2 ||
      m.featuresPerLevel > kMaxFeaturesPerLevel || m.depth < 1 || m.depth > kMaxDepth) {
    fail(name, "counts out of range");
  }
  const size_t want = expectedSize(m) + 4;
  if (bytes.size() != want) {
    fail(name, (bytes.size() < want ? "truncated (" : "wrong size (") +
                   std::to_string(bytes.size()) + " bytes, expected " + std::to_string(want) + ")");
  }
  const uint32_t stored = Reader(bytes.subspan(want - 4)).u32();
  if (wire::crc32(bytes.first(want - 4)) != stored) fail(name, "CRC mismatch (altered file)");

  Reader p(bytes.subspan(kHeaderBytes));
  const int64_t unitLimit = int64_t{kMaxUnitMagnitude} << kUnitFractionBits;
  auto unit = [&](int32_t raw) {
    if (std::llabs(raw) > unitLimit) fail(name, "coordinate out of range");
    return UnitQ::fromRaw(raw);
  };
  int64_t bound = 0;  // largest |coordinate| any sum of leaves can reach
  m.meanShape.resize(size_t(m.parts) * 2);
  for (auto& v : m.meanShape) {
    v = unit(p.i32());
    bound = std::max<int64_t>(bound, std::llabs(v.raw()));
  }
  const size_t features = size_t(m.levels) * m.featuresPerLevel;
  m.anchors.resize(features);
  m.deltas.resize(features * 2);
  for (int level = 0; level < m.levels; ++level) {
    const size_t base = size_t(level) * m.featuresPerLevel;
    for (int i = 0; i < m.featuresPerLevel; ++i) {
      m.anchors[base + i] = p.u8();
      if (m.anchors[base + i] >= m.parts) fail(name, "feature anchor out of range");
    }
    for (size_t i = 0; i < size_t(m.featuresPerLevel) * 2; ++i)
      m.deltas[base * 2 + i] = unit(p.i32());
  }
  const size_t trees = m.treeCount();
  const size_t leafValues = size_t(m.leavesPerTree()) * 2 * m.parts;
  m.splits.resize(trees * m.splitsPerTree());
  const size_t leafSize = size_t(2) * m.parts;
  m.leafShifts.resize(trees * m.leavesPerTree());
  m.leaves.resize(trees * leafValues);
  for (size_t t = 0; t < trees; ++t) {
    for (int s = 0; s < m.splitsPerTree(); ++s) {
      SplitFeature& f = m.splits[t * m.splitsPerTree() + s];
      f.idx1 = p.u16();
      f.idx2 = p.u16();
      f.thresh = p.i16();
      if (f.idx1 >= m.featuresPerLevel || f.idx2 >= m.featuresPerLevel) {
        fail(name, "split feature index out of range");
      }
      if (f.thresh < -256 || f.thresh > 255) fail(name, "split threshold out of range");
    }
    int64_t biggest = 0;  // largest leaf value of the tree, F24
    for (int leaf = 0; leaf < m.leavesPerTree(); ++leaf) {
      const size_t l = t * m.leavesPerTree() + leaf;
      m.leafShifts[l] = p.u8();
      if (m.leafShifts[l] > kMaxLeafShift) fail(name, "leaf scale out of range");
      // The values straight into place, then their largest magnitude: two
      // loops the compiler vectorises (16 M values at start-up).
      int16_t* values = &m.leaves[l * leafSize];
      p.i16s(values, leafSize);
      int32_t top = 0;
      for (size_t i = 0; i < leafSize; ++i) top = std::max(top, std::abs(int32_t(values[i])));
      biggest = std::max<int64_t>(biggest, int64_t(top) << (kMaxLeafShift - m.leafShifts[l]));
    }
    bound += biggest;
  }
  // The predictor adds leaves without saturating: refuse a model whose sum
  // could leave the UnitQ range.
  if (bound > UnitQ::kMaxRaw) fail(name, "leaf sums could overflow the shape format");
  return m;
}

LandmarkModel loadLandmarkModel(const std::string& path, std::pmr::memory_resource* leafMemory) {
  std::ifstream in(path, std::ios::binary | std::ios::ate);
  if (!in) fail(path, "cannot open the file (build it with the mien_landmark_model target)");
  // One read of the whole file (33 MB), not a byte at a time.
  const std::streamoff size = in.tellg();
  if (size < 0) fail(path, "cannot tell its size");
  std::vector<uint8_t> bytes(static_cast<size_t>(size));
  in.seekg(0);
  if (!in.read(reinterpret_cast<char*>(bytes.data()), size)) fail(path, "read error");
  return parseLandmarkModel(bytes, path, leafMemory);
}

std::vector<uint8_t> serializeLandmarkModel(const LandmarkModel& m) {
  Writer w;
  w.out.reserve(expectedSize(m) + 4);
  for (uint8_t c : kMagic) w.u8(c);
  w.u16(kVersion);
  w.u16(uint16_t(m.parts));
  w.u16(uint16_t(m.levels));
  w.u16(uint16_t(m.treesPerLevel));
  w.u16(uint16_t(m.featuresPerLevel));
  w.u8(uint8_t(m.depth));
  w.u8(uint8_t(kUnitFractionBits));
  for (UnitQ v : m.meanShape) w.u32(uint32_t(v.raw()));
  for (int level = 0; level < m.levels; ++level) {
    const size_t base = size_t(level) * m.featuresPerLevel;
    for (int i = 0; i < m.featuresPerLevel; ++i) w.u8(m.anchors[base + i]);
    for (size_t i = 0; i < size_t(m.featuresPerLevel) * 2; ++i) {
      w.u32(uint32_t(m.deltas[base * 2 + i].raw()));
    }
  }
  for (size_t t = 0; t < m.treeCount(); ++t) {
    for (int s = 0; s < m.splitsPerTree(); ++s) {
      const SplitFeature& f = m.splits[t * m.splitsPerTree() + s];
      w.u16(f.idx1);
      w.u16(f.idx2);
      w.u16(uint16_t(f.thresh));
    }
    for (int leaf = 0; leaf < m.leavesPerTree(); ++leaf) {
      const size_t l = t * m.leavesPerTree() + leaf;
      w.u8(m.leafShifts[l]);
      for (size_t i = 0; i < size_t(2) * m.parts; ++i)
        w.u16(uint16_t(m.leaves[l * 2 * m.parts + i]));
    }
  }
  w.u32(wire::crc32(w.out));
  return std::move(w.out);
}

}  // namespace mien::track
