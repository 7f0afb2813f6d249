// Device config: TOML through toml++, flags over it (see device_config.h).

#include "device_config.h"

#include <cmath>
#include <set>
#include <sstream>
#include <tuple>

#include "config/args.h"
#include "config/toml_table.h"
#include "link/link_spec.h"

namespace mien {

const char* const kDeviceUsage =
    "usage: mien-device [--config FILE] [--camera SOURCE] [--send LINK] [options]\n"
    "  --config FILE       TOML settings (see config/mien-device.toml); flags override it\n"
    "  --camera SOURCE     file:PATH (video, image or folder; ?repeat=N&fps=F),\n"
    "                      v4l2:/dev/videoN (or /dev/videoN), libcamera:N or libcamera:ID,\n"
    "                      synth:SCRIPT (the emulated camera; a path or a name in config/scripts)\n"
    "  --size WxH          capture size asked of a camera (default 640x480)\n"
    "  --fps F             capture rate asked of a camera\n"
    "  --pixel-format F    GREY, NV12, YU12, YUYV or MJPG (default: the cheapest offered)\n"
    "  --list-cameras      list V4L2 and libcamera cameras with their formats, then exit\n"
    "  --send LINK         udp:HOST:PORT or serial:DEV[@BAUD]\n"
    "  --key FILE          authenticate every packet with this pre-shared key (mode 0600;\n"
    "                      the host needs the same --key); none: plain packets\n"
    "  --new-key FILE      write a new random key to FILE (mode 0600), then exit\n"
    "  --record PATH       write one JSON line per frame (the recording format)\n"
    "  --frames N          stop after N frames\n"
    "  --realtime          pace a file source at its frame rate\n"
    "  --device-id N       device id in every packet (0-65535, default 0)\n"
    "  --focal PX          camera focal length in pixels (default: frame width)\n"
    "  --config-dir DIR    folder with candide3.wfm and the mappings (default: the data folder,\n"
    "                      $MIEN_DATA_DIR, PREFIX/share/mien installed, or the build's "
    "share/mien)\n"
    "  --verify V          where the detector re-checks a tracked face and searches for a\n"
    "                      lost one: inline (in the frame), background (a worker thread: no\n"
    "                      frame waits for it) or auto (default: inline for file: and\n"
    "                      synth:, else background)\n"
    "  --landmarks B       fixed (the core's tracker, default) or dlib (the float reference)\n"
    "  --fit MODE          direct (eq. 6 alone, fixed point, default), state-aware\n"
    "                      (Algorithm 1 in fixed point) or reference (the float Ceres direct fit)\n"
    "  --states MODE       personal (the person-relative stage, default), or the paper's\n"
    "                      c3 (classifiers + prior + templates), c2, c1; or off\n"
    "  --prior P           how c2/c3/personal use the transition prior: filtered (the\n"
    "                      forward algorithm, default) or observed (the paper's eq. 4)\n"
    "  --neutral-calibration S  personal states: the first S seconds of face are the\n"
    "                      person's neutral face (look at the camera, face at rest);\n"
    "                      SIGUSR1 starts such a calibration again while running\n"
    "  --landmark-model P  dlib 68-point model (default: Debian's libdlib-data file)\n"
    "  --fixed-landmark-model P  the core's converted model (default: "
    "DATA/models/landmarks68.mien)\n"
    "  --cascade P         OpenCV face cascade (default: Debian's opencv-data file)\n"
    "  --state-model P     face-state model (default: CONFIG_DIR/states/state_model.bin)\n"
    "  --leds MODE         gpio (the [leds] map of the config), console (print changes) or off\n"
    "  --stats [N]         print frame, stage-time, detector and link statistics at exit\n"
    "                      (and every N seconds)\n"
    "  --quiet             no summary on stderr\n"
    "exit status: 0 when every frame was sent (and recorded), 1 on an error, 2 on a bad\n"
    "argument, 3 when the run ended with frames the link did not take\n";

namespace {

LandmarkBackend landmarkBackendFromName(const std::string& v, const std::string& where) {
  if (v == "fixed") return LandmarkBackend::Fixed;
  if (v == "dlib") return LandmarkBackend::Dlib;
  throw ConfigError(where + ": must be fixed or dlib, not '" + v + "'");
}

VerifyMode verifyModeFromName(const std::string& v, const std::string& where) {
  if (v == "auto") return VerifyMode::Auto;
  if (v == "inline") return VerifyMode::Inline;
  if (v == "background") return VerifyMode::Background;
  throw ConfigError(where + ": must be auto, inline or background, not '" + v + "'");
}

FitBackend fitBackendFromName(const std::string& v, const std::string& where) {
  if (v == "state-aware") return FitBackend::StateAware;
  if (v == "direct") return FitBackend::Direct;
  if (v == "reference") return FitBackend::Reference;
  throw ConfigError(where + ": must be state-aware, direct or reference, not '" + v + "'");
}

StatesMode statesModeFromName(const std::string& v, const std::string& where) {
  if (v == "off") return StatesMode::Off;
  if (v == "c1") return StatesMode::C1;
  if (v == "c2") return StatesMode::C2;
  if (v == "c3") return StatesMode::C3;
  if (v == "personal") return StatesMode::Personal;
  throw ConfigError(where + ": must be personal, c3, c2, c1 or off, not '" + v + "'");
}

states::StatePrior statesPriorFromName(const std::string& v, const std::string& where) {
  if (v == "filtered") return states::StatePrior::Filtered;
  if (v == "observed") return states::StatePrior::Observed;
  throw ConfigError(where + ": must be filtered or observed, not '" + v + "'");
}

using config::Table;

void checkSize(int w, int h, const std::string& where) {
  if ((w > 0) != (h > 0)) throw ConfigError(where + ": width and height go together");
}

LedMode ledModeFromName(const std::string& v, const std::string& where) {
  if (v == "off") return LedMode::Off;
  if (v == "gpio") return LedMode::Gpio;
  if (v == "console") return LedMode::Console;
  throw ConfigError(where + ": must be gpio, console or off, not '" + v + "'");
}

void checkLink(const std::string& send, const std::string& where) {
  if (send.empty()) return;
  std::string error;
  if (!link::parseLinkSpec(send, link::LinkRole::Sender, error)) {
    throw ConfigError(where + ": " + error);
  }
}

void apply(const toml::table& root, const std::string& origin, DeviceConfig& c) {
  Table top(&root, "", origin);
  {
    Table t = top.sub("camera");
    t.str("source", c.camera);
    t.integer("width", c.capture.width, 0, 8192);
    t.integer("height", c.capture.height, 0, 8192);
    t.number("fps", c.capture.fps, 0, 1000);
    t.str("pixel_format", c.capture.pixelFormat);
    if (!c.capture.pixelFormat.empty()) {
      static const std::set<std::string> kFormats{"GREY", "NV12", "YU12", "YUYV", "MJPG"};
      if (!kFormats.count(c.capture.pixelFormat)) {
        t.fail("pixel_format", "must be one of GREY, NV12, YU12, YUYV, MJPG (or \"\"), not '" +
                                   c.capture.pixelFormat + "'");
      }
    }
    checkSize(c.capture.width, c.capture.height, origin + ": camera");
    t.done();
  }
  {
    Table t = top.sub("link");
    t.str("send", c.send);
    checkLink(c.send, origin + ": link.send");
    t.integer("device_id", c.deviceId, 0, 65535);
    t.str("key_file", c.keyFile);
    t.done();
  }
  {
    Table t = top.sub("record");
    t.str("path", c.record);
    t.done();
  }
  {
    Table t = top.sub("models");
    std::string dir;
    t.str("config_dir", dir);
    if (!dir.empty()) c.configDir = dir;
    t.str("landmark_model", c.landmarkModel);
    t.str("fixed_landmark_model", c.fixedLandmarkModel);
    t.str("cascade", c.cascade);
    t.str("state_model", c.stateModel);
    t.done();
  }
  {
    Table t = top.sub("chain");
    t.number("focal_px", c.chain.camera.focal, 0, 1e6);
    t.number("lost_error_ratio", c.chain.lostErrorRatio, 0.001, 1);
    t.number("no_face_relax", c.chain.noFaceRelax, 0, 1);
    t.integer("verify_every_frames", c.chain.verifyEveryFrames, 1, 100000);
    t.integer("tracked_trees", c.chain.trackedTrees, 0, 100000);
    t.number("min_face_contrast", c.chain.minFaceContrast, 0, 255);
    std::string name;
    t.str("verify", name);
    if (!name.empty()) c.chain.verify = verifyModeFromName(name, origin + ": chain.verify");
    name.clear();
    t.str("landmarks", name);
    if (!name.empty())
      c.chain.landmarks = landmarkBackendFromName(name, origin + ": chain.landmarks");
    name.clear();
    t.str("fit", name);
    if (!name.empty()) c.chain.fit = fitBackendFromName(name, origin + ": chain.fit");
    name.clear();
    t.str("states", name);
    if (!name.empty()) c.chain.states = statesModeFromName(name, origin + ": chain.states");
    name.clear();
    t.str("prior", name);
    if (!name.empty()) c.chain.statesPrior = statesPriorFromName(name, origin + ": chain.prior");
    t.number("min_state_probability", c.chain.minStateProbability, 0, 1);
    t.number("neutral_calibration_s", c.neutralCalibrationSec, 0, 60);
    t.boolean("smoothing", c.chain.smoothing);
    t.done();
  }
  {
    Table t = top.sub("resilience");
    t.integer("reopen_min_ms", c.reopenMinMs, 10, 600000);
    t.integer("reopen_max_ms", c.reopenMaxMs, 10, 600000);
    t.integer("frame_timeout_ms", c.capture.frameTimeoutMs, 50, 600000);
    if (c.reopenMaxMs < c.reopenMinMs) {
      t.fail("reopen_max_ms", "must be >= reopen_min_ms (" + std::to_string(c.reopenMinMs) + ")");
    }
    t.done();
  }
  {
    Table t = top.sub("stats");
    t.boolean("enabled", c.stats);
    t.number("every_s", c.statsEverySec, 0, 86400);
    t.done();
  }
  {
    Table t = top.sub("leds");
    std::string mode;
    t.str("mode", mode);
    if (!mode.empty()) c.ledMode = ledModeFromName(mode, origin + ": leds.mode");
    t.boolean("optional", c.ledsOptional);
    std::string chip = "gpiochip0";
    t.str("chip", chip);
    int blinkMs = 250;
    t.integer("blink_ms", blinkMs, 20, 10000);
    if (const toml::array* a = t.array("led")) {
      c.leds.clear();
      std::set<std::pair<std::string, unsigned>> used;
      for (size_t i = 0; i < a->size(); ++i) {
        const std::string path = "leds.led[" + std::to_string(i) + "]";
        const toml::node& n = *a->get(i);
        if (!n.is_table()) throw ConfigError(origin + ": " + path + ": must be a table");
        Table e(n.as_table(), path, origin);
        gpio::LedSpec s;
        s.chip = chip;
        s.blinkMs = blinkMs;
        std::string signal, pattern;
        e.str("signal", signal);
        if (signal.empty()) e.fail("signal", "is required (one of " + gpio::signalNames() + ")");
        const auto sig = gpio::signalFromName(signal);
        if (!sig)
          e.fail("signal", "unknown signal '" + signal + "' (known: " + gpio::signalNames() + ")");
        s.signal = *sig;
        // Errors are easier to notice blinking: that is their default.
        s.pattern = (s.signal == gpio::LedSignal::Error || s.signal == gpio::LedSignal::CameraLost)
                        ? gpio::Pattern::Blink
                        : gpio::Pattern::Steady;
        e.str("name", s.name);
        e.str("chip", s.chip);
        if (!e.has("line")) e.fail("line", "is required (the line offset on the chip)");
        e.integer("line", s.line, 0, 1023);
        e.str("pattern", pattern);
        if (pattern == "steady") {
          s.pattern = gpio::Pattern::Steady;
        } else if (pattern == "blink") {
          s.pattern = gpio::Pattern::Blink;
        } else if (!pattern.empty()) {
          e.fail("pattern", "must be steady or blink, not '" + pattern + "'");
        }
        e.integer("blink_ms", s.blinkMs, 20, 10000);
        e.boolean("active_low", s.activeLow);
        if (!used.insert({s.chip, s.line}).second) {
          e.fail("line", "line " + std::to_string(s.line) + " of " + s.chip + " is already used");
        }
        e.done();
        if (s.name.empty()) s.name = gpio::name(s.signal);
        c.leds.push_back(s);
      }
    }
    t.done();
  }
  top.done();
}

}  // namespace

void loadDeviceConfigText(const std::string& text, const std::string& origin,
                          DeviceConfig& config) {
  const toml::table root = config::parseToml(text, origin);
  apply(root, origin, config);
}

void loadDeviceConfigFile(const std::string& path, DeviceConfig& config) {
  loadDeviceConfigText(config::readConfigFile(path), path, config);
}

DeviceConfig parseDeviceArgs(int argc, const char* const* argv) {
  DeviceConfig c;
  c.configFile = config::Args::find(argc, argv, "--config");
  if (!c.configFile.empty()) loadDeviceConfigFile(c.configFile, c);

  config::Args args(argc, argv, "mien-device");
  auto named = [&](auto fromName) {
    try {
      return fromName(args.value(), args.flag());
    } catch (const ConfigError& e) {
      args.fail(e.what());
    }
  };
  while (args.next()) {
    if (args.is("--help") || args.is("-h")) {
      c.help = true;
      return c;
    } else if (args.is("--config")) {
      args.value();  // read above
    } else if (args.is("--camera")) {
      c.camera = args.value();
    } else if (args.is("--size")) {
      std::tie(c.capture.width, c.capture.height) = args.size(16, 8192);
    } else if (args.is("--fps")) {
      c.capture.fps = args.number(0.1, 1000);
    } else if (args.is("--pixel-format")) {
      c.capture.pixelFormat = args.value();
    } else if (args.is("--list-cameras")) {
      c.listCameras = true;
    } else if (args.is("--send")) {
      c.send = args.value();
    } else if (args.is("--key")) {
      c.keyFile = args.value();
    } else if (args.is("--new-key")) {
      c.newKeyFile = args.value();
    } else if (args.is("--record")) {
      c.record = args.value();
    } else if (args.is("--frames")) {
      c.frames = args.whole(1, 1LL << 40);
    } else if (args.is("--device-id")) {
      c.deviceId = uint16_t(args.whole(0, 65535));
    } else if (args.is("--focal")) {
      c.chain.camera.focal = args.number(1.000001, 1e6);
    } else if (args.is("--realtime")) {
      c.realtime = true;
    } else if (args.is("--config-dir")) {
      c.configDir = args.value();
    } else if (args.is("--landmark-model")) {
      c.landmarkModel = args.value();
    } else if (args.is("--fixed-landmark-model")) {
      c.fixedLandmarkModel = args.value();
    } else if (args.is("--verify")) {
      c.chain.verify = named(verifyModeFromName);
    } else if (args.is("--landmarks")) {
      c.chain.landmarks = named(landmarkBackendFromName);
    } else if (args.is("--fit")) {
      c.chain.fit = named(fitBackendFromName);
    } else if (args.is("--states")) {
      c.chain.states = named(statesModeFromName);
    } else if (args.is("--prior")) {
      c.chain.statesPrior = named(statesPriorFromName);
    } else if (args.is("--neutral-calibration")) {
      c.neutralCalibrationSec = args.number(0, 60);
    } else if (args.is("--cascade")) {
      c.cascade = args.value();
    } else if (args.is("--state-model")) {
      c.stateModel = args.value();
    } else if (args.is("--leds")) {
      c.ledMode = named(ledModeFromName);
    } else if (args.is("--stats")) {
      c.stats = true;
      // An optional interval: a number right after it.
      if (args.nextIsNumber()) c.statsEverySec = args.number(0, 86400);
    } else if (args.is("--quiet")) {
      c.quiet = true;
    } else {
      args.fail("unknown argument '" + args.flag() + "'");
    }
  }
  if (c.listCameras || !c.newKeyFile.empty()) return c;
  if (c.camera.empty()) args.fail("--camera is required (or camera.source in the config)");
  if (c.send.empty() && c.record.empty()) {
    args.fail("nothing to do: give --send and/or --record");
  }
  if (!c.send.empty()) {
    std::string error;
    if (!link::parseLinkSpec(c.send, link::LinkRole::Sender, error)) args.fail(error);
  }
  if (c.ledMode == LedMode::Gpio && c.leds.empty()) {
    args.fail("--leds gpio needs a [[leds.led]] map in the config");
  }
  return c;
}

}  // namespace mien
