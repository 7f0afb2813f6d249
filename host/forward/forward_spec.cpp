#include "forward/forward_spec.h"

#include <array>
#include <charconv>
#include <cmath>

namespace mien::forward {

namespace {

bool parseU16(std::string_view s, uint16_t& out, bool allowZero) {
  unsigned v = 0;
  const auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (ec != std::errc() || p != s.data() + s.size() || v > 65535 || (!allowZero && v == 0)) {
    return false;
  }
  out = uint16_t(v);
  return true;
}

// A positive whole number up to `max`.
bool parseInt(std::string_view s, int max, int& out) {
  int v = 0;
  const auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (ec != std::errc() || p != s.data() + s.size() || v < 1 || v > max) return false;
  out = v;
  return true;
}

// Three comma-separated finite numbers within +-10.
bool parseVector(std::string_view s, std::array<float, 3>& out) {
  std::array<float, 3> v{};
  for (std::size_t i = 0; i < 3; ++i) {
    const auto comma = s.find(',');
    if ((i < 2) != (comma != std::string_view::npos)) return false;
    const std::string_view part = s.substr(0, comma);
    const auto [p, ec] = std::from_chars(part.data(), part.data() + part.size(), v[i]);
    if (part.empty() || ec != std::errc() || p != part.data() + part.size() ||
        !std::isfinite(v[i]) || std::abs(v[i]) > 10.f) {
      return false;
    }
    s = comma == std::string_view::npos ? std::string_view{} : s.substr(comma + 1);
  }
  out = v;
  return true;
}

}  // namespace

std::optional<ForwardSpec> parseForwardSpec(const std::string& text, std::string& error) {
  ForwardSpec spec;
  std::string_view body = text, query;
  if (const auto q = body.find('?'); q != std::string_view::npos) {
    query = body.substr(q + 1);
    body = body.substr(0, q);
  }
  const auto colon = body.find(':');
  const std::string_view kind = body.substr(0, colon);
  const std::string_view rest =
      colon == std::string_view::npos ? std::string_view{} : body.substr(colon + 1);
  auto bad = [&](const std::string& why) {
    error = "--forward '" + text + "': " + why;
    return std::nullopt;
  };
  if (kind == "csv") {
    spec.kind = ForwardKind::Csv;
    if (rest.empty()) return bad("csv needs a path (csv:PATH)");
    spec.path = std::string(rest);
  } else if (kind == "vmc" || kind == "osf") {
    spec.kind = kind == "vmc" ? ForwardKind::Vmc : ForwardKind::Osf;
    spec.port = kind == "vmc" ? kVmcDefaultPort : kOsfDefaultPort;
    if (!rest.empty()) {
      const auto pc = rest.rfind(':');
      const std::string_view host = rest.substr(0, pc);
      if (host.empty()) return bad("empty host");
      spec.host = std::string(host);
      if (pc != std::string_view::npos && !parseU16(rest.substr(pc + 1), spec.port, false)) {
        return bad("port must be 1..65535");
      }
    }
  } else {
    return bad("want vmc:HOST:PORT, osf:HOST:PORT or csv:PATH");
  }
  while (!query.empty()) {
    const auto amp = query.find('&');
    const std::string_view kv = query.substr(0, amp);
    query = amp == std::string_view::npos ? std::string_view{} : query.substr(amp + 1);
    const auto eq = kv.find('=');
    const std::string_view k = kv.substr(0, eq);
    const std::string_view v =
        eq == std::string_view::npos ? std::string_view{} : kv.substr(eq + 1);
    if (k == "device") {
      uint16_t d = 0;
      if (!parseU16(v, d, true)) return bad("device must be 0..65535");
      spec.device = d;
    } else if (k == "head" && spec.kind == ForwardKind::Vmc) {
      if (!parseVector(v, spec.vmc.headPosition)) {
        return bad("head must be X,Y,Z in metres, each within +-10, e.g. head=0,0.06,0");
      }
    } else if (k == "mirror" && spec.kind == ForwardKind::Vmc) {
      if (v != "0" && v != "1") return bad("mirror must be 0 or 1");
      spec.vmc.mirror = v == "1";
    } else if (k == "size" && spec.kind == ForwardKind::Osf) {
      const auto x = v.find('x');
      int width = 0, height = 0;
      if (x == std::string_view::npos || !parseInt(v.substr(0, x), 16384, width) ||
          !parseInt(v.substr(x + 1), 16384, height)) {
        return bad("size must be WIDTHxHEIGHT in pixels, 1..16384 each, e.g. size=1280x720");
      }
      spec.camera.width = width;
      spec.camera.height = height;
    } else if (k == "focal" && spec.kind == ForwardKind::Osf) {
      int focal = 0;
      if (!parseInt(v, 100000, focal)) return bad("focal must be 1..100000 pixels");
      spec.camera.focal = focal;
    } else if (k == "names" && spec.kind == ForwardKind::Vmc) {
      if (v == "arkit") {
        spec.vmc.names = BlendNames::Arkit;
      } else if (v == "vrm") {
        spec.vmc.names = BlendNames::Vrm;
      } else {
        return bad("names must be arkit or vrm");
      }
    } else {
      return bad("unknown option '" + std::string(k) + "'");
    }
  }
  return spec;
}

}  // namespace mien::forward
