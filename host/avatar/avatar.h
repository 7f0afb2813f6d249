#pragma once
// An avatar as the renderer needs it: triangle primitives in the glTF frame
// (metres, +y up, +z out of the face, +x the person's left), morph targets
// (position deltas) named in the mesh's extras.targetNames (or its first
// primitive's, as VRM exporters write them), optional vertex colours and one
// optional base-colour texture per primitive; for VRM 0.x and 1.0 files also
// their expressions (VRM 0.x models face -z: they are turned to face +z). Read from and
// written to glTF 2.0 binary (.glb) with tinygltf. Loading throws
// std::runtime_error with one line naming the file; it is not on the
// per-frame path.

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include <glm/glm.hpp>

namespace mien::avatar {

struct Image {
  int width = 0, height = 0;
  std::vector<uint8_t> rgba;  // width * height * 4, top row first
  // The glTF sampler of the first texture that uses the image, as OpenGL
  // enums (glTF's own values); 0: not given, the renderer's default
  // (minification trilinear, magnification linear, wrap repeat).
  int minFilter = 0, magFilter = 0, wrapS = 0, wrapT = 0;
  // Only for writing: the encoded file (PNG or JPEG) and its MIME type.
  std::vector<uint8_t> encoded;
  std::string mimeType;
};

// How a primitive is shaded: lit (Lambert and a specular highlight),
// unlit (KHR_materials_unlit: its colour as it is) or toon (an approximation
// of VRM's MToon: the lit colour facing the light, the shade colour facing
// away, the band between them 1 - toony wide, moved by shift).
enum class Shading { Lit = 0, Unlit = 1, Toon = 2 };

struct Primitive {
  std::vector<glm::vec3> positions;
  std::vector<glm::vec3> normals;  // empty: the renderer recomputes them after morphing
  std::vector<glm::vec2> uvs;      // empty: no texture coordinates
  std::vector<glm::vec4> colors;   // empty: white
  std::vector<uint32_t> indices;   // triangles
  // One entry per avatar target (Avatar::targetNames order); an empty vector
  // means the target does not move this primitive.
  std::vector<std::vector<glm::vec3>> targetPositions;
  std::vector<std::vector<glm::vec3>> targetNormals;  // may be empty or shorter
  glm::vec4 baseColor{1.f};
  int texture = -1;          // index into Avatar::images
  bool doubleSided = false;  // the material's: otherwise back faces are not drawn
  int material = -1;         // the glTF material's index (-1: none)
  // The base colour texture's KHR_texture_transform: uv' = uv * scale (xy)
  // + offset (zw); rotation is not read.
  glm::vec4 uvTransform{1.f, 1.f, 0.f, 0.f};
  Shading shading = Shading::Lit;
  glm::vec3 shadeColor{1.f};  // toon: the shade side's colour, times the base colour
  float shadeToony = 0.9f;
  float shadeShift = 0.f;
  // Skinned to a humanoid's head (Avatar::head): per vertex, the weight of
  // the neck's joints below the head (x) and of the head's joints (y); empty
  // when no joint of either moves this primitive.
  std::vector<glm::vec2> headWeights;
};

// A humanoid's neck and head joints (VRM humanBones), where the head pose
// turns the head: the joints' rest positions in the avatar frame.
struct HeadJoints {
  bool present = false;
  glm::vec3 neck{0.f};
  glm::vec3 head{0.f};
};

// A VRM expression (docs/avatars.md): morph targets moved together, each by
// its bind weight times the expression's weight. Named as VRM 1.0 names its
// presets (happy, aa, blinkLeft...; VRM 0.x's presets are mapped onto them),
// or by the file's own name for a custom one.
enum class ExpressionOverride { None, Block, Blend };
struct ExpressionBind {
  std::size_t target = 0;  // index into Avatar::targetNames
  float weight = 0;        // 0..1
};
// VRM 1.0 textureTransformBinds: the material's texture transform at full
// weight (scale xy, offset zw, as Primitive::uvTransform).
struct TextureBind {
  std::size_t material = 0;  // glTF material index
  glm::vec4 transform{1.f, 1.f, 0.f, 0.f};
};
struct Expression {
  std::string name;
  std::vector<ExpressionBind> binds;
  std::vector<TextureBind> textureBinds;
  bool isBinary = false;  // on (1) above a weight of 0.5, else off
  // What this expression does to the blink, look and mouth expressions while
  // it is on: block them, blend them down by its weight, or nothing.
  ExpressionOverride overrideBlink = ExpressionOverride::None;
  ExpressionOverride overrideLookAt = ExpressionOverride::None;
  ExpressionOverride overrideMouth = ExpressionOverride::None;
};

struct Avatar {
  std::string name;
  // What the loader left out and the avatar is drawn without, one line each
  // naming the file and the field (e.g. a KTX2 texture): shown at start-up.
  std::vector<std::string> warnings;
  std::vector<std::string> targetNames;
  std::vector<Primitive> primitives;
  std::vector<Image> images;
  // VRM files: "0.x" or "1.0", and their expressions (empty otherwise).
  std::string vrm;
  std::vector<Expression> expressions;
  // The head and neck bones a skinned humanoid's head turns on (VRM); not
  // present: the head pose turns the whole model.
  HeadJoints head;
};

// Axis-aligned box in the glTF frame.
struct Bounds {
  glm::vec3 min{0.f}, max{0.f};
  glm::vec3 centre() const { return 0.5f * (min + max); }
  glm::vec3 size() const { return max - min; }
};

// The box around every vertex.
Bounds meshBounds(const Avatar& avatar);
// The box around the vertices that some target moves (the face of a
// full-body avatar); the whole mesh when no target moves anything.
Bounds faceBounds(const Avatar& avatar);
// A humanoid's head (its head joints' vertices) down to its shoulders (a
// fifth of a head below the neck joint, 0.7 of the head's height each side);
// faceBounds for any other avatar.
Bounds headAndShoulders(const Avatar& avatar);

// Reads a .glb (or .gltf with embedded buffers).
Avatar loadAvatar(const std::string& path);
Avatar loadAvatarFromMemory(const uint8_t* data, std::size_t size, std::string_view sourceName);

// Writes a .glb: one mesh per primitive group, targetNames in mesh extras,
// images from Image::encoded. Throws on failure.
void saveAvatar(const Avatar& avatar, const std::string& path);

}  // namespace mien::avatar
