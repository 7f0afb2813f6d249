// mien-make-avatars: writes the three bundled avatars (config/avatars/):
// human.glb (Candide-3 fitted to and textured with the astronaut photo),
// cartoon.glb and box.glb (procedural), each with the rig's 16 morph targets.

#include <cstdio>
#include <exception>
#include <filesystem>
#include <string>

#include "avatar/avatar.h"
#include "human_avatar.h"
#include "procedural_avatars.h"

namespace {

const char* kUsage =
    "usage: mien-make-avatars [--config DIR] [--photo PATH] [--out DIR] [--only NAME]\n"
    "  --config DIR   Candide-3 files (default: the source tree's config/)\n"
    "  --photo PATH   the human avatar's photo (default: config/samples/astronaut.png)\n"
    "  --out DIR      where the .glb files go (default: config/avatars/)\n"
    "  --only NAME    human, cartoon or box\n";

}  // namespace

int main(int argc, char** argv) {
  std::string config = MIEN_DEFAULT_CONFIG_DIR;
  std::string photo, out = MIEN_DEFAULT_AVATAR_DIR, only;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--help" || a == "-h") {
      std::fputs(kUsage, stdout);
      return 0;
    }
    if (i + 1 >= argc) {
      std::fprintf(stderr, "mien-make-avatars: %s needs a value\n", a.c_str());
      return 2;
    }
    const std::string v = argv[++i];
    if (a == "--config") {
      config = v;
    } else if (a == "--photo") {
      photo = v;
    } else if (a == "--out") {
      out = v;
    } else if (a == "--only") {
      only = v;
    } else {
      std::fprintf(stderr, "mien-make-avatars: unknown argument '%s'\n", a.c_str());
      return 2;
    }
  }
  if (photo.empty()) photo = config + "/samples/astronaut.png";
  try {
    std::filesystem::create_directories(out);
    auto save = [&](const mien::avatar::Avatar& av, const std::string& name) {
      const std::string path = out + "/" + name + ".glb";
      mien::avatar::saveAvatar(av, path);
      std::size_t verts = 0, tris = 0;
      for (const auto& p : av.primitives) {
        verts += p.positions.size();
        tris += p.indices.size() / 3;
      }
      std::printf("%s: %zu vertices, %zu triangles, %zu targets, %ju bytes\n", path.c_str(), verts,
                  tris, av.targetNames.size(), std::uintmax_t(std::filesystem::file_size(path)));
    };
    if (only.empty() || only == "human") {
      mien::tools::HumanAvatarReport r;
      const auto human = mien::tools::makeHumanAvatar(config, photo, r);
      std::printf("human: fit RMS %.2f px, lips moved up to %.2f px, texture %dx%d\n", r.rmsErrorPx,
                  r.lipShiftPx, r.textureWidth, r.textureHeight);
      save(human, "human");
    }
    if (only.empty() || only == "cartoon") save(mien::tools::makeCartoonAvatar(), "cartoon");
    if (only.empty() || only == "box") save(mien::tools::makeBoxAvatar(), "box");
  } catch (const std::exception& e) {
    std::fprintf(stderr, "mien-make-avatars: %s\n", e.what());
    return 1;
  }
  return 0;
}
