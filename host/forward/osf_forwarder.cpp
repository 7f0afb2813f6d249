#include "forward/osf_forwarder.h"

#include <algorithm>
#include <chrono>

#include "link/udp.h"

namespace mien::forward {

OsfForwarder::OsfForwarder(std::unique_ptr<link::UdpSender> udp, const OsfFaceModel& model,
                           const OsfCamera& camera, std::string where)
    : udp_(std::move(udp)), model_(model), where_(std::move(where)), camera_(camera) {}

OsfForwarder::~OsfForwarder() = default;

std::unique_ptr<OsfForwarder> OsfForwarder::open(const std::string& host, uint16_t port,
                                                 const OsfFaceModel& model, const OsfCamera& camera,
                                                 std::string& error) {
  auto udp = link::UdpSender::open(host, port, error);
  if (!udp) return nullptr;
  return std::unique_ptr<OsfForwarder>(
      new OsfForwarder(std::move(udp), model, camera, host + ":" + std::to_string(port)));
}

// The time field is the host's wall clock when the packet goes out, as
// facetracker.py sends time.time(): receivers (OpenSeeIKTarget) drop a
// packet that is not later than the last one they took, so the device's
// capture clock, which starts again at a device restart, froze them until it
// passed its old maximum. Kept strictly increasing should the clock step back.
double OsfForwarder::nextTime() {
  const double now =
      std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
  lastTime_ = std::max(now, lastTime_ + 1e-6);
  return lastTime_;
}

bool OsfForwarder::send(const RiggedFrame& in) {
  if (!in.frame.facePresent()) return true;
  encodeOsfPacket(in.frame, model_, camera_, nextTime(), packet_);
  if (!udp_->send(packet_)) {
    error_ = udp_->lastError();
    return false;
  }
  ++sent_;
  return true;
}

}  // namespace mien::forward
