#pragma once
// Writes frames as JSON lines (firmware/core/wire/recording.h), one flushed
// line per frame so that nothing is lost when the program is stopped, even
// by kill -9: mien-device's --record of what it sent and mien-host's of what
// it received. Standard C I/O only; the line buffer is reused, so a frame
// allocates nothing once the first line has been written.

#include <cstdio>
#include <string>

#include "wire/au_frame.h"

namespace mien::wire {

class Recorder {
 public:
  Recorder() = default;
  ~Recorder();
  Recorder(const Recorder&) = delete;
  Recorder& operator=(const Recorder&) = delete;

  // Opens (truncates) the file; false with `error` filled on failure.
  bool open(const std::string& path, std::string& error);
  // False when the line could not be written whole (a full disk, a lost
  // device): then lastError() says so, naming the file.
  bool write(const AuFrame& frame);
  uint64_t written() const { return written_; }
  const std::string& lastError() const { return error_; }

 private:
  std::FILE* file_ = nullptr;
  std::string path_, error_;
  std::string line_;
  uint64_t written_ = 0;
};

}  // namespace mien::wire
