#include "config/args.h"

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <sstream>

namespace mien::config {

long long parseWhole(const std::string& flag, const std::string& s, long long lo, long long hi) {
  char* end = nullptr;
  errno = 0;
  const long long v = std::strtoll(s.c_str(), &end, 10);
  if (s.empty() || *end || errno || v < lo || v > hi) {
    throw ConfigError(flag + " needs a whole number in [" + std::to_string(lo) + ", " +
                      std::to_string(hi) + "], not '" + s + "'");
  }
  return v;
}

double parseNumber(const std::string& flag, const std::string& s, double lo, double hi) {
  char* end = nullptr;
  const double v = std::strtod(s.c_str(), &end);
  if (s.empty() || *end || !std::isfinite(v) || v < lo || v > hi) {
    std::ostringstream m;
    m << flag << " needs a number in [" << lo << ", " << hi << "], not '" << s << "'";
    throw ConfigError(m.str());
  }
  return v;
}

bool Args::next() {
  if (++i_ >= argc_) return false;
  flag_ = argv_[i_];
  return true;
}

std::string Args::value() {
  if (i_ + 1 >= argc_) fail(flag_ + " needs a value");
  return argv_[++i_];
}

long long Args::whole(long long lo, long long hi) {
  const std::string v = value();
  try {
    return parseWhole(flag_, v, lo, hi);
  } catch (const ConfigError& e) {
    fail(e.what());
  }
}

double Args::number(double lo, double hi) {
  const std::string v = value();
  try {
    return parseNumber(flag_, v, lo, hi);
  } catch (const ConfigError& e) {
    fail(e.what());
  }
}

std::pair<int, int> Args::size(int lo, int hi) {
  const std::string v = value();
  const size_t x = v.find('x');
  if (x == std::string::npos) fail(flag_ + " needs WxH, e.g. 640x480");
  try {
    return {int(parseWhole(flag_, v.substr(0, x), lo, hi)),
            int(parseWhole(flag_, v.substr(x + 1), lo, hi))};
  } catch (const ConfigError& e) {
    fail(e.what());
  }
}

bool Args::nextIsNumber() const {
  return i_ + 1 < argc_ && argv_[i_ + 1][0] >= '0' && argv_[i_ + 1][0] <= '9';
}

void Args::fail(const std::string& msg) const {
  throw ConfigError(msg, "(run " + program_ + " --help for usage)");
}

std::string Args::find(int argc, const char* const* argv, const std::string& name) {
  std::string found;
  for (int i = 1; i + 1 < argc; ++i) {
    if (argv[i] == name) found = argv[i + 1];
  }
  return found;
}

}  // namespace mien::config
