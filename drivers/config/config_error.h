#pragma once
// The one error a settings file or a command line raises: a single line that
// names the file (or flag) and the key, e.g. "mien.toml: chain.fit: must be
// state-aware, direct or reference, not 'fast'".

#include <stdexcept>

namespace mien {

class ConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace mien
