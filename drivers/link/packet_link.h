#pragma once
// What the apps use: send AuFrames to a link, receive them from one. Both are
// made from a LinkSpec; the factories return nullptr and set `error` when the
// link cannot be opened. send() and poll() never throw and allocate only when
// a device id is seen for the first time.

#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <span>
#include <string>

#include "link/link_spec.h"
#include "link/packet_auth.h"
#include "link/udp.h"
#include "wire/au_frame.h"
#include "wire/cobs.h"
#include "wire/stream_stats.h"

namespace mien::link {

class PacketSender {
 public:
  virtual ~PacketSender() = default;
  // Encodes and sends one frame; false when the link refused it (lastError()).
  virtual bool send(const AuFrame& frame) = 0;
  virtual const std::string& lastError() const = 0;
  // A line about the link's state since the last call ("serial /dev/ttyUSB0
  // lost: ...; reopening", "... reopened"), or empty.
  virtual std::string takeNotice() { return {}; }
};

// A serial link that goes away (an adapter unplugged, a closed pty) is
// reopened at its path with back-off, as a camera is: after 250 ms, doubling
// to 5 s. Meanwhile the sender refuses frames (send() false: the caller
// counts them unsent) and the receiver reports timeouts. UDP has no such
// state.
//
// With a key every packet is sent authenticated (packet_auth.h: 84 bytes,
// a random session id per sender); without one, as the plain 60 bytes.
std::unique_ptr<PacketSender> makePacketSender(const LinkSpec& spec, std::string& error,
                                               const PacketKey* key = nullptr);

enum class PollStatus {
  Frame,    // `out` holds a new or late frame
  Timeout,  // nothing deliverable arrived in time
  Error,    // the link failed (lastError())
};

// Extra facts about a delivered frame.
struct ReceiveInfo {
  wire::PacketClass packetClass = wire::PacketClass::New;
  SourceAddress source;  // udp only; zero for serial
};

class PacketReceiver {
 public:
  virtual ~PacketReceiver() = default;

  // Waits up to timeoutMs (0: what is already there, < 0: forever) for the
  // next frame worth delivering. Undecodable packets and duplicates are
  // counted and skipped, never delivered.
  virtual PollStatus poll(int timeoutMs, AuFrame& out, ReceiveInfo* info = nullptr) = 0;
  virtual const std::string& lastError() const = 0;
  // As PacketSender::takeNotice.
  virtual std::string takeNotice() { return {}; }

  // Per-device sequence tracking, keyed by device id.
  const std::map<uint16_t, wire::StreamStats>& streams() const { return streams_; }
  const wire::StreamStats* stream(uint16_t deviceId) const;
  // Link-wide counters: every packet (received) and the decode failures,
  // which cannot be attributed to a device.
  // Only `received` and `decodeFailures` are used here.
  const wire::StreamCounters& linkCounters() const { return link_; }
  // UDP: the bound port (useful with port 0); serial: 0.
  virtual uint16_t port() const { return 0; }
  // Serial: the COBS deframer's counters (noise, oversize frames); UDP: null.
  virtual const wire::CobsDeframer::Counters* framingCounters() const { return nullptr; }
  // With a key: why packets were dropped before decoding (bad tag, replay,
  // ...); without one, null.
  const AuthCounters* authCounters() const { return opener_ ? &opener_->counters() : nullptr; }
  // Without a key: packets that were authenticated ones (84 bytes around a
  // good packet), counted as bad length; a sign that the sender has a key.
  uint64_t keyedPacketsWithoutKey() const { return keyedWithoutKey_; }

  // Authenticated packets only from now on (the factories call this).
  void requireKey(const PacketKey& key) { opener_.emplace(key); }

 protected:
  // Decodes and classifies one packet; true when `out` should be delivered.
  bool accept(std::span<const uint8_t> bytes, AuFrame& out, wire::PacketClass& cls);
  // Counts a packet rejected before decoding (e.g. a datagram cut by the buffer).
  void reject(wire::DecodeStatus status);

 private:
  wire::StreamCounters link_;
  std::map<uint16_t, wire::StreamStats> streams_;
  std::optional<PacketOpener> opener_;
  uint64_t keyedWithoutKey_ = 0;
};

// With a key, only authenticated packets of that key are accepted (and
// counted by cause in authCounters()); without one, plain packets only.
std::unique_ptr<PacketReceiver> makePacketReceiver(const LinkSpec& spec, std::string& error,
                                                   const PacketKey* key = nullptr);

}  // namespace mien::link
