#pragma once
// Where mien's shipped data is at run time: the Candide-3 files, the state
// model, the converted landmark model, the rig, the avatars and the emulated
// camera's scripts (the source tree's config/, plus models/ from the build).
// Nothing here is a path compiled in, so an installed program can be moved
// with its prefix (a relocatable install) and a build tree still finds its
// own data:
//
//   1. $MIEN_DATA_DIR, when set and not empty;
//   2. PREFIX/share/mien, where PREFIX is the folder above the program's own
//      (/usr/bin/mien-device -> /usr/share/mien: what `cmake --install` and
//      the Debian packages lay out);
//   3. BUILD/share/mien, where BUILD is the nearest folder above the program
//      that holds a CMakeCache.txt (a developer's build tree: CMake makes
//      share/mien there, links to config/ and to the converted model).
//
// If none exists the answer is case 2's path, so that a missing file is
// named where an installed program looks for it.

#include <string>

namespace mien::config {

// The data folder, found once per process (then cached; thread-safe).
const std::string& dataDir();

// The folder of the running program (from /proc/self/exe), "" if unknown.
std::string programDir();

// The build tree above the running program (case 3), "" if there is none.
std::string buildTreeDir();

// The lookup itself, on given inputs (for tests): the environment value,
// the program's folder.
std::string findDataDir(const char* env, const std::string& programDir);

}  // namespace mien::config
