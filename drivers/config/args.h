#pragma once
// A command line read flag by flag, with each value checked the way the
// settings file checks its keys. Every error is a ConfigError of one line
// plus a pointer to --help: "--frames needs a whole number in [1, 100], not
// 'zero'\n(run mien-host --help for usage)".

#include <string>
#include <utility>

#include "config/config_error.h"

namespace mien::config {

class Args {
 public:
  Args(int argc, const char* const* argv, std::string program)
      : argc_(argc), argv_(argv), program_(std::move(program)) {}

  // Moves to the next argument; false after the last.
  bool next();
  const std::string& flag() const { return flag_; }
  bool is(const char* name) const { return flag_ == name; }

  // The argument after the flag.
  std::string value();
  // value() as a whole number / a finite number in [lo, hi].
  long long whole(long long lo, long long hi);
  double number(double lo, double hi);
  // value() as WxH, both in [lo, hi].
  std::pair<int, int> size(int lo, int hi);
  // True when the next argument is a number (an optional value, as in --stats [N]).
  bool nextIsNumber() const;

  [[noreturn]] void fail(const std::string& msg) const;

  // The value of `name` wherever it is on the line ("" if absent), so that a
  // settings file can be read before the flags that override it.
  static std::string find(int argc, const char* const* argv, const std::string& name);

 private:
  int argc_;
  const char* const* argv_;
  std::string program_;
  int i_ = 0;
  std::string flag_;
};

// Same checks on a text value, for flags whose value has parts; the error
// names `flag`.
long long parseWhole(const std::string& flag, const std::string& s, long long lo, long long hi);
double parseNumber(const std::string& flag, const std::string& s, double lo, double hi);

}  // namespace mien::config
