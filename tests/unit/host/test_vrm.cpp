// VRM avatars: Godette as VRM 0.x (bundled: config/avatars/godette.vrm) and
// 1.0 (../shared/avatars) loads with its expressions through the glTF loader, the specification's
// expression samples load and are refused by the puppet with one line (they
// have no morph targets), bad VRM fields are refused naming the file and the
// field, and the expression rules (which preset follows which AU, blink
// split, isBinary, override block and blend, mirror, perfect sync) on
// expressions written here.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "avatar/avatar.h"
#include "render/expression_driver.h"
#include "render/puppet.h"
#include "rig/arkit_map.h"
#include "rig/rig.h"
#include "rig/target_binding.h"
#include "wire/au_frame.h"

namespace mien::render {
namespace {

using avatar::Expression;
using avatar::ExpressionOverride;

std::string sharedAvatar(const char* file) {
  return std::string(MIEN_SHARED_DATA) + "/../avatars/" + file;
}

const Expression* find(const avatar::Avatar& a, const std::string& name) {
  for (const auto& e : a.expressions) {
    if (e.name == name) return &e;
  }
  return nullptr;
}

TEST(VrmAvatar, GodetteLoadsInBothVersionsWithItsExpressions) {
  const std::string bundled = MIEN_SOURCE_DIR "/config/avatars/godette.vrm";
  for (const auto& [path, version] :
       {std::pair{bundled, "0.x"}, std::pair{sharedAvatar("Godette_vrm1.vrm"), "1.0"}}) {
    SCOPED_TRACE(path);
    if (!std::filesystem::exists(path)) continue;  // the 1.0 file is shared data only
    const avatar::Avatar a = avatar::loadAvatar(path);
    EXPECT_EQ(a.vrm, version);
    EXPECT_EQ(a.targetNames.size(), 15u);
    // VRM 0.x's presets under VRM 1.0's names, binds resolved to targets.
    for (const char* n : {"blink", "blinkLeft", "blinkRight", "happy", "angry", "sad", "relaxed",
                          "aa", "ih", "ou", "ee", "oh"}) {
      const Expression* e = find(a, n);
      ASSERT_NE(e, nullptr) << n;
      EXPECT_FALSE(e->binds.empty()) << n;
      for (const auto& b : e->binds) {
        EXPECT_LT(b.target, a.targetNames.size());
        EXPECT_GT(b.weight, 0.f);
        EXPECT_LE(b.weight, 1.f);
      }
    }
    EXPECT_EQ(find(a, "blink")->binds.size(), 2u);             // both lids
    EXPECT_FLOAT_EQ(find(a, "happy")->binds[0].weight, 0.5f);  // 50 of 100 in 0.x
    const Puppet p(avatar::loadAvatar(path),
                   rig::ArkitMap::load(MIEN_SOURCE_DIR "/config/rig/arkit.txt"));
    EXPECT_GE(p.expressions().driven(), 12u);
    // The humanoid's head and neck: the head above the neck, and the face's
    // vertices on the head's joints, the shoulders' on neither.
    ASSERT_TRUE(a.head.present);
    EXPECT_GT(a.head.head.y, a.head.neck.y);
    std::size_t onHead = 0, onNeither = 0;
    for (const auto& prim : a.primitives) {
      for (std::size_t v = 0; v < prim.headWeights.size(); ++v) {
        onHead += prim.headWeights[v].y > 0.99f;
        onNeither += prim.headWeights[v].x + prim.headWeights[v].y == 0.f;
      }
    }
    EXPECT_GT(onHead, 500u);
    EXPECT_GT(onNeither, 500u);
    // MToon materials (0.x materialProperties, 1.0 VRMC_materials_mtoon) are
    // toon-shaded with the file's shade colour: the face's is a light mauve.
    std::size_t toon = 0;
    for (const auto& prim : a.primitives) {
      if (prim.shading != avatar::Shading::Toon) continue;
      ++toon;
      EXPECT_GT(prim.shadeToony, 0.5f);
      EXPECT_LT(prim.shadeColor.g, 1.f);
    }
    EXPECT_GE(toon, 2u);
    EXPECT_FALSE(p.expressions().perfectSync());
  }
  // Both face +z (VRM 0.x's -z turned around): the same face box.
  if (!std::filesystem::exists(sharedAvatar("Godette_vrm1.vrm"))) {
    GTEST_SKIP() << "the 0.x file passed; the 1.0 one is absent: "
                 << sharedAvatar("Godette_vrm1.vrm");
  }
  const auto f0 = avatar::faceBounds(avatar::loadAvatar(bundled));
  const auto f1 = avatar::faceBounds(avatar::loadAvatar(sharedAvatar("Godette_vrm1.vrm")));
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(f0.centre()[i], f1.centre()[i], 0.01f) << i;
}

TEST(VrmAvatar, SpecificationSamplesLoadWithTheirTextureTransformBinds) {
  for (const char* file : {"VRMC_vrm_expressions_isBinary_Overridden.vrm",
                           "VRMC_vrm_expressions_isBinary_Overrides.vrm"}) {
    SCOPED_TRACE(file);
    const std::string path = sharedAvatar(file);
    if (!std::filesystem::exists(path)) GTEST_SKIP() << "shared avatar absent: " << path;
    const avatar::Avatar a = avatar::loadAvatar(path);
    EXPECT_EQ(a.vrm, "1.0");
    const Expression* happy = find(a, "happy");
    ASSERT_NE(happy, nullptr);
    EXPECT_EQ(happy->overrideBlink, ExpressionOverride::Blend);
    ASSERT_NE(find(a, "blink"), nullptr);
    // No morph target: the expressions move textures.
    ASSERT_EQ(happy->textureBinds.size(), 2u);
    EXPECT_EQ(happy->textureBinds[0].material, 0u);
    EXPECT_EQ(happy->textureBinds[0].transform, glm::vec4(0.125f, 0.125f, 0.875f, 0.f));
    EXPECT_EQ(happy->textureBinds[1].material, 2u);
    // The materials' own KHR_texture_transform.
    bool window = false;
    for (const auto& p : a.primitives) {
      if (p.material == 0) window = p.uvTransform == glm::vec4(0.125f, 0.125f, 0.f, 0.f);
    }
    EXPECT_TRUE(window);
    const Puppet puppet = Puppet::load(path);
    EXPECT_EQ(puppet.expressions().driven(), 2u);
  }
}

TEST(VrmAvatar, PlainGltfTargetsNamedAfterPresetsAreExpressions) {
  // three.js's RobotExpressive (CC0): a skinned robot whose head has the
  // morph targets Angry, Surprised and Sad, and no VRM extension.
  const std::string path = sharedAvatar("RobotExpressive.glb");
  if (!std::filesystem::exists(path)) GTEST_SKIP() << "shared avatar absent: " << path;
  const avatar::Avatar a = avatar::loadAvatar(path);
  EXPECT_EQ(a.vrm, "");
  for (const char* n : {"angry", "surprised", "sad"}) {
    const Expression* e = find(a, n);
    ASSERT_NE(e, nullptr) << n;
    ASSERT_EQ(e->binds.size(), 1u);
  }
  Puppet p(avatar::loadAvatar(path), rig::ArkitMap::load(MIEN_SOURCE_DIR "/config/rig/arkit.txt"));
  EXPECT_EQ(p.expressions().driven(), 3u);
  rig::AuValues frown{};
  frown[index(Au::LBI)] = frown[index(Au::RBI)] = 1.f;
  const auto w = p.weights(frown);
  const std::size_t angry = find(a, "angry")->binds[0].target;
  EXPECT_FLOAT_EQ(w[angry], 1.f);
}

TEST(VrmAvatar, CompressedQuantizedArkitHeadLoads) {
  // three.js's Face Cap head (test-only): EXT_meshopt_compression (decoded
  // with Debian's meshoptimizer), KHR_mesh_quantization, and a KTX2 texture
  // (KHR_texture_basisu), which is left out with a warning.
  const std::string path = sharedAvatar("facecap.glb");
  if (!std::filesystem::exists(path)) GTEST_SKIP() << "shared avatar absent: " << path;
  const avatar::Avatar a = avatar::loadAvatar(path);
  EXPECT_EQ(a.targetNames.size(), 52u);
  ASSERT_EQ(a.warnings.size(), 1u);
  EXPECT_EQ(a.warnings[0], path +
                               ": textures[0] is KHR_texture_basisu (KTX2), which mien does not "
                               "decode: drawn in its material's colour");
  // Dequantized: the head's accessor spans 9762 x 12089 x 11991 steps of
  // 1.95e-4 (its node's scale times its parents' 0.01 and 10), and the parent
  // turns it 90 degrees about x: 2.34 units tall (the file is not in metres).
  const float height = avatar::meshBounds(a).size().y;
  EXPECT_GT(height, 2.2f);
  EXPECT_LT(height, 2.45f);
  // Every one of its names binds: jawOpen and mouthPucker to the rig's own
  // targets of those names, the other 50 to ARKit weights, _L / _R ones too.
  rig::TargetBinding binding(a.targetNames);
  EXPECT_EQ(binding.rigBound(), 2u);
  EXPECT_EQ(binding.arkitBound(), 50u);
  // Its normals stay unit length under the node's 1/100 scale, and so do its
  // normal targets' sums (they were 5000 times too long once).
  for (const auto& p : a.primitives) {
    for (const auto& n : p.normals) ASSERT_NEAR(glm::length(n), 1.f, 1e-3f);
    for (const auto& t : p.targetNormals) {
      for (std::size_t i = 0; i < t.size(); ++i) ASSERT_LT(glm::length(p.normals[i] + t[i]), 2.5f);
    }
  }
}

TEST(VrmAvatar, CompressedTextFileDecodesToItsTriangleAndTarget) {
  // The fuzz corpus's seed: a .gltf whose triangle, morph target and indices
  // are meshopt-compressed (made with meshopt_encodeVertexBuffer and
  // meshopt_encodeIndexBuffer), with a fallback buffer without a uri.
#if !MIEN_HAVE_MESHOPT
  GTEST_SKIP() << "built without meshoptimizer (libmeshoptimizer-dev)";
#endif
  const avatar::Avatar a =
      avatar::loadAvatar(MIEN_SOURCE_DIR "/tests/fuzz/corpus/avatar/meshopt.gltf");
  ASSERT_EQ(a.primitives.size(), 1u);
  const avatar::Primitive& p = a.primitives[0];
  ASSERT_EQ(p.positions.size(), 3u);
  EXPECT_EQ(p.positions[0], glm::vec3(-0.1f, 0.f, 0.f));
  EXPECT_EQ(p.positions[1], glm::vec3(0.1f, 0.f, 0.f));
  EXPECT_EQ(p.positions[2], glm::vec3(0.f, 0.2f, 0.f));
  EXPECT_EQ(p.indices, (std::vector<uint32_t>{0, 1, 2}));
  ASSERT_EQ(a.targetNames, std::vector<std::string>{"jawOpen"});
  ASSERT_EQ(p.targetPositions[0].size(), 3u);
  EXPECT_EQ(p.targetPositions[0][2], glm::vec3(0.f, 0.05f, 0.f));
  EXPECT_EQ(p.targetPositions[0][0], glm::vec3(0.f));
}

TEST(VrmAvatar, CompressedDataThatDoesNotDecodeIsRefusedNamingTheView) {
  // facecap.glb with a byte of its first compressed view altered.
  const std::string path = sharedAvatar("facecap.glb");
  if (!std::filesystem::exists(path)) GTEST_SKIP() << "shared avatar absent: " << path;
  std::ifstream f(path, std::ios::binary);
  std::vector<uint8_t> bytes((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  uint32_t jsonLength = 0;
  std::memcpy(&jsonLength, bytes.data() + 12, 4);
  // bufferViews[1] reads buffer 0 (the BIN chunk) from byte 73536: its header byte.
  const std::size_t bin = 20 + jsonLength + 8;
  bytes[bin + 73536] ^= 0xff;
  try {
    avatar::loadAvatarFromMemory(bytes.data(), bytes.size(), "altered.glb");
    ADD_FAILURE() << "altered compressed data was read";
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(
        std::string(e.what()),
        "altered.glb: bufferViews[1] EXT_meshopt_compression: the compressed data is corrupt");
  }
}

// Each texture keeps its file's sampler: Godette's palettes ask for plain
// linear or nearest filtering and repeat; the bundled human avatar (written
// by avatar::saveGlb) for trilinear and clamping.
TEST(VrmAvatar, TexturesKeepTheirFilesSamplers) {
  const avatar::Avatar g = avatar::loadAvatar(MIEN_SOURCE_DIR "/config/avatars/godette.vrm");
  ASSERT_FALSE(g.images.empty());
  int nearest = 0, linear = 0;
  for (const auto& im : g.images) {
    EXPECT_EQ(im.wrapS, 10497);
    EXPECT_EQ(im.wrapT, 10497);
    nearest += im.minFilter == 9728 && im.magFilter == 9728;
    linear += im.minFilter == 9729 && im.magFilter == 9729;
  }
  EXPECT_EQ(nearest + linear, int(g.images.size()));
  EXPECT_GT(nearest, 0);
  EXPECT_GT(linear, 0);
  const avatar::Avatar h = avatar::loadAvatar(MIEN_SOURCE_DIR "/config/avatars/human.glb");
  ASSERT_EQ(h.images.size(), 2u);  // the face's, and the eyelids'
  for (const auto& im : h.images) {
    EXPECT_EQ(im.minFilter, 9987);
    EXPECT_EQ(im.magFilter, 9729);
    EXPECT_EQ(im.wrapS, 33071);
    EXPECT_EQ(im.wrapT, 33071);
  }
}

// A one-triangle glTF with one morph target and `extensions` as given.
std::string tinyVrm(const std::string& extensions) {
  // Buffer: 3 positions (36 bytes), 3 target deltas (36 bytes), base64.
  const std::string data =
      "AAAAAAAAAAAAAAAAAACAPwAAAAAAAAAAAAAAAAAAgD8AAAAAAAAAAAAAAADNzMw9AAAAAAAAAAAAAAAAAAAAAAAAAAAA"
      "AAAA";
  return R"({"asset":{"version":"2.0"},"extensionsUsed":[],"scene":0,"scenes":[{"nodes":[0]}],
"nodes":[{"mesh":0}],
"meshes":[{"primitives":[{"attributes":{"POSITION":0},"targets":[{"POSITION":1}]}],
  "extras":{"targetNames":["smile"]}}],
"accessors":[
 {"bufferView":0,"componentType":5126,"count":3,"type":"VEC3","min":[0,0,0],"max":[1,1,0]},
 {"bufferView":1,"componentType":5126,"count":3,"type":"VEC3","min":[0,0,0],"max":[0,0,0.1]}],
"bufferViews":[{"buffer":0,"byteOffset":0,"byteLength":36},{"buffer":0,"byteOffset":36,"byteLength":36}],
"buffers":[{"byteLength":72,"uri":"data:application/octet-stream;base64,)" +
         data + R"("}],
"extensions":)" +
         extensions + "}";
}

std::string loadError(const std::string& text) {
  try {
    avatar::loadAvatarFromMemory(reinterpret_cast<const uint8_t*>(text.data()), text.size(),
                                 "bad.vrm");
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "";
}

TEST(VrmAvatar, BadFieldsAreRefusedNamingTheFileAndTheField) {
  auto vrm1 = [](const std::string& bind) {
    return tinyVrm(R"({"VRMC_vrm":{"expressions":{"preset":{"happy":{"morphTargetBinds":[)" + bind +
                   "]}}}}}");
  };
  // A good one loads, as the 1.0 expression "happy" on target "smile".
  const std::string good = vrm1(R"({"node":0,"index":0,"weight":1})");
  const avatar::Avatar a = avatar::loadAvatarFromMemory(
      reinterpret_cast<const uint8_t*>(good.data()), good.size(), "good.vrm");
  ASSERT_EQ(a.expressions.size(), 1u);
  EXPECT_EQ(a.expressions[0].binds[0].target, 0u);
  EXPECT_EQ(loadError(vrm1(R"({"node":0,"index":3,"weight":1})")),
            "bad.vrm: VRMC_vrm expressions.preset.happy.morphTargetBinds[0]: mesh 0 has no morph "
            "target 3 (it has 1)");
  EXPECT_EQ(loadError(vrm1(R"({"node":7,"index":0,"weight":1})")),
            "bad.vrm: VRMC_vrm expressions.preset.happy.morphTargetBinds[0]: node 7 has no mesh");
  EXPECT_EQ(loadError(vrm1(R"({"node":0,"index":0,"weight":2})")),
            "bad.vrm: VRMC_vrm expressions.preset.happy.morphTargetBinds[0].weight must be in "
            "[0, 1]");
  EXPECT_EQ(loadError(vrm1(R"({"node":0,"index":-1,"weight":1})")),
            "bad.vrm: VRMC_vrm expressions.preset.happy.morphTargetBinds[0].index is not an index");
  EXPECT_EQ(loadError(vrm1(R"({"node":0,"index":"x","weight":1})")),
            "bad.vrm: VRMC_vrm expressions.preset.happy.morphTargetBinds[0].index is not a number");
  EXPECT_EQ(
      loadError(tinyVrm(
          R"({"VRMC_vrm":{"expressions":{"preset":{"happy":{"textureTransformBinds":[{"material":5}]}}}}})")),
      "bad.vrm: VRMC_vrm expressions.preset.happy.textureTransformBinds[0]: material 5 does not "
      "exist");
  EXPECT_EQ(
      loadError(tinyVrm(
          R"({"VRMC_vrm":{"expressions":{"preset":{"happy":{"overrideBlink":"sometimes"}}}}})")),
      "bad.vrm: VRMC_vrm expressions.preset.happy.overrideBlink must be none, block or blend");
  EXPECT_EQ(
      loadError(tinyVrm(
          R"({"VRM":{"blendShapeMaster":{"blendShapeGroups":[{"name":"Joy","presetName":"joy","binds":[{"mesh":4,"index":0,"weight":100}]}]}}})")),
      "bad.vrm: VRM blendShapeGroups[0].binds[0]: mesh 4 does not exist");
  EXPECT_EQ(
      loadError(tinyVrm(
          R"({"VRM":{"blendShapeMaster":{"blendShapeGroups":[{"name":"Joy","presetName":"joy","binds":[{"mesh":0,"index":0,"weight":150}]}]}}})")),
      "bad.vrm: VRM blendShapeGroups[0].binds[0].weight must be in [0, 100]");
  // A plain glTF target named after a preset (any case) is that expression.
  for (const auto& [target, expression] :
       {std::pair{"Blink_L", "blinkLeft"}, std::pair{"BLINKRIGHT", "blinkRight"},
        std::pair{"Joy", "happy"}, std::pair{"Surprised", "surprised"}}) {
    std::string plain = tinyVrm("{}");
    plain.replace(plain.find("\"smile\""), 7, std::string("\"") + target + "\"");
    const avatar::Avatar p = avatar::loadAvatarFromMemory(
        reinterpret_cast<const uint8_t*>(plain.data()), plain.size(), "plain.gltf");
    ASSERT_EQ(p.expressions.size(), 1u) << target;
    EXPECT_EQ(p.expressions[0].name, expression);
  }
  // An unknown 0.x preset is a custom expression under its own name.
  const std::string custom = tinyVrm(
      R"({"VRM":{"blendShapeMaster":{"blendShapeGroups":[{"name":"Wow","presetName":"wow","binds":[]}]}}})");
  const avatar::Avatar c = avatar::loadAvatarFromMemory(
      reinterpret_cast<const uint8_t*>(custom.data()), custom.size(), "c.vrm");
  ASSERT_EQ(c.expressions.size(), 1u);
  EXPECT_EQ(c.expressions[0].name, "Wow");
}

// Expressions over targets 0..n-1, one target each (weight 1).
std::vector<Expression> oneTargetEach(const std::vector<std::string>& names) {
  std::vector<Expression> out;
  for (std::size_t i = 0; i < names.size(); ++i) {
    Expression e;
    e.name = names[i];
    e.binds.push_back({i, 1.f});
    out.push_back(e);
  }
  return out;
}

rig::TargetWeights rigOf(std::initializer_list<std::pair<rig::Target, float>> l) {
  rig::TargetWeights w{};
  for (auto [t, v] : l) w[rig::index(t)] = v;
  return w;
}

TEST(ExpressionDriver, PresetsFollowTheRigAndABothEyesBlinkIsTheArtists) {
  const auto ex = oneTargetEach(
      {"blink", "blinkLeft", "blinkRight", "happy", "aa", "sad", "surprised", "lookUp", "neutral"});
  ExpressionDriver d(ex);
  EXPECT_EQ(d.driven(), 7u);  // not lookUp, not neutral
  std::vector<float> t(ex.size(), 0.f);
  const auto rig = rigOf({{rig::Target::EyeCloseLeft, 1.f},
                          {rig::Target::EyeCloseRight, 0.6f},
                          {rig::Target::MouthCornerUpLeft, 0.8f},
                          {rig::Target::MouthCornerUpRight, 0.4f},
                          {rig::Target::JawOpen, 0.5f},
                          {rig::Target::BrowRaiseLeft, 1.f},
                          {rig::Target::BrowRaiseRight, 0.8f}});
  d.apply(rig, rig::ArkitWeights{}, t);
  EXPECT_FLOAT_EQ(t[0], 0.6f);  // blink: both eyes as far as both are closed
  EXPECT_FLOAT_EQ(t[1], 0.4f);  // blinkLeft: the rest of the left eye
  EXPECT_FLOAT_EQ(t[2], 0.f);   // blinkRight: nothing left over
  EXPECT_FLOAT_EQ(t[3], 0.6f);  // happy: the mean smile
  EXPECT_FLOAT_EQ(t[4], 0.5f);  // aa: the jaw
  EXPECT_FLOAT_EQ(t[5], 0.f);   // sad: no corner down
  EXPECT_FLOAT_EQ(t[6], 0.5f);  // surprised: raised brows (0.9) with the jaw (0.5)
  EXPECT_FLOAT_EQ(t[7], 0.f);   // lookUp: gaze is not tracked
  // Without a "blink" of their own, each side is its own eye's closure.
  const auto lr = oneTargetEach({"blinkLeft", "blinkRight"});
  ExpressionDriver d2(lr);
  std::vector<float> t2(2, 0.f);
  d2.apply(rig, rig::ArkitWeights{}, t2);
  EXPECT_FLOAT_EQ(t2[0], 1.f);
  EXPECT_FLOAT_EQ(t2[1], 0.6f);
  // Mirrored AUs (mien-host --mirror): the avatar's left eye closes with the
  // person's right.
  rig::AuValues au{};
  au[index(Au::LEC)] = 1.f;
  au[index(Au::REC)] = 0.6f;
  d2.apply(rig::targetWeights(rig::mirrored(au)), rig::ArkitWeights{}, t2 = {0.f, 0.f});
  EXPECT_FLOAT_EQ(t2[0], 0.6f);
  EXPECT_FLOAT_EQ(t2[1], 1.f);
}

TEST(ExpressionDriver, BinaryExpressionsSnapAndOverridesBlockOrBlend) {
  auto ex = oneTargetEach({"happy", "blinkLeft", "aa"});
  ex[0].isBinary = true;
  ex[0].overrideBlink = ExpressionOverride::Block;
  std::vector<float> t(3, 0.f);
  const auto smile = [](float s) {
    return rigOf({{rig::Target::MouthCornerUpLeft, s},
                  {rig::Target::MouthCornerUpRight, s},
                  {rig::Target::EyeCloseLeft, 1.f},
                  {rig::Target::JawOpen, 0.5f}});
  };
  {
    ExpressionDriver d(ex);
    d.apply(smile(0.4f), rig::ArkitWeights{}, t);  // below 0.5: off, blocks nothing
    EXPECT_FLOAT_EQ(t[0], 0.f);
    EXPECT_FLOAT_EQ(t[1], 1.f);
    d.apply(smile(0.7f), rig::ArkitWeights{}, t = {0.f, 0.f, 0.f});  // on: 1, the blink blocked
    EXPECT_FLOAT_EQ(t[0], 1.f);
    EXPECT_FLOAT_EQ(t[1], 0.f);
    EXPECT_FLOAT_EQ(t[2], 0.5f);  // the mouth is not overridden
  }
  ex[0].isBinary = false;
  ex[0].overrideBlink = ExpressionOverride::None;
  ex[0].overrideMouth = ExpressionOverride::Blend;
  ExpressionDriver d(ex);
  d.apply(smile(0.6f), rig::ArkitWeights{}, t = {0.f, 0.f, 0.f});
  EXPECT_FLOAT_EQ(t[0], 0.6f);
  EXPECT_FLOAT_EQ(t[1], 1.f);
  EXPECT_FLOAT_EQ(t[2], 0.5f * (1.f - 0.6f));  // blended down by the smile's weight
}

TEST(ExpressionDriver, PerfectSyncExpressionsTakeTheArkitWeights) {
  const auto ex = oneTargetEach({"EyeBlinkLeft", "jawOpen", "happy"});
  ExpressionDriver d(ex);
  EXPECT_TRUE(d.perfectSync());
  rig::ArkitWeights a{};
  a[*rig::arkitIndex("eyeBlinkLeft")] = 0.7f;
  a[*rig::arkitIndex("eyeBlinkRight")] = 0.2f;
  a[*rig::arkitIndex("jawOpen")] = 0.3f;
  std::vector<float> t(3, 0.f);
  d.apply(rigOf({{rig::Target::MouthCornerUpLeft, 1.f}}), a, t);
  EXPECT_FLOAT_EQ(t[0], 0.7f);  // by name, whatever its case
  EXPECT_FLOAT_EQ(t[1], 0.3f);
  EXPECT_FLOAT_EQ(t[2], 0.f);  // the presets give way to perfect sync
}

TEST(Mirror, SwapsEachLeftAuWithItsRight) {
  rig::AuValues au{};
  for (std::size_t i = 0; i < kAuCount; ++i) au[i] = 0.1f * float(i + 1);
  const rig::AuValues m = rig::mirrored(au);
  for (auto [l, r] : {std::pair{Au::LBV, Au::RBV}, std::pair{Au::LBI, Au::RBI},
                      std::pair{Au::LEC, Au::REC}, std::pair{Au::LCV, Au::RCV}}) {
    EXPECT_EQ(m[index(l)], au[index(r)]);
    EXPECT_EQ(m[index(r)], au[index(l)]);
  }
  for (Au a : {Au::DCH, Au::CLV, Au::CJV}) EXPECT_EQ(m[index(a)], au[index(a)]);
  EXPECT_EQ(rig::mirrored(m), au);
}

}  // namespace
}  // namespace mien::render
