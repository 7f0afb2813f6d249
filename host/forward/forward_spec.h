#pragma once
// --forward targets:
//   vmc[:HOST[:PORT]][?names=arkit|vrm][&head=X,Y,Z][&mirror=0|1][&device=N]
//                                                    default 127.0.0.1:39539, ARKit names,
//                                                    head 0,0.06,0 m, not mirrored
//   osf[:HOST[:PORT]][?size=WxH][&focal=PX][&device=N]  default 127.0.0.1:11573,
//                                                    the device's frame 640x480, focal = width
//   csv:PATH[?device=N]
// `device=N` keeps only that device's frames (useful with several devices,
// since a VMC receiver drives one avatar).

#include <cstdint>
#include <optional>
#include <string>

#include "forward/osf_packet.h"
#include "forward/vmc_forwarder.h"

namespace mien::forward {

enum class ForwardKind { Vmc, Osf, Csv };

struct ForwardSpec {
  ForwardKind kind = ForwardKind::Vmc;
  std::string host = "127.0.0.1";
  uint16_t port = 0;
  std::string path;  // csv
  VmcOptions vmc;    // vmc: names, the head's rest position, mirror
  OsfCamera camera;  // osf: the device's frame size and focal length
  std::optional<uint16_t> device;
};

// nullopt with a one-line `error` when the text is not a target.
std::optional<ForwardSpec> parseForwardSpec(const std::string& text, std::string& error);

}  // namespace mien::forward
