// glTF avatars: the three shipped files have the rig's 16 targets moving the
// right side of the face, a user's ARKit-named .glb drives too, and broken
// files fail with one line naming the file.

#include <gtest/gtest.h>

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <string>

#include "avatar/avatar.h"
#include "render/puppet.h"
#include "rig/rig.h"

namespace mien::avatar {
namespace {

const std::string kAvatarDir = MIEN_SOURCE_DIR "/config/avatars";
const char* kShipped[] = {"human", "cartoon", "box"};

std::string tempPath(const std::string& name) {
  return (std::filesystem::temp_directory_path() /
          ("mien_test_avatar_" + std::to_string(::getpid()) + "_" + name))
      .string();
}

// Mean x of the vertices a target moves (glTF +x is the person's left).
float meanMovedX(const Avatar& a, std::size_t target, std::size_t& moved) {
  double sum = 0;
  moved = 0;
  for (const auto& p : a.primitives) {
    const auto& d = p.targetPositions[target];
    for (std::size_t i = 0; i < d.size(); ++i) {
      if (glm::length(d[i]) > 1e-6f) {
        sum += p.positions[i].x;
        ++moved;
      }
    }
  }
  return moved ? float(sum / double(moved)) : 0.f;
}

TEST(Avatar, ShippedFilesAreSmallAndHaveTheRigTargets) {
  for (const char* name : kShipped) {
    SCOPED_TRACE(name);
    const std::string path = kAvatarDir + "/" + name + ".glb";
    ASSERT_TRUE(std::filesystem::exists(path));
    EXPECT_LT(std::filesystem::file_size(path), 1u << 20);
    const Avatar a = loadAvatar(path);
    ASSERT_EQ(a.targetNames.size(), rig::kTargetCount);
    for (std::size_t t = 0; t < rig::kTargetCount; ++t) {
      EXPECT_EQ(a.targetNames[t], rig::kTargetNames[t]);
      std::size_t moved = 0;
      const float x = meanMovedX(a, t, moved);
      EXPECT_GT(moved, 0u) << a.targetNames[t];
      const std::string n = a.targetNames[t];
      if (n.ends_with("Left")) {
        EXPECT_GT(x, 0.f) << n << " moves the person's left (+x)";
      }
      if (n.ends_with("Right")) {
        EXPECT_LT(x, 0.f) << n;
      }
    }
    const Bounds b = meshBounds(a);
    // A head: 0.1 .. 0.4 m tall, in metres as glTF says.
    EXPECT_GT(b.size().y, 0.1f);
    EXPECT_LT(b.size().y, 0.4f);
  }
}

TEST(Avatar, HumanIsTexturedCandide) {
  const Avatar a = loadAvatar(kAvatarDir + "/human.glb");
  ASSERT_EQ(a.primitives.size(), 2u);  // the face, and its eyelids
  const Primitive& p = a.primitives[0];
  EXPECT_EQ(p.positions.size(), 113u);  // Candide-3's vertices
  EXPECT_EQ(p.indices.size(), 184u * 3);
  ASSERT_EQ(a.images.size(), 2u);
  EXPECT_EQ(p.texture, 0);
  EXPECT_EQ(a.primitives[1].texture, 1);
  EXPECT_GT(a.images[0].width, 32);
  ASSERT_EQ(p.uvs.size(), p.positions.size());
  for (const auto& uv : p.uvs) {
    EXPECT_GE(uv.x, 0.f);
    EXPECT_LE(uv.x, 1.f);
    EXPECT_GE(uv.y, 0.f);
    EXPECT_LE(uv.y, 1.f);
  }
  // The photo is of a face: her left side (+x) is on the image's right (u larger).
  float uLeft = 0, uRight = 0;
  for (std::size_t i = 0; i < p.positions.size(); ++i) {
    (p.positions[i].x > 0 ? uLeft : uRight) += p.uvs[i].x;
  }
  EXPECT_GT(uLeft, uRight);
}

TEST(Avatar, HumanClosesItsEyesWithLidsNotByFoldingTheFace) {
  // The face's own eye-closing targets are empty; each lid's closing target
  // moves only its own eye's lid, downwards, and the lid has no area at rest.
  const Avatar a = loadAvatar(kAvatarDir + "/human.glb");
  ASSERT_EQ(a.primitives.size(), 2u);
  const Primitive& face = a.primitives[0];
  const Primitive& lids = a.primitives[1];
  for (const char* name : {"eyeCloseLeft", "eyeCloseRight"}) {
    SCOPED_TRACE(name);
    const auto it = std::find(a.targetNames.begin(), a.targetNames.end(), name);
    ASSERT_NE(it, a.targetNames.end());
    const std::size_t t = std::size_t(it - a.targetNames.begin());
    for (const auto& d : face.targetPositions[t]) EXPECT_EQ(d, glm::vec3(0.f));
    float down = 0.f;
    for (std::size_t i = 0; i < lids.positions.size(); ++i) {
      const glm::vec3 d = lids.targetPositions[t][i];
      EXPECT_LE(d.y, 0.f);
      // Only the side of the eye it closes (the person's left is +x).
      if (d != glm::vec3(0.f)) {
        EXPECT_EQ(lids.positions[i].x > 0.f, std::string(name) == "eyeCloseLeft");
      }
      down = std::min(down, d.y);
    }
    EXPECT_LT(down, -0.005f) << "a lid closes by more than 5 mm";
  }
  double area = 0;
  for (std::size_t i = 0; i + 2 < lids.indices.size(); i += 3) {
    const glm::vec3 pa = lids.positions[lids.indices[i]], pb = lids.positions[lids.indices[i + 1]],
                    pc = lids.positions[lids.indices[i + 2]];
    area += glm::length(glm::cross(pb - pa, pc - pa));
  }
  EXPECT_LT(area, 1e-9) << "the lids draw nothing at rest";
}

TEST(Avatar, HumanShowsNoTeethBetweenItsLips) {
  // The photo smiles with parted lips; the avatar paints the teeth between
  // them as the dark inside of a mouth (tools/avatars/human_avatar.cpp), so
  // the lips close at rest onto a dark line, not a row of teeth. Candide-3's
  // lip middles (config/candide3_landmarks.txt): outer upper 7, inner upper
  // 87, inner lower 40, outer lower 8.
  const Avatar a = loadAvatar(kAvatarDir + "/human.glb");
  const Primitive& p = a.primitives[0];
  const Image& im = a.images[std::size_t(p.texture)];
  ASSERT_EQ(im.rgba.size(), std::size_t(im.width) * std::size_t(im.height) * 4);
  auto luma = [&](glm::vec2 uv) {
    const int x = std::clamp(int(uv.x * float(im.width)), 0, im.width - 1);
    const int y = std::clamp(int(uv.y * float(im.height)), 0, im.height - 1);
    const uint8_t* px = &im.rgba[(std::size_t(y) * std::size_t(im.width) + std::size_t(x)) * 4];
    return 0.299 * px[0] + 0.587 * px[1] + 0.114 * px[2];
  };
  const glm::vec2 inside = 0.5f * (p.uvs[87] + p.uvs[40]);
  const double lips =
      0.5 * (luma(0.5f * (p.uvs[7] + p.uvs[87])) + luma(0.5f * (p.uvs[40] + p.uvs[8])));
  EXPECT_LT(luma(inside), 0.6 * lips) << "between the lips is darker than the lips";
}

Avatar smallAvatar(const std::vector<std::string>& names) {
  Avatar a;
  a.name = "tri";
  a.targetNames = names;
  Primitive p;
  p.positions = {{0, 0, 0}, {0.1f, 0, 0}, {0, 0.1f, 0}, {0.1f, 0.1f, 0}};
  p.colors = {{1, 0, 0, 1}, {0, 1, 0, 1}, {0, 0, 1, 1}, {1, 1, 1, 1}};
  p.indices = {0, 1, 2, 2, 1, 3};
  for (std::size_t t = 0; t < names.size(); ++t) {
    std::vector<glm::vec3> d(4, glm::vec3(0));
    d[t % 4] = glm::vec3(0, 0.01f * float(t + 1), 0);  // sparse: one vertex
    p.targetPositions.push_back(d);
  }
  a.primitives.push_back(p);
  return a;
}

TEST(Avatar, SaveLoadRoundTripKeepsSparseTargets) {
  const Avatar a = smallAvatar({"jawOpen", "eyeCloseLeft", "browRaiseRight"});
  const std::string path = tempPath("rt.glb");
  saveAvatar(a, path);
  const Avatar b = loadAvatar(path);
  std::filesystem::remove(path);
  ASSERT_EQ(b.targetNames, a.targetNames);
  ASSERT_EQ(b.primitives.size(), 1u);
  const Primitive &pa = a.primitives[0], &pb = b.primitives[0];
  EXPECT_EQ(pb.indices, pa.indices);
  ASSERT_EQ(pb.positions.size(), pa.positions.size());
  for (std::size_t i = 0; i < pa.positions.size(); ++i) {
    EXPECT_EQ(pb.positions[i], pa.positions[i]);
    EXPECT_EQ(pb.colors[i], pa.colors[i]);
  }
  for (std::size_t t = 0; t < a.targetNames.size(); ++t) {
    ASSERT_EQ(pb.targetPositions[t].size(), 4u);
    for (std::size_t i = 0; i < 4; ++i)
      EXPECT_EQ(pb.targetPositions[t][i], pa.targetPositions[t][i]);
  }
}

TEST(Avatar, ArkitNamedUserAvatarIsDrivenByTheArkitMapping) {
  // What a Blender/VRoid "perfect sync" export looks like: ARKit names only.
  const std::string path = tempPath("arkit.glb");
  saveAvatar(smallAvatar({"eyeBlinkLeft", "mouthSmileRight", "browDownLeft", "cheekPuff"}), path);
  render::Puppet puppet = render::Puppet::load(path);
  std::filesystem::remove(path);
  EXPECT_EQ(puppet.binding().arkitBound(), 4u);
  rig::AuValues au{};
  au[index(Au::LEC)] = 0.8f;
  au[index(Au::RCV)] = 0.5f;
  au[index(Au::LBI)] = 0.25f;
  const auto w = puppet.weights(au);
  ASSERT_EQ(w.size(), 4u);
  EXPECT_FLOAT_EQ(w[0], 0.8f);
  EXPECT_FLOAT_EQ(w[1], 0.5f);
  EXPECT_FLOAT_EQ(w[2], 0.25f);
  EXPECT_FLOAT_EQ(w[3], 0.f);
}

TEST(Avatar, UndrivableAvatarIsRefused) {
  const std::string path = tempPath("names.glb");
  saveAvatar(smallAvatar({"Key 1", "Key 2"}), path);
  EXPECT_THROW(render::Puppet::load(path), std::runtime_error);
  std::filesystem::remove(path);
}

std::string expectOneLineError(const std::string& path) {
  try {
    loadAvatar(path);
    ADD_FAILURE() << path << " loaded";
  } catch (const std::runtime_error& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find(path), std::string::npos) << msg;
    EXPECT_EQ(msg.find('\n'), std::string::npos) << msg;
    // Printable: no raw bytes of the file echoed to the terminal.
    for (const char c : msg) {
      EXPECT_TRUE(static_cast<unsigned char>(c) >= 0x20 && static_cast<unsigned char>(c) < 0x7f)
          << msg;
    }
    return msg;
  }
  return "";
}

TEST(Avatar, NonFiniteGeometryIsRefusedNamingTheAccessor) {
  for (const float bad :
       {std::numeric_limits<float>::quiet_NaN(), std::numeric_limits<float>::infinity()}) {
    for (const bool inTarget : {false, true}) {
      Avatar a = smallAvatar({"jawOpen"});
      if (inTarget) {
        a.primitives[0].targetPositions[0][1].y = bad;
      } else {
        a.primitives[0].positions[2].x = bad;
      }
      const std::string path = tempPath("nan.glb");
      saveAvatar(a, path);
      const std::string msg = expectOneLineError(path);
      EXPECT_NE(msg.find("accessor "), std::string::npos) << msg;
      EXPECT_NE(msg.find(std::isnan(bad) ? "NaN" : "an infinite value"), std::string::npos) << msg;
      std::filesystem::remove(path);
    }
  }
}

TEST(Avatar, BrokenFilesFailWithOneLine) {
  expectOneLineError("/nonexistent/avatar.glb");
  const std::string good = kAvatarDir + "/box.glb";
  std::ifstream in(good, std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::pair<const char*, std::string> broken[] = {
      {"empty.glb", ""},
      {"garbage.glb", "this is not a glTF file at all"},
      {"header.glb", bytes.substr(0, 12)},
      {"cut.glb", bytes.substr(0, bytes.size() / 2)},
      {"json.gltf", R"({"asset":{"version":"2.0"},"meshes":[]})"},
      {"badacc.gltf",
       R"({"asset":{"version":"2.0"},"meshes":[{"primitives":[{"attributes":{"POSITION":7}}]}]})"},
      {"binary.gltf",
       std::string("{\"asset\":\x01\x02\xff\xfe\x1b[31m", 17) + bytes.substr(20, 200)},
  };
  for (const auto& [name, content] : broken) {
    SCOPED_TRACE(name);
    const std::string path = tempPath(name);
    std::ofstream(path, std::ios::binary) << content;
    expectOneLineError(path);
    std::filesystem::remove(path);
  }
}

}  // namespace
}  // namespace mien::avatar
