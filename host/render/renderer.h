#pragma once
// Draws one avatar: morph targets blended on the CPU (sparse deltas), head
// pose, one directional light with ambient and a little specular, an
// optional base-colour texture. The geometry convention is the device's fit
// (firmware/app/reference/direct_fit.h): a pinhole camera with x right, y
// down, z forward, millimetres; the avatar's glTF frame (metres, +x the
// person's left, +y up, +z out of the face) is turned to face the camera as
// (x, -y, -z), then rotated by R = Rz*Ry*Rx and translated. A pixel's centre
// is at integer (u, v), as in OpenCV. Knows nothing of receivers.
// Construction throws std::runtime_error; draw() and read*() do not allocate.

#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "avatar/avatar.h"
#include "render/gl_context.h"

namespace mien::render {

struct Camera {
  float focal = 0;  // pixels; 0: the frame width (the device fit's default)
  float cx = -1;    // -1: the frame centre
  float cy = -1;
};

struct Pose {
  glm::vec3 rotation{0.f};       // rx, ry, rz in radians, R = Rz*Ry*Rx
  glm::vec3 translationMm{0.f};  // of the pivot, in the camera frame
  glm::vec3 pivot{0.f};          // avatar point (glTF metres) the pose moves
};

struct Lighting {
  glm::vec3 towardsLight{-0.3f, -0.5f, -1.f};  // camera frame: upper left, in front
  glm::vec3 colour{1.f};
  float ambient = 0.35f;
  float diffuse = 0.7f;
  float specular = 0.08f;
};

struct DrawParams {
  std::span<const float> weights;  // one per avatar target (avatar.targetNames)
  // Per glTF material, its texture transform (Puppet::uvTransforms); empty,
  // or a material past its end: the primitive's own (KHR_texture_transform).
  std::span<const glm::vec4> uvTransforms;
  Pose pose;
  Camera camera;
  Lighting lighting;
  glm::vec3 background{0.12f, 0.13f, 0.15f};
};

// Each model unit of Candide is 100 mm (reference::kModelUnitMm); glTF avatars
// are in metres.
inline constexpr float kMmPerMetre = 1000.f;

// A pose that shows the avatar's face (faceBounds) upright, centred and
// `fill` of the frame height, for a camera of that frame.
Pose framingPose(const avatar::Avatar& avatar, int width, int height, const Camera& camera,
                 float fill = 0.75f);

// Where an avatar point (glTF metres, after morphing) lands in the image.
glm::vec2 projectPoint(const glm::vec3& point, const Pose& pose, const Camera& camera, int width,
                       int height);

class Renderer {
 public:
  // The context must stay alive and is made current here.
  Renderer(GlContext& context, const avatar::Avatar& avatar);
  ~Renderer();
  Renderer(const Renderer&) = delete;
  Renderer& operator=(const Renderer&) = delete;

  void draw(const DrawParams& params);
  // The last frame, top row first: width*height*3 RGB / width*height grey.
  void readRgb(std::span<uint8_t> rgb);
  void readGrey(std::span<uint8_t> grey);

  int width() const { return context_.width(); }
  int height() const { return context_.height(); }
  std::size_t targetCount() const { return targetCount_; }
  // "OpenGL 4.5 (Core Profile) Mesa 22.3.6, llvmpipe (LLVM 15.0.6, 256 bits)"
  const std::string& glDescription() const { return glDescription_; }

 private:
  struct Gpu;
  void morph(std::size_t p, std::span<const float> weights);
  void readPixels();

  GlContext& context_;
  GlApi gl_;
  // The head's turn on a humanoid's neck and head joints (avatar frame).
  void headTurn(const glm::vec3& rotation, glm::mat4& neck, glm::mat4& head) const;
  // Of a head turn, the neck's share (people turn the neck a little and the
  // head the rest); the head's own joint takes 1 - this.
  static constexpr float kNeckShare = 0.35f;
  avatar::HeadJoints head_;
  std::size_t targetCount_ = 0;
  std::string glDescription_;
  std::unique_ptr<Gpu> gpu_;
  std::vector<uint8_t> readback_;  // bottom row first, as GL reads it
};

}  // namespace mien::render
