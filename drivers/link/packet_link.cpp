#include "link/packet_link.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <thread>
#include <utility>

#include "link/serial.h"
#include "wire/cobs.h"
#include "wire/packet.h"

namespace mien::link {

namespace {

using Clock = std::chrono::steady_clock;

// Largest frame a serial receiver keeps: room for later, longer versions.
constexpr std::size_t kMaxSerialFrame = 256;
// Serial frames are 0x00, COBS bytes, 0x00: the leading delimiter ends any
// noise before the frame, so the frame itself survives it.
constexpr std::size_t kSerialFrameSize = 1 + wire::cobsEncodedSize(kAuthPacketSize);
constexpr int kSerialWriteTimeoutMs = 100;

// Milliseconds left until `deadline`, or -1 (forever) when there is none.
int remainingMs(bool forever, Clock::time_point deadline) {
  if (forever) return -1;
  const auto left =
      std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now()).count();
  return left > 0 ? int(left) : 0;
}

// A frame's bytes on a link: the plain packet, or with a key the
// authenticated one (packet_auth.h).
class PacketEncoder {
 public:
  explicit PacketEncoder(const PacketKey* key) {
    if (key) sealer_.emplace(*key);
  }
  std::span<const uint8_t> encode(const AuFrame& frame) {
    wire::encodePacket(frame, std::span(bytes_).first<wire::kPacketSize>());
    if (!sealer_) return std::span(bytes_).first(wire::kPacketSize);
    std::array<uint8_t, wire::kPacketSize> plain;
    std::copy_n(bytes_.begin(), plain.size(), plain.begin());
    sealer_->seal(plain, bytes_);
    return bytes_;
  }

 private:
  std::optional<PacketSealer> sealer_;
  std::array<uint8_t, kAuthPacketSize> bytes_{};
};

class UdpPacketSender final : public PacketSender {
 public:
  UdpPacketSender(std::unique_ptr<UdpSender> udp, const PacketKey* key)
      : udp_(std::move(udp)), encoder_(key) {}
  bool send(const AuFrame& frame) override { return udp_->send(encoder_.encode(frame)); }
  const std::string& lastError() const override { return udp_->lastError(); }

 private:
  std::unique_ptr<UdpSender> udp_;
  PacketEncoder encoder_;
};

// The serial port of a link, reopened at its path with back-off when it
// breaks (packet_link.h).
class SerialLink {
 public:
  SerialLink(std::unique_ptr<SerialPort> port, std::string path, int baud)
      : port_(std::move(port)), path_(std::move(path)), baud_(baud) {}

  // The port, or null while it is lost (a reopen is tried when due).
  SerialPort* port() {
    if (port_) return port_.get();
    const auto now = Clock::now();
    if (now < nextTry_) return nullptr;
    std::string error;
    port_ = SerialPort::open(path_, baud_, error);
    if (!port_) {
      backoff_ = std::min(backoff_ * 2, kMaxBackoff);
      nextTry_ = now + backoff_;
      error_ = "serial " + path_ + " lost, reopening: " + error;
      return nullptr;
    }
    notice_ = "serial " + path_ + " reopened";
    return port_.get();
  }
  // The port broke: close it and reopen later.
  void lost() {
    error_ = port_->lastError();
    notice_ = "serial " + path_ + " lost (" + error_ + "); reopening with back-off";
    port_.reset();
    backoff_ = kFirstBackoff;
    nextTry_ = Clock::now() + backoff_;
  }
  // How long until the next reopen is due (0 when the port is open).
  int msUntilRetry() const {
    if (port_) return 0;
    const auto left =
        std::chrono::duration_cast<std::chrono::milliseconds>(nextTry_ - Clock::now()).count();
    return left > 0 ? int(left) : 0;
  }
  const std::string& error() const { return port_ ? port_->lastError() : error_; }
  std::string takeNotice() { return std::exchange(notice_, {}); }

 private:
  static constexpr std::chrono::milliseconds kFirstBackoff{250};
  static constexpr std::chrono::milliseconds kMaxBackoff{5000};
  std::unique_ptr<SerialPort> port_;
  std::string path_;
  int baud_;
  std::chrono::milliseconds backoff_ = kFirstBackoff;
  Clock::time_point nextTry_;
  std::string error_, notice_;
};

class SerialPacketSender final : public PacketSender {
 public:
  SerialPacketSender(SerialLink link, const PacketKey* key)
      : link_(std::move(link)), encoder_(key) {}
  bool send(const AuFrame& frame) override {
    SerialPort* port = link_.port();
    if (!port) return false;
    frame_[0] = wire::kCobsDelimiter;
    const std::size_t n = wire::cobsEncode(encoder_.encode(frame), std::span(frame_).subspan(1));
    if (port->write(std::span(frame_).first(1 + n), kSerialWriteTimeoutMs)) return true;
    if (port->broken()) link_.lost();
    return false;
  }
  const std::string& lastError() const override { return link_.error(); }
  std::string takeNotice() override { return link_.takeNotice(); }

 private:
  SerialLink link_;
  PacketEncoder encoder_;
  std::array<uint8_t, kSerialFrameSize> frame_{};
};

class UdpPacketReceiver final : public PacketReceiver {
 public:
  explicit UdpPacketReceiver(std::unique_ptr<UdpReceiver> udp) : udp_(std::move(udp)) {}

  PollStatus poll(int timeoutMs, AuFrame& out, ReceiveInfo* info) override {
    const bool forever = timeoutMs < 0;
    const auto deadline = Clock::now() + std::chrono::milliseconds(forever ? 0 : timeoutMs);
    while (true) {
      std::size_t size = 0;
      SourceAddress from;
      switch (udp_->receive(buffer_, remainingMs(forever, deadline), size, &from)) {
        case ReceiveStatus::Error:
          return PollStatus::Error;
        case ReceiveStatus::Timeout:
          if (remainingMs(forever, deadline) == 0) return PollStatus::Timeout;
          continue;
        case ReceiveStatus::Data:
          break;
      }
      wire::PacketClass cls = wire::PacketClass::New;
      if (size > buffer_.size()) {
        reject(wire::DecodeStatus::BadLength);  // cut by the buffer: far too long anyway
      } else if (accept(std::span(buffer_).first(size), out, cls)) {
        if (info) *info = {cls, from};
        return PollStatus::Frame;
      }
      // Not deliverable: go on, even past the deadline, while datagrams are
      // queued (receive() with 0 ms left only checks).
    }
  }
  const std::string& lastError() const override { return udp_->lastError(); }
  uint16_t port() const override { return udp_->port(); }

 private:
  std::unique_ptr<UdpReceiver> udp_;
  // Longer than any packet, so that an over-long datagram is seen as such.
  std::array<uint8_t, 512> buffer_{};
};

class SerialPacketReceiver final : public PacketReceiver {
 public:
  explicit SerialPacketReceiver(SerialLink link)
      : link_(std::move(link)), deframer_(kMaxSerialFrame) {}

  PollStatus poll(int timeoutMs, AuFrame& out, ReceiveInfo* info) override {
    const bool forever = timeoutMs < 0;
    const auto deadline = Clock::now() + std::chrono::milliseconds(forever ? 0 : timeoutMs);
    while (true) {
      // Bytes left over from the last read come first: they may hold frames.
      while (readAt_ < readEnd_) {
        auto frame = deframer_.push(buffer_[readAt_++]);
        wire::PacketClass cls = wire::PacketClass::New;
        if (frame && accept(*frame, out, cls)) {
          if (info) *info = {cls, {}};
          return PollStatus::Frame;
        }
      }
      const int wait = remainingMs(forever, deadline);
      SerialPort* port = link_.port();
      if (!port) {
        // Lost: wait for the next reopen, within this poll's time.
        const int retry = link_.msUntilRetry();
        const int nap = wait < 0 ? retry : std::min(wait, retry);
        std::this_thread::sleep_for(std::chrono::milliseconds(std::max(nap, 1)));
        if (remainingMs(forever, deadline) == 0) return PollStatus::Timeout;
        continue;
      }
      const long n = port->read(buffer_, wait);
      if (n < 0) {
        if (!port->broken()) return PollStatus::Error;
        link_.lost();
        continue;
      }
      readAt_ = 0;
      readEnd_ = std::size_t(n);
      if (n == 0 && remainingMs(forever, deadline) == 0) return PollStatus::Timeout;
    }
  }
  const std::string& lastError() const override { return link_.error(); }
  std::string takeNotice() override { return link_.takeNotice(); }
  const wire::CobsDeframer::Counters* framingCounters() const override {
    return &deframer_.counters();
  }

 private:
  SerialLink link_;
  wire::CobsDeframer deframer_;
  std::array<uint8_t, 4096> buffer_{};
  std::size_t readAt_ = 0;
  std::size_t readEnd_ = 0;
};

}  // namespace

const wire::StreamStats* PacketReceiver::stream(uint16_t deviceId) const {
  const auto it = streams_.find(deviceId);
  return it == streams_.end() ? nullptr : &it->second;
}

void PacketReceiver::reject(wire::DecodeStatus status) {
  ++link_.received;
  ++link_.decodeFailures[std::size_t(status)];
}

bool PacketReceiver::accept(std::span<const uint8_t> bytes, AuFrame& out, wire::PacketClass& cls) {
  AuFrame frame;
  if (opener_) {
    const auto nowUs =
        std::chrono::duration_cast<std::chrono::microseconds>(Clock::now().time_since_epoch());
    std::span<const uint8_t> packet;
    if (opener_->open(bytes, nowUs.count(), packet) != AuthStatus::Ok) {
      ++link_.received;  // counted by its cause in authCounters()
      return false;
    }
    bytes = packet;
  } else if (bytes.size() == kAuthPacketSize &&
             wire::decodePacket(bytes.first(wire::kPacketSize), frame) == wire::DecodeStatus::Ok) {
    ++keyedWithoutKey_;
  }
  const wire::DecodeStatus status = wire::decodePacket(bytes, frame);
  if (status != wire::DecodeStatus::Ok) {
    reject(status);
    return false;
  }
  ++link_.received;
  cls = streams_[frame.deviceId].onPacket(frame.sequence, frame.captureTimeUs);
  if (!wire::isDelivered(cls)) return false;
  out = frame;
  return true;
}

std::unique_ptr<PacketSender> makePacketSender(const LinkSpec& spec, std::string& error,
                                               const PacketKey* key) {
  if (spec.kind == LinkKind::Udp) {
    auto udp = UdpSender::open(spec.host, spec.port, error);
    return udp ? std::make_unique<UdpPacketSender>(std::move(udp), key) : nullptr;
  }
  auto port = SerialPort::open(spec.device, spec.baud, error);
  return port ? std::make_unique<SerialPacketSender>(
                    SerialLink(std::move(port), spec.device, spec.baud), key)
              : nullptr;
}

std::unique_ptr<PacketReceiver> makePacketReceiver(const LinkSpec& spec, std::string& error,
                                                   const PacketKey* key) {
  std::unique_ptr<PacketReceiver> receiver;
  if (spec.kind == LinkKind::Udp) {
    auto udp = UdpReceiver::open(spec.host, spec.port, error);
    if (udp) receiver = std::make_unique<UdpPacketReceiver>(std::move(udp));
  } else {
    auto port = SerialPort::open(spec.device, spec.baud, error);
    if (port) {
      receiver = std::make_unique<SerialPacketReceiver>(
          SerialLink(std::move(port), spec.device, spec.baud));
    }
  }
  if (receiver && key) receiver->requireKey(*key);
  return receiver;
}

}  // namespace mien::link
