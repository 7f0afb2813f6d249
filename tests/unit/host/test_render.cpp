// The renderer against stored images (tests/data/render/*.png), and checks
// that do not need stored images: an AU moves the pixels it should, the head
// pose turns the face, grey matches RGB, projection matches the pixels, and
// a missing display fails cleanly.
//
// Tolerance (Mesa versions and CPUs differ in rasterisation and texture
// filtering details): a pixel matches when every channel is within
// kChannelTolerance; at most kMaxMismatchFraction of the pixels may not.
// Regenerate after an intended rendering change:
//   MIEN_REGENERATE_GOLDEN=1 ctest --test-dir BUILD -R RenderGolden
// (writes tests/data/render/*.png in the source tree; review them and commit).

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>
#include <csignal>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include "render/avatar_output.h"
#include "render/frame_output.h"
#include "render/gl_context.h"
#include "render/puppet.h"
#include "render/renderer.h"

namespace mien::render {
namespace {

constexpr int kW = 160, kH = 120;
constexpr int kChannelTolerance = 12;
constexpr double kMaxMismatchFraction = 0.01;
const std::string kAvatarDir = MIEN_SOURCE_DIR "/config/avatars";
const std::string kGoldenDir = MIEN_TEST_DATA "/render";

struct Setting {
  const char* name;
  std::vector<std::pair<Au, float>> au;
  glm::vec3 rotation;
};

const Setting kSettings[] = {
    {"neutral", {}, {0, 0, 0}},
    {"smile_open",
     {{Au::CJV, 0.8f}, {Au::LCV, 1.f}, {Au::RCV, 1.f}, {Au::LBV, 0.6f}, {Au::RBV, 0.6f}},
     {0, 0, 0}},
    {"wink_pucker_turn",
     {{Au::LEC, 1.f}, {Au::RBI, 1.f}, {Au::DCH, -0.8f}, {Au::RCV, -0.6f}},
     {-0.15f, 0.35f, 0.05f}},
};

class Scene {
 public:
  Scene(const std::string& avatar, int w, int h) : puppet_(Puppet::load(avatar)) {
    std::string error;
    ctx_ = createOffscreenContext(w, h, error);
    if (!ctx_) throw std::runtime_error(error);
    renderer_ = std::make_unique<Renderer>(*ctx_, puppet_.avatar());
    base_ = framingPose(puppet_.avatar(), w, h, Camera{});
  }
  std::vector<uint8_t> render(const rig::AuValues& au, glm::vec3 rotation = glm::vec3(0)) {
    DrawParams p;
    p.weights = puppet_.weights(au);
    p.uvTransforms = puppet_.uvTransforms();
    p.pose = base_;
    p.pose.rotation = rotation;
    renderer_->draw(p);
    std::vector<uint8_t> rgb(std::size_t(ctx_->width() * ctx_->height() * 3));
    renderer_->readRgb(rgb);
    return rgb;
  }
  Renderer& renderer() { return *renderer_; }
  const Pose& pose() const { return base_; }
  Puppet& puppet() { return puppet_; }

 private:
  Puppet puppet_;
  std::unique_ptr<GlContext> ctx_;
  std::unique_ptr<Renderer> renderer_;
  Pose base_;
};

rig::AuValues aus(const std::vector<std::pair<Au, float>>& list) {
  rig::AuValues a{};
  for (auto [au, v] : list) a[index(au)] = v;
  return a;
}

TEST(RenderGolden, BundledAvatarsMatchStoredImages) {
  const bool regenerate = std::getenv("MIEN_REGENERATE_GOLDEN") != nullptr;
  for (const char* avatar : {"human", "cartoon", "box"}) {
    Scene scene(kAvatarDir + "/" + avatar + ".glb", kW, kH);
    for (const Setting& s : kSettings) {
      const std::string name = std::string(avatar) + "_" + s.name;
      SCOPED_TRACE(name);
      const auto rgb = scene.render(aus(s.au), s.rotation);
      const std::string golden = kGoldenDir + "/" + name + ".png";
      if (regenerate) {
        std::filesystem::create_directories(kGoldenDir);
        ASSERT_TRUE(writePng(golden, rgb, kW, kH));
        continue;
      }
      std::vector<uint8_t> want;
      int w = 0, h = 0;
      ASSERT_TRUE(readPng(golden, want, w, h))
          << "missing " << golden << " (MIEN_REGENERATE_GOLDEN=1 writes it)";
      ASSERT_EQ(w, kW);
      ASSERT_EQ(h, kH);
      std::size_t bad = 0;
      for (std::size_t i = 0; i < rgb.size(); i += 3) {
        int d = 0;
        for (int c = 0; c < 3; ++c) d = std::max(d, std::abs(int(rgb[i + c]) - int(want[i + c])));
        bad += d > kChannelTolerance;
      }
      const double frac = double(bad) / double(kW * kH);
      EXPECT_LE(frac, kMaxMismatchFraction)
          << bad << " pixels differ by more than " << kChannelTolerance;
      if (frac > kMaxMismatchFraction) {
        writePng(::testing::TempDir() + "/" + name + "_actual.png", rgb, kW, kH);
      }
    }
  }
}

// Sum of absolute RGB differences inside a pixel box.
double changeIn(const std::vector<uint8_t>& a, const std::vector<uint8_t>& b, int w, glm::vec2 lo,
                glm::vec2 hi) {
  double s = 0;
  for (int y = std::max(0, int(lo.y)); y <= int(hi.y); ++y) {
    for (int x = std::max(0, int(lo.x)); x <= int(hi.x); ++x) {
      const std::size_t i = (std::size_t(y) * std::size_t(w) + std::size_t(x)) * 3;
      for (int c = 0; c < 3; ++c) s += std::abs(int(a[i + c]) - int(b[i + c]));
    }
  }
  return s;
}

// Pixel box of the vertices a target moves, projected with the scene's pose.
// spread: false gives the box of the moved vertices alone (where a part is).
void movedBox(Scene& scene, rig::Target t, int w, int h, glm::vec2& lo, glm::vec2& hi,
              bool spread = true) {
  // A moved vertex changes its triangles and, through the recomputed vertex
  // normals, the shading of their neighbours: the box covers triangles
  // within two rings of a moved vertex, before and after the move.
  lo = glm::vec2(1e9f);
  hi = glm::vec2(-1e9f);
  for (const auto& p : scene.puppet().avatar().primitives) {
    const auto& d = p.targetPositions[index(t)];
    auto moves = [&](uint32_t i) { return i < d.size() && glm::length(d[i]) > 1e-6f; };
    std::vector<bool> near(p.positions.size(), false);
    for (std::size_t k = 0; k + 2 < p.indices.size(); k += 3) {
      const uint32_t* tri = &p.indices[k];
      for (int c = 0; c < 3; ++c) {
        if (spread ? moves(tri[0]) || moves(tri[1]) || moves(tri[2]) : moves(tri[c])) {
          near[tri[c]] = true;
        }
      }
    }
    for (std::size_t k = 0; k + 2 < p.indices.size(); k += 3) {
      const uint32_t* tri = &p.indices[k];
      if (!near[tri[0]] && !near[tri[1]] && !near[tri[2]]) continue;
      for (int c = 0; c < 3; ++c) {
        const uint32_t i = tri[c];
        const glm::vec3 delta = moves(i) ? d[i] : glm::vec3(0.f);
        for (const glm::vec3 q : {p.positions[i], p.positions[i] + delta}) {
          const glm::vec2 px = projectPoint(q, scene.pose(), Camera{}, w, h);
          lo = glm::min(lo, px);
          hi = glm::max(hi, px);
        }
      }
    }
  }
  lo -= glm::vec2(2.f);
  hi = glm::min(hi + glm::vec2(2.f), glm::vec2(float(w - 1), float(h - 1)));
}

TEST(Render, JawOpenMovesTheLowerFaceNotTheEyes) {
  constexpr int w = 320, h = 240;
  for (const char* avatar : {"human", "cartoon", "box"}) {
    SCOPED_TRACE(avatar);
    Scene scene(kAvatarDir + "/" + avatar + ".glb", w, h);
    const auto neutral = scene.render({});
    const auto open = scene.render(aus({{Au::CJV, 1.f}}));
    glm::vec2 jawLo, jawHi, eyeLo, eyeHi, eyeRLo, eyeRHi;
    movedBox(scene, rig::Target::JawOpen, w, h, jawLo, jawHi);
    movedBox(scene, rig::Target::EyeCloseLeft, w, h, eyeLo, eyeHi, false);
    movedBox(scene, rig::Target::EyeCloseRight, w, h, eyeRLo, eyeRHi, false);
    // Image y grows downwards: the jaw is below the eyes.
    EXPECT_GT(jawLo.y, 0.5f * (eyeLo.y + eyeHi.y));
    const double inJaw = changeIn(neutral, open, w, jawLo, jawHi);
    const double inEyes =
        changeIn(neutral, open, w, eyeLo, eyeHi) + changeIn(neutral, open, w, eyeRLo, eyeRHi);
    const double total = changeIn(neutral, open, w, {0, 0}, {w - 1, h - 1});
    EXPECT_GT(inJaw, 1000.0);  // at least ~4 pixels changed fully
    EXPECT_EQ(inJaw, total) << "the change is where the jaw is";
    EXPECT_EQ(inEyes, 0.0);
  }
}

// Godette as VRM 0.x (bundled) and, when ../shared/avatars has it, as VRM 1.0.
std::vector<std::string> godettes() {
  std::vector<std::string> out = {kAvatarDir + "/godette.vrm"};
  const std::string v1 = std::string(MIEN_SHARED_DATA) + "/../avatars/Godette_vrm1.vrm";
  if (std::filesystem::exists(v1)) out.push_back(v1);
  return out;
}

// The pixels where a and b differ by more than `levels` in a channel.
std::vector<glm::ivec2> changed(const std::vector<uint8_t>& a, const std::vector<uint8_t>& b, int w,
                                int h, int levels = 0) {
  std::vector<glm::ivec2> out;
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const std::size_t i = (std::size_t(y) * std::size_t(w) + std::size_t(x)) * 3;
      for (std::size_t c = i; c < i + 3; ++c) {
        if (std::abs(int(a[c]) - int(b[c])) > levels) {
          out.push_back({x, y});
          break;
        }
      }
    }
  }
  return out;
}

// Their box; false when none.
bool boxOf(const std::vector<glm::ivec2>& px, glm::ivec2& lo, glm::ivec2& hi) {
  lo = glm::ivec2(1 << 30);
  hi = glm::ivec2(-1);
  for (const auto& p : px) lo = glm::min(lo, p), hi = glm::max(hi, p);
  return !px.empty();
}

// A blink changes the eyes and not the mouth, an open jaw the mouth and not
// the eyes, a wink of the left eye only the image's right side.
// `levels`: how far a pixel must change to count (0: any change).
void expectBlinksWithItsEyesAndTalksWithItsMouth(const std::vector<std::string>& paths,
                                                 int levels = 0) {
  constexpr int w = 320, h = 240;
  for (const std::string& path : paths) {
    SCOPED_TRACE(path);
    Scene scene(path, w, h);
    const auto neutral = scene.render({});
    const auto blink = scene.render(aus({{Au::LEC, 1.f}, {Au::REC, 1.f}}));
    const auto open = scene.render(aus({{Au::CJV, 1.f}}));
    const auto wink = scene.render(aus({{Au::LEC, 1.f}}));
    const auto blinked = changed(neutral, blink, w, h, levels),
               opened = changed(neutral, open, w, h, levels),
               winked = changed(neutral, wink, w, h, levels);
    glm::ivec2 bLo, bHi, mLo, mHi, wLo, wHi;
    ASSERT_TRUE(boxOf(blinked, bLo, bHi));
    ASSERT_TRUE(boxOf(opened, mLo, mHi));
    ASSERT_TRUE(boxOf(winked, wLo, wHi));
    // The eyes close above the mouth, which opens below them: the blink
    // leaves the mouth alone (Godette's blink targets move a stray vertex by
    // the chin: a pixel or two of it may change) and the vowel the eyes.
    std::size_t inMouth = 0, aboveMouth = 0;
    for (const auto& p : blinked) {
      inMouth += p.y >= mLo.y && p.x >= mLo.x && p.x <= mHi.x;
      aboveMouth += p.y < mLo.y;
    }
    EXPECT_LE(inMouth * 100, blinked.size()) << inMouth << " of " << blinked.size();
    EXPECT_GE(aboveMouth * 100, blinked.size() * 99);
    for (const auto& p : opened) EXPECT_GT(p.y, (bLo.y + bHi.y) / 2);
    // Both eyes: the change spans the face's middle; the left eye alone (the
    // character's own left, on the image's right) stays right of it.
    EXPECT_LT(bLo.x, w / 2);
    EXPECT_GT(bHi.x, w / 2);
    EXPECT_GT(wLo.x, w / 2 - 4);
  }
}

TEST(Render, VrmCharacterBlinksWithItsEyesAndTalksWithItsMouth) {
  // Godette (VRM 0.x, bundled, and 1.0) through its expressions.
  expectBlinksWithItsEyesAndTalksWithItsMouth(godettes());
}

TEST(Render, ArkitHeadBlinksWithItsEyesAndTalksWithItsMouth) {
  // three.js's Face Cap head (test-only): 52 ARKit targets named with _L / _R,
  // meshopt-compressed and quantized, in a node scaled to centimetres.
  const std::string path = std::string(MIEN_SHARED_DATA) + "/../avatars/facecap.glb";
  if (!std::filesystem::exists(path)) GTEST_SKIP() << "shared avatar absent: " << path;
  // Its normal targets are 8-bit: every target nudges the shading of the
  // whole face by a level or two, so only changes of more than 8 count.
  expectBlinksWithItsEyesAndTalksWithItsMouth({path}, 8);
}

// The VRM 1.0 specification's expression samples: no morph target, only
// textureTransformBinds, which move a material's texture (its meters of
// happy and blink, and a window that shows whether the override rules were
// kept). Happy moves the happy meter's texture and not the blink meter's,
// blink the other way; with both on, the sample's override rule holds back
// the blink (Overrides: happy is binary and blends the blink down) or not
// (Overridden: happy blends blink by its weight, 1).
TEST(Render, VrmSpecificationSamplesDriveTheirTexturesByExpression) {
  constexpr int w = 320, h = 240;
  for (const char* file : {"VRMC_vrm_expressions_isBinary_Overrides.vrm",
                           "VRMC_vrm_expressions_isBinary_Overridden.vrm"}) {
    SCOPED_TRACE(file);
    const std::string path = std::string(MIEN_SHARED_DATA) + "/../avatars/" + file;
    if (!std::filesystem::exists(path)) GTEST_SKIP() << "shared avatar absent: " << path;
    Scene scene(path, w, h);
    const auto neutral = scene.render({});
    const auto happy = scene.render(aus({{Au::LCV, 1.f}, {Au::RCV, 1.f}}));
    const auto blink = scene.render(aus({{Au::LEC, 1.f}, {Au::REC, 1.f}}));
    const auto happied = changed(neutral, happy, w, h), blinked = changed(neutral, blink, w, h);
    glm::ivec2 hLo, hHi, bLo, bHi;
    ASSERT_TRUE(boxOf(happied, hLo, hHi));
    ASSERT_TRUE(boxOf(blinked, bLo, bHi));
    // Each changes its own meter (happy's row is above blink's) and the
    // window above both.
    std::size_t happyInBlinkRow = 0;
    for (const auto& p : happied) happyInBlinkRow += p.y > bHi.y - 4 && p.y <= bHi.y;
    EXPECT_EQ(happyInBlinkRow, 0u);
    EXPECT_LT(hLo.y, bHi.y);
    // Material 3 is the blink meter, 2 the happy one.
    Puppet& p = scene.puppet();
    p.weights(aus({{Au::LCV, 1.f}, {Au::RCV, 1.f}, {Au::LEC, 1.f}, {Au::REC, 1.f}}));
    const glm::vec4 blinkMeter = p.uvTransforms()[3], happyMeter = p.uvTransforms()[2];
    EXPECT_NEAR(happyMeter.z, 0.0009765625f, 1e-6f);
    // Happy at 1 blends the blink down to 0: the blink meter stays at rest.
    EXPECT_NEAR(blinkMeter.z, 0.5009765625f, 1e-6f);
  }
}

TEST(Render, VrmCharacterTurnsItsHeadNotItsBody) {
  // The head pose turns the humanoid's head and neck joints: the face moves,
  // the shoulders and arms at the bottom of the frame stay.
  constexpr int w = 320, h = 240;
  for (const std::string& path : godettes()) {
    SCOPED_TRACE(path);
    Scene scene(path, w, h);
    ASSERT_TRUE(scene.puppet().avatar().head.present);
    const auto ahead = scene.render({});
    const auto turned = scene.render({}, glm::vec3(0.f, 0.4f, 0.f));
    const auto moved = changed(ahead, turned, w, h);
    // The bottom tenth of the frame, outside its middle third (the neck and
    // collar, which the neck joint turns): the shoulders and arms.
    std::size_t arms = 0, face = 0;
    for (const auto& p : moved) {
      (p.y >= h * 9 / 10 && std::abs(p.x - w / 2) > w / 6 ? arms : face) += 1;
    }
    EXPECT_GT(face, std::size_t(w * h / 20)) << "the face turns";
    EXPECT_EQ(arms, 0u) << "the shoulders and arms stay";
  }
}

TEST(Render, MirrorOptionClosesTheAvatarsOtherEye) {
  // mien-host --mirror, through the host's avatar output (offscreen PNGs).
  const std::string dir = std::filesystem::temp_directory_path() / "mien_mirror_test";
  std::filesystem::create_directories(dir);
  std::string error;
  auto out =
      openAvatarOutput("offscreen:" + dir, kAvatarDir + "/godette.vrm", "", 320, 240, 30, error);
  ASSERT_TRUE(out) << error;
  auto draw = [&](bool mirror, float lec) {
    AuFrame f;
    f.flags = frame_flags::kFacePresent;
    f[Au::LEC] = fixed::Q1_14(double(lec));
    out->mirror = mirror;
    EXPECT_TRUE(drawFrame(*out, f));
    return out->avatarRgb;
  };
  const auto open = draw(false, 0.f), wink = draw(false, 1.f), mirrored = draw(true, 1.f);
  auto meanX = [](const std::vector<glm::ivec2>& px) {
    double x = 0;
    for (const auto& p : px) x += p.x;
    return px.empty() ? -1.0 : x / double(px.size());
  };
  // The person's left eye: the avatar's left, on the image's right; mirrored,
  // the avatar's right eye, on the image's left.
  EXPECT_GT(meanX(changed(open, wink, 320, 240)), 160 + 10);
  EXPECT_LT(meanX(changed(open, mirrored, 320, 240)), 160 - 10);
  std::filesystem::remove_all(dir);
}

// A 20 cm square facing the camera in one colour, shaded as asked.
avatar::Avatar square(avatar::Shading shading) {
  avatar::Avatar a;
  avatar::Primitive p;
  p.positions = {{-0.1f, -0.1f, 0.f}, {0.1f, -0.1f, 0.f}, {0.1f, 0.1f, 0.f}, {-0.1f, 0.1f, 0.f}};
  p.normals.assign(4, glm::vec3(0.f, 0.f, 1.f));
  p.indices = {0, 1, 2, 0, 2, 3};
  p.baseColor = glm::vec4(0.8f, 0.4f, 0.2f, 1.f);
  p.shading = shading;
  p.shadeColor = glm::vec3(0.5f);
  p.shadeToony = 1.f;  // a hard step between the lit and the shade colour
  a.primitives.push_back(p);
  return a;
}

// The centre pixel of the square under a light towards (0, 0, z) in camera axes.
glm::ivec3 centrePixel(const avatar::Avatar& a, float lightZ) {
  std::string error;
  auto ctx = createOffscreenContext(64, 64, error);
  EXPECT_TRUE(ctx) << error;
  Renderer r(*ctx, a);
  DrawParams p;
  p.pose = framingPose(a, 64, 64, p.camera);
  p.lighting.towardsLight = glm::vec3(0.f, 0.f, lightZ);
  r.draw(p);
  std::vector<uint8_t> rgb(64 * 64 * 3);
  r.readRgb(rgb);
  const std::size_t i = (32 * 64 + 32) * 3;
  return {rgb[i], rgb[i + 1], rgb[i + 2]};
}

TEST(Render, UnlitAndToonMaterialsShadeAsTheySay) {
  // Unlit (KHR_materials_unlit): its colour whatever the light.
  const glm::ivec3 colour(204, 102, 51);
  for (float z : {-1.f, 1.f}) {
    const glm::ivec3 c = centrePixel(square(avatar::Shading::Unlit), z);
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(c[k], colour[k], 1) << k;
  }
  // Toon (MToon): the lit colour facing the light (the camera looks along +z:
  // a light towards -z is in front), the shade colour (half) facing away.
  const glm::ivec3 lit = centrePixel(square(avatar::Shading::Toon), -1.f);
  const glm::ivec3 shade = centrePixel(square(avatar::Shading::Toon), 1.f);
  for (int k = 0; k < 3; ++k) {
    EXPECT_NEAR(lit[k], colour[k], 1) << k;
    EXPECT_NEAR(shade[k], colour[k] / 2, 1) << k;
  }
  // Lit (the default) is darker away from the light than towards it.
  EXPECT_LT(centrePixel(square(avatar::Shading::Lit), 1.f).r,
            centrePixel(square(avatar::Shading::Lit), -1.f).r);
}

TEST(Render, LeftEyeCloseChangesTheImageRightSide) {
  // The person's left eye is on the image's right (an unmirrored camera view).
  constexpr int w = 320, h = 240;
  for (const char* avatar : {"human", "cartoon", "box"}) {
    SCOPED_TRACE(avatar);
    Scene scene(kAvatarDir + "/" + avatar + ".glb", w, h);
    const auto neutral = scene.render({});
    const auto closed = scene.render(aus({{Au::LEC, 1.f}}));
    const double right = changeIn(neutral, closed, w, {w / 2, 0}, {w - 1, h - 1});
    const double left = changeIn(neutral, closed, w, {0, 0}, {w / 2 - 1, h - 1});
    EXPECT_GT(right, 1000.0);
    EXPECT_EQ(left, 0.0);
  }
}

// Bounding box of the pixels that differ from the background colour.
void foregroundBox(const std::vector<uint8_t>& rgb, int w, int h, glm::vec2& lo, glm::vec2& hi) {
  const uint8_t* bg = rgb.data();  // top-left corner is background
  lo = glm::vec2(1e9f);
  hi = glm::vec2(-1e9f);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const uint8_t* p = rgb.data() + (std::size_t(y) * w + x) * 3;
      if (std::abs(p[0] - bg[0]) + std::abs(p[1] - bg[1]) + std::abs(p[2] - bg[2]) > 30) {
        lo = glm::min(lo, glm::vec2(x, y));
        hi = glm::max(hi, glm::vec2(x, y));
      }
    }
  }
}

TEST(Render, PixelsLandWhereTheProjectionSays) {
  // A flat white square facing the camera: its rendered pixels must cover
  // exactly the projected corners (pixel centres at integers, as in OpenCV).
  avatar::Avatar a;
  avatar::Primitive p;
  p.positions = {{-0.05f, -0.05f, 0}, {0.05f, -0.05f, 0}, {-0.05f, 0.05f, 0}, {0.05f, 0.05f, 0}};
  p.indices = {0, 1, 2, 2, 1, 3};
  a.primitives.push_back(p);
  constexpr int w = 320, h = 240;
  std::string error;
  auto ctx = createOffscreenContext(w, h, error);
  ASSERT_TRUE(ctx) << error;
  Renderer r(*ctx, a);
  DrawParams d;
  d.lighting.ambient = 1.f;
  d.lighting.diffuse = 0.f;
  d.lighting.specular = 0.f;
  std::vector<uint8_t> rgb(w * h * 3);
  for (const glm::vec3 t :
       {glm::vec3(0, 0, 500), glm::vec3(37, -21, 640), glm::vec3(-60, 15, 420)}) {
    SCOPED_TRACE(t.x);
    d.pose.translationMm = t;
    r.draw(d);
    r.readRgb(rgb);
    glm::vec2 lo, hi;
    foregroundBox(rgb, w, h, lo, hi);
    glm::vec2 plo(1e9f), phi(-1e9f);
    for (const auto& v : p.positions) {
      const glm::vec2 q = projectPoint(v, d.pose, Camera{}, w, h);
      plo = glm::min(plo, q);
      phi = glm::max(phi, q);
    }
    // Pixels whose centre is inside the square are drawn.
    EXPECT_NEAR(lo.x, std::ceil(plo.x), 1.f);
    EXPECT_NEAR(lo.y, std::ceil(plo.y), 1.f);
    EXPECT_NEAR(hi.x, std::floor(phi.x), 1.f);
    EXPECT_NEAR(hi.y, std::floor(phi.y), 1.f);
  }
}

TEST(Render, HeadPoseTurnsTheFace) {
  constexpr int w = 320, h = 240;
  Scene scene(kAvatarDir + "/box.glb", w, h);
  const auto centred = scene.render({});
  const glm::vec2 c = projectPoint(scene.pose().pivot, scene.pose(), Camera{}, w, h);
  EXPECT_NEAR(c.x, 0.5f * w, 1e-3f);
  EXPECT_NEAR(c.y, 0.5f * h, 1e-3f);
  // A yaw turn changes the image, and turning back restores it exactly.
  const auto turned = scene.render({}, {0, 0.4f, 0});
  EXPECT_GT(changeIn(centred, turned, w, {0, 0}, {w - 1, h - 1}), 10000.0);
  EXPECT_EQ(scene.render({}), centred);
}

TEST(Render, GreyIsTheLumaOfRgb) {
  Scene scene(kAvatarDir + "/human.glb", kW, kH);
  const auto rgb = scene.render(aus({{Au::CJV, 0.5f}}));
  std::vector<uint8_t> grey(kW * kH);
  scene.renderer().readGrey(grey);
  for (std::size_t i = 0; i < grey.size(); ++i) {
    const double y = 0.299 * rgb[3 * i] + 0.587 * rgb[3 * i + 1] + 0.114 * rgb[3 * i + 2];
    ASSERT_NEAR(double(grey[i]), y, 1.0) << i;
  }
}

TEST(Render, OffscreenRejectsBadSizes) {
  std::string error;
  EXPECT_EQ(createOffscreenContext(0, 480, error), nullptr);
  EXPECT_FALSE(error.empty());
  EXPECT_EQ(createOffscreenContext(640, 100000, error), nullptr);
}

// An X server for the window test: the display given, or a private Xvfb
// (Debian's xvfb) on a free display number, stopped when this goes away.
class XServer {
 public:
  XServer() {
    if (const char* d = std::getenv("DISPLAY"); d && *d) {
      ok_ = true;
      return;
    }
    for (int n = 90; n < 100 && pid_ <= 0; ++n) {
      const std::string sock = "/tmp/.X11-unix/X" + std::to_string(n);
      if (std::filesystem::exists(sock) ||
          std::filesystem::exists("/tmp/.X" + std::to_string(n) + "-lock")) {
        continue;
      }
      const std::string display = ":" + std::to_string(n);
      pid_ = ::fork();
      if (pid_ == 0) {
        ::execlp("Xvfb", "Xvfb", display.c_str(), "-screen", "0", "640x480x24", "-nolisten", "tcp",
                 static_cast<char*>(nullptr));
        ::_exit(127);
      }
      for (int i = 0; i < 100 && pid_ > 0; ++i) {  // up to 5 s for its socket
        int status = 0;
        if (::waitpid(pid_, &status, WNOHANG) == pid_) pid_ = -1;  // it exited: no Xvfb
        if (pid_ > 0 && std::filesystem::exists(sock)) {
          ::setenv("DISPLAY", display.c_str(), 1);
          ok_ = true;
          return;
        }
        ::usleep(50000);
      }
    }
  }
  ~XServer() {
    if (pid_ > 0) {
      ::kill(pid_, SIGTERM);
      ::waitpid(pid_, nullptr, 0);
      ::unsetenv("DISPLAY");
    }
  }
  bool ok() const { return ok_; }

 private:
  pid_t pid_ = -1;
  bool ok_ = false;
};

TEST(Render, WindowUnderXvfbDrawsWhatOffscreenDraws) {
  // The same frame of every avatar here (the bundled ones, and those of
  // ../shared/avatars that are present) through OSMesa and through a GLFW
  // window on an X server (a private Xvfb when there is no display).
  XServer x;
  if (!x.ok()) GTEST_SKIP() << "no display, and no Xvfb to start one (Debian package xvfb)";
  constexpr int w = 320, h = 240;
  std::vector<std::string> paths;
  for (const char* f : {"godette.vrm", "human.glb", "cartoon.glb", "box.glb"}) {
    paths.push_back(kAvatarDir + "/" + f);
  }
  for (const char* f : {"Godette_vrm1.vrm", "RobotExpressive.glb", "facecap.glb",
                        "VRMC_vrm_expressions_isBinary_Overrides.vrm"}) {
    const std::string path = std::string(MIEN_SHARED_DATA) + "/../avatars/" + f;
    if (std::filesystem::exists(path)) paths.push_back(path);
  }
  for (const std::string& path : paths) {
    SCOPED_TRACE(path);
    Puppet puppet = Puppet::load(path);
    rig::AuValues au{};
    au[index(Au::CJV)] = 0.6f;
    au[index(Au::LEC)] = 1.f;
    std::vector<std::vector<uint8_t>> images;
    for (bool window : {false, true}) {
      std::string error;
      auto ctx = window ? createWindowContext(w, h, "mien test", false, error)
                        : createOffscreenContext(w, h, error);
      ASSERT_TRUE(ctx) << error;
      Renderer r(*ctx, puppet.avatar());
      DrawParams p;
      p.pose = framingPose(puppet.avatar(), w, h, p.camera);
      p.pose.rotation = glm::vec3(0.1f, 0.3f, 0.f);
      p.weights = puppet.weights(au);
      r.draw(p);
      images.emplace_back(std::size_t(w * h * 3));
      r.readRgb(images.back());
    }
    std::size_t off = 0;
    double sum = 0;
    for (std::size_t i = 0; i < images[0].size(); ++i) {
      const int d = std::abs(int(images[0][i]) - int(images[1][i]));
      sum += d;
      off += d > 8;
    }
    std::printf("%s: window against offscreen: mean channel difference %.4f, %zu channels over 8\n",
                path.c_str(), sum / double(images[0].size()), off);
    EXPECT_LE(sum / double(images[0].size()), 1.0);
    EXPECT_LE(off, images[0].size() / 200) << "channels more than 8 apart";
    // Both drew the avatar (not two blank or unread frames): a tenth of the
    // image differs from the background's colour at the corner.
    for (const auto& im : images) {
      std::size_t drawn = 0;
      for (std::size_t i = 0; i < im.size(); i += 3) {
        drawn += std::abs(int(im[i]) - int(im[0])) + std::abs(int(im[i + 1]) - int(im[1])) +
                     std::abs(int(im[i + 2]) - int(im[2])) >
                 24;
      }
      EXPECT_GT(drawn, std::size_t(w * h / 10));
    }
  }
}

TEST(Render, WindowWithoutDisplayFailsWithOneLine) {
  const char* display = std::getenv("DISPLAY");
  const char* wayland = std::getenv("WAYLAND_DISPLAY");
  const std::string saved = display ? display : "", savedW = wayland ? wayland : "";
  ::unsetenv("DISPLAY");
  ::unsetenv("WAYLAND_DISPLAY");
  std::string error;
  auto ctx = createWindowContext(320, 240, "test", false, error);
  if (display) ::setenv("DISPLAY", saved.c_str(), 1);
  if (wayland) ::setenv("WAYLAND_DISPLAY", savedW.c_str(), 1);
  EXPECT_EQ(ctx, nullptr);
  EXPECT_NE(error.find("no display"), std::string::npos) << error;
  EXPECT_EQ(error.find('\n'), std::string::npos);
}

}  // namespace
}  // namespace mien::render
