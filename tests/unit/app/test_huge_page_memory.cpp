// The huge-page memory mien-device puts the landmark leaves in: blocks of a
// huge page or more are 2 MiB-aligned and advised MADV_HUGEPAGE (the kernel
// marks the mapping "hg"), smaller ones are plain, and the converted model on
// it predicts bit for bit what the default load does.
#include <gtest/gtest.h>

#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <string>

#include "huge_page_memory.h"
#include "track/ert_predictor.h"
#include "track/landmark_model.h"
#include "track/landmark_tracker.h"

namespace mien {
namespace {

// THP's mode, e.g. "madvise", or "" when the kernel has no THP.
std::string thpMode() {
  std::ifstream in("/sys/kernel/mm/transparent_hugepage/enabled");
  std::string line;
  std::getline(in, line);
  const size_t open = line.find('['), close = line.find(']');
  return open == std::string::npos || close == std::string::npos
             ? ""
             : line.substr(open + 1, close - open - 1);
}

// The VmFlags line of the mapping that holds p, from /proc/self/smaps.
std::string vmFlagsOf(const void* p) {
  std::ifstream in("/proc/self/smaps");
  const auto addr = reinterpret_cast<uintptr_t>(p);
  bool inside = false;
  for (std::string line; std::getline(in, line);) {
    unsigned long long lo = 0, hi = 0;
    // Mapping lines start "lo-hi perms ..."; field lines ("Size: ...") do not.
    if (std::sscanf(line.c_str(), "%llx-%llx ", &lo, &hi) == 2) {
      inside = addr >= lo && addr < hi;
    } else if (inside && line.rfind("VmFlags:", 0) == 0) {
      return line;
    }
  }
  return "";
}

TEST(HugePageMemory, BigBlocksAreAlignedAndAdvised) {
  HugePageMemory memory;
  const size_t bytes = 5 * memory.hugePageBytes() + 12345;
  void* p = memory.allocate(bytes, alignof(int16_t));
  ASSERT_NE(p, nullptr);
  EXPECT_EQ(reinterpret_cast<uintptr_t>(p) % memory.hugePageBytes(), 0u);
  std::memset(p, 0x5a, bytes);  // all of it is ours
  const std::string mode = thpMode();
  const bool advised = memory.lastAdviceTaken();
  const std::string flags = vmFlagsOf(p);
  memory.deallocate(p, bytes, alignof(int16_t));
  if (mode.empty() || mode == "never")
    GTEST_SKIP() << "transparent huge pages are off here (" << (mode.empty() ? "absent" : mode)
                 << "): the memory falls back to normal pages";
  EXPECT_TRUE(advised);
  EXPECT_NE(flags.find(" hg"), std::string::npos) << flags;
}

TEST(HugePageMemory, SmallBlocksArePlain) {
  HugePageMemory memory;
  void* p = memory.allocate(4096, 64);
  EXPECT_EQ(reinterpret_cast<uintptr_t>(p) % 64, 0u);
  EXPECT_FALSE(memory.lastAdviceTaken());  // nothing big asked for yet
  memory.deallocate(p, 4096, 64);
  EXPECT_TRUE(memory.is_equal(memory));
  EXPECT_FALSE(memory.is_equal(*std::pmr::new_delete_resource()));
}

TEST(HugePageMemory, ConvertedModelPredictsTheSameOnHugePages) {
  const std::string path = MIEN_BINARY_DIR "/models/landmarks68.mien";
  if (!std::filesystem::exists(path))
    GTEST_SKIP() << "no converted model at " << path << " (build mien_landmark_model)";
  track::ErtPredictor plain(track::loadLandmarkModel(path));
  track::ErtPredictor huge(track::loadLandmarkModel(path, hugePageMemory()));
  ASSERT_EQ(huge.model().leaves.get_allocator().resource(), hugePageMemory());
  EXPECT_EQ(
      reinterpret_cast<uintptr_t>(huge.model().leaves.data()) % hugePageMemory()->hugePageBytes(),
      0u);
  EXPECT_EQ(huge.model().leaves, plain.model().leaves);
  const cv::Mat img = cv::imread(std::string(MIEN_SOURCE_DIR) + "/config/samples/astronaut.png",
                                 cv::IMREAD_GRAYSCALE);
  ASSERT_FALSE(img.empty());
  const GreyView g{img.data, img.cols, img.rows, int(img.step[0])};
  // Boxes on and off the face: the leaves chosen differ, the sums must not.
  for (const PixelBox box :
       {PixelBox{170, 70, 330, 230}, PixelBox{0, 0, 120, 120}, PixelBox{300, 300, 511, 511}}) {
    Landmarks68 a, b;
    huge.predict(g, box, a);
    plain.predict(g, box, b);
    for (size_t i = 0; i < a.size(); ++i) {
      EXPECT_EQ(a[i].x.raw(), b[i].x.raw()) << "landmark " << i;
      EXPECT_EQ(a[i].y.raw(), b[i].y.raw()) << "landmark " << i;
    }
  }
}

}  // namespace
}  // namespace mien
