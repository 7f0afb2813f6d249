#include "config/data_dir.h"

#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <system_error>
#include <vector>

namespace mien::config {

namespace fs = std::filesystem;

namespace {

bool isDir(const fs::path& p) {
  std::error_code ec;
  return fs::is_directory(p, ec);
}

bool isFile(const fs::path& p) {
  std::error_code ec;
  return fs::is_regular_file(p, ec);
}

// How far above the program a build tree's CMakeCache.txt may be
// (BUILD/tests/unit/app/test is three folders down).
constexpr int kBuildTreeDepth = 5;

std::string buildTreeAbove(const std::string& programDir) {
  if (programDir.empty()) return "";
  fs::path dir(programDir);
  for (int i = 0; i <= kBuildTreeDepth && !dir.empty(); ++i) {
    if (isFile(dir / "CMakeCache.txt")) return dir.string();
    const fs::path up = dir.parent_path();
    if (up == dir) break;
    dir = up;
  }
  return "";
}

}  // namespace

std::string programDir() {
  std::vector<char> self(4096, '\0');
  const ssize_t n = readlink("/proc/self/exe", self.data(), self.size() - 1);
  if (n <= 0) return "";
  return fs::path(std::string(self.data(), size_t(n))).parent_path().string();
}

std::string buildTreeDir() {
  return buildTreeAbove(programDir());
}

std::string findDataDir(const char* env, const std::string& programDir) {
  if (env && *env) return env;
  const fs::path installed = programDir.empty()
                                 ? fs::path("/usr/share/mien")
                                 : fs::path(programDir).parent_path() / "share" / "mien";
  if (isDir(installed)) return installed.string();
  if (const std::string build = buildTreeAbove(programDir); !build.empty()) {
    const fs::path data = fs::path(build) / "share" / "mien";
    if (isDir(data)) return data.string();
  }
  return installed.string();
}

const std::string& dataDir() {
  static const std::string dir = findDataDir(std::getenv("MIEN_DATA_DIR"), programDir());
  return dir;
}

}  // namespace mien::config
