#pragma once
// The one error a settings file or a command line raises: a single line that
// names the file (or flag) and the key, e.g. "mien.toml: chain.fit: must be
// state-aware, direct or reference, not 'fast'". What it quotes from the
// input can be any byte: control characters are written as \xNN, so the
// message stays one line that is safe to print (plus, for a bad flag, the
// program's own hint on a second line).

#include <stdexcept>
#include <string>

namespace mien {

class ConfigError : public std::runtime_error {
 public:
  explicit ConfigError(const std::string& what) : std::runtime_error(oneLine(what)) {}
  // The line, then a hint of the program's own on a second line.
  ConfigError(const std::string& what, const std::string& hint)
      : std::runtime_error(oneLine(what) + "\n" + oneLine(hint)) {}

 private:
  static std::string oneLine(const std::string& s) {
    static constexpr char kHex[] = "0123456789abcdef";
    std::string out;
    out.reserve(s.size());
    for (const char c : s) {
      const auto u = static_cast<unsigned char>(c);
      if (u < 0x20 || u == 0x7f) {
        out += "\\x";
        out += kHex[u >> 4];
        out += kHex[u & 15];
      } else {
        out += c;
      }
    }
    return out;
  }
};

}  // namespace mien
