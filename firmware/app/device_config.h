#pragma once
// mien-device's settings: built-in defaults, then a TOML file (--config),
// then command-line flags, each overriding the one before. Every key of the
// file is checked at load: a wrong type, a value out of range and an unknown
// key (a typo must not be silently ignored) all throw ConfigError with one
// line naming the file and the key.

#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include "camera/frame_source.h"
#include "config/config_error.h"
#include "config/data_dir.h"
#include "device_pipeline.h"
#include "gpio/status_leds.h"

namespace mien {

enum class LedMode : uint8_t { Off, Gpio, Console };

struct DeviceConfig {
  // [camera]
  std::string camera;      // a frame source spec (camera.source)
  CaptureOptions capture;  // with [resilience] frame_timeout_ms as capture.frameTimeoutMs
  // [link]
  std::string send;  // link.send
  uint16_t deviceId = 0;
  std::string keyFile;  // link.key_file: authenticated packets; "": plain
  // [record]
  std::string record;
  // [models]
  std::string configDir = config::dataDir();  // config/data_dir.h
  std::string landmarkModel = ModelPaths{}.landmarkModel;
  std::string fixedLandmarkModel = ModelPaths{}.fixedLandmarkModel;
  std::string cascade = ModelPaths{}.cascade;
  std::string stateModel;  // "": configDir/states/state_model.bin
  // [chain]: the reference chain's parameters
  ChainOptions chain;
  // chain.neutral_calibration_s: the first this many seconds with a face are
  // the person's neutral face (personal states); 0: learnt as it goes.
  double neutralCalibrationSec = 0;
  // [leds]
  LedMode ledMode = LedMode::Off;
  bool ledsOptional = true;  // a missing chip or line: run without LEDs
  std::vector<gpio::LedSpec> leds;
  // [resilience]
  int reopenMinMs = 250;  // first retry after the camera is lost; doubles up to max
  int reopenMaxMs = 5000;
  // [stats]
  bool stats = false;
  double statsEverySec = 0;  // 0: only at exit
  // Flags only.
  long frames = -1;
  bool realtime = false;
  bool quiet = false;
  bool listCameras = false;
  std::string newKeyFile;  // --new-key: write a key and exit
  bool help = false;
  std::string configFile;
};

// Reads a TOML file over `config`; throws ConfigError.
void loadDeviceConfigFile(const std::string& path, DeviceConfig& config);
// The same for TOML text (`origin` names it in messages), for tests and fuzzing.
void loadDeviceConfigText(const std::string& text, const std::string& origin, DeviceConfig& config);

// Command-line flags: --config PATH is read first, wherever it stands, then
// every other flag overrides what the file said. Throws ConfigError with a
// usage message; checks that there is something to do.
DeviceConfig parseDeviceArgs(int argc, const char* const* argv);

extern const char* const kDeviceUsage;

}  // namespace mien
