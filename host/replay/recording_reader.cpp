#include "replay/recording_reader.h"

#include <cmath>
#include <nlohmann/json.hpp>
#include <optional>

namespace mien::replay {

namespace {

using nlohmann::json;

constexpr int kMaxDepth = 8;  // the line's object is depth 0

RecordingError bad(std::string key) {
  return {RecordingStatus::BadValue, 0, std::move(key)};
}
RecordingError missing(std::string key) {
  return {RecordingStatus::MissingKey, 0, std::move(key)};
}

// A number in range for QType, rounded to its nearest step (values up to
// half a step outside the range round onto its ends).
template <typename QType>
std::optional<QType> toQ(const json& v) {
  if (!v.is_number()) return std::nullopt;
  const double d = v.get<double>();
  const double lsb = 1.0 / double(int64_t{1} << QType::kFractionBits);
  if (!(d >= QType::min().toDouble() - lsb / 2 && d <= QType::max().toDouble() + lsb / 2)) {
    return std::nullopt;
  }
  return QType(d);
}

// An integral number in [lo, hi] (1.0 counts as 1).
std::optional<int> smallInt(const json& v, int lo, int hi) {
  if (!v.is_number()) return std::nullopt;
  const double d = v.get<double>();
  if (d != std::floor(d) || d < lo || d > hi) return std::nullopt;
  return int(d);
}

std::optional<uint64_t> unsignedInt(const json& v, uint64_t max) {
  if (!v.is_number_unsigned()) return std::nullopt;
  const uint64_t u = v.get<uint64_t>();
  if (u > max) return std::nullopt;
  return u;
}

RecordingError readStates(const json& s, FaceStates& out) {
  if (!s.is_object()) return bad("states");
  struct Flag {
    const char* key;
    int lo;
  };
  static constexpr Flag kKeys[7] = {
      {"brow_frown", 0},     {"eye_closed_left", 0}, {"eye_closed_right", 0}, {"mouth_closed", 0},
      {"mouth_emotion", -1}, {"mouth_shape", -1},    {"asymmetry", -1}};
  int v[7] = {};
  for (int i = 0; i < 7; ++i) {
    const auto it = s.find(kKeys[i].key);
    if (it == s.end()) continue;  // absent: not recognised
    const auto x = smallInt(*it, kKeys[i].lo, 1);
    if (!x) return bad(std::string("states.") + kKeys[i].key);
    v[i] = *x;
  }
  out.browFrown = v[0];
  out.eyeClosedLeft = v[1];
  out.eyeClosedRight = v[2];
  out.mouthClosed = v[3];
  out.mouthEmotion = Tristate(v[4]);
  out.mouthShape = Tristate(v[5]);
  out.asymmetry = Tristate(v[6]);
  return {};
}

RecordingError readAus(const json& a, AuFrame& f) {
  if (!a.is_object()) return bad("au");
  for (std::size_t i = 0; i < kAuCount; ++i) {
    const std::string key(kAuNames[i]);
    const auto it = a.find(key);
    if (it == a.end()) return missing("au." + key);
    const auto q = toQ<fixed::Q1_14>(*it);
    if (!q) return bad("au." + key);
    f.au[i] = *q;
  }
  return {};
}

RecordingError readPose(const json& p, HeadPose& out) {
  if (!p.is_object()) return bad("pose");
  static constexpr const char* kKeys[6] = {"rx", "ry", "rz", "tx", "ty", "tz"};
  for (int i = 0; i < 6; ++i) {
    const auto it = p.find(kKeys[i]);
    if (it == p.end()) return missing(std::string("pose.") + kKeys[i]);
    if (i < 3) {
      const auto q = toQ<fixed::Q2_13>(*it);
      if (!q) return bad(std::string("pose.") + kKeys[i]);
      (i == 0 ? out.rx : i == 1 ? out.ry : out.rz) = *q;
    } else {
      const auto q = toQ<fixed::Q12_3>(*it);
      if (!q) return bad(std::string("pose.") + kKeys[i]);
      (i == 3 ? out.tx : i == 4 ? out.ty : out.tz) = *q;
    }
  }
  return {};
}

RecordingError readFrame(const json& j, AuFrame& f) {
  if (!j.is_object()) return {RecordingStatus::Syntax, 0, {}};
  const auto seq = j.find("seq");
  if (seq == j.end()) return missing("seq");
  const auto s = unsignedInt(*seq, UINT32_MAX);
  if (!s) return bad("seq");
  f.sequence = uint32_t(*s);

  const auto t = j.find("t_us");
  if (t == j.end()) return missing("t_us");
  const auto us = unsignedInt(*t, UINT64_MAX);
  if (!us) return bad("t_us");
  f.captureTimeUs = *us;

  const auto face = j.find("face");
  if (face == j.end()) return missing("face");
  if (!face->is_boolean()) return bad("face");
  f.flags = face->get<bool>() ? frame_flags::kFacePresent : 0;

  if (const auto d = j.find("device"); d != j.end()) {
    const auto id = unsignedInt(*d, UINT16_MAX);
    if (!id) return bad("device");
    f.deviceId = uint16_t(*id);
  }
  if (const auto c = j.find("conf"); c != j.end()) {
    if (!c->is_number()) return bad("conf");
    const double v = c->get<double>();
    if (!(v >= 0 && v <= 1)) return bad("conf");
    f.confidence = uint8_t(std::lround(v * 255.0));
  }
  if (const auto st = j.find("states"); st != j.end()) {
    RecordingError e = readStates(*st, f.states);
    if (e.status != RecordingStatus::Ok) return e;
  }
  const auto au = j.find("au");
  if (au == j.end()) return missing("au");
  if (RecordingError e = readAus(*au, f); e.status != RecordingStatus::Ok) return e;
  const auto pose = j.find("pose");
  if (pose == j.end()) return missing("pose");
  return readPose(*pose, f.pose);
}

bool blank(std::string_view line) {
  for (const char c : line) {
    if (c != ' ' && c != '\t' && c != '\r' && c != '\n') return false;
  }
  return true;
}

}  // namespace

std::string_view toString(RecordingStatus s) {
  switch (s) {
    case RecordingStatus::Ok:
      return "ok";
    case RecordingStatus::Blank:
      return "blank line";
    case RecordingStatus::Syntax:
      return "not a JSON object";
    case RecordingStatus::MissingKey:
      return "missing key";
    case RecordingStatus::BadValue:
      return "bad value";
  }
  return "unknown";
}

std::string RecordingError::describe() const {
  std::string s(toString(status));
  if (!detail.empty()) return s + ": " + detail;
  if (status == RecordingStatus::Syntax) s += " at column " + std::to_string(column + 1);
  return s;
}

RecordingError parseRecordingLine(std::string_view line, AuFrame& out) {
  if (blank(line)) return {RecordingStatus::Blank, 0, {}};
  // Values nested deeper than kMaxDepth are refused while parsing (the
  // callback discards them, so a line of a million '[' builds nothing).
  bool tooDeep = false;
  const json::parser_callback_t depthCheck = [&](int depth, json::parse_event_t, json&) {
    if (depth > kMaxDepth) tooDeep = true;
    return !tooDeep;
  };
  json j;
  try {
    j = json::parse(line.begin(), line.end(), depthCheck);
  } catch (const json::parse_error& e) {
    return {
        RecordingStatus::Syntax, std::min<std::size_t>(e.byte ? e.byte - 1 : 0, line.size()), {}};
  } catch (const json::out_of_range&) {
    // A well-formed number beyond double's range ("1e999"): a value no
    // range check passes.
    return {RecordingStatus::BadValue, 0, "a number beyond double's range"};
  } catch (const json::exception&) {
    return {RecordingStatus::Syntax, 0, {}};
  }
  if (tooDeep)
    return {RecordingStatus::Syntax, 0, "values nested deeper than " + std::to_string(kMaxDepth)};
  AuFrame f;
  RecordingError e = readFrame(j, f);
  if (e.status == RecordingStatus::Ok) out = f;
  return e;
}

}  // namespace mien::replay
