#pragma once
// What mien-host runs, opened from its settings: the input (a packet
// receiver or a replayed recording), the recorder, the forwarders and the
// avatar, and the loop that takes each frame through them.

#include <atomic>
#include <chrono>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "forward/osf_forwarder.h"
#include "host_config.h"
#include "link/link_spec.h"
#include "link/packet_link.h"
#include "receive/stream_report.h"
#include "render/avatar_output.h"
#include "replay/replay_source.h"
#include "rig/arkit_map.h"
#include "wire/recorder.h"

namespace mien::host {

class Host {
 public:
  // nullptr with one line in `error` when something cannot be opened.
  static std::unique_ptr<Host> open(const HostConfig& config, std::string& error);

  // Runs until the input ends, a limit of the settings is reached, `stop` is
  // set or a frame cannot be delivered; prints what it did at the start and
  // the end (unless quiet). Returns the exit code.
  int run(const std::atomic<bool>& stop);

 private:
  using Clock = std::chrono::steady_clock;

  explicit Host(const HostConfig& config) : config_(config) {}
  // Everything one frame goes through, live or replayed; false stops the host.
  bool handle(const AuFrame& frame, Clock::time_point arrived);
  void printStart() const;
  void printSummary(long long received);

  HostConfig config_;
  std::optional<link::LinkSpec> spec_;
  std::unique_ptr<link::PacketReceiver> receiver_;
  std::unique_ptr<replay::ReplaySource> replay_;
  wire::Recorder recorder_;
  std::optional<rig::ArkitMap> arkit_;
  std::optional<forward::OsfFaceModel> osfModel_;
  std::vector<std::unique_ptr<forward::Forwarder>> forwarders_;
  std::unique_ptr<render::AvatarOutput> avatar_;
  int renderDevice_ = -1;
  std::map<uint16_t, StreamTiming> timing_;
  std::vector<double> latencies_;
};

}  // namespace mien::host
