#pragma once
// Authenticated packets (docs/wire-protocol.md, "Authenticated packets"):
// with a pre-shared key, each 60-byte wire packet travels with a trailer of
// a session id and a truncated keyed MAC, so that on a shared network only a
// holder of the key can drive the avatar. The MAC is libsodium's
// crypto_auth (HMAC-SHA-512-256) cut to 16 bytes; nothing here is
// hand-written crypto. This lives in the link layer: the core's codec
// (wire/packet.h) never sees the trailer.
//
//   bytes 0..59   the wire packet, unchanged
//   bytes 60..67  session id, u64 little-endian, random per sender start
//   bytes 68..83  tag: HMAC-SHA-512-256(key, bytes 0..67), first 16 bytes
//
// The receiver (PacketOpener) drops a packet with a bad tag, one replayed
// within its session (a sequence window of 64 per device), one of a session
// it has retired, and one of a new session while the device's current one
// is still live; a device that restarts (a new session id) is accepted once
// its old session has been silent for `sessionQuietUs`.

#include <array>
#include <cstddef>
#include <cstdint>
#include <map>
#include <span>
#include <string>
#include <string_view>

#include "wire/packet.h"

namespace mien::link {

constexpr std::size_t kKeySize = 32;
constexpr std::size_t kSessionIdSize = 8;
constexpr std::size_t kTagSize = 16;
constexpr std::size_t kAuthTrailerSize = kSessionIdSize + kTagSize;
constexpr std::size_t kAuthPacketSize = wire::kPacketSize + kAuthTrailerSize;  // 84

struct PacketKey {
  std::array<uint8_t, kKeySize> bytes{};
};

// Reads a key file: 64 hex digits (the 32 key bytes), optionally followed by
// one newline. Refused, with one line naming the file, when it is not a
// regular file, when its group or others may read or write it (mode must
// be 0600 or 0400), or when its text is anything else.
bool loadPacketKey(const std::string& path, PacketKey& key, std::string& error);

// Writes a new random key to `path` with mode 0600; refuses an existing file.
bool writeNewPacketKey(const std::string& path, std::string& error);

// The 16-byte tag of `message` (an authenticated packet's bytes 0..67).
void packetTag(const PacketKey& key, std::span<const uint8_t> message,
               std::span<uint8_t, kTagSize> tag);

// Appends the trailer to packets of one sender run.
class PacketSealer {
 public:
  // A random session id (libsodium's randombytes).
  explicit PacketSealer(const PacketKey& key);
  PacketSealer(const PacketKey& key, uint64_t sessionId);

  uint64_t sessionId() const { return sessionId_; }
  void seal(std::span<const uint8_t, wire::kPacketSize> packet,
            std::span<uint8_t, kAuthPacketSize> out) const;

 private:
  PacketKey key_;
  uint64_t sessionId_;
};

// Why an authenticated receiver dropped a packet (or Ok).
enum class AuthStatus : uint8_t {
  Ok = 0,
  NoTag,           // not kAuthPacketSize bytes: an unauthenticated (or cut) packet
  BadTag,          // the MAC does not match: another key, or altered bytes
  Replayed,        // its session's sequence number was seen, or is 64 or more behind
  RetiredSession,  // a session of this device that an earlier one replaced
  SessionBusy,     // a new session while the device's current one is live
};
constexpr std::size_t kAuthStatusCount = 6;
std::string_view toString(AuthStatus status);

struct AuthCounters {
  uint64_t byStatus[kAuthStatusCount] = {};
  uint64_t sessions = 0;  // sessions accepted (the first of each device included)
  uint64_t dropped() const;
};

class PacketOpener {
 public:
  struct Options {
    // A new session of a device is accepted once its current one has been
    // silent this long (a restarted device takes longer than this to start).
    int64_t sessionQuietUs = 500'000;
    // Sessions remembered per device as retired (their packets refused).
    std::size_t retiredSessions = 8;
  };
  PacketOpener(const PacketKey& key, Options options);
  explicit PacketOpener(const PacketKey& key) : PacketOpener(key, Options{}) {}

  // Checks `bytes` at receiver time `nowUs` (any monotonic microseconds).
  // On Ok, `packet` is the 60-byte wire packet inside, to be decoded by
  // wire::decodePacket. Allocates only when a device id is seen first.
  AuthStatus open(std::span<const uint8_t> bytes, int64_t nowUs, std::span<const uint8_t>& packet);

  const AuthCounters& counters() const { return counters_; }

 private:
  struct Session {
    uint64_t id = 0;
    uint32_t newest = 0;  // newest sequence number seen
    uint64_t seen = 0;    // bit k: newest - 1 - k seen
    int64_t lastUs = 0;   // receiver time of the last accepted packet
    std::array<uint64_t, 16> retired{};
    std::size_t retiredCount = 0, retiredNext = 0;
  };
  AuthStatus check(Session& s, bool fresh, uint64_t sessionId, uint32_t sequence, int64_t nowUs);

  PacketKey key_;
  Options options_;
  std::map<uint16_t, Session> devices_;
  AuthCounters counters_;
};

}  // namespace mien::link
