// mien-host: receives the AU stream over UDP or serial (or replays a
// recording), reports each device's rate, drops, duplicates and bad packets,
// records one JSON line per frame, draws the avatar (window, PNG frames or a
// video file) and forwards the stream to game engines and VTuber tools
// (VMC/OSC, OpenSeeFace packets, CSV). Settings: host_config.h; the run:
// host_run.h.

#include <atomic>
#include <csignal>
#include <cstdio>

#include "host_config.h"
#include "host_run.h"

namespace {

std::atomic<bool> gStop{false};
void onSignal(int) {
  gStop = true;
}

}  // namespace

int main(int argc, char** argv) {
  mien::host::HostConfig config;
  try {
    config = mien::host::parseHostArgs(argc, argv);
  } catch (const mien::ConfigError& e) {
    std::fprintf(stderr, "mien-host: %s\n", e.what());
    return 2;
  }
  if (config.help) {
    std::fputs(mien::host::kHostUsage, stdout);
    return 0;
  }
  std::string error;
  auto host = mien::host::Host::open(config, error);
  if (!host) {
    std::fprintf(stderr, "mien-host: %s\n", error.c_str());
    return 1;
  }
  std::signal(SIGINT, onSignal);
  std::signal(SIGTERM, onSignal);
  return host->run(gStop);
}
