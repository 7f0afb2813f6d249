#pragma once
// mien-host's settings: built-in defaults, then a TOML file (--config), then
// command-line flags, each overriding the one before (a --forward on the
// command line replaces the file's forward.targets). The file is read with
// the same strict tables as mien-device's: a wrong type, a value out of range
// and an unknown key all throw ConfigError with one line naming the file and
// the key. See config/mien-host.toml.

#include <cstdint>
#include <string>
#include <vector>

#include "config/config_error.h"
#include "config/data_dir.h"
#include "forward/forward_spec.h"

namespace mien::host {

struct HostConfig {
  std::string configFile;  // --config
  // [input]: exactly one of listen / replay.
  std::string listen;   // udp:PORT, udp:BIND:PORT or serial:DEV[@BAUD]
  std::string replay;   // a recording (JSON lines)
  std::string keyFile;  // input.key_file: authenticated packets only; "": plain
  double speed = 1;     // replay speed factor; 0: as fast as possible ("max")
  // [record]
  std::string record;  // one JSON line per received frame; "": none
  // [render]
  std::string renderMode;  // window, offscreen:DIR, video:PATH; "": no avatar
  std::string avatar = config::dataDir() + "/avatars/human.glb";  // config/data_dir.h
  std::string sideBySide;  // the camera's video, left of the avatar
  bool mirror = false;     // the avatar acts as a mirror (else it copies the person)
  int width = 640, height = 480;
  double videoFps = 30;
  int renderDevice = -1;  // the device drawn; -1: the first seen
  // [forward]
  std::vector<forward::ForwardSpec> forward;
  // [run]
  long long frames = -1;   // exit after this many frames; -1: no limit
  double idleExitSec = 0;  // exit when no packet came for this long (after the first)
  double timeoutSec = 0;   // exit after this long in all
  double statsEverySec = 0;
  bool latency = false;
  bool quiet = false;

  bool help = false;
};

extern const char* const kHostUsage;

// Reads TOML text (origin names it in messages) over `config`.
void loadHostConfigText(const std::string& text, const std::string& origin, HostConfig& config);
void loadHostConfigFile(const std::string& path, HostConfig& config);

// Defaults, then --config FILE if given, then the other flags; checks that
// the result can run (an input, --side-by-side with a file output, ...).
HostConfig parseHostArgs(int argc, const char* const* argv);

}  // namespace mien::host
