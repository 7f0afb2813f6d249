#include "avatar/avatar.h"

#include <tiny_gltf.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <initializer_list>
#include <limits>
#include <sstream>
#include <stdexcept>

#include <glm/gtc/quaternion.hpp>
#include <glm/gtc/type_ptr.hpp>
#if MIEN_HAVE_MESHOPT
#include <meshoptimizer.h>
#endif

namespace mien::avatar {

namespace {

[[noreturn]] void fail(std::string_view source, const std::string& msg) {
  throw std::runtime_error(std::string(source) + ": " + msg);
}

float componentToFloat(const unsigned char* p, int componentType, bool normalized) {
  switch (componentType) {
    case TINYGLTF_COMPONENT_TYPE_FLOAT: {
      float f;
      std::memcpy(&f, p, 4);
      return f;
    }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE:
      return normalized ? float(*p) / 255.f : float(*p);
    case TINYGLTF_COMPONENT_TYPE_BYTE: {
      const float v = float(int8_t(*p));
      return normalized ? std::max(v / 127.f, -1.f) : v;
    }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: {
      uint16_t v;
      std::memcpy(&v, p, 2);
      return normalized ? float(v) / 65535.f : float(v);
    }
    case TINYGLTF_COMPONENT_TYPE_SHORT: {
      int16_t v;
      std::memcpy(&v, p, 2);
      return normalized ? std::max(float(v) / 32767.f, -1.f) : float(v);
    }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT: {
      uint32_t v;
      std::memcpy(&v, p, 4);
      return float(v);
    }
    default:
      return 0.f;
  }
}

int componentSize(int componentType) {
  const int s = tinygltf::GetComponentSizeInBytes(uint32_t(componentType));
  return s > 0 ? s : 0;
}

// Copies `count` elements of `comps` components, starting at byte `offset` of
// a buffer view, checking every byte against the buffer.
void readElements(const tinygltf::Model& m, int viewIndex, std::size_t offset, std::size_t count,
                  int comps, int componentType, bool normalized, std::string_view source,
                  std::vector<float>& out, std::size_t outFirst, bool tight = false) {
  if (viewIndex < 0 || std::size_t(viewIndex) >= m.bufferViews.size()) {
    fail(source, "accessor refers to a missing buffer view");
  }
  const auto& view = m.bufferViews[std::size_t(viewIndex)];
  if (view.buffer < 0 || std::size_t(view.buffer) >= m.buffers.size()) {
    fail(source, "buffer view refers to a missing buffer");
  }
  const auto& buf = m.buffers[std::size_t(view.buffer)].data;
  const int cs = componentSize(componentType);
  if (cs == 0) fail(source, "accessor has an unknown component type");
  const std::size_t elem = std::size_t(cs) * std::size_t(comps);
  // Sparse indices and values are tightly packed whatever the view says.
  const std::size_t stride = tight ? elem : view.byteStride ? view.byteStride : elem;
  if (count == 0) return;
  const std::size_t first = view.byteOffset + offset;
  const std::size_t last = first + (count - 1) * stride + elem;
  if (last > view.byteOffset + view.byteLength || last > buf.size() || first < view.byteOffset) {
    fail(source, "accessor reads past the end of its buffer");
  }
  for (std::size_t i = 0; i < count; ++i) {
    const unsigned char* p = buf.data() + first + i * stride;
    for (int c = 0; c < comps; ++c) {
      out[(outFirst + i) * std::size_t(comps) + std::size_t(c)] =
          componentToFloat(p + c * cs, componentType, normalized);
    }
  }
}

// An accessor as floats, `comps` per element (sparse accessors applied; an
// accessor without a buffer view is zeros, as the spec says).
std::vector<float> readAccessor(const tinygltf::Model& m, int index, int comps,
                                std::string_view source) {
  if (index < 0 || std::size_t(index) >= m.accessors.size()) {
    fail(source, "a primitive refers to a missing accessor");
  }
  const auto& a = m.accessors[std::size_t(index)];
  const int have = tinygltf::GetNumComponentsInType(uint32_t(a.type));
  if (have != comps) {
    fail(source, "accessor " + std::to_string(index) + " has " + std::to_string(have) +
                     " components, expected " + std::to_string(comps));
  }
  if (a.count > (std::size_t(1) << 26)) fail(source, "accessor is implausibly large");
  std::vector<float> out(a.count * std::size_t(comps), 0.f);
  if (a.bufferView >= 0) {
    readElements(m, a.bufferView, a.byteOffset, a.count, comps, a.componentType, a.normalized,
                 source, out, 0);
  }
  if (a.sparse.isSparse) {
    const std::size_t n = std::size_t(a.sparse.count);
    std::vector<float> idx(n);
    readElements(m, a.sparse.indices.bufferView, std::size_t(a.sparse.indices.byteOffset), n, 1,
                 a.sparse.indices.componentType, false, source, idx, 0, true);
    std::vector<float> vals(n * std::size_t(comps));
    readElements(m, a.sparse.values.bufferView, std::size_t(a.sparse.values.byteOffset), n, comps,
                 a.componentType, a.normalized, source, vals, 0, true);
    for (std::size_t i = 0; i < n; ++i) {
      const std::size_t k = std::size_t(idx[i]);
      if (k >= a.count) fail(source, "sparse accessor index out of range");
      for (int c = 0; c < comps; ++c) out[k * comps + c] = vals[i * comps + c];
    }
  }
  // NaN or infinite geometry draws nothing and says nothing: refuse it here.
  for (std::size_t i = 0; i < out.size(); ++i) {
    if (!std::isfinite(out[i])) {
      fail(source, "accessor " + std::to_string(index) + " (" + a.name + ") holds " +
                       (std::isnan(out[i]) ? "NaN" : "an infinite value") + " at element " +
                       std::to_string(i / std::size_t(comps)));
    }
  }
  return out;
}

std::vector<uint32_t> readIndices(const tinygltf::Model& m, int index, std::string_view source) {
  const auto f = readAccessor(m, index, 1, source);
  std::vector<uint32_t> out(f.size());
  for (std::size_t i = 0; i < f.size(); ++i) out[i] = uint32_t(f[i]);
  return out;
}

template <typename V, int N>
std::vector<V> toVec(const std::vector<float>& f) {
  std::vector<V> v(f.size() / N);
  for (std::size_t i = 0; i < v.size(); ++i) {
    for (int c = 0; c < N; ++c) v[i][c] = f[i * N + c];
  }
  return v;
}

glm::mat4 nodeMatrix(const tinygltf::Node& n) {
  if (n.matrix.size() == 16) {
    glm::mat4 m;
    for (int i = 0; i < 16; ++i) glm::value_ptr(m)[i] = float(n.matrix[std::size_t(i)]);
    return m;
  }
  glm::mat4 m(1.f);
  if (n.translation.size() == 3) {
    m = glm::translate(m, glm::vec3(n.translation[0], n.translation[1], n.translation[2]));
  }
  if (n.rotation.size() == 4) {
    m *= glm::mat4_cast(glm::quat(float(n.rotation[3]), float(n.rotation[0]), float(n.rotation[1]),
                                  float(n.rotation[2])));
  }
  if (n.scale.size() == 3) m = glm::scale(m, glm::vec3(n.scale[0], n.scale[1], n.scale[2]));
  return m;
}

std::vector<std::string> meshTargetNames(const tinygltf::Mesh& mesh, std::size_t targetCount,
                                         int meshIndex) {
  std::vector<std::string> names;
  const tinygltf::Value* list = nullptr;
  if (mesh.extras.Has("targetNames")) {
    list = &mesh.extras.Get("targetNames");
  } else if (!mesh.primitives.empty() && mesh.primitives[0].extras.Has("targetNames")) {
    list = &mesh.primitives[0].extras.Get("targetNames");  // where VRM exporters put them
  }
  for (std::size_t i = 0; i < targetCount; ++i) {
    std::string n;
    if (list && list->IsArray() && i < list->ArrayLen() && list->Get(int(i)).IsString()) {
      n = list->Get(int(i)).Get<std::string>();
    }
    // Unnamed: named after its mesh, so that two meshes' targets stay apart.
    names.push_back(n.empty() ? "mesh" + std::to_string(meshIndex) + ".target" + std::to_string(i)
                              : n);
  }
  return names;
}

// A finite number in [lo, hi] from `v`, or `fallback`.
float numberOr(const tinygltf::Value& v, float lo, float hi, float fallback) {
  if (!v.IsNumber()) return fallback;
  const double d = v.GetNumberAsDouble();
  return std::isfinite(d) ? float(std::clamp(d, double(lo), double(hi))) : fallback;
}

// An RGB colour in [0, 1] from the first three numbers of `v`, or `fallback`.
glm::vec3 colourOr(const tinygltf::Value& v, glm::vec3 fallback) {
  if (!v.IsArray() || v.ArrayLen() < 3) return fallback;
  glm::vec3 c;
  for (int i = 0; i < 3; ++i) c[i] = numberOr(v.Get(i), 0.f, 1.f, fallback[i]);
  return c;
}

// VRM 1.0's VRMC_materials_mtoon: shadeColorFactor, shadingToonyFactor,
// shadingShiftFactor (the shade texture is taken to be the base one).
void toonFromMtoon1(const tinygltf::Value& e, Primitive& p) {
  p.shading = Shading::Toon;
  p.shadeColor = colourOr(e.Get("shadeColorFactor"), glm::vec3(1.f));
  p.shadeToony = numberOr(e.Get("shadingToonyFactor"), 0.f, 1.f, 0.9f);
  p.shadeShift = numberOr(e.Get("shadingShiftFactor"), -1.f, 1.f, 0.f);
}

struct Loader {
  const tinygltf::Model& m;
  std::string_view source;
  Avatar& out;
  std::vector<int> imageOfTexture;  // glTF image index -> Avatar::images index
  // glTF mesh index -> the Avatar::targetNames slot of each of its targets
  // (VRM expressions bind a mesh's target by its index).
  std::vector<std::vector<std::size_t>> slotsOfMesh;
  // Rest-pose world transform of every node reached, and for each avatar
  // primitive the glTF skin it is bound to (-1: none) with its joints and
  // weights per vertex, for the head joints (readHeadJoints).
  std::vector<glm::mat4> nodeWorld = std::vector<glm::mat4>(m.nodes.size(), glm::mat4(1.f));
  std::vector<int> parentOf = std::vector<int>(m.nodes.size(), -1);
  struct SkinData {
    int skin = -1;
    std::vector<glm::vec4> joints, weights;
  };
  std::vector<SkinData> skinOfPrimitive{};
  int depth = 0;

  // A texture's sampler, where its values are glTF's (any other value, or no
  // sampler, leaves the renderer's default).
  void samplerOf(int sampler, Image& im) const {
    if (sampler < 0 || std::size_t(sampler) >= m.samplers.size()) return;
    const tinygltf::Sampler& s = m.samplers[std::size_t(sampler)];
    const auto oneOf = [](int v, std::initializer_list<int> ok) {
      return std::find(ok.begin(), ok.end(), v) != ok.end() ? v : 0;
    };
    im.minFilter = oneOf(s.minFilter, {9728, 9729, 9984, 9985, 9986, 9987});
    im.magFilter = oneOf(s.magFilter, {9728, 9729});
    im.wrapS = oneOf(s.wrapS, {33071, 33648, 10497});
    im.wrapT = oneOf(s.wrapT, {33071, 33648, 10497});
  }

  // The base colour texture's KHR_texture_transform (offset, scale).
  glm::vec4 textureTransform(const tinygltf::Material& mat, int materialIndex) const {
    glm::vec4 t{1.f, 1.f, 0.f, 0.f};
    const auto& ext = mat.pbrMetallicRoughness.baseColorTexture.extensions;
    const auto it = ext.find("KHR_texture_transform");
    if (it == ext.end()) return t;
    const std::string field =
        "materials[" + std::to_string(materialIndex) + "] KHR_texture_transform";
    readPair(it->second, "scale", field, t.x, t.y);
    readPair(it->second, "offset", field, t.z, t.w);
    return t;
  }
  // v[key] as two finite numbers into a, b (left as they are when absent).
  void readPair(const tinygltf::Value& v, const char* key, const std::string& field, float& a,
                float& b) const;

  int textureFor(int materialIndex, glm::vec4& baseColor) {
    if (materialIndex < 0 || std::size_t(materialIndex) >= m.materials.size()) return -1;
    const auto& pbr = m.materials[std::size_t(materialIndex)].pbrMetallicRoughness;
    if (pbr.baseColorFactor.size() == 4) {
      baseColor = glm::vec4(pbr.baseColorFactor[0], pbr.baseColorFactor[1], pbr.baseColorFactor[2],
                            pbr.baseColorFactor[3]);
    }
    const int t = pbr.baseColorTexture.index;
    if (t < 0 || std::size_t(t) >= m.textures.size()) return -1;
    const int img = m.textures[std::size_t(t)].source;
    if (img < 0 && m.textures[std::size_t(t)].extensions.count("KHR_texture_basisu")) {
      const std::string w = std::string(source) + ": textures[" + std::to_string(t) +
                            "] is KHR_texture_basisu (KTX2), which mien does not decode: drawn in "
                            "its material's colour";
      if (std::find(out.warnings.begin(), out.warnings.end(), w) == out.warnings.end()) {
        out.warnings.push_back(w);
      }
      return -1;
    }
    if (img < 0 || std::size_t(img) >= m.images.size()) return -1;
    if (imageOfTexture[std::size_t(img)] >= 0) return imageOfTexture[std::size_t(img)];
    const auto& gi = m.images[std::size_t(img)];
    if (gi.width <= 0 || gi.height <= 0 || gi.image.empty()) {
      fail(source, "image " + std::to_string(img) + " could not be decoded");
    }
    Image im;
    im.width = gi.width;
    im.height = gi.height;
    samplerOf(m.textures[std::size_t(t)].sampler, im);
    const std::size_t px = std::size_t(gi.width) * std::size_t(gi.height);
    const int comp = gi.component;
    if (gi.bits != 8 || comp < 1 || comp > 4 || gi.image.size() < px * std::size_t(comp)) {
      fail(source, "image " + std::to_string(img) + " is not 8-bit grey/RGB/RGBA");
    }
    im.rgba.resize(px * 4);
    for (std::size_t i = 0; i < px; ++i) {
      const unsigned char* s = gi.image.data() + i * std::size_t(comp);
      unsigned char* d = im.rgba.data() + i * 4;
      d[0] = s[0];
      d[1] = comp >= 3 ? s[1] : s[0];
      d[2] = comp >= 3 ? s[2] : s[0];
      d[3] = comp == 4 ? s[3] : comp == 2 ? s[1] : 255;
    }
    out.images.push_back(std::move(im));
    imageOfTexture[std::size_t(img)] = int(out.images.size()) - 1;
    return imageOfTexture[std::size_t(img)];
  }

  void addMesh(int meshIndex, const glm::mat4& world, int skin = -1) {
    const tinygltf::Mesh& mesh = m.meshes[std::size_t(meshIndex)];
    std::size_t targetCount = 0;
    for (const auto& p : mesh.primitives) targetCount = std::max(targetCount, p.targets.size());
    const auto names = meshTargetNames(mesh, targetCount, meshIndex);
    // Slot of each of this mesh's targets among the avatar's (by name, so two
    // meshes with a "jawOpen" each share one weight).
    std::vector<std::size_t> slot(targetCount);
    for (std::size_t i = 0; i < targetCount; ++i) {
      const auto it = std::find(out.targetNames.begin(), out.targetNames.end(), names[i]);
      slot[i] = std::size_t(it - out.targetNames.begin());
      if (it == out.targetNames.end()) {
        out.targetNames.push_back(names[i]);
        for (auto& prim : out.primitives) prim.targetPositions.emplace_back();
      }
    }
    slotsOfMesh[std::size_t(meshIndex)] = slot;
    const glm::mat3 linear(world);
    // Normals go through the inverse transpose, scaled to keep their length
    // (a pure rotation when the node's scale is uniform): base normals are
    // normalised anyway, but a morph target's normal deltas are added to them
    // as they are, and a node scaled by 1/100 (centimetre files, quantized
    // meshes) would otherwise make them 100 times too long.
    glm::mat3 normalMat = glm::transpose(glm::inverse(linear));
    if (const float det = std::abs(glm::determinant(normalMat)); det > 0.f && std::isfinite(det)) {
      normalMat /= std::cbrt(det);
    }
    for (const auto& gp : mesh.primitives) {
      const int mode = gp.mode < 0 ? TINYGLTF_MODE_TRIANGLES : gp.mode;
      if (mode != TINYGLTF_MODE_TRIANGLES) continue;  // points, lines, strips: not a face
      const auto pos = gp.attributes.find("POSITION");
      if (pos == gp.attributes.end()) fail(source, "a primitive has no POSITION");
      Primitive p;
      p.positions = toVec<glm::vec3, 3>(readAccessor(m, pos->second, 3, source));
      const std::size_t n = p.positions.size();
      for (auto& v : p.positions) v = glm::vec3(world * glm::vec4(v, 1.f));
      if (auto it = gp.attributes.find("NORMAL"); it != gp.attributes.end()) {
        p.normals = toVec<glm::vec3, 3>(readAccessor(m, it->second, 3, source));
        for (auto& v : p.normals) v = glm::normalize(normalMat * v);
      }
      if (auto it = gp.attributes.find("TEXCOORD_0"); it != gp.attributes.end()) {
        p.uvs = toVec<glm::vec2, 2>(readAccessor(m, it->second, 2, source));
      }
      if (auto it = gp.attributes.find("COLOR_0"); it != gp.attributes.end()) {
        const auto& acc = m.accessors.at(std::size_t(it->second));
        const int comps = tinygltf::GetNumComponentsInType(uint32_t(acc.type));
        if (comps == 4) {
          p.colors = toVec<glm::vec4, 4>(readAccessor(m, it->second, 4, source));
        } else {
          const auto rgb = toVec<glm::vec3, 3>(readAccessor(m, it->second, 3, source));
          for (const auto& c : rgb) p.colors.emplace_back(c, 1.f);
        }
      }
      if ((!p.normals.empty() && p.normals.size() != n) || (!p.uvs.empty() && p.uvs.size() != n) ||
          (!p.colors.empty() && p.colors.size() != n)) {
        fail(source, "a primitive's attributes have different vertex counts");
      }
      if (gp.indices >= 0) {
        p.indices = readIndices(m, gp.indices, source);
      } else {
        for (std::size_t i = 0; i < n; ++i) p.indices.push_back(uint32_t(i));
      }
      if (p.indices.size() % 3 != 0) fail(source, "triangle index count is not a multiple of 3");
      for (uint32_t i : p.indices) {
        if (i >= n) fail(source, "a triangle index is out of range");
      }
      p.targetPositions.resize(out.targetNames.size());
      p.targetNormals.resize(out.targetNames.size());
      for (std::size_t t = 0; t < gp.targets.size(); ++t) {
        const auto& target = gp.targets[t];
        if (auto it = target.find("POSITION"); it != target.end()) {
          auto d = toVec<glm::vec3, 3>(readAccessor(m, it->second, 3, source));
          if (d.size() != n) fail(source, "morph target '" + names[t] + "' has a wrong count");
          for (auto& v : d) v = linear * v;
          p.targetPositions[slot[t]] = std::move(d);
        }
        if (auto it = target.find("NORMAL"); it != target.end() && !p.normals.empty()) {
          auto d = toVec<glm::vec3, 3>(readAccessor(m, it->second, 3, source));
          if (d.size() != n) fail(source, "morph target '" + names[t] + "' has a wrong count");
          for (auto& v : d) v = normalMat * v;
          p.targetNormals[slot[t]] = std::move(d);
        }
      }
      p.texture = textureFor(gp.material, p.baseColor);
      if (gp.material >= 0 && std::size_t(gp.material) < m.materials.size()) {
        const tinygltf::Material& mat = m.materials[std::size_t(gp.material)];
        p.material = gp.material;
        p.uvTransform = textureTransform(mat, gp.material);
        p.doubleSided = mat.doubleSided;
        if (mat.extensions.count("KHR_materials_unlit")) p.shading = Shading::Unlit;
        if (const auto it = mat.extensions.find("VRMC_materials_mtoon");
            it != mat.extensions.end()) {
          toonFromMtoon1(it->second, p);
        }
      }
      if (p.uvs.empty()) p.texture = -1;
      SkinData sd;
      const auto j = gp.attributes.find("JOINTS_0"), w = gp.attributes.find("WEIGHTS_0");
      if (skin >= 0 && j != gp.attributes.end() && w != gp.attributes.end()) {
        sd.skin = skin;
        sd.joints = toVec<glm::vec4, 4>(readAccessor(m, j->second, 4, source));
        sd.weights = toVec<glm::vec4, 4>(readAccessor(m, w->second, 4, source));
        if (sd.joints.size() != n || sd.weights.size() != n) {
          fail(source, "a primitive's JOINTS_0 or WEIGHTS_0 has a wrong count");
        }
      }
      skinOfPrimitive.push_back(std::move(sd));
      out.primitives.push_back(std::move(p));
    }
  }

  void addNode(int index, const glm::mat4& parent) {
    if (index < 0 || std::size_t(index) >= m.nodes.size())
      fail(source, "scene refers to a missing node");
    if (++depth > 64) fail(source, "node hierarchy is too deep (a cycle?)");
    const auto& node = m.nodes[std::size_t(index)];
    const glm::mat4 world = parent * nodeMatrix(node);
    nodeWorld[std::size_t(index)] = world;
    if (node.mesh >= 0) {
      if (std::size_t(node.mesh) >= m.meshes.size()) fail(source, "node refers to a missing mesh");
      addMesh(node.mesh, world, node.skin);
    }
    for (int c : node.children) {
      if (c >= 0 && std::size_t(c) < m.nodes.size()) parentOf[std::size_t(c)] = index;
      addNode(c, world);
    }
    --depth;
  }
};

// --- VRM (docs/avatars.md) ---

// `s` in lower case (ASCII): names in VRM files and glTF nodes compared
// without regard to case.
std::string lower(std::string s) {
  for (char& c : s) c = char(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

// VRM 0.x's presets by VRM 1.0's names.
std::string vrm10Name(const std::string& preset0x, const std::string& groupName) {
  static const std::pair<const char*, const char*> kMap[] = {{"a", "aa"},
                                                             {"i", "ih"},
                                                             {"u", "ou"},
                                                             {"e", "ee"},
                                                             {"o", "oh"},
                                                             {"joy", "happy"},
                                                             {"angry", "angry"},
                                                             {"sorrow", "sad"},
                                                             {"fun", "relaxed"},
                                                             {"blink", "blink"},
                                                             {"blink_l", "blinkLeft"},
                                                             {"blink_r", "blinkRight"},
                                                             {"lookup", "lookUp"},
                                                             {"lookdown", "lookDown"},
                                                             {"lookleft", "lookLeft"},
                                                             {"lookright", "lookRight"},
                                                             {"neutral", "neutral"}};
  const std::string p = lower(preset0x);
  for (const auto& [from, to] : kMap) {
    if (p == from) return to;
  }
  return groupName;  // "unknown" and custom groups keep their own name
}

double number(const tinygltf::Value& v, std::string_view source, const std::string& field) {
  if (!v.IsNumber()) fail(source, field + " is not a number");
  const double d = v.GetNumberAsDouble();
  if (!std::isfinite(d)) fail(source, field + " is not finite");
  return d;
}

void Loader::readPair(const tinygltf::Value& v, const char* key, const std::string& field, float& a,
                      float& b) const {
  if (!v.Has(key)) return;
  const tinygltf::Value& p = v.Get(key);
  const std::string f = field + "." + key;
  if (!p.IsArray() || p.ArrayLen() != 2) fail(source, f + " is not two numbers");
  a = float(number(p.Get(0), source, f + "[0]"));
  b = float(number(p.Get(1), source, f + "[1]"));
}

int index(const tinygltf::Value& v, std::string_view source, const std::string& field) {
  const double d = number(v, source, field);
  if (d < 0 || d > 1e9 || d != std::floor(d)) fail(source, field + " is not an index");
  return int(d);
}

ExpressionOverride overrideMode(const tinygltf::Value& e, const char* key, std::string_view source,
                                const std::string& field) {
  if (!e.Has(key)) return ExpressionOverride::None;
  const tinygltf::Value& v = e.Get(key);
  const std::string s = v.IsString() ? v.Get<std::string>() : "";
  if (s == "none") return ExpressionOverride::None;
  if (s == "block") return ExpressionOverride::Block;
  if (s == "blend") return ExpressionOverride::Blend;
  fail(source, field + "." + key + " must be none, block or blend");
}

// The avatar slot of target `target` of glTF mesh `mesh`, checked.
std::size_t bindSlot(const Loader& l, int mesh, int target, const std::string& field) {
  if (std::size_t(mesh) >= l.slotsOfMesh.size()) {
    fail(l.source, field + ": mesh " + std::to_string(mesh) + " does not exist");
  }
  const auto& slots = l.slotsOfMesh[std::size_t(mesh)];
  if (std::size_t(target) >= slots.size()) {
    fail(l.source, field + ": mesh " + std::to_string(mesh) + " has no morph target " +
                       std::to_string(target) + " (it has " + std::to_string(slots.size()) + ")");
  }
  return slots[std::size_t(target)];
}

// VRM 0.x's materialProperties (by material name): "VRM/MToon" materials are
// toon-shaded with their _ShadeColor, _ShadeToony and _ShadeShift.
void readVrm0Materials(Loader& l, const tinygltf::Value& vrm) {
  const tinygltf::Value& props = vrm.Get("materialProperties");
  for (std::size_t i = 0; props.IsArray() && i < props.ArrayLen(); ++i) {
    const tinygltf::Value& mp = props.Get(int(i));
    if (!mp.IsObject() || !mp.Get("shader").IsString() ||
        mp.Get("shader").Get<std::string>() != "VRM/MToon" || !mp.Get("name").IsString()) {
      continue;
    }
    const std::string name = mp.Get("name").Get<std::string>();
    for (Primitive& p : l.out.primitives) {
      if (p.material < 0 || l.m.materials[std::size_t(p.material)].name != name) continue;
      p.shading = Shading::Toon;
      p.shadeColor = colourOr(mp.Get("vectorProperties").Get("_ShadeColor"), glm::vec3(1.f));
      p.shadeToony = numberOr(mp.Get("floatProperties").Get("_ShadeToony"), 0.f, 1.f, 0.9f);
      p.shadeShift = numberOr(mp.Get("floatProperties").Get("_ShadeShift"), -1.f, 1.f, 0.f);
    }
  }
}

void readVrm0(Loader& l, const tinygltf::Value& vrm) {
  l.out.vrm = "0.x";
  readVrm0Materials(l, vrm);
  if (!vrm.Has("blendShapeMaster")) return;
  const tinygltf::Value& groups = vrm.Get("blendShapeMaster").Get("blendShapeGroups");
  if (!groups.IsArray()) return;
  for (std::size_t g = 0; g < groups.ArrayLen(); ++g) {
    const tinygltf::Value& grp = groups.Get(int(g));
    const std::string field = "VRM blendShapeGroups[" + std::to_string(g) + "]";
    Expression e;
    const std::string name = grp.Has("name") && grp.Get("name").IsString()
                                 ? grp.Get("name").Get<std::string>()
                                 : "group" + std::to_string(g);
    const std::string preset = grp.Has("presetName") && grp.Get("presetName").IsString()
                                   ? grp.Get("presetName").Get<std::string>()
                                   : "unknown";
    e.name = vrm10Name(preset, name);
    e.isBinary =
        grp.Has("isBinary") && grp.Get("isBinary").IsBool() && grp.Get("isBinary").Get<bool>();
    const tinygltf::Value& binds = grp.Get("binds");
    for (std::size_t b = 0; binds.IsArray() && b < binds.ArrayLen(); ++b) {
      const tinygltf::Value& bind = binds.Get(int(b));
      const std::string bf = field + ".binds[" + std::to_string(b) + "]";
      const int mesh = index(bind.Get("mesh"), l.source, bf + ".mesh");
      const int target = index(bind.Get("index"), l.source, bf + ".index");
      const double w = number(bind.Get("weight"), l.source, bf + ".weight");  // 0..100
      if (w < 0 || w > 100) fail(l.source, bf + ".weight must be in [0, 100]");
      e.binds.push_back({bindSlot(l, mesh, target, bf), float(w / 100.0)});
    }
    l.out.expressions.push_back(std::move(e));
  }
}

void readVrm1Expression(Loader& l, const std::string& name, const tinygltf::Value& v,
                        const std::string& field) {
  Expression e;
  e.name = name;
  if (!v.IsObject()) fail(l.source, field + " is not an object");
  e.isBinary = v.Has("isBinary") && v.Get("isBinary").IsBool() && v.Get("isBinary").Get<bool>();
  e.overrideBlink = overrideMode(v, "overrideBlink", l.source, field);
  e.overrideLookAt = overrideMode(v, "overrideLookAt", l.source, field);
  e.overrideMouth = overrideMode(v, "overrideMouth", l.source, field);
  const tinygltf::Value& binds = v.Get("morphTargetBinds");
  for (std::size_t b = 0; binds.IsArray() && b < binds.ArrayLen(); ++b) {
    const tinygltf::Value& bind = binds.Get(int(b));
    const std::string bf = field + ".morphTargetBinds[" + std::to_string(b) + "]";
    const int node = index(bind.Get("node"), l.source, bf + ".node");
    if (std::size_t(node) >= l.m.nodes.size() || l.m.nodes[std::size_t(node)].mesh < 0) {
      fail(l.source, bf + ": node " + std::to_string(node) + " has no mesh");
    }
    const int target = index(bind.Get("index"), l.source, bf + ".index");
    const double w = number(bind.Get("weight"), l.source, bf + ".weight");  // 0..1
    if (w < 0 || w > 1) fail(l.source, bf + ".weight must be in [0, 1]");
    e.binds.push_back({bindSlot(l, l.m.nodes[std::size_t(node)].mesh, target, bf), float(w)});
  }
  const tinygltf::Value& tbinds = v.Get("textureTransformBinds");
  for (std::size_t b = 0; tbinds.IsArray() && b < tbinds.ArrayLen(); ++b) {
    const tinygltf::Value& bind = tbinds.Get(int(b));
    const std::string bf = field + ".textureTransformBinds[" + std::to_string(b) + "]";
    const int material = index(bind.Get("material"), l.source, bf + ".material");
    if (std::size_t(material) >= l.m.materials.size()) {
      fail(l.source, bf + ": material " + std::to_string(material) + " does not exist");
    }
    TextureBind t;
    t.material = std::size_t(material);
    l.readPair(bind, "scale", bf, t.transform.x, t.transform.y);
    l.readPair(bind, "offset", bf, t.transform.z, t.transform.w);
    e.textureBinds.push_back(t);
  }
  l.out.expressions.push_back(std::move(e));
}

void readVrm1(Loader& l, const tinygltf::Value& vrm) {
  l.out.vrm = "1.0";
  if (!vrm.Has("expressions")) return;
  const tinygltf::Value& ex = vrm.Get("expressions");
  for (const char* kind : {"preset", "custom"}) {
    if (!ex.Has(kind) || !ex.Get(kind).IsObject()) continue;
    const tinygltf::Value& set = ex.Get(kind);
    for (const std::string& key : set.Keys()) {
      readVrm1Expression(l, key, set.Get(key),
                         std::string("VRMC_vrm expressions.") + kind + "." + key);
    }
  }
}

// VRM 0.x models face -z (VRM 1.0 and the renderer: +z): half a turn about y.
void turnAround(Avatar& a) {
  auto turn = [](glm::vec3& v) { v = glm::vec3(-v.x, v.y, -v.z); };
  turn(a.head.neck);
  turn(a.head.head);
  for (auto& p : a.primitives) {
    for (auto& v : p.positions) turn(v);
    for (auto& v : p.normals) turn(v);
    for (auto& t : p.targetPositions)
      for (auto& v : t) turn(v);
    for (auto& t : p.targetNormals)
      for (auto& v : t) turn(v);
  }
}

// The humanoid's neck and head nodes: VRM 0.x humanBones [{bone, node}],
// VRM 1.0 humanBones {name: {node}}; -1 when absent.
void humanBones(const tinygltf::Value& humanoid, bool vrm1, int& neck, int& head) {
  neck = head = -1;
  if (!humanoid.IsObject() || !humanoid.Has("humanBones")) return;
  const tinygltf::Value& bones = humanoid.Get("humanBones");
  auto node = [](const tinygltf::Value& v) {
    return v.IsObject() && v.Has("node") && v.Get("node").IsNumber()
               ? int(v.Get("node").GetNumberAsInt())
               : -1;
  };
  if (vrm1) {
    if (bones.IsObject() && bones.Has("neck")) neck = node(bones.Get("neck"));
    if (bones.IsObject() && bones.Has("head")) head = node(bones.Get("head"));
    return;
  }
  for (std::size_t i = 0; bones.IsArray() && i < bones.ArrayLen(); ++i) {
    const tinygltf::Value& b = bones.Get(int(i));
    if (!b.IsObject() || !b.Has("bone") || !b.Get("bone").IsString()) continue;
    const std::string name = b.Get("bone").Get<std::string>();
    if (name == "neck") neck = node(b);
    if (name == "head") head = node(b);
  }
}

// Per vertex of skinned primitives, the weights of the neck's and the head's
// joints, and the two joints' rest positions. Only when the skins' bind pose
// is the rest pose (each joint's world x inverse bind = identity, as VRM
// exporters write them): the head pose then moves just those joints.
void readHeadJoints(Loader& l, int neck, int head) {
  const std::size_t nodes = l.m.nodes.size();
  if (head < 0 || std::size_t(head) >= nodes) return;
  if (neck >= 0 && (std::size_t(neck) >= nodes || neck == head)) neck = -1;
  // A node is below `top` when walking up its parents reaches it.
  auto below = [&](int node, int top) {
    for (int k = 0; node >= 0 && k < 256; ++k, node = l.parentOf[std::size_t(node)]) {
      if (node == top) return true;
    }
    return false;
  };
  if (neck >= 0 && !below(head, neck)) neck = -1;  // not the head's parent chain: ignore it
  bool any = false;
  for (std::size_t pi = 0; pi < l.out.primitives.size(); ++pi) {
    const Loader::SkinData& sd = l.skinOfPrimitive[pi];
    if (sd.skin < 0 || std::size_t(sd.skin) >= l.m.skins.size()) continue;
    const tinygltf::Skin& skin = l.m.skins[std::size_t(sd.skin)];
    std::vector<float> inv;
    if (skin.inverseBindMatrices >= 0)
      inv = readAccessor(l.m, skin.inverseBindMatrices, 16, l.source);
    // 0: neither, 1: below the neck only, 2: below the head.
    std::vector<int> part(skin.joints.size(), 0);
    for (std::size_t j = 0; j < skin.joints.size(); ++j) {
      const int node = skin.joints[j];
      if (node < 0 || std::size_t(node) >= nodes) fail(l.source, "a skin joint is not a node");
      part[j] = below(node, head) ? 2 : (neck >= 0 && below(node, neck)) ? 1 : 0;
      if (inv.size() >= (j + 1) * 16) {
        const glm::mat4 ib = glm::make_mat4(&inv[j * 16]);
        const glm::mat4 d = l.nodeWorld[std::size_t(node)] * ib;
        for (int c = 0; c < 4; ++c)
          for (int r = 0; r < 4; ++r) {
            if (std::abs(d[c][r] - (c == r ? 1.f : 0.f)) > 1e-3f) return;  // posed bind: skip
          }
      }
    }
    Primitive& p = l.out.primitives[pi];
    p.headWeights.assign(p.positions.size(), glm::vec2(0.f));
    bool moves = false;
    for (std::size_t v = 0; v < p.positions.size(); ++v) {
      for (int k = 0; k < 4; ++k) {
        const float w = sd.weights[v][k];
        const std::size_t j = std::size_t(sd.joints[v][k]);
        if (w <= 0.f || j >= part.size() || part[j] == 0) continue;
        p.headWeights[v][part[j] - 1] += w;
        moves = true;
      }
    }
    if (!moves) p.headWeights.clear();
    any = any || moves;
  }
  if (!any) return;
  l.out.head.present = true;
  l.out.head.head = glm::vec3(l.nodeWorld[std::size_t(head)][3]);
  l.out.head.neck = neck >= 0 ? glm::vec3(l.nodeWorld[std::size_t(neck)][3]) : l.out.head.head;
}

// A plain glTF's morph targets named after a VRM expression preset (any
// case, VRM 1.0's or 0.x's name: "Angry", "Sad", "Surprised", "Blink_L"...)
// become that expression, one target each: what three.js's RobotExpressive
// and many hand-made characters have.
void presetNamedTargets(Loader& l) {
  // The names in lower case, with VRM 1.0's name of each.
  static const std::pair<const char*, const char*> kPresets[] = {{"happy", "happy"},
                                                                 {"angry", "angry"},
                                                                 {"sad", "sad"},
                                                                 {"relaxed", "relaxed"},
                                                                 {"surprised", "surprised"},
                                                                 {"aa", "aa"},
                                                                 {"ih", "ih"},
                                                                 {"ou", "ou"},
                                                                 {"ee", "ee"},
                                                                 {"oh", "oh"},
                                                                 {"blink", "blink"},
                                                                 {"blinkleft", "blinkLeft"},
                                                                 {"blinkright", "blinkRight"},
                                                                 {"joy", "happy"},
                                                                 {"sorrow", "sad"},
                                                                 {"fun", "relaxed"},
                                                                 {"blink_l", "blinkLeft"},
                                                                 {"blink_r", "blinkRight"}};
  for (std::size_t t = 0; t < l.out.targetNames.size(); ++t) {
    const std::string n = lower(l.out.targetNames[t]);
    for (const auto& [key, name] : kPresets) {
      if (n != key) continue;
      Expression e;
      e.name = name;
      e.binds.push_back({t, 1.f});
      l.out.expressions.push_back(std::move(e));
    }
  }
}

// A plain glTF humanoid's head and neck: its nodes named so (any case), for a
// skinned character that is not VRM (RobotExpressive's "Head" and "Neck").
void headNodesByName(const Loader& l, int& neck, int& head) {
  neck = head = -1;
  for (std::size_t i = 0; i < l.m.nodes.size(); ++i) {
    const std::string n = lower(l.m.nodes[i].name);
    if (n == "head" && head < 0) head = int(i);
    if (n == "neck" && neck < 0) neck = int(i);
  }
}

void readVrm(Loader& l) {
  int neck = -1, head = -1;
  if (const auto it = l.m.extensions.find("VRMC_vrm"); it != l.m.extensions.end()) {
    readVrm1(l, it->second);
    humanBones(it->second.Get("humanoid"), true, neck, head);
    readHeadJoints(l, neck, head);
  } else if (const auto it0 = l.m.extensions.find("VRM"); it0 != l.m.extensions.end()) {
    readVrm0(l, it0->second);
    humanBones(it0->second.Get("humanoid"), false, neck, head);
    readHeadJoints(l, neck, head);
    turnAround(l.out);
  } else {
    presetNamedTargets(l);
    headNodesByName(l, neck, head);
    readHeadJoints(l, neck, head);
  }
}

// A binary glTF (.glb, .vrm) starts with "glTF".
bool isBinaryGltf(const uint8_t* data, std::size_t size) {
  return size >= 4 && std::memcmp(data, "glTF", 4) == 0;
}

// The file's JSON: all of a text glTF, or a binary one's first chunk (its
// length as the file says, little-endian hosts; cut at the file's end).
std::string_view jsonText(const uint8_t* data, std::size_t size) {
  const char* text = reinterpret_cast<const char*>(data);
  if (!isBinaryGltf(data, size)) return {text, size};
  if (size < 20) return {};
  uint32_t len = 0;
  std::memcpy(&len, data + 12, 4);
  return {text + 20, std::min<std::size_t>(len, size - 20)};
}

// glTF extensions a file may require that the loader cannot read: named in
// one line instead of tinygltf's complaint about what they left out.
void refuseUnsupportedExtensions(const uint8_t* data, std::size_t size, std::string_view source) {
  const std::string_view text = jsonText(data, size);
  const auto at = text.find("\"extensionsRequired\"");
  if (at == std::string_view::npos) return;
  const auto end = text.find(']', at);
  const std::string_view list = text.substr(at, end == std::string_view::npos ? 256 : end - at);
  // KHR_texture_basisu is not refused: its textures are left out (the
  // materials keep their colours); KHR_mesh_quantization's integer
  // attributes are read like any other accessor.
  for (const char* ext : {
#if !MIEN_HAVE_MESHOPT
         "EXT_meshopt_compression",
#endif
             "KHR_draco_mesh_compression"
       }) {
    if (list.find(ext) != std::string_view::npos) {
      fail(source, std::string("needs the glTF extension ") + ext +
                       ", which mien does not read (export it without that compression)");
    }
  }
}

// Images tinygltf is handed: KTX2 (KHR_texture_basisu) is not decoded here;
// its image stays empty and the texture that uses it is left out (the file
// names it with the extension, never as a plain source).
bool loadImage(tinygltf::Image* image, const int index, std::string* err, std::string* warn,
               int width, int height, const unsigned char* bytes, int size, void* user) {
  if (image->mimeType == "image/ktx2") return true;
  return tinygltf::LoadImageData(image, index, err, warn, width, height, bytes, size, user);
}

#if MIEN_HAVE_MESHOPT
// A glTF whose buffers include EXT_meshopt_compression fallbacks (no uri, no
// bytes: the decoder fills them) is rewritten so that tinygltf, which takes a
// buffer without a uri for a binary file's own chunk (and refuses it in a
// text file), accepts it: each fallback gets a data uri of 4 zero bytes
// (decodeMeshopt gives it its bytes). Other files are returned unchanged
// (empty).
std::vector<uint8_t> withoutMeshoptFallbacks(const uint8_t* data, std::size_t size) {
  const bool binary = isBinaryGltf(data, size);
  const std::string_view json = jsonText(data, size);
  // Only a file that names the extension is parsed here (tinygltf parses
  // every file anyway).
  if (json.find("EXT_meshopt_compression") == std::string_view::npos) return {};
  if (binary) {
    uint32_t declared = 0;  // a chunk longer than the file is tinygltf's to refuse
    std::memcpy(&declared, data + 12, 4);
    if (std::memcmp(data + 16, "JSON", 4) != 0 || declared != json.size()) return {};
  }
  // As tinygltf parses (char pointers): one instantiation of the parser.
  nlohmann::json j = nlohmann::json::parse(json.data(), json.data() + json.size(), nullptr, false);
  if (!j.is_object() || !j.contains("buffers") || !j["buffers"].is_array()) return {};
  bool changed = false;
  for (auto& b : j["buffers"]) {
    if (b.is_object() && !b.contains("uri") && b.contains("extensions") &&
        b["extensions"].is_object() && b["extensions"].contains("EXT_meshopt_compression")) {
      b["uri"] = "data:application/octet-stream;base64,AAAAAA==";
      b["byteLength"] = 4;
      changed = true;
    }
  }
  if (!changed) return {};
  std::string text = j.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
  if (!binary) return std::vector<uint8_t>(text.begin(), text.end());
  while (text.size() % 4 != 0) text += ' ';
  std::vector<uint8_t> out(data, data + 12);
  const std::size_t rest = 20 + json.size();
  const std::size_t binStart = std::min(size, (rest + 3) / 4 * 4);
  const uint32_t newJson = uint32_t(text.size());
  const uint8_t* jl = reinterpret_cast<const uint8_t*>(&newJson);
  out.insert(out.end(), jl, jl + 4);
  out.insert(out.end(), {'J', 'S', 'O', 'N'});
  out.insert(out.end(), text.begin(), text.end());
  out.insert(out.end(), data + binStart, data + size);
  const uint32_t total = uint32_t(out.size());
  std::memcpy(out.data() + 8, &total, 4);
  return out;
}

// EXT_meshopt_compression: each compressed buffer view is decoded (Debian's
// meshoptimizer) into its place in the fallback buffer, which the file leaves
// empty; readers then see an uncompressed view. Every size and offset is
// checked first, each view is decoded into its own vector (the source may be
// the same buffer), and all of them together stay below kMaxDecoded.
void decodeMeshopt(tinygltf::Model& m, std::string_view source) {
  constexpr std::size_t kMaxDecoded = std::size_t(1) << 28;  // 256 MiB
  constexpr double kMaxNumber = double(std::size_t(1) << 40);
  std::size_t decoded = 0;
  for (std::size_t v = 0; v < m.bufferViews.size(); ++v) {
    tinygltf::BufferView& view = m.bufferViews[v];
    const auto it = view.extensions.find("EXT_meshopt_compression");
    if (it == view.extensions.end()) continue;
    const tinygltf::Value& e = it->second;
    const std::string field = "bufferViews[" + std::to_string(v) + "] EXT_meshopt_compression";
    auto number = [&](const char* key) {
      if (!e.Has(key)) return std::size_t(0);
      const tinygltf::Value& n = e.Get(key);
      if (!n.IsNumber() || !(n.GetNumberAsDouble() >= 0) || n.GetNumberAsDouble() > kMaxNumber) {
        fail(source, field + "." + key + " is not a size");
      }
      return std::size_t(n.GetNumberAsDouble());
    };
    auto text = [&](const char* key, const char* fallback) {
      return e.Has(key) && e.Get(key).IsString() ? e.Get(key).Get<std::string>()
                                                 : std::string(fallback);
    };
    const std::size_t buffer = number("buffer"), offset = number("byteOffset");
    const std::size_t length = number("byteLength"), stride = number("byteStride");
    const std::size_t count = number("count");
    const std::string mode = text("mode", ""), filter = text("filter", "NONE");
    if (!e.Has("buffer") || buffer >= m.buffers.size()) fail(source, field + ".buffer is missing");
    const std::vector<unsigned char>& src = m.buffers[buffer].data;
    if (offset > src.size() || length > src.size() - offset) {
      fail(source, field + " reads past the end of buffer " + std::to_string(buffer));
    }
    if (stride == 0 || stride > 256 || count > (std::size_t(1) << 26)) {
      fail(source, field + " has a bad byteStride or count");
    }
    if (view.buffer < 0 || std::size_t(view.buffer) >= m.buffers.size()) {
      fail(source, "bufferViews[" + std::to_string(v) + "] refers to a missing buffer");
    }
    const std::size_t bytes = stride * count;
    if (bytes > view.byteLength || view.byteOffset > kMaxDecoded || view.byteLength > kMaxDecoded ||
        (decoded += bytes) > kMaxDecoded) {
      fail(source, field + ": count * byteStride does not fit the view, or is implausibly large");
    }
    std::vector<unsigned char> out(bytes);
    const unsigned char* in = src.data() + offset;
    int rc = -1;
    if (mode == "ATTRIBUTES") {
      if (stride % 4 != 0) fail(source, field + ": attributes need a byteStride of 4n");
      rc = meshopt_decodeVertexBuffer(out.data(), count, stride, in, length);
    } else if (mode == "TRIANGLES" || mode == "INDICES") {
      if (stride != 2 && stride != 4) fail(source, field + ": indices need a byteStride of 2 or 4");
      if (mode == "TRIANGLES" && count % 3 != 0) fail(source, field + ": count is not 3n");
      if (filter != "NONE") fail(source, field + ": a filter applies to attributes only");
      rc = mode == "TRIANGLES" ? meshopt_decodeIndexBuffer(out.data(), count, stride, in, length)
                               : meshopt_decodeIndexSequence(out.data(), count, stride, in, length);
    } else {
      fail(source, field + ".mode '" + mode + "' is not ATTRIBUTES, TRIANGLES or INDICES");
    }
    if (rc != 0) fail(source, field + ": the compressed data is corrupt");
    if (filter == "OCTAHEDRAL") {
      if (stride != 4 && stride != 8) {
        fail(source, field + ": OCTAHEDRAL needs a byteStride of 4 or 8");
      }
      meshopt_decodeFilterOct(out.data(), count, stride);
    } else if (filter == "QUATERNION") {
      if (stride != 8) fail(source, field + ": QUATERNION needs a byteStride of 8");
      meshopt_decodeFilterQuat(out.data(), count, stride);
    } else if (filter == "EXPONENTIAL") {
      meshopt_decodeFilterExp(out.data(), count, stride);
    } else if (filter != "NONE") {
      fail(source, field + ".filter '" + filter + "' is not known");
    }
    std::vector<unsigned char>& dst = m.buffers[std::size_t(view.buffer)].data;
    if (dst.size() < view.byteOffset + view.byteLength) {
      dst.resize(view.byteOffset + view.byteLength);
    }
    std::copy(out.begin(), out.end(), dst.begin() + std::ptrdiff_t(view.byteOffset));
  }
}
#endif

}  // namespace

Bounds meshBounds(const Avatar& avatar) {
  glm::vec3 lo(std::numeric_limits<float>::max()), hi(-std::numeric_limits<float>::max());
  for (const auto& p : avatar.primitives) {
    for (const auto& v : p.positions) {
      lo = glm::min(lo, v);
      hi = glm::max(hi, v);
    }
  }
  return {lo, hi};
}

Bounds faceBounds(const Avatar& avatar) {
  glm::vec3 lo(std::numeric_limits<float>::max()), hi(-std::numeric_limits<float>::max());
  glm::vec3 alo = lo, ahi = hi;
  bool anyMoved = false;
  for (const auto& p : avatar.primitives) {
    for (std::size_t i = 0; i < p.positions.size(); ++i) {
      alo = glm::min(alo, p.positions[i]);
      ahi = glm::max(ahi, p.positions[i]);
      bool moved = false;
      for (const auto& t : p.targetPositions) {
        if (!t.empty() && glm::dot(t[i], t[i]) > 1e-12f) moved = true;
      }
      if (moved) {
        anyMoved = true;
        lo = glm::min(lo, p.positions[i]);
        hi = glm::max(hi, p.positions[i]);
      }
    }
  }
  if (!anyMoved) return {alo, ahi};
  return {lo, hi};
}

Bounds headAndShoulders(const Avatar& avatar) {
  if (!avatar.head.present) return faceBounds(avatar);
  // The head: every vertex mostly on the head's joints (hair included).
  glm::vec3 lo(std::numeric_limits<float>::max()), hi(-std::numeric_limits<float>::max());
  for (const auto& p : avatar.primitives) {
    for (std::size_t i = 0; i < p.headWeights.size(); ++i) {
      if (p.headWeights[i].y < 0.5f) continue;
      lo = glm::min(lo, p.positions[i]);
      hi = glm::max(hi, p.positions[i]);
    }
  }
  if (lo.x > hi.x) return faceBounds(avatar);
  // Down to the shoulders: a fifth of a head below the neck joint, and 0.7 of
  // the head's height each side of its centre.
  const float headHeight = hi.y - lo.y;
  const float cx = 0.5f * (lo.x + hi.x);
  lo.y = std::min(lo.y, avatar.head.neck.y - 0.2f * headHeight);
  lo.x = std::min(lo.x, cx - 0.7f * headHeight);
  hi.x = std::max(hi.x, cx + 0.7f * headHeight);
  return {lo, hi};
}

Avatar loadAvatarFromMemory(const uint8_t* data, std::size_t size, std::string_view source) {
  refuseUnsupportedExtensions(data, size, source);
#if MIEN_HAVE_MESHOPT
  const std::vector<uint8_t> rewritten = withoutMeshoptFallbacks(data, size);
  if (!rewritten.empty()) {
    data = rewritten.data();
    size = rewritten.size();
  }
#endif
  tinygltf::TinyGLTF loader;
  loader.SetImageLoader(loadImage, nullptr);  // nullptr: tinygltf's default options
  tinygltf::Model model;
  std::string err, warn;
  bool ok = false;
  if (isBinaryGltf(data, size)) {
    ok = loader.LoadBinaryFromMemory(&model, &err, &warn, data, unsigned(size), "");
  } else {
    ok = loader.LoadASCIIFromString(&model, &err, &warn, reinterpret_cast<const char*>(data),
                                    unsigned(size), "");
  }
  if (!ok) {
    std::string e = err.empty() ? "not a glTF file" : err;
    // The loader's message may quote the file: keep it one printable line.
    for (char& c : e) {
      if (static_cast<unsigned char>(c) < 0x20 || static_cast<unsigned char>(c) >= 0x7f) c = ' ';
    }
    if (e.size() > 160) e = e.substr(0, 157) + "...";
    fail(source, "not a valid glTF 2.0 file (" + e + ")");
  }
#if MIEN_HAVE_MESHOPT
  decodeMeshopt(model, source);
#endif
  Avatar avatar;
  Loader l{model, source, avatar, std::vector<int>(model.images.size(), -1),
           std::vector<std::vector<std::size_t>>(model.meshes.size())};
  const int scene = model.defaultScene >= 0 ? model.defaultScene : 0;
  if (std::size_t(scene) < model.scenes.size()) {
    for (int n : model.scenes[std::size_t(scene)].nodes) l.addNode(n, glm::mat4(1.f));
  } else {
    for (std::size_t i = 0; i < model.meshes.size(); ++i) l.addMesh(int(i), glm::mat4(1.f));
  }
  if (avatar.primitives.empty()) fail(source, "no triangle mesh in the file");
  for (auto& p : avatar.primitives) {
    p.targetPositions.resize(avatar.targetNames.size());
    p.targetNormals.resize(avatar.targetNames.size());
  }
  if (!model.meshes.empty()) avatar.name = model.meshes[0].name;
  readVrm(l);
  return avatar;
}

Avatar loadAvatar(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error("cannot open avatar " + path);
  std::vector<uint8_t> bytes((std::istreambuf_iterator<char>(in)),
                             std::istreambuf_iterator<char>());
  if (bytes.empty()) throw std::runtime_error(path + ": empty file, not a glTF avatar");
  return loadAvatarFromMemory(bytes.data(), bytes.size(), path);
}

namespace {

struct Writer {
  tinygltf::Model m;
  std::vector<unsigned char>& buf() { return m.buffers[0].data; }

  int view(const void* data, std::size_t bytes, int target) {
    while (buf().size() % 4) buf().push_back(0);
    tinygltf::BufferView v;
    v.buffer = 0;
    v.byteOffset = buf().size();
    v.byteLength = bytes;
    v.target = target;
    const auto* p = static_cast<const unsigned char*>(data);
    buf().insert(buf().end(), p, p + bytes);
    m.bufferViews.push_back(v);
    return int(m.bufferViews.size()) - 1;
  }

  template <typename V>
  int floats(const std::vector<V>& v, int type, bool minMax) {
    constexpr int n = V::length();
    tinygltf::Accessor a;
    a.bufferView = view(v.data(), v.size() * sizeof(V), TINYGLTF_TARGET_ARRAY_BUFFER);
    a.componentType = TINYGLTF_COMPONENT_TYPE_FLOAT;
    a.count = v.size();
    a.type = type;
    if (minMax) {
      a.minValues.assign(n, std::numeric_limits<double>::max());
      a.maxValues.assign(n, -std::numeric_limits<double>::max());
      for (const auto& e : v) {
        for (int c = 0; c < n; ++c) {
          a.minValues[c] = std::min(a.minValues[c], double(e[c]));
          a.maxValues[c] = std::max(a.maxValues[c], double(e[c]));
        }
      }
    }
    m.accessors.push_back(a);
    return int(m.accessors.size()) - 1;
  }

  // A morph target that moves few vertices: a sparse accessor over zeros
  // (no buffer view), indices and values of the moved vertices only.
  int sparseDeltas(const std::vector<glm::vec3>& d) {
    std::vector<uint32_t> idx;
    std::vector<glm::vec3> val;
    for (std::size_t i = 0; i < d.size(); ++i) {
      if (d[i] != glm::vec3(0.f)) {
        idx.push_back(uint32_t(i));
        val.push_back(d[i]);
      }
    }
    if (idx.empty()) return zeros(d.size());
    if (idx.size() * 2 > d.size()) return floats(d, TINYGLTF_TYPE_VEC3, true);
    tinygltf::Accessor a;
    a.componentType = TINYGLTF_COMPONENT_TYPE_FLOAT;
    a.count = d.size();
    a.type = TINYGLTF_TYPE_VEC3;
    a.minValues.assign(3, 0.0);
    a.maxValues.assign(3, 0.0);
    for (const auto& v : d) {
      for (int c = 0; c < 3; ++c) {
        a.minValues[c] = std::min(a.minValues[c], double(v[c]));
        a.maxValues[c] = std::max(a.maxValues[c], double(v[c]));
      }
    }
    a.sparse.isSparse = true;
    a.sparse.count = int(idx.size());
    a.sparse.indices.bufferView = view(idx.data(), idx.size() * 4, 0);
    a.sparse.indices.byteOffset = 0;
    a.sparse.indices.componentType = TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT;
    a.sparse.values.bufferView = view(val.data(), val.size() * sizeof(glm::vec3), 0);
    a.sparse.values.byteOffset = 0;
    m.accessors.push_back(a);
    return int(m.accessors.size()) - 1;
  }

  // A target that does not move the primitive: an accessor without a buffer
  // view, which glTF defines as all zeros.
  int zeros(std::size_t count) {
    tinygltf::Accessor a;
    a.componentType = TINYGLTF_COMPONENT_TYPE_FLOAT;
    a.count = count;
    a.type = TINYGLTF_TYPE_VEC3;
    a.minValues = {0, 0, 0};
    a.maxValues = {0, 0, 0};
    m.accessors.push_back(a);
    return int(m.accessors.size()) - 1;
  }
};

}  // namespace

void saveAvatar(const Avatar& avatar, const std::string& path) {
  Writer w;
  w.m.asset.version = "2.0";
  w.m.asset.generator = "mien-make-avatars";
  w.m.buffers.emplace_back();
  for (const auto& im : avatar.images) {
    if (im.encoded.empty()) throw std::runtime_error(path + ": image has no encoded data");
    tinygltf::Image gi;
    gi.bufferView = w.view(im.encoded.data(), im.encoded.size(), 0);
    gi.mimeType = im.mimeType;
    w.m.images.push_back(gi);
    tinygltf::Texture t;
    t.source = int(w.m.images.size()) - 1;
    t.sampler = 0;
    w.m.textures.push_back(t);
  }
  if (!avatar.images.empty()) {
    // Trilinear: the bundled avatars' photo textures are drawn smaller than
    // they are (and the emulated camera's face was tuned on this filter).
    tinygltf::Sampler s;
    s.magFilter = TINYGLTF_TEXTURE_FILTER_LINEAR;
    s.minFilter = TINYGLTF_TEXTURE_FILTER_LINEAR_MIPMAP_LINEAR;
    s.wrapS = s.wrapT = TINYGLTF_TEXTURE_WRAP_CLAMP_TO_EDGE;
    w.m.samplers.push_back(s);
  }
  tinygltf::Mesh mesh;
  mesh.name = avatar.name;
  for (const auto& p : avatar.primitives) {
    tinygltf::Primitive gp;
    gp.mode = TINYGLTF_MODE_TRIANGLES;
    gp.attributes["POSITION"] = w.floats(p.positions, TINYGLTF_TYPE_VEC3, true);
    if (!p.normals.empty())
      gp.attributes["NORMAL"] = w.floats(p.normals, TINYGLTF_TYPE_VEC3, false);
    if (!p.uvs.empty()) gp.attributes["TEXCOORD_0"] = w.floats(p.uvs, TINYGLTF_TYPE_VEC2, false);
    if (!p.colors.empty()) gp.attributes["COLOR_0"] = w.floats(p.colors, TINYGLTF_TYPE_VEC4, false);
    tinygltf::Accessor ia;
    ia.bufferView =
        w.view(p.indices.data(), p.indices.size() * 4, TINYGLTF_TARGET_ELEMENT_ARRAY_BUFFER);
    ia.componentType = TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT;
    ia.count = p.indices.size();
    ia.type = TINYGLTF_TYPE_SCALAR;
    w.m.accessors.push_back(ia);
    gp.indices = int(w.m.accessors.size()) - 1;
    for (std::size_t t = 0; t < avatar.targetNames.size(); ++t) {
      const bool has = t < p.targetPositions.size() && !p.targetPositions[t].empty();
      std::map<std::string, int> target;
      target["POSITION"] = has ? w.sparseDeltas(p.targetPositions[t]) : w.zeros(p.positions.size());
      gp.targets.push_back(target);
    }
    tinygltf::Material mat;
    mat.pbrMetallicRoughness.baseColorFactor = {p.baseColor.r, p.baseColor.g, p.baseColor.b,
                                                p.baseColor.a};
    mat.pbrMetallicRoughness.metallicFactor = 0.0;
    mat.pbrMetallicRoughness.roughnessFactor = 0.8;
    if (p.texture >= 0) mat.pbrMetallicRoughness.baseColorTexture.index = p.texture;
    w.m.materials.push_back(mat);
    gp.material = int(w.m.materials.size()) - 1;
    mesh.primitives.push_back(gp);
  }
  tinygltf::Value::Array names;
  for (const auto& n : avatar.targetNames) names.emplace_back(n);
  tinygltf::Value::Object extras;
  extras["targetNames"] = tinygltf::Value(names);
  mesh.extras = tinygltf::Value(extras);
  mesh.weights.assign(avatar.targetNames.size(), 0.0);
  w.m.meshes.push_back(mesh);
  tinygltf::Node node;
  node.mesh = 0;
  node.name = avatar.name;
  w.m.nodes.push_back(node);
  tinygltf::Scene scene;
  scene.nodes = {0};
  w.m.scenes.push_back(scene);
  w.m.defaultScene = 0;
  tinygltf::TinyGLTF gltf;
  if (!gltf.WriteGltfSceneToFile(&w.m, path, false, true, false, true)) {
    throw std::runtime_error("cannot write " + path);
  }
}

}  // namespace mien::avatar
