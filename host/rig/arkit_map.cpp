#include "rig/arkit_map.h"

#include <algorithm>
#include <charconv>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>

namespace mien::rig {

namespace {

std::string_view trim(std::string_view s) {
  const auto b = s.find_first_not_of(" \t\r");
  if (b == std::string_view::npos) return {};
  const auto e = s.find_last_not_of(" \t\r");
  return s.substr(b, e - b + 1);
}

[[noreturn]] void fail(std::string_view source, int line, const std::string& msg) {
  throw std::runtime_error(std::string(source) + ":" + std::to_string(line) + ": " + msg);
}

// One term: "[COEF*]TARGET".
ArkitMap::Term parseTerm(std::string_view s, std::string_view source, int line) {
  s = trim(s);
  float coef = 1.f;
  const auto star = s.find('*');
  if (star != std::string_view::npos) {
    const std::string_view c = trim(s.substr(0, star));
    const auto [p, ec] = std::from_chars(c.data(), c.data() + c.size(), coef);
    if (ec != std::errc() || p != c.data() + c.size() || !(coef > 0.f && coef <= 4.f)) {
      fail(source, line, "bad coefficient '" + std::string(c) + "' (want a number in (0, 4])");
    }
    s = trim(s.substr(star + 1));
  }
  const auto t = targetFromName(s);
  if (!t) fail(source, line, "unknown rig target '" + std::string(s) + "'");
  return {*t, coef};
}

}  // namespace

std::optional<std::size_t> arkitIndex(std::string_view n) {
  for (std::size_t i = 0; i < kArkitCount; ++i) {
    if (kArkitNames[i] == n) return i;
  }
  return std::nullopt;
}

std::optional<std::size_t> arkitIndexOfTarget(std::string_view n) {
  if (const auto i = arkitIndex(n)) return i;
  if (n.size() > 2 && n[n.size() - 2] == '_' && (n.back() == 'L' || n.back() == 'R')) {
    std::string full(n.substr(0, n.size() - 2));
    full += n.back() == 'L' ? "Left" : "Right";
    return arkitIndex(full);
  }
  return std::nullopt;
}

ArkitMap ArkitMap::parse(std::string_view text, std::string_view source) {
  ArkitMap map;
  std::array<bool, kArkitCount> seen{};
  int lineNo = 0;
  std::size_t pos = 0;
  while (pos <= text.size()) {
    const auto nl = text.find('\n', pos);
    std::string_view line = text.substr(pos, nl == std::string_view::npos ? text.npos : nl - pos);
    pos = nl == std::string_view::npos ? text.size() + 1 : nl + 1;
    ++lineNo;
    line = trim(line);
    if (line.empty() || line.front() == '#') continue;
    const auto hash = line.find('#');
    if (hash == std::string_view::npos) fail(source, lineNo, "missing '# reason'");
    const std::string_view reason = trim(line.substr(hash + 1));
    if (reason.empty()) fail(source, lineNo, "empty reason");
    const std::string_view body = trim(line.substr(0, hash));
    const auto eq = body.find('=');
    if (eq == std::string_view::npos) fail(source, lineNo, "expected 'NAME = FORMULA # reason'");
    const std::string_view nameText = trim(body.substr(0, eq));
    const auto idx = arkitIndex(nameText);
    if (!idx) fail(source, lineNo, "unknown ARKit name '" + std::string(nameText) + "'");
    if (seen[*idx]) fail(source, lineNo, "'" + std::string(nameText) + "' given twice");
    seen[*idx] = true;
    map.reasons_[*idx] = std::string(reason);
    std::string_view formula = trim(body.substr(eq + 1));
    if (formula == "0") continue;
    if (formula.empty()) fail(source, lineNo, "empty formula (write 0 and say why)");
    while (!formula.empty()) {
      const auto plus = formula.find('+');
      map.terms_[*idx].push_back(parseTerm(formula.substr(0, plus), source, lineNo));
      formula = plus == std::string_view::npos ? std::string_view{} : formula.substr(plus + 1);
      if (plus != std::string_view::npos && trim(formula).empty()) {
        fail(source, lineNo, "formula ends with '+'");
      }
    }
  }
  for (std::size_t i = 0; i < kArkitCount; ++i) {
    if (!seen[i]) {
      throw std::runtime_error(std::string(source) + ": ARKit name '" +
                               std::string(kArkitNames[i]) + "' is missing");
    }
  }
  return map;
}

ArkitMap ArkitMap::load(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error("cannot read ARKit mapping " + path);
  std::stringstream ss;
  ss << in.rdbuf();
  return parse(ss.str(), path);
}

ArkitWeights ArkitMap::apply(const TargetWeights& w) const {
  ArkitWeights out{};
  for (std::size_t i = 0; i < kArkitCount; ++i) {
    float s = 0.f;
    for (const Term& t : terms_[i]) s += t.coefficient * w[index(t.target)];
    out[i] = std::clamp(s, 0.f, 1.f);
  }
  return out;
}

}  // namespace mien::rig
