#pragma once
// VMC protocol (OSC over UDP, https://protocol.vmc.info) as a Performer sends
// it to a Marionette: one OSC bundle per frame holding
//   /VMC/Ext/OK 1                                   (the model is loaded)
//   /VMC/Ext/T <seconds since the first frame>
//   /VMC/Ext/Bone/Pos "Head" px py pz qx qy qz qw   (rest position, local rotation:
//                                                    head_rotation.h)
//   /VMC/Ext/Blend/Val <name> <weight>              (one per blendshape)
//   /VMC/Ext/Blend/Apply
// with ARKit's 52 names ("perfect sync") or VRM's 11 presets. The messages
// are built with liblo once at start-up; per frame only their float
// arguments change and the bundle is serialised into a fixed buffer.

#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "forward/forwarder.h"

namespace mien::link {
class UdpSender;
}

namespace mien::forward {

inline constexpr uint16_t kVmcDefaultPort = 39539;

enum class BlendNames { Arkit, Vrm };

struct VmcOptions {
  BlendNames names = BlendNames::Arkit;
  // The Head bone's local position under its parent (metres, Unity axes),
  // sent with its rotation. Marionettes such as EVMC4U set the bone's local
  // position from it (its "bone position" sync, on by default), so it must
  // be the avatar's own rest position, or the head sinks onto the neck
  // joint. The default is the bundled VRM character's (Godette: 0.061 m
  // above its neck; the VRM 1.0 samples have 0.063 and 0.1).
  std::array<float, 3> headPosition{0.f, 0.06f, 0.f};
  // false: the avatar copies the person (a turn to one's own left turns it
  // to its own left, a left blink closes its left eye); true: it acts as a
  // mirror (the turn and the tilt reversed, left and right names swapped).
  bool mirror = false;
};

class VmcForwarder final : public Forwarder {
 public:
  static std::unique_ptr<VmcForwarder> open(const std::string& host, uint16_t port,
                                            const VmcOptions& options, std::string& error);
  ~VmcForwarder() override;

  bool send(const RiggedFrame& frame) override;
  const std::string& lastError() const override { return error_; }
  std::string describe() const override;

  // The last bundle sent, as OSC bytes (for tests).
  const std::vector<uint8_t>& lastBundle() const { return buffer_; }

 private:
  struct Lo;
  VmcForwarder(std::unique_ptr<link::UdpSender> udp, std::unique_ptr<Lo> lo, std::string where,
               const VmcOptions& options);

  std::unique_ptr<link::UdpSender> udp_;
  std::unique_ptr<Lo> lo_;
  std::string where_;
  VmcOptions options_;
  std::vector<uint8_t> buffer_;  // sized once, to the bundle's length
  uint64_t firstCaptureUs_ = 0;
  bool started_ = false;
  std::string error_;
};

}  // namespace mien::forward
