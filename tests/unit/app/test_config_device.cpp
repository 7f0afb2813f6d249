// Device config: the shipped file loads, every key is checked with a message
// naming it, unknown keys are refused, and flags override the file.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "device_config.h"

namespace mien {
namespace {

std::string loadError(const std::string& text) {
  DeviceConfig c;
  try {
    loadDeviceConfigText(text, "t.toml", c);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

TEST(DeviceConfig, ShippedFileLoads) {
  DeviceConfig c;
  loadDeviceConfigFile(std::string(MIEN_SOURCE_DIR) + "/config/mien-device.toml", c);
  EXPECT_EQ(c.camera, "v4l2:/dev/video0");
  EXPECT_EQ(c.capture.width, 640);
  EXPECT_EQ(c.capture.height, 480);
  EXPECT_EQ(c.capture.fps, 30);
  EXPECT_EQ(c.send, "udp:127.0.0.1:9000");
  EXPECT_EQ(c.configDir, config::dataDir());
  EXPECT_EQ(c.ledMode, LedMode::Off);
  ASSERT_EQ(c.leds.size(), 4u);
  EXPECT_EQ(c.leds[0].signal, gpio::LedSignal::Tracking);
  EXPECT_EQ(c.leds[0].line, 17u);
  EXPECT_EQ(c.leds[0].chip, "gpiochip0");
  EXPECT_EQ(c.leds[3].signal, gpio::LedSignal::Error);
  EXPECT_EQ(c.leds[3].pattern, gpio::Pattern::Blink);
  // The file states the built-in defaults: loading it changes nothing else.
  const DeviceConfig d;
  EXPECT_EQ(c.chain.lostErrorRatio, d.chain.lostErrorRatio);
  EXPECT_EQ(c.chain.noFaceRelax, d.chain.noFaceRelax);
  EXPECT_EQ(c.chain.verifyEveryFrames, d.chain.verifyEveryFrames);
  EXPECT_EQ(c.chain.verify, d.chain.verify);
  EXPECT_EQ(c.chain.trackedTrees, d.chain.trackedTrees);
  EXPECT_EQ(c.chain.minFaceContrast, d.chain.minFaceContrast);
  EXPECT_EQ(c.reopenMinMs, d.reopenMinMs);
  EXPECT_EQ(c.reopenMaxMs, d.reopenMaxMs);
  EXPECT_EQ(c.landmarkModel, d.landmarkModel);
  EXPECT_EQ(c.cascade, d.cascade);
  EXPECT_EQ(c.chain.states, d.chain.states);
  EXPECT_EQ(c.chain.statesPrior, d.chain.statesPrior);
  EXPECT_EQ(c.chain.fit, d.chain.fit);
  EXPECT_EQ(c.neutralCalibrationSec, d.neutralCalibrationSec);
  EXPECT_EQ(c.stateModel, d.stateModel);
}

TEST(DeviceConfig, FrameTimeoutReachesTheCamera) {
  DeviceConfig c;
  EXPECT_EQ(c.capture.frameTimeoutMs, 2000);
  loadDeviceConfigText("[resilience]\nframe_timeout_ms = 500\n", "t.toml", c);
  // The capture options are what openFrameSource hands the V4L2 and libcamera
  // sources (V4l2Source.NoFrameInTimeIsReportedAsLost checks that they keep it).
  EXPECT_EQ(c.capture.frameTimeoutMs, 500);
}

TEST(DeviceConfig, PersonalStatesAndTheNeutralCalibration) {
  DeviceConfig c;
  loadDeviceConfigText(
      "[chain]\nstates = \"personal\"\nneutral_calibration_s = 1.5\n"
      "[models]\nstate_model = \"/tmp/m.bin\"\n",
      "t.toml", c);
  EXPECT_EQ(c.chain.states, StatesMode::Personal);
  EXPECT_DOUBLE_EQ(c.neutralCalibrationSec, 1.5);
  EXPECT_EQ(c.stateModel, "/tmp/m.bin");
  EXPECT_NE(loadError("[chain]\nneutral_calibration_s = -1\n").find("neutral_calibration_s"),
            std::string::npos);
  EXPECT_NE(loadError("[chain]\nstates = \"c4\"\n").find("personal, c3, c2, c1 or off"),
            std::string::npos);
  const char* argv[] = {"mien-device",           "--camera", "file:x.mp4", "--record", "o.jsonl",
                        "--neutral-calibration", "2",        "--states",   "c1"};
  const DeviceConfig f = parseDeviceArgs(9, argv);
  EXPECT_DOUBLE_EQ(f.neutralCalibrationSec, 2);
  EXPECT_EQ(f.chain.states, StatesMode::C1);
}

TEST(DeviceConfig, ReadsEverySection) {
  DeviceConfig c;
  loadDeviceConfigText(R"(
[camera]
source = "libcamera:1"
pixel_format = "NV12"
[link]
send = "serial:/dev/ttyS0@57600"
device_id = 7
key_file = "/etc/mien/link.key"
[chain]
focal_px = 600.5
verify_every_frames = 5
tracked_trees = 250
verify = "background"
states = "c2"
prior = "observed"
[leds]
mode = "console"
blink_ms = 400
[[leds.led]]
signal = "eye_closed_left"
line = 4
chip = "gpiochip1"
active_low = true
pattern = "blink"
)",
                       "t.toml", c);
  EXPECT_EQ(c.camera, "libcamera:1");
  EXPECT_EQ(c.capture.pixelFormat, "NV12");
  EXPECT_EQ(c.send, "serial:/dev/ttyS0@57600");
  EXPECT_EQ(c.deviceId, 7);
  EXPECT_EQ(c.keyFile, "/etc/mien/link.key");
  EXPECT_DOUBLE_EQ(c.chain.camera.focal, 600.5);
  EXPECT_EQ(c.chain.verifyEveryFrames, 5);
  EXPECT_EQ(c.chain.trackedTrees, 250);
  EXPECT_EQ(c.chain.verify, VerifyMode::Background);
  EXPECT_EQ(c.chain.states, StatesMode::C2);
  EXPECT_EQ(c.chain.statesPrior, states::StatePrior::Observed);
  EXPECT_EQ(c.ledMode, LedMode::Console);
  ASSERT_EQ(c.leds.size(), 1u);
  EXPECT_EQ(c.leds[0].signal, gpio::LedSignal::EyeClosedLeft);
  EXPECT_EQ(c.leds[0].name, "eye_closed_left");
  EXPECT_EQ(c.leds[0].chip, "gpiochip1");
  EXPECT_TRUE(c.leds[0].activeLow);
  EXPECT_EQ(c.leds[0].pattern, gpio::Pattern::Blink);
  EXPECT_EQ(c.leds[0].blinkMs, 400);
}

struct BadCase {
  const char* toml;
  const char* expected;  // must appear in the message
};

TEST(DeviceConfig, EveryBadValueNamesItsKey) {
  const BadCase cases[] = {
      {"[camera]\nwidth = 640.5", "t.toml: camera.width: must be a whole number"},
      {"[camera]\nwidth = 9000\nheight = 480", "camera.width: must be in [0, 8192], not 9000"},
      {"[camera]\nwidth = 640", "camera: width and height go together"},
      {"[camera]\nfps = -1", "camera.fps: must be in [0, 1000]"},
      {"[camera]\nfps = \"30\"", "camera.fps: must be a number"},
      {"[camera]\nsource = 3", "camera.source: must be a string"},
      {"[camera]\npixel_format = \"RGB\"", "camera.pixel_format: must be one of"},
      {"[link]\nsend = \"tcp:1.2.3.4:5\"", "link.send: "},
      {"[link]\ndevice_id = 70000", "link.device_id: must be in [0, 65535]"},
      {"[chain]\nlost_error_ratio = 0", "chain.lost_error_ratio: must be in"},
      {"[chain]\nno_face_relax = 1.5", "chain.no_face_relax: must be in [0, 1]"},
      {"[chain]\nverify_every_frames = 0", "chain.verify_every_frames: must be in"},
      {"[chain]\nverify = \"later\"",
       "chain.verify: must be auto, inline or background, not 'later'"},
      {"[chain]\ntracked_trees = -1", "chain.tracked_trees: must be in"},
      {"[chain]\nmin_face_contrast = true", "chain.min_face_contrast: must be a number"},
      {"[chain]\nprior = \"hmm\"", "chain.prior: must be filtered or observed, not 'hmm'"},
      {"[resilience]\nreopen_min_ms = 500\nreopen_max_ms = 100",
       "resilience.reopen_max_ms: must be >= reopen_min_ms"},
      {"[resilience]\nframe_timeout_ms = 1", "resilience.frame_timeout_ms: must be in"},
      {"[stats]\nenabled = 1", "stats.enabled: must be true or false"},
      {"[leds]\nmode = \"blinkenlights\"", "leds.mode: must be gpio, console or off"},
      {"[leds]\noptional = \"yes\"", "leds.optional: must be true or false"},
      {"[[leds.led]]\nline = 3", "leds.led[0].signal: is required"},
      {"[[leds.led]]\nsignal = \"eyes_closed\"\nline = 3",
       "leds.led[0].signal: unknown signal 'eyes_closed'"},
      {"[[leds.led]]\nsignal = \"tracking\"", "leds.led[0].line: is required"},
      {"[[leds.led]]\nsignal = \"tracking\"\nline = -1", "leds.led[0].line: must be in"},
      {"[[leds.led]]\nsignal = \"tracking\"\nline = 1\npattern = \"pulse\"",
       "leds.led[0].pattern: must be steady or blink"},
      {"[[leds.led]]\nsignal = \"tracking\"\nline = 1\n[[leds.led]]\nsignal = \"error\"\nline = 1",
       "leds.led[1].line: line 1 of gpiochip0 is already used"},
      {"[leds]\nled = 3", "leds.led: must be an array of tables"},
      {"camera = 3", "camera: must be a table"},
  };
  for (const BadCase& c : cases) {
    const std::string e = loadError(c.toml);
    EXPECT_NE(e.find(c.expected), std::string::npos) << c.toml << "\n -> " << e;
    EXPECT_EQ(e.find('\n'), std::string::npos) << e;
  }
}

TEST(DeviceConfig, UnknownKeysAreErrors) {
  EXPECT_NE(loadError("[camera]\nwidht = 640").find("t.toml: camera.widht: unknown key"),
            std::string::npos);
  EXPECT_NE(loadError("[camra]\nwidth = 640").find("t.toml: camra: unknown key"),
            std::string::npos);
  EXPECT_NE(loadError("[[leds.led]]\nsignal = \"tracking\"\nline = 1\ncolour = \"red\"")
                .find("leds.led[0].colour: unknown key"),
            std::string::npos);
  EXPECT_NE(loadError("top = 1").find("top: unknown key"), std::string::npos);
}

TEST(DeviceConfig, SyntaxErrorsGiveLineAndColumn) {
  const std::string e = loadError("[camera]\nwidth = = 3\n");
  EXPECT_EQ(e.rfind("t.toml:2:", 0), 0u) << e;
}

class DeviceArgs : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::path(MIEN_BINARY_DIR) / "test_config_device";
    std::filesystem::create_directories(dir_);
    // One file per test: ctest runs the tests as parallel processes, and a
    // shared file was truncated by one test's SetUp while another read it.
    file_ = (dir_ / (std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()) +
                     ".toml"))
                .string();
    std::ofstream(file_) << "[camera]\nsource = \"file:a.png\"\nfps = 15\n"
                            "[link]\nsend = \"udp:127.0.0.1:9\"\ndevice_id = 3\n"
                            "[stats]\nenabled = true\n";
  }
  DeviceConfig parse(std::vector<const char*> args) {
    args.insert(args.begin(), "mien-device");
    return parseDeviceArgs(int(args.size()), args.data());
  }
  std::string parseError(std::vector<const char*> args) {
    try {
      parse(std::move(args));
    } catch (const ConfigError& e) {
      return e.what();
    }
    return "";
  }
  std::filesystem::path dir_;
  std::string file_;
};

TEST_F(DeviceArgs, FlagsOverrideTheFileWhereverConfigStands) {
  const DeviceConfig c = parse({"--device-id", "9", "--config", file_.c_str(), "--fps", "25"});
  EXPECT_EQ(c.camera, "file:a.png");  // from the file
  EXPECT_EQ(c.send, "udp:127.0.0.1:9");
  EXPECT_EQ(c.deviceId, 9);  // the flag, though it came before --config
  EXPECT_EQ(c.capture.fps, 25);
  EXPECT_TRUE(c.stats);
  const DeviceConfig d = parse({"--config", file_.c_str(), "--camera", "/dev/video2", "--size",
                                "320x240", "--leds", "console", "--stats", "5", "--frames", "10"});
  EXPECT_EQ(d.camera, "/dev/video2");
  EXPECT_EQ(d.capture.width, 320);
  EXPECT_EQ(d.capture.height, 240);
  EXPECT_EQ(d.ledMode, LedMode::Console);
  EXPECT_EQ(d.statsEverySec, 5);
  EXPECT_EQ(d.frames, 10);
  EXPECT_EQ(d.chain.statesPrior, states::StatePrior::Filtered);  // the default
  EXPECT_EQ(parse({"--config", file_.c_str(), "--prior", "observed"}).chain.statesPrior,
            states::StatePrior::Observed);
}

TEST_F(DeviceArgs, BadFlagsAndMissingSettingsSayWhat) {
  EXPECT_NE(parseError({"--bogus"}).find("unknown argument '--bogus'"), std::string::npos);
  EXPECT_NE(parseError({"--record", "x"}).find("--camera is required"), std::string::npos);
  EXPECT_NE(parseError({"--camera", "file:x"}).find("nothing to do"), std::string::npos);
  EXPECT_NE(parseError({"--camera", "file:x", "--record", "x", "--size", "640"}).find("--size"),
            std::string::npos);
  EXPECT_NE(parseError({"--camera", "file:x", "--record", "x", "--leds", "disco"}).find("--leds"),
            std::string::npos);
  EXPECT_NE(parseError({"--camera", "file:x", "--record", "x", "--leds", "gpio"})
                .find("needs a [[leds.led]] map"),
            std::string::npos);
  EXPECT_NE(parseError({"--config", "/nonexistent.toml"}).find("cannot read config"),
            std::string::npos);
  EXPECT_NE(parseError({"--frames", "zero"}).find("--frames"), std::string::npos);
  EXPECT_NE(parseError({"--prior", "last"}).find("--prior: must be filtered or observed"),
            std::string::npos);
}

TEST(DeviceConfig, ADirectoryIsNotAConfigFile) {
  DeviceConfig c;
  const std::string dir = std::filesystem::temp_directory_path().string();
  try {
    loadDeviceConfigFile(dir, c);
    FAIL() << "a directory was accepted as a config";
  } catch (const ConfigError& e) {
    EXPECT_EQ(std::string(e.what()),
              "cannot read config " + dir + ": it is a directory, not a TOML file");
  }
}

}  // namespace
}  // namespace mien
