// Host config: the shipped file loads and states the defaults, every key is
// checked with a message naming it, unknown keys are refused, and flags
// override the file.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <vector>

#include "forward/forward_spec.h"
#include "host_config.h"

namespace mien::host {
namespace {

std::string loadError(const std::string& text) {
  HostConfig c;
  try {
    loadHostConfigText(text, "h.toml", c);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

HostConfig parse(std::vector<const char*> args) {
  args.insert(args.begin(), "mien-host");
  return parseHostArgs(int(args.size()), args.data());
}

std::string parseError(std::vector<const char*> args) {
  try {
    parse(std::move(args));
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

std::string writeTemp(const std::string& name, const std::string& text) {
  const auto path = std::filesystem::temp_directory_path() / name;
  std::ofstream(path) << text;
  return path.string();
}

TEST(HostConfig, ShippedFileLoadsAndStatesTheDefaults) {
  HostConfig c;
  loadHostConfigFile(std::string(MIEN_SOURCE_DIR) + "/config/mien-host.toml", c);
  const HostConfig d;
  EXPECT_EQ(c.listen, "udp:9000");
  EXPECT_EQ(c.replay, "");
  EXPECT_EQ(c.speed, d.speed);
  EXPECT_EQ(c.record, d.record);
  EXPECT_EQ(c.renderMode, d.renderMode);
  EXPECT_EQ(c.avatar, d.avatar);
  EXPECT_EQ(c.width, d.width);
  EXPECT_EQ(c.height, d.height);
  EXPECT_EQ(c.videoFps, d.videoFps);
  EXPECT_EQ(c.renderDevice, d.renderDevice);
  EXPECT_TRUE(c.forward.empty());
  EXPECT_EQ(c.frames, d.frames);
  EXPECT_EQ(c.idleExitSec, d.idleExitSec);
  EXPECT_EQ(c.timeoutSec, d.timeoutSec);
  EXPECT_EQ(c.statsEverySec, d.statsEverySec);
  EXPECT_EQ(c.latency, d.latency);
  EXPECT_EQ(c.quiet, d.quiet);
}

TEST(HostConfig, EveryTableIsRead) {
  HostConfig c;
  loadHostConfigText(
      "[input]\nreplay = \"r.jsonl\"\nspeed = \"max\"\nkey_file = \"k.key\"\n"
      "[record]\npath = \"out.jsonl\"\n"
      "[render]\nmode = \"video:a.avi\"\navatar = \"x.glb\"\nside_by_side = \"in.mp4\"\n"
      "width = 320\nheight = 240\nvideo_fps = 25\ndevice = 3\n"
      "[forward]\ntargets = [\"vmc\", \"csv:o.csv?device=2\", \"osf:10.0.0.2:1234\"]\n"
      "[run]\nframes = 90\nidle_exit_s = 2.5\ntimeout_s = 60\nstats_every_s = 5\n"
      "latency = true\nquiet = true\n",
      "h.toml", c);
  EXPECT_EQ(c.replay, "r.jsonl");
  EXPECT_EQ(c.speed, 0);
  EXPECT_EQ(c.keyFile, "k.key");
  EXPECT_EQ(c.record, "out.jsonl");
  EXPECT_EQ(c.renderMode, "video:a.avi");
  EXPECT_EQ(c.avatar, "x.glb");
  EXPECT_EQ(c.sideBySide, "in.mp4");
  EXPECT_EQ(c.width, 320);
  EXPECT_EQ(c.height, 240);
  EXPECT_EQ(c.videoFps, 25);
  EXPECT_EQ(c.renderDevice, 3);
  ASSERT_EQ(c.forward.size(), 3u);
  EXPECT_EQ(c.forward[0].kind, forward::ForwardKind::Vmc);
  EXPECT_EQ(c.forward[0].port, 39539);
  EXPECT_EQ(c.forward[1].kind, forward::ForwardKind::Csv);
  EXPECT_EQ(c.forward[1].path, "o.csv");
  ASSERT_TRUE(c.forward[1].device.has_value());
  EXPECT_EQ(*c.forward[1].device, 2);
  EXPECT_EQ(c.forward[2].kind, forward::ForwardKind::Osf);
  EXPECT_EQ(c.forward[2].host, "10.0.0.2");
  EXPECT_EQ(c.forward[2].port, 1234);
  EXPECT_EQ(c.frames, 90);
  EXPECT_EQ(c.idleExitSec, 2.5);
  EXPECT_EQ(c.timeoutSec, 60);
  EXPECT_EQ(c.statsEverySec, 5);
  EXPECT_TRUE(c.latency);
  EXPECT_TRUE(c.quiet);
}

TEST(HostConfig, UnknownKeysAreRefusedByName) {
  EXPECT_NE(loadError("[input]\nlisen = \"udp:9000\"").find("h.toml: input.lisen: unknown key"),
            std::string::npos);
  EXPECT_NE(loadError("[rendr]\nmode = \"window\"").find("h.toml: rendr: unknown key"),
            std::string::npos);
  EXPECT_NE(loadError("listen = \"udp:9000\"").find("h.toml: listen: unknown key"),
            std::string::npos);
}

TEST(HostConfig, BadValuesNameTheKey) {
  EXPECT_EQ(loadError("[render]\nwidth = 8"), "h.toml: render.width: must be in [16, 4096], not 8");
  EXPECT_EQ(loadError("[render]\nwidth = \"wide\""),
            "h.toml: render.width: must be a whole number");
  EXPECT_NE(loadError("[render]\nmode = \"screen\"").find("h.toml: render.mode: must be window"),
            std::string::npos);
  EXPECT_NE(loadError("[input]\nspeed = \"fast\"").find("h.toml: input.speed:"), std::string::npos);
  EXPECT_NE(loadError("[input]\nspeed = 0").find("h.toml: input.speed: must be in"),
            std::string::npos);
  EXPECT_NE(loadError("[forward]\ntargets = [\"vmc\", \"tcp:1\"]").find("forward.targets[1]:"),
            std::string::npos);
  EXPECT_EQ(loadError("[forward]\ntargets = \"vmc\""),
            "h.toml: forward.targets: must be an array of strings");
  EXPECT_NE(loadError("[run]\nframes = 0").find("h.toml: run.frames: must be >= 1"),
            std::string::npos);
  EXPECT_EQ(loadError("[run]\nlatency = 1"), "h.toml: run.latency: must be true or false");
  EXPECT_NE(loadError("[input]\nlisten = \"udp:1\"\nreplay = \"r\"").find("input.replay: excludes"),
            std::string::npos);
  EXPECT_EQ(loadError("[input\nlisten = 1").rfind("h.toml:1:", 0), 0u);
}

TEST(HostConfig, FlagsAlone) {
  const HostConfig c = parse({"--listen", "udp:9100", "--forward", "vmc", "--forward", "csv:a.csv",
                              "--size", "320x200", "--frames", "7", "--speed", "2"});
  EXPECT_EQ(c.listen, "udp:9100");
  ASSERT_EQ(c.forward.size(), 2u);
  EXPECT_EQ(c.forward[1].kind, forward::ForwardKind::Csv);
  EXPECT_EQ(c.width, 320);
  EXPECT_EQ(c.height, 200);
  EXPECT_EQ(c.frames, 7);
  EXPECT_EQ(c.speed, 2);
  EXPECT_TRUE(parse({"--help"}).help);
}

TEST(HostConfig, FlagsOverrideTheFile) {
  const std::string path = writeTemp(
      "mien_host_config_test.toml",
      "[input]\nlisten = \"udp:9000\"\n[forward]\ntargets = [\"vmc\"]\n[run]\nquiet = true\n"
      "frames = 10\n");
  const HostConfig fromFile = parse({"--config", path.c_str()});
  EXPECT_EQ(fromFile.listen, "udp:9000");
  EXPECT_EQ(fromFile.forward.size(), 1u);
  EXPECT_TRUE(fromFile.quiet);
  EXPECT_EQ(fromFile.frames, 10);

  // A --replay replaces the file's listen; --forward replaces its targets.
  const HostConfig c = parse({"--config", path.c_str(), "--replay", "r.jsonl", "--forward",
                              "csv:x.csv", "--forward", "osf", "--frames", "3"});
  EXPECT_EQ(c.listen, "");
  EXPECT_EQ(c.replay, "r.jsonl");
  ASSERT_EQ(c.forward.size(), 2u);
  EXPECT_EQ(c.forward[0].kind, forward::ForwardKind::Csv);
  EXPECT_EQ(c.forward[1].kind, forward::ForwardKind::Osf);
  EXPECT_EQ(c.frames, 3);
  EXPECT_TRUE(c.quiet);
  std::filesystem::remove(path);
}

TEST(HostConfig, BadFlagsGiveOneLineAndTheHelpPointer) {
  EXPECT_EQ(parseError({"--bogus"}),
            "unknown argument '--bogus'\n(run mien-host --help for usage)");
  EXPECT_EQ(parseError({}).rfind("--listen is required", 0), 0u);
  EXPECT_EQ(parseError({"--listen", "udp:1", "--replay", "r"}).rfind("--listen and --replay", 0),
            0u);
  EXPECT_EQ(parseError({"--listen", "udp:1", "--frames", "zero"})
                .rfind("--frames needs a whole number in [1, ", 0),
            0u);
  EXPECT_EQ(parseError({"--listen", "udp:1", "--size", "10x10"})
                .rfind("--size needs a whole number in [16, 4096], not '10'", 0),
            0u);
  EXPECT_EQ(parseError({"--listen", "udp:1", "--speed", "-1"}).rfind("--speed needs a number", 0),
            0u);
  EXPECT_NE(parseError({"--listen", "udp:1", "--forward", "tcp:1"}).find("--forward:"),
            std::string::npos);
  EXPECT_EQ(parseError({"--listen", "udp:1", "--render", "screen"}).rfind("--render: must be", 0),
            0u);
  EXPECT_EQ(parseError({"--listen", "udp:1", "--side-by-side", "v.mp4"}),
            "--side-by-side needs --render\n(run mien-host --help for usage)");
  EXPECT_EQ(parseError({"--listen", "udp:1", "--render", "window", "--side-by-side", "v.mp4"})
                .rfind("--side-by-side needs --render offscreen:DIR or video:PATH", 0),
            0u);
  EXPECT_EQ(parseError({"--listen", "udp:1", "--render", "fullscreen", "--side-by-side", "v.mp4"})
                .rfind("--side-by-side needs --render offscreen:DIR or video:PATH", 0),
            0u);
  EXPECT_EQ(parseError({"--listen"}), "--listen needs a value\n(run mien-host --help for usage)");
  EXPECT_EQ(parseError({"--config", "/no/such/host.toml"}),
            "cannot read config /no/such/host.toml");
}

// The kiosk's mode: the window on the primary monitor.
TEST(HostConfig, FullscreenIsARenderMode) {
  EXPECT_EQ(parse({"--listen", "udp:1", "--render", "fullscreen"}).renderMode, "fullscreen");
}

TEST(HostConfig, MirrorFromTheFileOrTheFlag) {
  HostConfig c;
  loadHostConfigText("[render]\nmirror = true\n", "h.toml", c);
  EXPECT_TRUE(c.mirror);
  EXPECT_FALSE(HostConfig{}.mirror);
  EXPECT_TRUE(parse({"--listen", "udp:9100", "--mirror"}).mirror);
  EXPECT_EQ(loadError("[render]\nmirror = 1"), "h.toml: render.mirror: must be true or false");
}

TEST(ForwardSpec, OsfTakesTheDevicesFrameSizeAndFocalLength) {
  std::string error;
  const auto s = forward::parseForwardSpec("osf:127.0.0.1:11573?size=1280x720&focal=900", error);
  ASSERT_TRUE(s) << error;
  EXPECT_EQ(s->camera.width, 1280);
  EXPECT_EQ(s->camera.height, 720);
  EXPECT_EQ(s->camera.focalPx(), 900.0);
  const auto d = forward::parseForwardSpec("osf", error);
  ASSERT_TRUE(d);
  EXPECT_EQ(d->camera.width, 640);
  EXPECT_EQ(d->camera.height, 480);
  EXPECT_EQ(d->camera.focalPx(), 640.0);  // the frame width, as the device's default
  for (const char* bad : {"osf?size=640", "osf?size=0x480", "osf?size=640x480x3", "osf?size=axb",
                          "osf?focal=-3", "osf?focal=", "vmc?size=640x480"}) {
    EXPECT_FALSE(forward::parseForwardSpec(bad, error)) << bad;
    EXPECT_EQ(error.rfind(std::string("--forward '") + bad + "': ", 0), 0u) << error;
  }
}

TEST(ForwardSpec, VmcTakesTheHeadsRestPositionAndMirror) {
  std::string error;
  const auto s = forward::parseForwardSpec("vmc?names=vrm&head=0,0.1,-0.01&mirror=1", error);
  ASSERT_TRUE(s) << error;
  EXPECT_EQ(s->vmc.names, forward::BlendNames::Vrm);
  EXPECT_FLOAT_EQ(s->vmc.headPosition[1], 0.1f);
  EXPECT_FLOAT_EQ(s->vmc.headPosition[2], -0.01f);
  EXPECT_TRUE(s->vmc.mirror);
  const auto d = forward::parseForwardSpec("vmc", error);
  ASSERT_TRUE(d);
  EXPECT_FALSE(d->vmc.mirror);
  EXPECT_FLOAT_EQ(d->vmc.headPosition[1], 0.06f);
  for (const char* bad : {"vmc?head=0,0.1", "vmc?head=0,0.1,0,1", "vmc?head=0,x,0",
                          "vmc?head=0,20,0", "vmc?head=0,,0", "vmc?mirror=yes", "osf?mirror=1"}) {
    EXPECT_FALSE(forward::parseForwardSpec(bad, error)) << bad;
  }
}

}  // namespace
}  // namespace mien::host
