// The landmark model file: a round trip through serialize/parse, and every
// kind of damaged file refused with one clear line naming it.
#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <memory_resource>
#include <string>
#include <vector>

#include "track/ert_predictor.h"
#include "track/landmark_model.h"
#include "track/synthetic_model.h"
#include "wire/packet.h"

namespace mien::track {
namespace {

void expectSame(const LandmarkModel& a, const LandmarkModel& b) {
  EXPECT_EQ(a.parts, b.parts);
  EXPECT_EQ(a.levels, b.levels);
  EXPECT_EQ(a.treesPerLevel, b.treesPerLevel);
  EXPECT_EQ(a.featuresPerLevel, b.featuresPerLevel);
  EXPECT_EQ(a.depth, b.depth);
  EXPECT_EQ(a.meanShape, b.meanShape);
  EXPECT_EQ(a.anchors, b.anchors);
  EXPECT_EQ(a.deltas, b.deltas);
  ASSERT_EQ(a.splits.size(), b.splits.size());
  for (size_t i = 0; i < a.splits.size(); ++i) {
    EXPECT_EQ(a.splits[i].idx1, b.splits[i].idx1);
    EXPECT_EQ(a.splits[i].idx2, b.splits[i].idx2);
    EXPECT_EQ(a.splits[i].thresh, b.splits[i].thresh);
  }
  EXPECT_EQ(a.leafShifts, b.leafShifts);
  EXPECT_EQ(a.leaves, b.leaves);
}

// The one-line error of parsing these bytes, or "" when they parse.
std::string errorOf(const std::vector<uint8_t>& bytes) {
  try {
    parseLandmarkModel(bytes, "m.mien");
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "";
}

// Re-seals a deliberately inconsistent payload with a valid CRC, so that the
// parser's own checks (not the CRC) must catch it.
std::vector<uint8_t> resealed(std::vector<uint8_t> b) {
  const uint32_t crc = wire::crc32(std::span<const uint8_t>(b).first(b.size() - 4));
  for (int i = 0; i < 4; ++i) b[b.size() - 4 + i] = uint8_t(crc >> (8 * i));
  return b;
}

TEST(TrackModel, RoundTrips) {
  const LandmarkModel m = makeSyntheticModel(3, 2, 5, 40, 4);
  const std::vector<uint8_t> bytes = serializeLandmarkModel(m);
  // Header 20 + mean 68*2*4 + features 2*40*9 + trees 10*(15*6 + 16*(1 + 136*2)) + CRC 4.
  EXPECT_EQ(bytes.size(), 20u + 544 + 720 + 10 * (90 + 16 * 273) + 4);
  expectSame(parseLandmarkModel(bytes, "synthetic"), m);
  EXPECT_EQ(serializeLandmarkModel(parseLandmarkModel(bytes, "synthetic")), bytes);
}

TEST(TrackModel, TruncatedFilesAreRefused) {
  const std::vector<uint8_t> bytes = serializeLandmarkModel(makeSyntheticModel());
  for (size_t n : {size_t(0), size_t(7), size_t(19), size_t(24), size_t(100), bytes.size() / 2,
                   bytes.size() - 5, bytes.size() - 1}) {
    const std::string e = errorOf(std::vector<uint8_t>(bytes.begin(), bytes.begin() + n));
    EXPECT_NE(e.find("landmark model m.mien: truncated"), std::string::npos) << n << ": " << e;
    EXPECT_EQ(e.find('\n'), std::string::npos);
  }
  std::vector<uint8_t> longer = bytes;
  longer.push_back(0);
  EXPECT_NE(errorOf(longer).find("wrong size"), std::string::npos);
}

TEST(TrackModel, AlteredFilesAreRefused) {
  const std::vector<uint8_t> bytes = serializeLandmarkModel(makeSyntheticModel());
  // Any flipped bit after the header: the CRC catches it.
  for (size_t at :
       {size_t(20), size_t(600), bytes.size() / 2, bytes.size() - 5, bytes.size() - 1}) {
    std::vector<uint8_t> b = bytes;
    b[at] ^= 0x10;
    EXPECT_NE(errorOf(b).find("CRC mismatch"), std::string::npos) << at;
  }
  std::vector<uint8_t> magic = bytes;
  magic[0] = 'X';
  EXPECT_NE(errorOf(magic).find("bad magic"), std::string::npos);
  std::vector<uint8_t> version = bytes;
  version[8] = 9;
  EXPECT_NE(errorOf(version).find("unsupported version 9"), std::string::npos);
  std::vector<uint8_t> depth = bytes;
  depth[18] = 0;
  EXPECT_NE(errorOf(depth).find("counts out of range"), std::string::npos);
}

TEST(TrackModel, InconsistentContentIsRefusedEvenWithAGoodCrc) {
  LandmarkModel m = makeSyntheticModel();
  const size_t features = 20 + size_t(m.parts) * 8;  // first anchor byte
  std::vector<uint8_t> b = serializeLandmarkModel(m);
  b[features] = 200;  // anchor >= 68 parts
  EXPECT_NE(errorOf(resealed(b)).find("feature anchor out of range"), std::string::npos);

  LandmarkModel s = makeSyntheticModel();
  s.splits[5].idx2 = uint16_t(s.featuresPerLevel);
  EXPECT_NE(errorOf(serializeLandmarkModel(s)).find("split feature index"), std::string::npos);
  LandmarkModel t = makeSyntheticModel();
  t.splits[2].thresh = 300;
  EXPECT_NE(errorOf(serializeLandmarkModel(t)).find("threshold"), std::string::npos);
  LandmarkModel l = makeSyntheticModel();
  l.leafShifts[3] = 25;
  EXPECT_NE(errorOf(serializeLandmarkModel(l)).find("leaf scale"), std::string::npos);
  LandmarkModel c = makeSyntheticModel();
  c.meanShape[0] = UnitQ(17.0);
  EXPECT_NE(errorOf(serializeLandmarkModel(c)).find("coordinate out of range"), std::string::npos);
  // Leaves big enough that some path could overflow the shape format.
  LandmarkModel o = makeSyntheticModel(1, 3, 200, 64, 3);
  for (auto& v : o.leafShifts) v = 0;
  for (auto& v : o.leaves) v = 30000;
  EXPECT_NE(errorOf(serializeLandmarkModel(o)).find("overflow"), std::string::npos);
}

TEST(TrackModel, MissingFileNamesIt) {
  try {
    loadLandmarkModel("/no/such/landmarks.mien");
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("/no/such/landmarks.mien"), std::string::npos);
  }
  const std::string path = testing::TempDir() + "/track_model_ok.mien";
  const std::vector<uint8_t> bytes = serializeLandmarkModel(makeSyntheticModel());
  std::ofstream(path, std::ios::binary)
      .write(reinterpret_cast<const char*>(bytes.data()), std::streamsize(bytes.size()));
  EXPECT_EQ(loadLandmarkModel(path).treeCount(), 48u);
  std::remove(path.c_str());
}

// A memory resource that counts the bytes it holds (the app's stand-in is
// huge-page memory, firmware/app/huge_page_memory.h).
class CountingMemory : public std::pmr::memory_resource {
 public:
  size_t live = 0;

 private:
  void* do_allocate(size_t bytes, size_t alignment) override {
    live += bytes;
    return std::pmr::new_delete_resource()->allocate(bytes, alignment);
  }
  void do_deallocate(void* p, size_t bytes, size_t alignment) override {
    live -= bytes;
    std::pmr::new_delete_resource()->deallocate(p, bytes, alignment);
  }
  bool do_is_equal(const std::pmr::memory_resource& o) const noexcept override {
    return this == &o;
  }
};

TEST(TrackModel, LeavesLiveWhereTheLoaderIsTold) {
  const LandmarkModel m = makeSyntheticModel(7, 3, 24, 50, 4);
  const std::vector<uint8_t> bytes = serializeLandmarkModel(m);
  EXPECT_EQ(parseLandmarkModel(bytes, "default").leaves.get_allocator().resource(),
            std::pmr::get_default_resource());

  CountingMemory memory;
  {
    LandmarkModel placed = parseLandmarkModel(bytes, "placed", &memory);
    expectSame(placed, m);
    EXPECT_EQ(placed.leaves.get_allocator().resource(), &memory);
    // Only the leaves, allocated once (no growth, no copy).
    EXPECT_EQ(memory.live, placed.leaves.size() * sizeof(int16_t));
    const size_t leafBytes = memory.live;

    // The predictor keeps them where they are and predicts the same.
    ErtPredictor onMemory(std::move(placed));
    ErtPredictor plain(parseLandmarkModel(bytes, "default"));
    EXPECT_EQ(onMemory.model().leaves.get_allocator().resource(), &memory);
    EXPECT_EQ(memory.live, leafBytes);
    const int w = 96, h = 80;
    std::vector<uint8_t> img(size_t(w) * h);
    for (size_t i = 0; i < img.size(); ++i) img[i] = uint8_t((i * 37) ^ (i / w * 11));
    const GreyView g{img.data(), w, h, w};
    const PixelBox box{10, 8, 70, 68};
    std::vector<Landmark> a(size_t(m.parts)), b(size_t(m.parts));
    onMemory.predict(g, box, a);
    plain.predict(g, box, b);
    for (size_t i = 0; i < a.size(); ++i) {
      EXPECT_EQ(a[i].x.raw(), b[i].x.raw()) << i;
      EXPECT_EQ(a[i].y.raw(), b[i].y.raw()) << i;
    }
  }
  EXPECT_EQ(memory.live, 0u);
}

}  // namespace
}  // namespace mien::track
