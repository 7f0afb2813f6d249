#include "wire/recorder.h"

#include <cerrno>
#include <cstring>

#include "wire/recording.h"

namespace mien::wire {

Recorder::~Recorder() {
  if (file_) std::fclose(file_);
}

bool Recorder::open(const std::string& path, std::string& error) {
  file_ = std::fopen(path.c_str(), "w");
  if (!file_) {
    error = "cannot write " + path + ": " + std::strerror(errno);
    return false;
  }
  path_ = path;
  return true;
}

bool Recorder::write(const AuFrame& frame) {
  if (!file_) return false;
  line_.clear();
  appendJsonLine(frame, line_);
  errno = 0;
  const bool ok =
      std::fwrite(line_.data(), 1, line_.size(), file_) == line_.size() && std::fflush(file_) == 0;
  if (ok) {
    ++written_;
  } else {
    error_ = "cannot write " + path_ + ": " + (errno ? std::strerror(errno) : "short write") +
             " (after " + std::to_string(written_) + " frames)";
    std::clearerr(file_);
  }
  return ok;
}

}  // namespace mien::wire
