#pragma once
// Sends one OpenSeeFace packet (osf_packet.h) per frame with a face, as its
// tracker does: frames without a face send nothing. The face id is the
// device id, so several devices arrive as several faces.

#include <array>
#include <memory>
#include <string>

#include "forward/forwarder.h"
#include "forward/osf_packet.h"

namespace mien::link {
class UdpSender;
}

namespace mien::forward {

class OsfForwarder final : public Forwarder {
 public:
  // `model` must outlive the forwarder; `camera` is the device's (the points
  // are projected with it and its size is sent).
  static std::unique_ptr<OsfForwarder> open(const std::string& host, uint16_t port,
                                            const OsfFaceModel& model, const OsfCamera& camera,
                                            std::string& error);
  ~OsfForwarder() override;

  bool send(const RiggedFrame& frame) override;
  const std::string& lastError() const override { return error_; }
  std::string describe() const override { return "osf:" + where_; }

 private:
  OsfForwarder(std::unique_ptr<link::UdpSender> udp, const OsfFaceModel& model,
               const OsfCamera& camera, std::string where);
  double nextTime();
  std::unique_ptr<link::UdpSender> udp_;
  const OsfFaceModel& model_;
  std::string where_;
  OsfCamera camera_;
  double lastTime_ = 0;  // the last packet's time: each one's is later
  std::array<uint8_t, kOsfPacketSize> packet_{};
  std::string error_;
};

}  // namespace mien::forward
