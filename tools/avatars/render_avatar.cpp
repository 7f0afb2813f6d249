// mien-render-avatar: renders one avatar offscreen at given AUs and head
// rotation to a PNG (previews for docs, quick checks of a user's .glb).

#include <cstdio>
#include <cstdlib>
#include <exception>
#include <sstream>
#include <string>
#include <vector>

#include "fit/action_units.h"
#include "render/frame_output.h"
#include "render/gl_context.h"
#include "render/puppet.h"
#include "render/renderer.h"

namespace {

const char* kUsage =
    "usage: mien-render-avatar --avatar PATH --out PNG [--au LBV=0.5,CJV=1,...]\n"
    "                          [--turn RX,RY,RZ] [--size WxH]\n"
    "  --au     AU values by Table I name (default: all 0)\n"
    "  --turn   head rotation in degrees (pitch, yaw, roll)\n"
    "  --size   image size (default 640x480)\n";

[[noreturn]] void usage(const std::string& m) {
  std::fprintf(stderr, "mien-render-avatar: %s\n", m.c_str());
  std::exit(2);
}

}  // namespace

int main(int argc, char** argv) {
  std::string avatarPath, out, aus, turn;
  int w = 640, h = 480;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--help" || a == "-h") {
      std::fputs(kUsage, stdout);
      return 0;
    }
    if (i + 1 >= argc) usage(a + " needs a value");
    const std::string v = argv[++i];
    if (a == "--avatar")
      avatarPath = v;
    else if (a == "--out")
      out = v;
    else if (a == "--au")
      aus = v;
    else if (a == "--turn")
      turn = v;
    else if (a == "--size") {
      if (std::sscanf(v.c_str(), "%dx%d", &w, &h) != 2 || w < 16 || h < 16) usage("bad --size");
    } else
      usage("unknown argument '" + a + "'");
  }
  if (avatarPath.empty() || out.empty()) usage("--avatar and --out are required");
  mien::rig::AuValues au{};
  std::stringstream ss(aus);
  for (std::string item; std::getline(ss, item, ',');) {
    const auto eq = item.find('=');
    bool found = false;
    for (std::size_t k = 0; k < mien::kAuCount && eq != std::string::npos; ++k) {
      if (item.substr(0, eq) == mien::kAuNames[k]) {
        au[k] = std::strtof(item.c_str() + eq + 1, nullptr);
        found = true;
      }
    }
    if (!found) usage("bad --au item '" + item + "'");
  }
  float deg[3] = {0, 0, 0};
  if (!turn.empty() && std::sscanf(turn.c_str(), "%f,%f,%f", &deg[0], &deg[1], &deg[2]) != 3) {
    usage("--turn needs RX,RY,RZ in degrees");
  }
  try {
    mien::render::Puppet puppet = mien::render::Puppet::load(avatarPath);
    std::string error;
    auto ctx = mien::render::createOffscreenContext(w, h, error);
    if (!ctx) throw std::runtime_error(error);
    mien::render::Renderer renderer(*ctx, puppet.avatar());
    mien::render::DrawParams p;
    p.weights = puppet.weights(au);
    p.uvTransforms = puppet.uvTransforms();
    p.pose = mien::render::framingPose(puppet.avatar(), w, h, p.camera);
    p.pose.rotation = glm::radians(glm::vec3(deg[0], deg[1], deg[2]));
    renderer.draw(p);
    std::vector<uint8_t> rgb(std::size_t(w) * std::size_t(h) * 3);
    renderer.readRgb(rgb);
    if (!mien::render::writePng(out, rgb, w, h)) throw std::runtime_error("cannot write " + out);
    std::printf("%s (%s)\n", out.c_str(), renderer.glDescription().c_str());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "mien-render-avatar: %s\n", e.what());
    return 1;
  }
  return 0;
}
