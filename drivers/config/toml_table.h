#pragma once
// The strict reading of a TOML settings file that mien-device and mien-host
// share: every key read is checked (type and range) and every key left
// unread is refused, so a typo is reported instead of ignored. Errors are
// ConfigError with one line: "FILE: table.key: what".

#include <cstdint>
#include <set>
#include <string>
#include <vector>

#include <toml++/toml.h>

#include "config/config_error.h"

namespace mien {

namespace config {

// Parses TOML text; origin names it in messages (a path, or "t.toml" in tests).
// A syntax error is "ORIGIN:LINE:COLUMN: what".
toml::table parseToml(const std::string& text, const std::string& origin);
// The whole file; "cannot read config PATH" when it cannot be opened.
std::string readConfigFile(const std::string& path);

// Walks one table, checking every key it reads and refusing the others.
class Table {
 public:
  Table(const toml::table* t, std::string path, const std::string& origin)
      : t_(t), path_(std::move(path)), origin_(origin) {}

  [[noreturn]] void fail(const std::string& key, const std::string& what) const;
  std::string full(const std::string& key) const { return path_.empty() ? key : path_ + "." + key; }
  bool has(const std::string& key) const { return t_ && t_->contains(key); }

  void str(const std::string& key, std::string& out);
  void boolean(const std::string& key, bool& out);
  template <typename T>
  void integer(const std::string& key, T& out, int64_t lo, int64_t hi) {
    int64_t v = 0;
    if (wholeNumber(key, v, lo, hi)) out = T(v);
  }
  void number(const std::string& key, double& out, double lo, double hi);
  // An array of strings (each element checked).
  void strings(const std::string& key, std::vector<std::string>& out);
  Table sub(const std::string& key);
  // The key's node as it is (nullptr if absent), for a value of more than one
  // type; it counts as read.
  const toml::node* node(const std::string& key) { return get(key); }
  const toml::array* array(const std::string& key);
  // Every key the table has must have been read.
  void done() const;

 private:
  bool wholeNumber(const std::string& key, int64_t& out, int64_t lo, int64_t hi);
  const toml::node* get(const std::string& key);
  std::string known() const;
  [[noreturn]] void range(const std::string& key, double lo, double hi, double v) const;

  const toml::table* t_;
  std::string path_;
  const std::string& origin_;
  std::set<std::string> read_;
};

}  // namespace config
}  // namespace mien
