#include "fit/candide_model.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace mien::fit {

namespace {

// Bounds that no sane model exceeds; they keep a corrupt file from asking for
// gigabytes.
constexpr int kMaxVertices = 100000;
constexpr int kMaxUnits = 1000;
constexpr float kMaxCoordinate = 1000.f;

class LineReader {
 public:
  LineReader(std::string_view text, std::string_view source) : text_(text), source_(source) {}

  // Next line, with its trailing '\r' removed. False at the end.
  bool next(std::string_view& line) {
    if (pos_ >= text_.size()) return false;
    size_t end = text_.find('\n', pos_);
    if (end == std::string_view::npos) end = text_.size();
    line = text_.substr(pos_, end - pos_);
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    pos_ = end + 1;
    ++lineNumber_;
    return true;
  }

  [[noreturn]] void fail(const std::string& what) const {
    throw std::runtime_error(std::string(source_) + ":" + std::to_string(lineNumber_) + ": " +
                             what);
  }

 private:
  std::string_view text_;
  std::string_view source_;
  size_t pos_ = 0;
  int lineNumber_ = 0;
};

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t')) s.remove_suffix(1);
  return s;
}

bool isComment(std::string_view line) {
  return !line.empty() && line.front() == '#';
}

// Parses exactly n numbers from a data line.
template <typename T, size_t N>
bool parseNumbers(std::string_view line, std::array<T, N>& out) {
  std::istringstream in{std::string(line)};
  for (auto& v : out) {
    if (!(in >> v)) return false;
  }
  std::string rest;
  return !(in >> rest);
}

// Unit names: "# AUV5   Outer brow raiser" -> "AUV5", "# FAP 3 open_jaw" -> "FAP3",
// shape units keep their title.
std::string unitName(std::string_view comment, bool animation) {
  std::string_view body = trim(comment.substr(1));
  if (!animation) return std::string(body);
  std::string name;
  size_t i = 0;
  while (i < body.size() && std::isalpha(static_cast<unsigned char>(body[i]))) name += body[i++];
  while (i < body.size() && body[i] == ' ') ++i;
  while (i < body.size() && std::isdigit(static_cast<unsigned char>(body[i]))) name += body[i++];
  return name;
}

enum class Section { None, Vertices, Faces, Animation, Shape, Done };

}  // namespace

const ModelUnit* CandideModel::findAnimationUnit(std::string_view name) const {
  for (const auto& u : animationUnits) {
    if (u.name == name) return &u;
  }
  return nullptr;
}

CandideModel parseCandide(std::string_view text, std::string_view sourceName) {
  CandideModel model;
  LineReader reader(text, sourceName);
  Section section = Section::None;
  int expected = -1;  // items left in the current list, -1 before its count
  int unitLeft = -1;  // deltas left in the current unit, -1 before its count
  std::string pendingName;
  std::vector<ModelUnit>* units = nullptr;

  std::string_view raw;
  while (section != Section::Done && reader.next(raw)) {
    std::string_view line = trim(raw);
    if (line.empty()) continue;
    if (isComment(line)) {
      if (line.starts_with("# VERTEX LIST")) {
        section = Section::Vertices;
      } else if (line.starts_with("# FACE LIST")) {
        section = Section::Faces;
      } else if (line.starts_with("# ANIMATION UNITS LIST")) {
        section = Section::Animation;
        units = &model.animationUnits;
      } else if (line.starts_with("# SHAPE UNITS LIST")) {
        section = Section::Shape;
        units = &model.shapeUnits;
      } else if (line.starts_with("# ANIMATION PARAMETERS")) {
        section = Section::Done;
      } else if ((section == Section::Animation || section == Section::Shape) && unitLeft <= 0 &&
                 pendingName.empty()) {
        // The first comment line before a unit's count names it.
        pendingName = unitName(line, section == Section::Animation);
      } else {
        continue;
      }
      if (section != Section::Done && line.starts_with("# ") && line.find("LIST") != line.npos) {
        expected = -1;
        unitLeft = -1;
        pendingName.clear();
      }
      continue;
    }
    if (section == Section::None) reader.fail("data before the vertex list");

    if (expected < 0) {
      std::array<int, 1> n{};
      if (!parseNumbers(line, n)) reader.fail("expected a count");
      const int limit =
          section == Section::Animation || section == Section::Shape ? kMaxUnits : kMaxVertices;
      if (n[0] < 0 || n[0] > limit) reader.fail("count out of range");
      expected = n[0];
      if (section == Section::Vertices) model.vertices.reserve(expected);
      continue;
    }

    switch (section) {
      case Section::Vertices: {
        if (expected == 0) reader.fail("more vertices than counted");
        std::array<float, 3> v{};
        if (!parseNumbers(line, v)) reader.fail("expected three vertex coordinates");
        for (float c : v) {
          if (!std::isfinite(c) || std::fabs(c) > kMaxCoordinate) reader.fail("bad coordinate");
        }
        model.vertices.push_back({v[0], v[1], v[2]});
        --expected;
        break;
      }
      case Section::Faces: {
        if (expected == 0) reader.fail("more faces than counted");
        std::array<int, 3> f{};
        if (!parseNumbers(line, f)) reader.fail("expected three vertex indices");
        for (int i : f) {
          if (i < 0 || i >= int(model.vertices.size())) reader.fail("face vertex out of range");
        }
        model.triangles.push_back(f);
        --expected;
        break;
      }
      case Section::Animation:
      case Section::Shape: {
        if (unitLeft <= 0) {
          if (expected == 0) reader.fail("more units than counted");
          std::array<int, 1> n{};
          if (!parseNumbers(line, n) || n[0] < 0 || n[0] > int(model.vertices.size())) {
            reader.fail("expected a unit's vertex count");
          }
          units->push_back({pendingName, {}});
          pendingName.clear();
          unitLeft = n[0];
          --expected;
          if (unitLeft == 0) unitLeft = -1;
          break;
        }
        std::array<float, 4> d{};
        if (!parseNumbers(line, d)) reader.fail("expected: vertex dx dy dz");
        const float index = d[0];
        if (index != std::floor(index) || index < 0 || index >= float(model.vertices.size())) {
          reader.fail("unit vertex out of range");
        }
        for (int k = 1; k < 4; ++k) {
          if (!std::isfinite(d[k]) || std::fabs(d[k]) > kMaxCoordinate) reader.fail("bad delta");
        }
        units->back().deltas.push_back({int(index), {d[1], d[2], d[3]}});
        if (--unitLeft == 0) unitLeft = -1;
        break;
      }
      default:
        break;
    }
  }
  if (model.vertices.empty()) reader.fail("no vertices");
  if (section == Section::Vertices || section == Section::Faces || unitLeft > 0 || expected > 0) {
    reader.fail("file ends inside a list");
  }
  return model;
}

AuBasis buildAuBasis(const CandideModel& model, std::string_view mapText,
                     std::string_view sourceName) {
  AuBasis basis;
  for (auto& field : basis.au) field.assign(model.vertices.size(), Vec3f{});
  std::array<bool, kAuCount> seen{};
  LineReader reader(mapText, sourceName);
  std::string_view raw;
  while (reader.next(raw)) {
    std::string_view line = trim(raw.substr(0, raw.find('#')));
    if (line.empty()) continue;
    std::istringstream in{std::string(line)};
    std::string auName, unitName, side;
    float scale = 0;
    if (!(in >> auName >> unitName >> side >> scale)) reader.fail("expected: AU UNIT SIDE SCALE");
    size_t au = kAuCount;
    for (size_t i = 0; i < kAuCount; ++i) {
      if (kAuNames[i] == auName) au = i;
    }
    if (au == kAuCount) reader.fail("unknown AU '" + auName + "'");
    const ModelUnit* unit = model.findAnimationUnit(unitName);
    if (!unit) reader.fail("the model has no unit '" + unitName + "'");
    if (side != "left" && side != "right" && side != "both") {
      reader.fail("side must be left, right or both, not '" + side + "'");
    }
    if (!std::isfinite(scale)) reader.fail("bad scale");
    for (const auto& d : unit->deltas) {
      const float x = model.vertices[d.vertex].x;
      float w = 1.f;
      if (side != "both") {
        const bool onLeft = side == "left";
        if (std::fabs(x) < 1e-6f) {
          w = 0.5f;
        } else if ((x > 0) != onLeft) {
          w = 0.f;
        }
      }
      Vec3f& v = basis.au[au][d.vertex];
      v.x += w * scale * d.delta.x;
      v.y += w * scale * d.delta.y;
      v.z += w * scale * d.delta.z;
    }
    seen[au] = true;
  }
  for (size_t i = 0; i < kAuCount; ++i) {
    if (!seen[i]) {
      throw std::runtime_error(std::string(sourceName) + ": AU " + std::string(kAuNames[i]) +
                               " has no units");
    }
  }
  return basis;
}

std::vector<LandmarkVertex> parseLandmarkMap(const CandideModel& model, std::string_view text,
                                             std::string_view sourceName) {
  std::vector<LandmarkVertex> map;
  std::array<bool, kLandmarkCount> seen{};
  LineReader reader(text, sourceName);
  std::string_view raw;
  while (reader.next(raw)) {
    std::string_view line = trim(raw.substr(0, raw.find('#')));
    if (line.empty()) continue;
    std::array<float, 3> v{};
    if (!parseNumbers(line, v)) reader.fail("expected: LANDMARK VERTEX WEIGHT");
    const int landmark = int(v[0]), vertex = int(v[1]);
    if (float(landmark) != v[0] || landmark < 0 || landmark >= kLandmarkCount) {
      reader.fail("landmark index out of range");
    }
    if (float(vertex) != v[1] || vertex < 0 || vertex >= int(model.vertices.size())) {
      reader.fail("vertex index out of range");
    }
    if (!(v[2] > 0.f && v[2] <= 1.f)) reader.fail("weight must be in (0, 1]");
    if (seen[landmark]) reader.fail("landmark listed twice");
    seen[landmark] = true;
    map.push_back({landmark, vertex, v[2]});
  }
  if (map.size() < 6) {
    throw std::runtime_error(std::string(sourceName) + ": fewer than 6 landmarks mapped");
  }
  return map;
}

void checkLandmarkMapCoversAus(const AuBasis& aus, const std::vector<LandmarkVertex>& map,
                               std::string_view sourceName) {
  auto norm2 = [](const Vec3f& d) { return d.x * d.x + d.y * d.y + d.z * d.z; };
  for (std::size_t a = 0; a < kAuCount; ++a) {
    const std::vector<Vec3f>& field = aus.au[a];
    float largest = 0;
    for (const Vec3f& d : field) largest = std::max(largest, norm2(d));
    int seen = 0;
    for (const LandmarkVertex& lv : map) {
      const auto v = std::size_t(lv.vertex);
      if (v < field.size() && largest > 0 && norm2(field[v]) >= 0.01f * largest) ++seen;
    }
    if (seen < 2) {
      throw std::runtime_error(std::string(sourceName) + ": the landmarks mapped cannot show AU " +
                               std::string(kAuNames[a]) + " (it moves " + std::to_string(seen) +
                               " of the " + std::to_string(map.size()) +
                               " mapped vertices; 2 needed): is the file complete?");
    }
  }
}

std::string readTextFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error("cannot read " + path);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

}  // namespace mien::fit
