#include "link/packet_auth.h"

#include <fcntl.h>
#include <sodium.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>

namespace mien::link {

namespace {

static_assert(crypto_auth_KEYBYTES == kKeySize);
static_assert(crypto_auth_BYTES >= kTagSize);

constexpr std::size_t kDeviceIdOffset = 4;
constexpr std::size_t kSequenceOffset = 6;
constexpr std::size_t kWindow = 64;

// libsodium must be initialised once before randombytes; it is thread-safe
// and idempotent.
bool ensureSodium() {
  static const bool ok = sodium_init() >= 0;
  return ok;
}

uint64_t readU64(const uint8_t* p) {
  uint64_t v = 0;
  for (int i = 7; i >= 0; --i) v = (v << 8) | p[i];
  return v;
}

uint32_t readU32(const uint8_t* p) {
  return uint32_t(p[0]) | uint32_t(p[1]) << 8 | uint32_t(p[2]) << 16 | uint32_t(p[3]) << 24;
}

int hexDigit(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}

std::string modeText(mode_t mode) {
  char buf[8];
  std::snprintf(buf, sizeof buf, "%04o", unsigned(mode & 07777));
  return buf;
}

}  // namespace

bool loadPacketKey(const std::string& path, PacketKey& key, std::string& error) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC | O_NOFOLLOW | O_NONBLOCK);
  if (fd < 0) {
    error = "key file " + path + ": " + std::strerror(errno);
    return false;
  }
  struct stat st {};
  if (::fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) {
    ::close(fd);
    error = "key file " + path + ": not a regular file";
    return false;
  }
  if (st.st_mode & (S_IRWXG | S_IRWXO)) {
    ::close(fd);
    error = "key file " + path + " is open to others (mode " + modeText(st.st_mode) +
            "): chmod 600 " + path;
    return false;
  }
  char text[kKeySize * 2 + 2];
  std::size_t n = 0;
  while (n < sizeof text) {
    const ssize_t got = ::read(fd, text + n, sizeof text - n);
    if (got < 0 && errno == EINTR) continue;
    if (got <= 0) break;
    n += std::size_t(got);
  }
  ::close(fd);
  const bool newline = n == kKeySize * 2 + 1 && text[kKeySize * 2] == '\n';
  if (n != kKeySize * 2 && !newline) {
    error = "key file " + path + ": expected 64 hex digits (a 32-byte key), got " +
            (n == sizeof text ? "more" : std::to_string(n) + " bytes");
    return false;
  }
  for (std::size_t i = 0; i < kKeySize; ++i) {
    const int hi = hexDigit(text[2 * i]), lo = hexDigit(text[2 * i + 1]);
    if (hi < 0 || lo < 0) {
      error = "key file " + path + ": not a hex digit at byte " + std::to_string(2 * i + 1);
      sodium_memzero(text, sizeof text);
      return false;
    }
    key.bytes[i] = uint8_t(hi << 4 | lo);
  }
  sodium_memzero(text, sizeof text);
  return true;
}

bool writeNewPacketKey(const std::string& path, std::string& error) {
  if (!ensureSodium()) {
    error = "libsodium failed to initialise";
    return false;
  }
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0600);
  if (fd < 0) {
    error = "key file " + path + ": " + std::strerror(errno);
    return false;
  }
  PacketKey key;
  crypto_auth_keygen(key.bytes.data());
  char text[kKeySize * 2 + 1];
  for (std::size_t i = 0; i < kKeySize; ++i) {
    std::snprintf(text + 2 * i, 3, "%02x", key.bytes[i]);
  }
  text[kKeySize * 2] = '\n';
  const bool ok = ::write(fd, text, sizeof text) == ssize_t(sizeof text) && ::fsync(fd) == 0;
  const int writeErrno = errno;
  sodium_memzero(text, sizeof text);
  sodium_memzero(key.bytes.data(), key.bytes.size());
  if (::close(fd) != 0 || !ok) {
    error = "key file " + path + ": " + std::strerror(ok ? errno : writeErrno);
    ::unlink(path.c_str());
    return false;
  }
  return true;
}

void packetTag(const PacketKey& key, std::span<const uint8_t> message,
               std::span<uint8_t, kTagSize> tag) {
  uint8_t full[crypto_auth_BYTES];
  crypto_auth(full, message.data(), message.size(), key.bytes.data());
  std::memcpy(tag.data(), full, kTagSize);
}

PacketSealer::PacketSealer(const PacketKey& key) : key_(key), sessionId_(0) {
  ensureSodium();
  randombytes_buf(&sessionId_, sizeof sessionId_);
}

PacketSealer::PacketSealer(const PacketKey& key, uint64_t sessionId)
    : key_(key), sessionId_(sessionId) {}

void PacketSealer::seal(std::span<const uint8_t, wire::kPacketSize> packet,
                        std::span<uint8_t, kAuthPacketSize> out) const {
  std::memcpy(out.data(), packet.data(), wire::kPacketSize);
  for (std::size_t i = 0; i < kSessionIdSize; ++i) {
    out[wire::kPacketSize + i] = uint8_t(sessionId_ >> (8 * i));
  }
  constexpr std::size_t kSigned = wire::kPacketSize + kSessionIdSize;
  packetTag(key_, out.first(kSigned), out.subspan<kSigned, kTagSize>());
}

std::string_view toString(AuthStatus status) {
  switch (status) {
    case AuthStatus::Ok:
      return "ok";
    case AuthStatus::NoTag:
      return "without a tag";
    case AuthStatus::BadTag:
      return "bad tag";
    case AuthStatus::Replayed:
      return "replayed";
    case AuthStatus::RetiredSession:
      return "of a retired session";
    case AuthStatus::SessionBusy:
      return "of a second live session";
  }
  return "?";
}

uint64_t AuthCounters::dropped() const {
  uint64_t n = 0;
  for (std::size_t i = 1; i < kAuthStatusCount; ++i) n += byStatus[i];
  return n;
}

PacketOpener::PacketOpener(const PacketKey& key, Options options) : key_(key), options_(options) {
  options_.retiredSessions = std::min<std::size_t>(options_.retiredSessions, 16);
}

AuthStatus PacketOpener::open(std::span<const uint8_t> bytes, int64_t nowUs,
                              std::span<const uint8_t>& packet) {
  AuthStatus status = AuthStatus::Ok;
  if (bytes.size() != kAuthPacketSize) {
    status = AuthStatus::NoTag;
  } else {
    constexpr std::size_t kSigned = wire::kPacketSize + kSessionIdSize;
    uint8_t tag[kTagSize];
    packetTag(key_, bytes.first(kSigned), tag);
    if (sodium_memcmp(tag, bytes.data() + kSigned, kTagSize) != 0) {
      status = AuthStatus::BadTag;
    } else {
      // The tag is good, so these bytes are the key holder's: the device id
      // and sequence are read at their fixed offsets before the packet is
      // decoded (its CRC and fields are the decoder's business).
      const uint16_t device = uint16_t(bytes[kDeviceIdOffset] | bytes[kDeviceIdOffset + 1] << 8);
      const auto [it, fresh] = devices_.try_emplace(device);
      status = check(it->second, fresh, readU64(bytes.data() + wire::kPacketSize),
                     readU32(bytes.data() + kSequenceOffset), nowUs);
    }
  }
  ++counters_.byStatus[std::size_t(status)];
  if (status == AuthStatus::Ok) packet = bytes.first(wire::kPacketSize);
  return status;
}

AuthStatus PacketOpener::check(Session& s, bool fresh, uint64_t sessionId, uint32_t sequence,
                               int64_t nowUs) {
  if (fresh || sessionId != s.id) {
    for (std::size_t i = 0; !fresh && i < s.retiredCount; ++i) {
      if (s.retired[i] == sessionId) return AuthStatus::RetiredSession;
    }
    if (!fresh && nowUs - s.lastUs < options_.sessionQuietUs) return AuthStatus::SessionBusy;
    if (!fresh && options_.retiredSessions > 0) {
      s.retired[s.retiredNext] = s.id;
      s.retiredNext = (s.retiredNext + 1) % options_.retiredSessions;
      s.retiredCount = std::min(s.retiredCount + 1, options_.retiredSessions);
    }
    s.id = sessionId;
    s.newest = sequence;
    s.seen = 0;
    s.lastUs = nowUs;
    ++counters_.sessions;
    return AuthStatus::Ok;
  }
  const uint32_t ahead = sequence - s.newest;  // modulo 2^32
  if (ahead != 0 && ahead < 0x80000000u) {
    // Bit k of `seen` stands for newest - 1 - k: the old newest becomes bit
    // ahead - 1, and what falls out of the window is forgotten.
    if (ahead < kWindow) {
      s.seen = (s.seen << ahead) | (uint64_t(1) << (ahead - 1));
    } else {
      s.seen = ahead == kWindow ? uint64_t(1) << (kWindow - 1) : 0;
    }
    s.newest = sequence;
  } else {
    const uint32_t behind = s.newest - sequence;  // 0: the newest itself
    if (behind == 0 || behind > kWindow) return AuthStatus::Replayed;
    const uint64_t bit = uint64_t(1) << (behind - 1);
    if (s.seen & bit) return AuthStatus::Replayed;
    s.seen |= bit;
  }
  s.lastUs = nowUs;
  return AuthStatus::Ok;
}

}  // namespace mien::link
