#include "config/toml_table.h"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace mien::config {

toml::table parseToml(const std::string& text, const std::string& origin) {
  try {
    return toml::parse(text, origin);
  } catch (const toml::parse_error& e) {
    const auto& b = e.source().begin;
    // toml++ quotes what it saw, which may be any byte: ConfigError keeps
    // the line printable.
    throw ConfigError(origin + ":" + std::to_string(b.line) + ":" + std::to_string(b.column) +
                      ": " + std::string(e.description()));
  }
}

std::string readConfigFile(const std::string& path) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) {
    throw ConfigError("cannot read config " + path + ": it is a directory, not a TOML file");
  }
  std::ifstream in(path);
  if (!in) throw ConfigError("cannot read config " + path);
  std::stringstream ss;
  ss << in.rdbuf();
  if (in.bad()) throw ConfigError("cannot read config " + path);
  return ss.str();
}

void Table::fail(const std::string& key, const std::string& what) const {
  throw ConfigError(origin_ + ": " + full(key) + ": " + what);
}

void Table::str(const std::string& key, std::string& out) {
  if (const toml::node* n = get(key)) {
    if (!n->is_string()) fail(key, "must be a string");
    out = n->as_string()->get();
  }
}

void Table::boolean(const std::string& key, bool& out) {
  if (const toml::node* n = get(key)) {
    if (!n->is_boolean()) fail(key, "must be true or false");
    out = n->as_boolean()->get();
  }
}

bool Table::wholeNumber(const std::string& key, int64_t& out, int64_t lo, int64_t hi) {
  const toml::node* n = get(key);
  if (!n) return false;
  if (!n->is_integer()) fail(key, "must be a whole number");
  const int64_t v = n->as_integer()->get();
  if (v < lo || v > hi) range(key, double(lo), double(hi), double(v));
  out = v;
  return true;
}

void Table::number(const std::string& key, double& out, double lo, double hi) {
  if (const toml::node* n = get(key)) {
    double v;
    if (n->is_integer()) {
      v = double(n->as_integer()->get());
    } else if (n->is_floating_point()) {
      v = n->as_floating_point()->get();
    } else {
      fail(key, "must be a number");
    }
    if (!std::isfinite(v) || v < lo || v > hi) range(key, lo, hi, v);
    out = v;
  }
}

void Table::strings(const std::string& key, std::vector<std::string>& out) {
  const toml::node* n = get(key);
  if (!n) return;
  if (!n->is_array()) fail(key, "must be an array of strings");
  out.clear();
  for (const toml::node& e : *n->as_array()) {
    if (!e.is_string()) fail(key, "must be an array of strings");
    out.push_back(e.as_string()->get());
  }
}

Table Table::sub(const std::string& key) {
  const toml::node* n = get(key);
  if (n && !n->is_table()) fail(key, "must be a table ([" + full(key) + "])");
  return Table(n ? n->as_table() : nullptr, full(key), origin_);
}

const toml::array* Table::array(const std::string& key) {
  const toml::node* n = get(key);
  if (n && !n->is_array()) fail(key, "must be an array of tables ([[" + full(key) + "]])");
  return n ? n->as_array() : nullptr;
}

void Table::done() const {
  if (!t_) return;
  for (const auto& [k, v] : *t_) {
    const std::string key(k.str());
    if (!read_.count(key)) fail(key, "unknown key" + known());
  }
}

const toml::node* Table::get(const std::string& key) {
  read_.insert(key);
  return t_ ? t_->get(key) : nullptr;
}

std::string Table::known() const {
  std::string s;
  for (const auto& k : read_) s += std::string(s.empty() ? " (known here: " : ", ") + k;
  return s.empty() ? "" : s + ")";
}

void Table::range(const std::string& key, double lo, double hi, double v) const {
  std::ostringstream m;
  m << "must be in [" << lo << ", " << hi << "], not " << v;
  fail(key, m.str());
}

}  // namespace mien::config
