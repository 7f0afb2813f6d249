// The tracker on bad input (run under ASan in the asan-core preset), with no
// heap allocation per frame, and the cross-architecture hash: the same frame
// sequence gives the same landmarks, bit for bit, on x86-64 and aarch64.
#include <gtest/gtest.h>

#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <new>
#include <optional>
#include <string>
#include <vector>

#include "track/landmark_tracker.h"
#include "track/synthetic_model.h"

#include "unit/core/allocation_counter.h"

namespace mien::track {
namespace {

// The converted dlib model: the host build makes it (target
// mien_landmark_model). A cross build cannot run the converter, so it looks
// for the host release build's file in the same source tree (tools/setup/
// test.sh builds that first); MIEN_LANDMARK_MODEL overrides both.
std::optional<std::string> convertedModel() {
  std::vector<std::string> candidates;
  if (const char* env = std::getenv("MIEN_LANDMARK_MODEL")) candidates.push_back(env);
  candidates.push_back(std::string(MIEN_BINARY_DIR) + "/models/landmarks68.mien");
  candidates.push_back(std::string(MIEN_SOURCE_DIR) + "/build/release/models/landmarks68.mien");
  for (const auto& c : candidates)
    if (std::filesystem::exists(c)) return c;
  return std::nullopt;
}

// A synthetic, face-like grey frame: bright oval on a darker ramp, dark eyes
// and mouth, shifted by (dx, dy). Integer arithmetic, identical everywhere.
std::vector<uint8_t> drawFace(int w, int h, int dx, int dy) {
  std::vector<uint8_t> img(size_t(w) * h);
  const int cx = w / 2 + dx, cy = h / 2 + dy, rx = w / 5, ry = h / 3;
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      int v = 40 + (x * 60) / w + (y * 30) / h;
      const int64_t ex = x - cx, ey = y - cy;
      if (ex * ex * ry * ry + ey * ey * rx * rx <= int64_t(rx) * rx * ry * ry)
        v = 180 + (x + y) % 7;
      auto blob = [&](int bx, int by, int r, int value) {
        if ((x - bx) * (x - bx) + (y - by) * (y - by) <= r * r) v = value;
      };
      blob(cx - rx / 2, cy - ry / 4, rx / 6, 50);
      blob(cx + rx / 2, cy - ry / 4, rx / 6, 50);
      blob(cx, cy + ry / 2, rx / 4, 70);
      blob(cx, cy + ry / 8, rx / 10, 150);
      img[size_t(y) * w + x] = uint8_t(v);
    }
  }
  return img;
}

uint64_t fnv(uint64_t h, int64_t v) {
  for (int i = 0; i < 8; ++i) {
    h ^= uint64_t(v >> (8 * i)) & 0xff;
    h *= 1099511628211ull;
  }
  return h;
}

uint64_t hashResult(uint64_t h, const TrackResult& r) {
  h = fnv(h, r.found);
  h = fnv(h, r.confidence);
  h = fnv(h, r.box.left);
  h = fnv(h, r.box.top);
  h = fnv(h, r.box.right);
  h = fnv(h, r.box.bottom);
  for (const auto& p : r.landmarks) h = fnv(fnv(h, p.x.raw()), p.y.raw());
  return h;
}

// Tracks through 12 frames of a face moving right and down; the predictor's
// raw output in a box that follows it is hashed too, so the hash covers the
// arithmetic even when the tracker (rightly) finds no face.
uint64_t hashSequence(LandmarkModel model, TrackerOptions options = {}) {
  LandmarkTracker tracker(std::move(model), options);
  uint64_t h = 14695981039346656037ull;
  const int w = 320, hgt = 240;
  for (int k = 0; k < 12; ++k) {
    const std::vector<uint8_t> img = drawFace(w, hgt, 2 * k, k);
    const GreyView g{img.data(), w, hgt, w};
    const PixelBox box{96 + 2 * k, 56 + k, 224 + 2 * k, 184 + k};
    TrackResult r = tracker.tracking() ? tracker.track(g) : tracker.start(g, box);
    h = hashResult(h, r);
    TrackResult raw;
    const_cast<ErtPredictor&>(tracker.predictor()).predict(g, box, raw.landmarks);
    raw.box = tracker.boxFromLandmarks(raw.landmarks);
    h = hashResult(h, raw);
  }
  return h;
}

// Golden hashes, recorded on x86-64 and checked on every architecture. They
// change only when the integer arithmetic (or the model file) changes; the
// failure message prints the new value.
constexpr uint64_t kSyntheticHash = 0x839dd5745b695ddcull;
constexpr uint64_t kDlibModelHash = 0xf9719d07a3bc509full;

TEST(TrackTracker, SyntheticModelHashIsTheSameOnEveryArchitecture) {
  const uint64_t h = hashSequence(makeSyntheticModel(5, 4, 40, 100, 4));
  std::printf("synthetic-model tracking hash: 0x%016llx\n", (unsigned long long)h);
  EXPECT_EQ(h, kSyntheticHash) << std::hex << "got 0x" << h;
}

TEST(TrackTracker, ConvertedModelHashIsTheSameOnEveryArchitecture) {
  const auto path = convertedModel();
  if (!path)
    GTEST_SKIP() << "no converted landmark model (build mien_landmark_model in build/release)";
  const uint64_t h = hashSequence(loadLandmarkModel(*path));
  std::printf("converted-model tracking hash: 0x%016llx (%s)\n", (unsigned long long)h,
              path->c_str());
  EXPECT_EQ(h, kDlibModelHash) << std::hex << "got 0x" << h;
}

// Fewer trees per level on tracked frames: its own golden hash; a limit of
// the whole level or more is the full cascade, bit for bit.
constexpr uint64_t kSyntheticFewerTreesHash = 0xe641ae973c4e64d7ull;

TEST(TrackTracker, FewerTreesWhileTrackingHashesTheSameEverywhere) {
  TrackerOptions o;
  o.trackedTrees = 13;  // of 40
  const uint64_t h = hashSequence(makeSyntheticModel(5, 4, 40, 100, 4), o);
  std::printf("synthetic-model tracking, 13 trees a level: 0x%016llx\n", (unsigned long long)h);
  EXPECT_NE(h, kSyntheticHash);
  EXPECT_EQ(h, kSyntheticFewerTreesHash) << std::hex << "got 0x" << h;
  for (int all : {40, 500}) {
    o.trackedTrees = all;
    EXPECT_EQ(hashSequence(makeSyntheticModel(5, 4, 40, 100, 4), o), kSyntheticHash) << all;
  }
}

// Frames and boxes that must give a clean "no face" and never read outside.
void expectNoFaceOnBadInput(LandmarkTracker& t) {
  const uint8_t one = 128;
  EXPECT_FALSE(t.start({&one, 1, 1, 1}, {0, 0, 0, 0}).found);
  EXPECT_FALSE(t.start({&one, 1, 1, 1}, {-50, -50, 50, 50}).found);
  EXPECT_FALSE(t.track({&one, 1, 1, 1}).found);
  EXPECT_FALSE(t.start(GreyView{}, {0, 0, 99, 99}).found);
  // A wide strip: 10000 x 10 of a ramp, boxes inside, across and far away.
  std::vector<uint8_t> strip(10000 * 10);
  for (size_t i = 0; i < strip.size(); ++i) strip[i] = uint8_t(i * 37);
  const GreyView s{strip.data(), 10000, 10, 10000};
  for (const PixelBox& b :
       {PixelBox{0, 0, 9, 9}, PixelBox{4000, -100, 4200, 100}, PixelBox{0, 0, 9999, 9999},
        PixelBox{-100000, -100000, -90000, -90000}, PixelBox{9990, 0, 10100, 110},
        PixelBox{2147483000, 0, 2147483600, 600}, PixelBox{50, 50, 10, 10}}) {
    EXPECT_FALSE(t.start(s, b).found) << b.left << "," << b.top;
  }
  // Black and white 640x480 frames, box in the middle and half outside.
  for (uint8_t v : {uint8_t(0), uint8_t(255)}) {
    const std::vector<uint8_t> flat(640 * 480, v);
    const GreyView f{flat.data(), 640, 480, 640};
    EXPECT_FALSE(t.start(f, {220, 140, 420, 340}).found);
    EXPECT_FALSE(t.start(f, {540, 380, 740, 580}).found);
    EXPECT_FALSE(t.track(f).found);
  }
  // A real face frame, box wholly outside it.
  const std::vector<uint8_t> face = drawFace(320, 240, 0, 0);
  const GreyView g{face.data(), 320, 240, 320};
  EXPECT_FALSE(t.start(g, {400, 300, 528, 428}).found);
  EXPECT_FALSE(t.start(g, {-300, -300, -150, -150}).found);
  EXPECT_FALSE(t.tracking());
}

TEST(TrackTracker, BadInputGivesNoFaceWithTheSyntheticModel) {
  LandmarkTracker t(makeSyntheticModel());
  expectNoFaceOnBadInput(t);
}

TEST(TrackTracker, BadInputGivesNoFaceWithTheConvertedModel) {
  const auto path = convertedModel();
  if (!path)
    GTEST_SKIP() << "no converted landmark model (build mien_landmark_model in build/release)";
  LandmarkTracker t(loadLandmarkModel(*path));
  expectNoFaceOnBadInput(t);
}

TEST(TrackTracker, NoHeapAllocationPerFrame) {
  TrackerOptions o;
  o.trackedTrees = 20;
  LandmarkTracker t(makeSyntheticModel(2, 5, 50, 200, 4)),
      warm(makeSyntheticModel(2, 5, 50, 200, 4), o);
  const std::vector<uint8_t> img = drawFace(320, 240, 0, 0);
  const GreyView g{img.data(), 320, 240, 320};
  const long before = gAllocations.load();
  for (int k = 0; k < 5; ++k) {
    t.start(g, {96, 56, 224, 184});
    t.track(g);
    warm.start(g, {96, 56, 224, 184});
    warm.track(g);
    Landmarks68 out;
    const_cast<ErtPredictor&>(t.predictor()).predict(g, {90, 50, 230, 190}, out);
  }
  EXPECT_EQ(gAllocations.load(), before);
}

// dlib's cascade written out plainly from the kernels (ert_kernels.h): each
// chosen leaf shifted and added to the shape on its own.
std::vector<Landmark> predictOneLeafAtATime(const LandmarkModel& m, const GreyView& g,
                                            const PixelBox& box) {
  std::vector<int32_t> mean, shape;
  for (const UnitQ& v : m.meanShape) mean.push_back(v.raw());
  shape = mean;
  std::vector<uint8_t> pixels(size_t(m.featuresPerLevel));
  for (int level = 0; level < m.levels; ++level) {
    const Similarity t = similarityBetween(mean, shape);
    for (int i = 0; i < m.featuresPerLevel; ++i) {
      const size_t f = size_t(level) * m.featuresPerLevel + size_t(i);
      const int k = m.anchors[f];
      const UnitPoint anchor{UnitQ::fromRaw(shape[2 * k]), UnitQ::fromRaw(shape[2 * k + 1])};
      pixels[size_t(i)] = *pixelAddressOrZero(
          g, featurePositionWide(anchor, t, {m.deltas[2 * f], m.deltas[2 * f + 1]}, box));
    }
    for (int j = 0; j < m.treesPerLevel; ++j) {
      const size_t tree = size_t(level) * m.treesPerLevel + size_t(j);
      const int leaf = treeLeaf(m.treeSplits(tree), m.depth, pixels.data());
      addLeaf(shape.data(), m.treeLeaf(tree, leaf), 2 * m.parts, m.leafShift(tree, leaf));
    }
  }
  std::vector<Landmark> out;
  for (int i = 0; i < m.parts; ++i)
    out.push_back(
        unitToPixel({UnitQ::fromRaw(shape[2 * i]), UnitQ::fromRaw(shape[2 * i + 1])}, box));
  return out;
}

TEST(TrackTracker, PredictorAddsTheSameLeavesAsOneAtATime) {
  // The predictor files each level's leaves by shift and adds each shift's
  // run at once (in blocks of 255 for 68 points, or as int32 sums for other
  // lengths). 600 trees a level, most of their leaves of shift 24 with
  // values over the whole int16 range (a run of more than two blocks), the
  // rest 18..22; and the same model cut to 5 points.
  LandmarkModel m = makeSyntheticModel(5, 2, 600, 64, 3);
  uint32_t s = 77;
  auto next = [&s]() {
    s ^= s << 13;
    s ^= s >> 17;
    s ^= s << 5;
    return s;
  };
  for (size_t l = 0; l < m.leafShifts.size(); ++l) {
    if (next() % 8 == 0) continue;
    m.leafShifts[l] = 24;
    for (int k = 0; k < 2 * m.parts; ++k)
      m.leaves[l * 2 * size_t(m.parts) + size_t(k)] = int16_t(int32_t(next() % 65536) - 32768);
  }
  LandmarkModel few = m;
  few.parts = 5;
  few.meanShape.resize(10);
  for (auto& a : few.anchors) a = uint8_t(a % 5);
  few.leaves.clear();
  for (size_t l = 0; l < m.leafShifts.size(); ++l)
    for (int k = 0; k < 10; ++k) few.leaves.push_back(m.leaves[l * 136 + size_t(k)]);
  const std::vector<uint8_t> img = drawFace(320, 240, 0, 0);
  const GreyView g{img.data(), 320, 240, 320};
  for (const LandmarkModel* model : {&m, &few}) {
    ErtPredictor p(*model);
    std::vector<Landmark> got(size_t(model->parts));
    for (const PixelBox& box : {PixelBox{96, 56, 224, 184}, PixelBox{-30, 10, 200, 240}}) {
      p.predict(g, box, got);
      const std::vector<Landmark> expect = predictOneLeafAtATime(*model, g, box);
      for (int i = 0; i < model->parts; ++i) {
        EXPECT_EQ(got[size_t(i)].x, expect[size_t(i)].x) << model->parts << " " << i;
        EXPECT_EQ(got[size_t(i)].y, expect[size_t(i)].y) << model->parts << " " << i;
      }
    }
  }
}

TEST(TrackTracker, RefusesAModelWithout68Points) {
  LandmarkModel m = makeSyntheticModel();
  m.parts = 5;
  m.meanShape.resize(10);
  EXPECT_THROW(LandmarkTracker{m}, std::invalid_argument);
}

TEST(TrackTracker, BoxFromLandmarksInvertsThePrediction) {
  // Landmarks that are the mean shape drawn in a box give that box back.
  const LandmarkModel m = makeSyntheticModel();
  LandmarkTracker t(m);
  for (const PixelBox& box : {PixelBox{10, 20, 138, 148}, PixelBox{-50, 7, 250, 307}}) {
    Landmarks68 p;
    for (int i = 0; i < 68; ++i)
      p[i] = unitToPixel({m.meanShape[2 * i], m.meanShape[2 * i + 1]}, box);
    EXPECT_EQ(t.boxFromLandmarks(p), box);
  }
}

}  // namespace
}  // namespace mien::track
