#include "render/renderer.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <stdexcept>

#include <glm/gtc/matrix_transform.hpp>
#include <glm/gtc/quaternion.hpp>
#include <glm/gtc/type_ptr.hpp>

namespace mien::render {

namespace {

// GLSL 1.40 (GL 3.1) is accepted by every context we ask for, core 3.3 and
// 4.5 included, so one source serves OSMesa and windows on boards alike.
// A humanoid's head turns on its neck and head joints: aHead is each vertex's
// weight on the neck's joints below the head (x) and on the head's (y), and
// uNeck, uHead those joints' turns in the avatar frame (identity, and aHead
// 0, for every other avatar: the sums then give aPos and aNormal exactly).
constexpr const char* kVertexShader = R"(
in vec3 aPos;
in vec3 aNormal;
in vec2 aUv;
in vec4 aColor;
in vec2 aHead;
uniform mat4 uModelView;
uniform mat4 uProjection;
uniform mat3 uNormalMatrix;
uniform mat4 uNeck;
uniform mat4 uHead;
uniform vec4 uUv;  // the texture transform: scale xy, offset zw
out vec3 vEye;
out vec3 vNormal;
out vec2 vUv;
out vec4 vColor;
void main() {
  float rest = 1.0 - aHead.x - aHead.y;
  vec4 p = vec4(aPos, 1.0);
  vec4 posed = rest * p + aHead.x * (uNeck * p) + aHead.y * (uHead * p);
  vec3 n = rest * aNormal + aHead.x * (mat3(uNeck) * aNormal) + aHead.y * (mat3(uHead) * aNormal);
  vec4 eye = uModelView * vec4(posed.xyz, 1.0);
  vEye = eye.xyz;
  vNormal = uNormalMatrix * n;
  vUv = aUv * uUv.xy + uUv.zw;
  vColor = aColor;
  gl_Position = uProjection * eye;
}
)";

// The fragment shader is compiled once per shading model and texturing that
// the avatar's materials use (SHADING, TEXTURED defined before it): llvmpipe
// runs both sides of a branch on a uniform, so one program for all paid for
// every model's arithmetic at every fragment (Godette, all toon: 81 -> 67 M
// instructions a frame under callgrind).
constexpr const char* kFragmentShader = R"(
in vec3 vEye;
in vec3 vNormal;
in vec2 vUv;
in vec4 vColor;
uniform sampler2D uTexture;
uniform vec4 uBaseColor;
uniform vec3 uTowardsLight;
uniform vec3 uLightColour;
uniform float uAmbient;
uniform float uDiffuse;
uniform float uSpecular;
// SHADING 0: lit (Lambert + specular), 1: unlit (KHR_materials_unlit), 2: toon
// (an MToon approximation: the lit colour on the side towards the light, the
// shade colour away from it, with a band whose width is 1 - toony).
uniform vec3 uShadeColor;
uniform float uToony;
uniform float uShadeShift;
out vec4 fragColor;
void main() {
  vec3 n = normalize(vNormal);
  vec3 toEye = normalize(-vEye);
  // Winding differs between meshes: light the side that faces the viewer.
  if (dot(n, toEye) < 0.0) n = -n;
  vec4 albedo = uBaseColor * vColor;
#if TEXTURED
  albedo *= texture(uTexture, vUv);
#endif
#if SHADING == 1
  fragColor = vec4(albedo.rgb, 1.0);
#elif SHADING == 2
  float lo = -1.0 + uToony, hi = 1.0 - uToony;
  float t = clamp((dot(n, uTowardsLight) + uShadeShift - lo) / max(hi - lo, 1e-4), 0.0, 1.0);
  fragColor = vec4(mix(uShadeColor * albedo.rgb, albedo.rgb, t) * uLightColour, 1.0);
#else
  float d = max(dot(n, uTowardsLight), 0.0);
  vec3 h = normalize(uTowardsLight + toEye);
  float s = uSpecular * pow(max(dot(n, h), 0.0), 24.0);
  fragColor = vec4(albedo.rgb * uLightColour * (uAmbient + uDiffuse * d) + vec3(s), 1.0);
#endif
}
)";

// The variants: three shading models, each with or without a texture.
constexpr std::size_t kPrograms = 6;
// One linked variant (id 0: not needed by this avatar) and its uniforms.
struct ShaderProgram {
  GLuint id = 0;
  GLint uModelView = -1, uProjection = -1, uNormalMatrix = -1, uTexture = -1, uBaseColor = -1,
        uTowardsLight = -1, uLightColour = -1, uAmbient = -1, uDiffuse = -1, uSpecular = -1,
        uNeck = -1, uHead = -1, uShadeColor = -1, uToony = -1, uShadeShift = -1, uUv = -1;
};
std::size_t programIndex(avatar::Shading shading, bool textured) {
  return std::size_t(shading) * 2 + (textured ? 1 : 0);
}

enum Attribute : GLuint { kPos = 0, kNormal = 1, kUv = 2, kColor = 3, kHead = 4 };

// glTF frame turned to face the camera: (x, -y, -z). Also camera frame to GL
// eye frame, since both flips are the same matrix.
const glm::mat4 kFlip = glm::scale(glm::mat4(1.f), glm::vec3(1.f, -1.f, -1.f));

Camera resolved(const Camera& c, int w, int h) {
  Camera r = c;
  if (r.focal <= 0) r.focal = float(w);
  if (r.cx < 0) r.cx = 0.5f * float(w);
  if (r.cy < 0) r.cy = 0.5f * float(h);
  return r;
}

glm::mat4 rotation4(const glm::vec3& r) {
  const glm::mat4 rx = glm::rotate(glm::mat4(1.f), r.x, glm::vec3(1, 0, 0));
  const glm::mat4 ry = glm::rotate(glm::mat4(1.f), r.y, glm::vec3(0, 1, 0));
  const glm::mat4 rz = glm::rotate(glm::mat4(1.f), r.z, glm::vec3(0, 0, 1));
  return rz * ry * rx;
}

// Avatar (glTF metres) to camera frame (mm).
glm::mat4 modelToCamera(const Pose& p) {
  return glm::translate(glm::mat4(1.f), p.translationMm) * rotation4(p.rotation) * kFlip *
         glm::scale(glm::mat4(1.f), glm::vec3(kMmPerMetre)) *
         glm::translate(glm::mat4(1.f), -p.pivot);
}

// Pinhole intrinsics as a GL projection of the eye frame; +0.5 moves
// OpenCV's pixel centres (integers) to GL's (half-integers).
glm::mat4 projection(const Camera& c, int w, int h) {
  constexpr float kNear = 20.f, kFar = 20000.f;
  glm::mat4 p(0.f);
  p[0][0] = 2.f * c.focal / float(w);
  p[1][1] = 2.f * c.focal / float(h);
  p[2][0] = 1.f - 2.f * (c.cx + 0.5f) / float(w);
  p[2][1] = 2.f * (c.cy + 0.5f) / float(h) - 1.f;
  p[2][2] = -(kFar + kNear) / (kFar - kNear);
  p[3][2] = -2.f * kFar * kNear / (kFar - kNear);
  p[2][3] = -1.f;
  return p;
}

constexpr float kHeadSizeMetres = 0.4f;

}  // namespace

Pose framingPose(const avatar::Avatar& avatar, int width, int height, const Camera& camera,
                 float fill) {
  const Camera c = resolved(camera, width, height);
  // A head-sized mesh is framed whole; a taller one (a full-body avatar) by
  // its head and shoulders when its bones say where they are, else by the
  // part its targets move, its face.
  avatar::Bounds b = avatar::meshBounds(avatar);
  if (b.size().y > kHeadSizeMetres) {
    b = avatar.head.present ? avatar::headAndShoulders(avatar) : avatar::faceBounds(avatar);
  }
  const glm::vec3 size = b.size() * kMmPerMetre;
  const float extent = std::max({size.y, size.x * float(height) / float(width), 1.f});
  Pose p;
  p.pivot = b.centre();
  const float tz = c.focal * extent / (fill * float(height)) + 0.5f * size.z;
  p.translationMm = {(0.5f * float(width) - c.cx) * tz / c.focal,
                     (0.5f * float(height) - c.cy) * tz / c.focal, tz};
  return p;
}

glm::vec2 projectPoint(const glm::vec3& point, const Pose& pose, const Camera& camera, int width,
                       int height) {
  const Camera c = resolved(camera, width, height);
  const glm::vec4 q = modelToCamera(pose) * glm::vec4(point, 1.f);
  return {c.focal * q.x / q.z + c.cx, c.focal * q.y / q.z + c.cy};
}

struct Renderer::Gpu {
  struct Target {
    std::vector<uint32_t> vertex;
    std::vector<glm::vec3> position;
    std::vector<glm::vec3> normal;  // same length as vertex, or empty
  };
  struct Prim {
    GLuint vao = 0, dynamicVbo = 0, staticVbo = 0, ebo = 0;
    GLsizei indexCount = 0;
    GLuint texture = 0;
    glm::vec4 baseColor{1.f};
    bool recomputeNormals = true;
    bool cull = false;        // single-sided material: back faces are skipped
    std::size_t program = 0;  // its shader variant: an index into Gpu::programs
    glm::vec3 shadeColor{1.f};
    float toony = 0.9f, shadeShift = 0.f;
    int material = -1;                          // glTF material (DrawParams::uvTransforms)
    glm::vec4 uvTransform{1.f, 1.f, 0.f, 0.f};  // its own, when the frame gives none
    std::vector<glm::vec3> basePos, baseNormal, pos, normal;
    std::vector<uint32_t> indices;
    std::vector<Target> targets;
    std::vector<float> interleaved;  // pos, normal per vertex
  };
  std::vector<Prim> prims;
  std::vector<GLuint> textures;
  std::array<ShaderProgram, kPrograms> programs;
};

namespace {

GLuint compile(const GlApi& gl, GLenum type, const char* src, const std::string& defines = "") {
  const GLuint s = gl.glCreateShader(type);
  const std::string header = "#version 140\n" + defines;
  const char* parts[] = {header.c_str(), src};
  gl.glShaderSource(s, 2, parts, nullptr);
  gl.glCompileShader(s);
  GLint ok = 0;
  gl.glGetShaderiv(s, GL_COMPILE_STATUS, &ok);
  if (!ok) {
    char log[1024] = {};
    gl.glGetShaderInfoLog(s, sizeof log, nullptr, log);
    std::string l(log);
    std::replace(l.begin(), l.end(), '\n', ' ');
    throw std::runtime_error("renderer: shader does not compile: " + l);
  }
  return s;
}

// Compiles and links one variant (fragment defines), with its uniforms.
ShaderProgram linkProgram(const GlApi& gl, const std::string& defines) {
  ShaderProgram p;
  const GLuint vs = compile(gl, GL_VERTEX_SHADER, kVertexShader);
  const GLuint fs = compile(gl, GL_FRAGMENT_SHADER, kFragmentShader, defines);
  p.id = gl.glCreateProgram();
  gl.glAttachShader(p.id, vs);
  gl.glAttachShader(p.id, fs);
  gl.glBindAttribLocation(p.id, kPos, "aPos");
  gl.glBindAttribLocation(p.id, kNormal, "aNormal");
  gl.glBindAttribLocation(p.id, kUv, "aUv");
  gl.glBindAttribLocation(p.id, kColor, "aColor");
  gl.glBindAttribLocation(p.id, kHead, "aHead");
  gl.glBindFragDataLocation(p.id, 0, "fragColor");
  gl.glLinkProgram(p.id);
  gl.glDeleteShader(vs);
  gl.glDeleteShader(fs);
  GLint linked = 0;
  gl.glGetProgramiv(p.id, GL_LINK_STATUS, &linked);
  if (!linked) throw std::runtime_error("renderer: shader program does not link");
  const auto loc = [&](const char* n) { return gl.glGetUniformLocation(p.id, n); };
  p.uModelView = loc("uModelView");
  p.uProjection = loc("uProjection");
  p.uNormalMatrix = loc("uNormalMatrix");
  p.uTexture = loc("uTexture");
  p.uBaseColor = loc("uBaseColor");
  p.uTowardsLight = loc("uTowardsLight");
  p.uLightColour = loc("uLightColour");
  p.uAmbient = loc("uAmbient");
  p.uDiffuse = loc("uDiffuse");
  p.uSpecular = loc("uSpecular");
  p.uNeck = loc("uNeck");
  p.uHead = loc("uHead");
  p.uShadeColor = loc("uShadeColor");
  p.uToony = loc("uToony");
  p.uShadeShift = loc("uShadeShift");
  p.uUv = loc("uUv");
  return p;
}

}  // namespace

Renderer::Renderer(GlContext& context, const avatar::Avatar& avatar)
    : context_(context), gpu_(std::make_unique<Gpu>()) {
  context_.makeCurrent();
  std::string missing;
  if (!gl_.load([&](const char* n) { return context_.getProcAddress(n); }, missing)) {
    throw std::runtime_error("renderer: OpenGL function " + missing + " is missing (need GL 3.1)");
  }
  auto str = [&](GLenum e) {
    const auto* s = reinterpret_cast<const char*>(gl_.glGetString(e));
    return std::string(s ? s : "?");
  };
  glDescription_ = "OpenGL " + str(GL_VERSION) + ", " + str(GL_RENDERER);
  targetCount_ = avatar.targetNames.size();
  readback_.resize(std::size_t(context_.width()) * std::size_t(context_.height()) * 4);

  Gpu& g = *gpu_;
  head_ = avatar.head;

  for (const auto& im : avatar.images) {
    GLuint t = 0;
    gl_.glGenTextures(1, &t);
    gl_.glBindTexture(GL_TEXTURE_2D, t);
    gl_.glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
    // Rows top first: t = 0 is the image's top, which is glTF's v = 0.
    gl_.glTexImage2D(GL_TEXTURE_2D, 0, GL_RGBA8, im.width, im.height, 0, GL_RGBA, GL_UNSIGNED_BYTE,
                     im.rgba.data());
    // The file's sampler (glTF's values are OpenGL's), else trilinear and
    // repeat (glTF's default wrap). A VRM's palette textures ask for plain
    // linear or nearest: one texel fetch instead of eight, and no blur of
    // the palette's cells.
    const GLint minFilter = im.minFilter ? im.minFilter : GL_LINEAR_MIPMAP_LINEAR;
    if (minFilter != GL_LINEAR && minFilter != GL_NEAREST) gl_.glGenerateMipmap(GL_TEXTURE_2D);
    gl_.glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, minFilter);
    gl_.glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER,
                        im.magFilter ? im.magFilter : GL_LINEAR);
    gl_.glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, im.wrapS ? im.wrapS : GL_REPEAT);
    gl_.glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, im.wrapT ? im.wrapT : GL_REPEAT);
    g.textures.push_back(t);
  }

  for (const auto& ap : avatar.primitives) {
    Gpu::Prim p;
    const std::size_t n = ap.positions.size();
    p.basePos = ap.positions;
    p.recomputeNormals = ap.normals.size() != n;
    p.baseNormal = p.recomputeNormals ? std::vector<glm::vec3>(n) : ap.normals;
    p.pos = p.basePos;
    p.normal = p.baseNormal;
    p.indices = ap.indices;
    p.baseColor = ap.baseColor;
    p.shadeColor = ap.shadeColor;
    p.toony = ap.shadeToony;
    p.shadeShift = ap.shadeShift;
    p.material = ap.material;
    p.uvTransform = ap.uvTransform;
    // Back faces are skipped only in VRM files, whose exporters state each
    // material's sides; the bundled masks (and the emulated camera's face)
    // are open surfaces drawn from both sides, as before.
    p.cull = !avatar.vrm.empty() && !ap.doubleSided;
    p.texture = ap.texture >= 0 && std::size_t(ap.texture) < g.textures.size()
                    ? g.textures[std::size_t(ap.texture)]
                    : 0;
    // The shader variant of its shading and texturing, linked the first
    // time a primitive needs it.
    p.program = programIndex(ap.shading, p.texture != 0);
    if (g.programs[p.program].id == 0) {
      g.programs[p.program] =
          linkProgram(gl_, "#define SHADING " + std::to_string(int(ap.shading)) +
                               "\n#define TEXTURED " + (p.texture != 0 ? "1" : "0") + "\n");
    }
    p.targets.resize(targetCount_);
    for (std::size_t t = 0; t < targetCount_ && t < ap.targetPositions.size(); ++t) {
      const auto& d = ap.targetPositions[t];
      const bool hasNormals =
          !p.recomputeNormals && t < ap.targetNormals.size() && ap.targetNormals[t].size() == n;
      for (std::size_t i = 0; i < d.size() && i < n; ++i) {
        const bool moves = glm::dot(d[i], d[i]) > 0.f;
        const bool turns =
            hasNormals && glm::dot(ap.targetNormals[t][i], ap.targetNormals[t][i]) > 0.f;
        if (!moves && !turns) continue;
        p.targets[t].vertex.push_back(uint32_t(i));
        p.targets[t].position.push_back(d[i]);
        if (hasNormals) p.targets[t].normal.push_back(ap.targetNormals[t][i]);
      }
    }
    p.interleaved.resize(n * 6);
    constexpr std::size_t kStatic = 8;  // uv, colour, head weights
    std::vector<float> stat(n * kStatic);
    for (std::size_t i = 0; i < n; ++i) {
      const glm::vec2 uv = i < ap.uvs.size() ? ap.uvs[i] : glm::vec2(0.f);
      const glm::vec4 c = i < ap.colors.size() ? ap.colors[i] : glm::vec4(1.f);
      const glm::vec2 hw = i < ap.headWeights.size() ? ap.headWeights[i] : glm::vec2(0.f);
      const float v[kStatic] = {uv.x, uv.y, c.r, c.g, c.b, c.a, hw.x, hw.y};
      std::copy(v, v + kStatic, stat.begin() + std::ptrdiff_t(i * kStatic));
    }
    gl_.glGenVertexArrays(1, &p.vao);
    gl_.glBindVertexArray(p.vao);
    gl_.glGenBuffers(1, &p.dynamicVbo);
    gl_.glBindBuffer(GL_ARRAY_BUFFER, p.dynamicVbo);
    gl_.glBufferData(GL_ARRAY_BUFFER, GLsizeiptr(n * 6 * sizeof(float)), nullptr, GL_STREAM_DRAW);
    gl_.glVertexAttribPointer(kPos, 3, GL_FLOAT, GL_FALSE, 6 * sizeof(float), nullptr);
    gl_.glVertexAttribPointer(kNormal, 3, GL_FLOAT, GL_FALSE, 6 * sizeof(float),
                              reinterpret_cast<void*>(3 * sizeof(float)));
    gl_.glEnableVertexAttribArray(kPos);
    gl_.glEnableVertexAttribArray(kNormal);
    gl_.glGenBuffers(1, &p.staticVbo);
    gl_.glBindBuffer(GL_ARRAY_BUFFER, p.staticVbo);
    gl_.glBufferData(GL_ARRAY_BUFFER, GLsizeiptr(stat.size() * sizeof(float)), stat.data(),
                     GL_STATIC_DRAW);
    gl_.glVertexAttribPointer(kUv, 2, GL_FLOAT, GL_FALSE, kStatic * sizeof(float), nullptr);
    gl_.glVertexAttribPointer(kColor, 4, GL_FLOAT, GL_FALSE, kStatic * sizeof(float),
                              reinterpret_cast<void*>(2 * sizeof(float)));
    gl_.glVertexAttribPointer(kHead, 2, GL_FLOAT, GL_FALSE, kStatic * sizeof(float),
                              reinterpret_cast<void*>(6 * sizeof(float)));
    gl_.glEnableVertexAttribArray(kUv);
    gl_.glEnableVertexAttribArray(kColor);
    gl_.glEnableVertexAttribArray(kHead);
    gl_.glGenBuffers(1, &p.ebo);
    gl_.glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, p.ebo);
    gl_.glBufferData(GL_ELEMENT_ARRAY_BUFFER, GLsizeiptr(p.indices.size() * sizeof(uint32_t)),
                     p.indices.data(), GL_STATIC_DRAW);
    p.indexCount = GLsizei(p.indices.size());
    gl_.glBindVertexArray(0);
    g.prims.push_back(std::move(p));
  }
  if (const GLenum e = gl_.glGetError(); e != GL_NO_ERROR) {
    throw std::runtime_error("renderer: OpenGL error " + std::to_string(e) + " while uploading");
  }
}

Renderer::~Renderer() {
  context_.makeCurrent();
  for (auto& p : gpu_->prims) {
    gl_.glDeleteBuffers(1, &p.dynamicVbo);
    gl_.glDeleteBuffers(1, &p.staticVbo);
    gl_.glDeleteBuffers(1, &p.ebo);
    gl_.glDeleteVertexArrays(1, &p.vao);
  }
  for (GLuint t : gpu_->textures) gl_.glDeleteTextures(1, &t);
  for (const auto& prog : gpu_->programs) {
    if (prog.id) gl_.glDeleteProgram(prog.id);
  }
}

void Renderer::morph(std::size_t index, std::span<const float> weights) {
  Gpu::Prim& p = gpu_->prims[index];
  std::copy(p.basePos.begin(), p.basePos.end(), p.pos.begin());
  if (!p.recomputeNormals) std::copy(p.baseNormal.begin(), p.baseNormal.end(), p.normal.begin());
  for (std::size_t t = 0; t < p.targets.size() && t < weights.size(); ++t) {
    const float w = weights[t];
    if (w == 0.f) continue;
    const Gpu::Target& tg = p.targets[t];
    for (std::size_t k = 0; k < tg.vertex.size(); ++k) p.pos[tg.vertex[k]] += w * tg.position[k];
    for (std::size_t k = 0; k < tg.normal.size(); ++k) p.normal[tg.vertex[k]] += w * tg.normal[k];
  }
  if (p.recomputeNormals) {
    // Area-weighted face normals, so a morph re-shades correctly.
    std::fill(p.normal.begin(), p.normal.end(), glm::vec3(0.f));
    for (std::size_t i = 0; i + 2 < p.indices.size(); i += 3) {
      const uint32_t a = p.indices[i], b = p.indices[i + 1], c = p.indices[i + 2];
      const glm::vec3 n = glm::cross(p.pos[b] - p.pos[a], p.pos[c] - p.pos[a]);
      p.normal[a] += n;
      p.normal[b] += n;
      p.normal[c] += n;
    }
    for (auto& n : p.normal) {
      if (glm::dot(n, n) == 0.f) n = glm::vec3(0, 0, 1);
    }
  }
  for (std::size_t i = 0; i < p.pos.size(); ++i) {
    float* d = &p.interleaved[i * 6];
    d[0] = p.pos[i].x;
    d[1] = p.pos[i].y;
    d[2] = p.pos[i].z;
    d[3] = p.normal[i].x;
    d[4] = p.normal[i].y;
    d[5] = p.normal[i].z;
  }
}

void Renderer::headTurn(const glm::vec3& rotation, glm::mat4& neck, glm::mat4& head) const {
  // The pose's rotation (camera axes) in the avatar frame, shared between
  // the neck (kNeckShare of the angle) and the head (the rest), each about
  // its own joint.
  const glm::quat q = glm::quat_cast(glm::mat3(kFlip * rotation4(rotation) * kFlip));
  const bool hasNeck = head_.neck != head_.head;
  const glm::quat qn = hasNeck ? glm::slerp(glm::quat(1.f, 0.f, 0.f, 0.f), q, kNeckShare)
                               : glm::quat(1.f, 0.f, 0.f, 0.f);
  const glm::quat qh = glm::inverse(qn) * q;
  auto about = [](const glm::vec3& joint, const glm::quat& r) {
    return glm::translate(glm::mat4(1.f), joint) * glm::mat4_cast(r) *
           glm::translate(glm::mat4(1.f), -joint);
  };
  neck = about(head_.neck, qn);
  head = neck * about(head_.head, qh);
}

void Renderer::draw(const DrawParams& params) {
  context_.makeCurrent();
  const int w = context_.width(), h = context_.height();
  const Camera cam = resolved(params.camera, w, h);
  // A humanoid turns its head on its neck and head joints; any other avatar
  // turns whole.
  Pose bodyPose = params.pose;
  glm::mat4 neck(1.f), head(1.f);
  if (head_.present) {
    bodyPose.rotation = glm::vec3(0.f);
    headTurn(params.pose.rotation, neck, head);
  }
  const glm::mat4 modelView = kFlip * modelToCamera(bodyPose);
  const glm::mat3 normalMatrix = glm::transpose(glm::inverse(glm::mat3(modelView)));
  const glm::mat4 proj = projection(cam, w, h);
  const glm::vec3 light =
      glm::normalize(glm::vec3(kFlip * glm::vec4(params.lighting.towardsLight, 0.f)));

  gl_.glViewport(0, 0, w, h);
  gl_.glClearColor(params.background.r, params.background.g, params.background.b, 1.f);
  gl_.glEnable(GL_DEPTH_TEST);
  gl_.glDepthFunc(GL_LESS);
  gl_.glDisable(GL_CULL_FACE);
  gl_.glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);

  const Gpu& g = *gpu_;
  // The frame's uniforms, in every variant this avatar uses.
  for (const ShaderProgram& prog : g.programs) {
    if (!prog.id) continue;
    gl_.glUseProgram(prog.id);
    gl_.glUniformMatrix4fv(prog.uModelView, 1, GL_FALSE, glm::value_ptr(modelView));
    gl_.glUniformMatrix4fv(prog.uProjection, 1, GL_FALSE, glm::value_ptr(proj));
    gl_.glUniformMatrix3fv(prog.uNormalMatrix, 1, GL_FALSE, glm::value_ptr(normalMatrix));
    gl_.glUniformMatrix4fv(prog.uNeck, 1, GL_FALSE, glm::value_ptr(neck));
    gl_.glUniformMatrix4fv(prog.uHead, 1, GL_FALSE, glm::value_ptr(head));
    gl_.glUniform3fv(prog.uTowardsLight, 1, glm::value_ptr(light));
    gl_.glUniform3fv(prog.uLightColour, 1, glm::value_ptr(params.lighting.colour));
    gl_.glUniform1f(prog.uAmbient, params.lighting.ambient);
    gl_.glUniform1f(prog.uDiffuse, params.lighting.diffuse);
    gl_.glUniform1f(prog.uSpecular, params.lighting.specular);
    gl_.glUniform1i(prog.uTexture, 0);
  }
  gl_.glActiveTexture(GL_TEXTURE0);
  for (std::size_t i = 0; i < g.prims.size(); ++i) {
    morph(i, params.weights);
    const Gpu::Prim& p = g.prims[i];
    const ShaderProgram& prog = g.programs[p.program];
    gl_.glUseProgram(prog.id);
    gl_.glBindVertexArray(p.vao);
    gl_.glBindBuffer(GL_ARRAY_BUFFER, p.dynamicVbo);
    gl_.glBufferSubData(GL_ARRAY_BUFFER, 0, GLsizeiptr(p.interleaved.size() * sizeof(float)),
                        p.interleaved.data());
    // glTF's single-sided materials: back faces are not drawn (half the
    // fragments of a closed body).
    if (p.cull) {
      gl_.glEnable(GL_CULL_FACE);
    } else {
      gl_.glDisable(GL_CULL_FACE);
    }
    gl_.glUniform4fv(prog.uBaseColor, 1, glm::value_ptr(p.baseColor));
    gl_.glUniform3fv(prog.uShadeColor, 1, glm::value_ptr(p.shadeColor));
    gl_.glUniform1f(prog.uToony, p.toony);
    gl_.glUniform1f(prog.uShadeShift, p.shadeShift);
    const bool moved = p.material >= 0 && std::size_t(p.material) < params.uvTransforms.size();
    const glm::vec4 uv = moved ? params.uvTransforms[std::size_t(p.material)] : p.uvTransform;
    gl_.glUniform4fv(prog.uUv, 1, glm::value_ptr(uv));
    gl_.glBindTexture(GL_TEXTURE_2D, p.texture);
    gl_.glDrawElements(GL_TRIANGLES, p.indexCount, GL_UNSIGNED_INT, nullptr);
  }
  gl_.glBindVertexArray(0);
  context_.present();
}

void Renderer::readPixels() {
  context_.makeCurrent();
  gl_.glPixelStorei(GL_PACK_ALIGNMENT, 1);
  gl_.glReadPixels(0, 0, context_.width(), context_.height(), GL_RGBA, GL_UNSIGNED_BYTE,
                   readback_.data());
}

void Renderer::readRgb(std::span<uint8_t> rgb) {
  const std::size_t w = std::size_t(context_.width()), h = std::size_t(context_.height());
  if (rgb.size() < w * h * 3) return;
  readPixels();
  for (std::size_t y = 0; y < h; ++y) {
    const uint8_t* s = readback_.data() + (h - 1 - y) * w * 4;
    uint8_t* d = rgb.data() + y * w * 3;
    for (std::size_t x = 0; x < w; ++x) {
      d[3 * x] = s[4 * x];
      d[3 * x + 1] = s[4 * x + 1];
      d[3 * x + 2] = s[4 * x + 2];
    }
  }
}

void Renderer::readGrey(std::span<uint8_t> grey) {
  const std::size_t w = std::size_t(context_.width()), h = std::size_t(context_.height());
  if (grey.size() < w * h) return;
  readPixels();
  for (std::size_t y = 0; y < h; ++y) {
    const uint8_t* s = readback_.data() + (h - 1 - y) * w * 4;
    uint8_t* d = grey.data() + y * w;
    for (std::size_t x = 0; x < w; ++x) {
      // ITU-R BT.601 luma in 8-bit fixed point (the weights sum to 256).
      d[x] = uint8_t((77 * s[4 * x] + 150 * s[4 * x + 1] + 29 * s[4 * x + 2] + 128) >> 8);
    }
  }
}

}  // namespace mien::render
