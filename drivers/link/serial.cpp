#include "link/serial.h"

#include <fcntl.h>
#include <poll.h>
#include <termios.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstring>

namespace mien::link {

namespace {

struct BaudRate {
  int rate;
  speed_t code;
};

constexpr BaudRate kBaudRates[] = {
    {1200, B1200},       {2400, B2400},       {4800, B4800},       {9600, B9600},
    {19200, B19200},     {38400, B38400},     {57600, B57600},     {115200, B115200},
    {230400, B230400},   {460800, B460800},   {500000, B500000},   {576000, B576000},
    {921600, B921600},   {1000000, B1000000}, {1500000, B1500000}, {2000000, B2000000},
    {3000000, B3000000}, {4000000, B4000000},
};

bool baudCode(int baud, speed_t& code) {
  for (const BaudRate& b : kBaudRates) {
    if (b.rate == baud) {
      code = b.code;
      return true;
    }
  }
  return false;
}

int remainingMs(std::chrono::steady_clock::time_point deadline) {
  const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
      deadline - std::chrono::steady_clock::now());
  return left.count() > 0 ? int(left.count()) : 0;
}

}  // namespace

bool isSupportedBaud(int baud) {
  speed_t code;
  return baudCode(baud, code);
}

std::string supportedBaudList() {
  std::string s;
  for (const BaudRate& b : kBaudRates) {
    if (!s.empty()) s += ", ";
    s += std::to_string(b.rate);
  }
  return s;
}

std::unique_ptr<SerialPort> SerialPort::open(const std::string& path, int baud,
                                             std::string& error) {
  speed_t code;
  if (!baudCode(baud, code)) {
    error = "serial " + path + ": baud rate " + std::to_string(baud) + " is not supported (" +
            supportedBaudList() + ")";
    return nullptr;
  }
  const int fd = ::open(path.c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) {
    const int e = errno;
    if (e == ENOENT) {
      error = "serial device " + path + " does not exist";
    } else if (e == EACCES) {
      error = "serial device " + path + ": permission denied (is the user in group dialout?)";
    } else {
      error = "cannot open serial device " + path + ": " + std::strerror(e);
    }
    return nullptr;
  }
  termios tio{};
  if (::tcgetattr(fd, &tio) != 0) {
    const int e = errno;
    ::close(fd);
    error = "serial device " + path +
            (e == ENOTTY ? std::string(" is not a tty") : ": " + std::string(std::strerror(e)));
    return nullptr;
  }
  ::cfmakeraw(&tio);
  tio.c_cflag |= CLOCAL | CREAD;  // ignore modem lines, enable the receiver
  tio.c_cflag &= ~(CSTOPB | PARENB | CRTSCTS);
  tio.c_iflag &= ~(IXON | IXOFF | IXANY);  // 0x11/0x13 are data, not flow control
  tio.c_cc[VMIN] = 0;                      // reads return what is there; poll() waits
  tio.c_cc[VTIME] = 0;
  if (::cfsetispeed(&tio, code) != 0 || ::cfsetospeed(&tio, code) != 0 ||
      ::tcsetattr(fd, TCSANOW, &tio) != 0) {
    const int e = errno;
    ::close(fd);
    error = "cannot configure serial device " + path + ": " + std::strerror(e);
    return nullptr;
  }
  ::tcflush(fd, TCIOFLUSH);  // drop whatever arrived before we were ready
  return std::unique_ptr<SerialPort>(new SerialPort(fd, path));
}

SerialPort::~SerialPort() {
  ::close(fd_);
}

bool SerialPort::write(std::span<const uint8_t> bytes, int timeoutMs) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeoutMs);
  std::size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n = ::write(fd_, bytes.data() + done, bytes.size() - done);
    if (n > 0) {
      done += std::size_t(n);
      continue;
    }
    if (n < 0 && errno == EINTR) continue;
    if (n < 0 && errno != EAGAIN && errno != EWOULDBLOCK) {
      lastError_ = "serial write to " + path_ + " failed: " + std::strerror(errno);
      broken_ = true;
      return false;
    }
    pollfd p{fd_, POLLOUT, 0};
    const int rc = ::poll(&p, 1, remainingMs(deadline));
    if (rc == 0) {
      lastError_ = "serial write to " + path_ + " timed out";
      return false;
    }
    if (rc < 0 && errno != EINTR) {
      lastError_ = "serial poll on " + path_ + " failed: " + std::strerror(errno);
      broken_ = true;
      return false;
    }
    if (rc > 0 && (p.revents & (POLLERR | POLLHUP | POLLNVAL))) {
      lastError_ = "serial device " + path_ + " hung up";
      broken_ = true;
      return false;
    }
  }
  return true;
}

long SerialPort::read(std::span<uint8_t> buffer, int timeoutMs) {
  pollfd p{fd_, POLLIN, 0};
  int rc;
  do {
    rc = ::poll(&p, 1, timeoutMs);
  } while (rc < 0 && errno == EINTR);
  if (rc < 0) {
    lastError_ = "serial poll on " + path_ + " failed: " + std::strerror(errno);
    broken_ = true;
    return -1;
  }
  if (rc == 0) return 0;
  if (p.revents & (POLLERR | POLLNVAL)) {
    lastError_ = "serial device " + path_ + " reported an error";
    broken_ = true;
    return -1;
  }
  const ssize_t n = ::read(fd_, buffer.data(), buffer.size());
  if (n < 0) {
    if (errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR) return 0;
    lastError_ = "serial read from " + path_ + " failed: " + std::strerror(errno);
    broken_ = true;
    return -1;
  }
  if (n == 0 && (p.revents & POLLHUP)) {
    lastError_ = "serial device " + path_ + " hung up";
    broken_ = true;
    return -1;
  }
  return long(n);
}

}  // namespace mien::link
