// Fuzzes the authenticated-packet receiver (link/packet_auth.h) with the
// test vectors' key (00 01 .. 1f), in two passes over one input:
//  1. the input as one datagram (the committed corpus holds real ones);
//  2. the input as a script of datagrams for one receiver, so that its
//     sessions and sequence window are driven through many states: each
//     step is a header byte h, then
//       h & 0x80: a packet sealed with the key: the next 60 bytes (zero
//                 padded) under session id (h & 0x07), time + (h >> 3 & 0x0f)
//                 * 50 ms;
//       else:     h & 0x7f raw bytes, time + 1 ms.
// Checked: only a sealed packet opens; what opens is its first 60 bytes; the
// same bytes never open twice; the counters add up; the packet inside
// decodes (or is refused) without harm.
#include <array>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <span>

#include "link/packet_auth.h"
#include "wire/packet.h"

namespace {

using namespace mien;

link::PacketKey fuzzKey() {
  link::PacketKey key;
  for (std::size_t i = 0; i < key.bytes.size(); ++i) key.bytes[i] = uint8_t(i);
  return key;
}

void decodeInside(std::span<const uint8_t> packet) {
  AuFrame frame;
  const auto status = wire::decodePacket(packet, frame);
  if (wire::toString(status).empty()) std::abort();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const link::PacketKey key = fuzzKey();
  const std::span<const uint8_t> input(data, size);

  {
    link::PacketOpener opener(key);
    std::span<const uint8_t> packet;
    if (opener.open(input, 0, packet) == link::AuthStatus::Ok) {
      if (size != link::kAuthPacketSize || packet.size() != wire::kPacketSize) std::abort();
      if (packet.data() != data) std::abort();
      decodeInside(packet);
      if (opener.open(input, 0, packet) == link::AuthStatus::Ok) std::abort();  // a replay
    }
  }

  link::PacketOpener opener(key);
  uint64_t opens = 0;
  int64_t now = 0;
  std::size_t at = 0;
  std::array<uint8_t, link::kAuthPacketSize> sealed{};
  while (at < size) {
    const uint8_t h = data[at++];
    std::span<const uint8_t> bytes;
    if (h & 0x80) {
      std::array<uint8_t, wire::kPacketSize> plain{};
      const std::size_t n = std::min(plain.size(), size - at);
      std::memcpy(plain.data(), data + at, n);
      at += n;
      link::PacketSealer(key, h & 0x07).seal(plain, sealed);
      bytes = sealed;
      now += int64_t(h >> 3 & 0x0f) * 50'000;
    } else {
      const std::size_t n = std::min<std::size_t>(h & 0x7f, size - at);
      bytes = input.subspan(at, n);
      at += n;
      now += 1000;
    }
    std::span<const uint8_t> packet;
    const link::AuthStatus status = opener.open(bytes, now, packet);
    ++opens;
    if (link::toString(status).empty()) std::abort();
    if (status != link::AuthStatus::Ok) continue;
    if (bytes.size() != link::kAuthPacketSize || packet.size() != wire::kPacketSize) std::abort();
    if (packet.data() != bytes.data()) std::abort();
    // What opened carries a tag of the key over its first 68 bytes.
    std::array<uint8_t, link::kTagSize> tag{};
    link::packetTag(key, bytes.first(wire::kPacketSize + link::kSessionIdSize), tag);
    if (std::memcmp(tag.data(), bytes.data() + 68, tag.size()) != 0) std::abort();
    decodeInside(packet);
    if (opener.open(bytes, now, packet) == link::AuthStatus::Ok) std::abort();  // a replay
    ++opens;
  }
  uint64_t counted = 0;
  for (uint64_t n : opener.counters().byStatus) counted += n;
  if (counted != opens) std::abort();
  return 0;
}
