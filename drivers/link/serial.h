#pragma once
// A serial tty in raw mode (termios): 8N1, no flow control, no echo, no line
// editing or character translation, so every byte of a COBS frame passes.

#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <string>

namespace mien::link {

// Rates with a termios constant on Linux.
bool isSupportedBaud(int baud);
std::string supportedBaudList();  // "9600, 19200, ..."

class SerialPort {
 public:
  // Opens `path` and puts it in raw mode at `baud`. Fails with a clear line
  // when the path is missing, is not a tty, or the rate is not supported.
  static std::unique_ptr<SerialPort> open(const std::string& path, int baud, std::string& error);
  ~SerialPort();
  SerialPort(const SerialPort&) = delete;
  SerialPort& operator=(const SerialPort&) = delete;

  // Writes all of `bytes`, waiting at most timeoutMs for the tty to drain.
  // False on timeout or error (a frame may then be cut: the next delimiter
  // resynchronises the receiver).
  bool write(std::span<const uint8_t> bytes, int timeoutMs);

  // Waits up to timeoutMs (0: just check, < 0: forever) and reads what is
  // there. Returns the byte count (0 on timeout), or -1 on error.
  long read(std::span<uint8_t> buffer, int timeoutMs);

  const std::string& path() const { return path_; }
  const std::string& lastError() const { return lastError_; }
  // True after an error that a retry on this descriptor cannot mend (the
  // device hung up or went away), as opposed to a write that timed out.
  bool broken() const { return broken_; }

 private:
  SerialPort(int fd, std::string path) : fd_(fd), path_(std::move(path)) {}
  int fd_;
  std::string path_;
  std::string lastError_;
  bool broken_ = false;
};

}  // namespace mien::link
