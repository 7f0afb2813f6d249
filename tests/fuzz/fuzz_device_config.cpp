// Fuzzes mien-device's config file reader (firmware/app/device_config.h) with
// arbitrary text: any input either loads or is refused with one ConfigError
// line naming the origin; nothing else may escape, and what loads stays in
// the documented ranges.
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <string_view>

#include "device_config.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  mien::DeviceConfig c;
  try {
    mien::loadDeviceConfigText(text, "fuzz.toml", c);
  } catch (const mien::ConfigError& e) {
    const std::string_view what(e.what());
    if (what.substr(0, 9) != "fuzz.toml" || what.find('\n') != std::string_view::npos) {
      std::fprintf(stderr, "not one line naming the origin: %s\n", e.what());
      std::abort();
    }
    return 0;
  }
  if (c.chain.verifyEveryFrames < 1 || c.chain.trackedTrees < 0 ||
      !(c.chain.lostErrorRatio > 0 && c.chain.lostErrorRatio <= 1) ||
      !(c.chain.minStateProbability >= 0 && c.chain.minStateProbability <= 1)) {
    std::abort();
  }
  return 0;
}
