// Where the shipped data is found (config/data_dir.h): the environment,
// PREFIX/share/mien of an install, the build tree's share/mien, in that
// order; never a path compiled in.
#include "config/data_dir.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

namespace mien::config {
namespace {

namespace fs = std::filesystem;

class DataDirTest : public ::testing::Test {
 protected:
  void SetUp() override {
    root_ = fs::temp_directory_path() / ("mien_data_dir_" + std::to_string(getpid()));
    fs::remove_all(root_);
    fs::create_directories(root_);
  }
  void TearDown() override { fs::remove_all(root_); }
  fs::path make(const std::string& rel) {
    fs::create_directories(root_ / rel);
    return root_ / rel;
  }
  void touch(const std::string& rel) { std::ofstream(root_ / rel) << "x"; }
  fs::path root_;
};

TEST_F(DataDirTest, TheEnvironmentWins) {
  make("usr/share/mien");
  EXPECT_EQ(findDataDir("/elsewhere/data", (root_ / "usr/bin").string()), "/elsewhere/data");
}

TEST_F(DataDirTest, AnEmptyEnvironmentValueIsUnset) {
  make("usr/bin");
  make("usr/share/mien");
  EXPECT_EQ(findDataDir("", (root_ / "usr/bin").string()), (root_ / "usr/share/mien").string());
}

TEST_F(DataDirTest, AnInstallFindsItsPrefixWhereverItWasMoved) {
  make("opt/mien-0.1/bin");
  make("opt/mien-0.1/share/mien");
  EXPECT_EQ(findDataDir(nullptr, (root_ / "opt/mien-0.1/bin").string()),
            (root_ / "opt/mien-0.1/share/mien").string());
}

TEST_F(DataDirTest, ABuildTreeIsTheNearestFolderAboveWithACMakeCache) {
  make("build/release/firmware/app");
  make("build/release/share/mien");
  touch("build/release/CMakeCache.txt");
  EXPECT_EQ(findDataDir(nullptr, (root_ / "build/release/firmware/app").string()),
            (root_ / "build/release/share/mien").string());
}

TEST_F(DataDirTest, NothingFoundNamesTheInstalledPlace) {
  make("usr/bin");
  EXPECT_EQ(findDataDir(nullptr, (root_ / "usr/bin").string()),
            (root_ / "usr/share/mien").string());
}

// The tests themselves run in a build tree: its share/mien holds the
// shipped data, the converted landmark model included.
TEST(DataDir, ThisBuildTreeHasItsData) {
  const std::string dir = dataDir();
  EXPECT_EQ(fs::canonical(dir), fs::canonical(fs::path(MIEN_BINARY_DIR) / "share/mien"));
  EXPECT_TRUE(fs::exists(fs::path(dir) / "candide3.wfm"));
  EXPECT_TRUE(fs::exists(fs::path(dir) / "states/state_model.bin"));
  EXPECT_TRUE(fs::exists(fs::path(dir) / "scripts/smile.toml"));
  EXPECT_EQ(buildTreeDir().empty(), false);
}

}  // namespace
}  // namespace mien::config
