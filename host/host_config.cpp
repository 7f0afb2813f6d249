// Host config: TOML through the shared strict tables, flags over it.

#include "host_config.h"

#include <tuple>

#include "config/args.h"
#include "config/toml_table.h"

namespace mien::host {

const char* const kHostUsage =
    "usage: mien-host --listen LINK | --replay FILE [--record PATH] [options]\n"
    "  --config FILE       TOML settings (see config/mien-host.toml); flags override it\n"
    "  --listen LINK       udp:PORT, udp:BIND:PORT or serial:DEV[@BAUD]\n"
    "  --key FILE          accept only packets authenticated with this pre-shared key\n"
    "                      (mode 0600; mien-device --new-key FILE makes one)\n"
    "  --replay FILE       re-emit a recording (JSON lines) at its original timing\n"
    "  --speed S           replay speed factor, 0.001 to 1000 (default 1), or max: as fast as\n"
    "                      possible\n"
    "  --forward TARGET    repeatable: vmc[:HOST[:PORT]][?names=arkit|vrm][&device=N]\n"
    "                      (default port 39539), osf[:HOST[:PORT]][?device=N] (OpenSeeFace\n"
    "                      packets, default port 11573), csv:PATH[?device=N]; given here,\n"
    "                      they replace the config's forward.targets\n"
    "  --render-device ID  the device whose frames --render draws (default: the first seen)\n"
    "  --stats S           print each stream's rate and losses every S seconds\n"
    "  --latency           report the forwarding latency (frame in -> all sent) at exit\n"
    "  --record PATH       write one JSON line per received frame\n"
    "  --frames N          exit after N frames\n"
    "  --idle-exit S       exit when no packet came for S seconds (after the first)\n"
    "  --timeout S         exit after S seconds in all\n"
    "  --quiet             no summary on stderr\n"
    "  --render MODE       draw the avatar per frame: window, fullscreen (the window on the\n"
    "                      primary monitor), offscreen:DIR (PNG frames) or video:PATH (MJPG .avi)\n"
    "  --avatar PATH       a .glb or .vrm avatar (default: DATA/avatars/human.glb; DATA is\n"
    "                      $MIEN_DATA_DIR, PREFIX/share/mien installed, or the build's "
    "share/mien)\n"
    "  --side-by-side VID  put the camera's video VID left of the avatar (offscreen/video)\n"
    "  --mirror            the avatar acts as a mirror (your left eye closes its right one);\n"
    "                      by default it copies you side for side\n"
    "  --size WxH          avatar image size (default 640x480)\n"
    "  --video-fps F       frame rate written into video:PATH (default 30)\n";

namespace {

constexpr double kMaxSeconds = 1e7;

forward::ForwardSpec forwardTarget(const std::string& text, const std::string& where) {
  std::string error;
  auto spec = forward::parseForwardSpec(text, error);
  if (!spec) throw ConfigError(where + ": " + error);
  return *spec;
}

void checkRenderMode(const std::string& mode, const std::string& where) {
  if (mode.empty() || mode == "window" || mode == "fullscreen") return;
  if (mode.rfind("offscreen:", 0) == 0 && mode.size() > 10) return;
  if (mode.rfind("video:", 0) == 0 && mode.size() > 6) return;
  throw ConfigError(where + ": must be window, fullscreen, offscreen:DIR or video:PATH, not '" +
                    mode + "'");
}

void apply(const toml::table& root, const std::string& origin, HostConfig& c) {
  config::Table top(&root, "", origin);
  {
    config::Table t = top.sub("input");
    t.str("listen", c.listen);
    t.str("replay", c.replay);
    t.str("key_file", c.keyFile);
    if (const toml::node* n = t.node("speed")) {
      if (n->is_string() && n->as_string()->get() == "max") {
        c.speed = 0;
      } else if (!n->is_string()) {
        double speed = 1;
        t.number("speed", speed, 1e-3, 1000);
        c.speed = speed;
      } else {
        t.fail("speed", "must be a factor in [0.001, 1000] or \"max\"");
      }
    }
    if (!c.listen.empty() && !c.replay.empty()) t.fail("replay", "excludes input.listen");
    t.done();
  }
  {
    config::Table t = top.sub("record");
    t.str("path", c.record);
    t.done();
  }
  {
    config::Table t = top.sub("render");
    t.str("mode", c.renderMode);
    checkRenderMode(c.renderMode, origin + ": render.mode");
    std::string avatar;
    t.str("avatar", avatar);
    if (!avatar.empty()) c.avatar = avatar;
    t.str("side_by_side", c.sideBySide);
    t.boolean("mirror", c.mirror);
    t.integer("width", c.width, 16, 4096);
    t.integer("height", c.height, 16, 4096);
    t.number("video_fps", c.videoFps, 1, 999);
    t.integer("device", c.renderDevice, -1, 65535);
    t.done();
  }
  {
    config::Table t = top.sub("forward");
    std::vector<std::string> targets;
    const bool given = t.has("targets");
    t.strings("targets", targets);
    if (given) {
      c.forward.clear();
      for (std::size_t i = 0; i < targets.size(); ++i) {
        c.forward.push_back(
            forwardTarget(targets[i], origin + ": forward.targets[" + std::to_string(i) + "]"));
      }
    }
    t.done();
  }
  {
    config::Table t = top.sub("run");
    t.integer("frames", c.frames, -1, int64_t(1) << 40);
    if (c.frames == 0) t.fail("frames", "must be >= 1 (or -1: no limit)");
    t.number("idle_exit_s", c.idleExitSec, 0, kMaxSeconds);
    t.number("timeout_s", c.timeoutSec, 0, kMaxSeconds);
    t.number("stats_every_s", c.statsEverySec, 0, kMaxSeconds);
    t.boolean("latency", c.latency);
    t.boolean("quiet", c.quiet);
    t.done();
  }
  top.done();
}

}  // namespace

void loadHostConfigText(const std::string& text, const std::string& origin, HostConfig& config) {
  apply(config::parseToml(text, origin), origin, config);
}

void loadHostConfigFile(const std::string& path, HostConfig& config) {
  loadHostConfigText(config::readConfigFile(path), path, config);
}

HostConfig parseHostArgs(int argc, const char* const* argv) {
  HostConfig c;
  c.configFile = config::Args::find(argc, argv, "--config");
  if (!c.configFile.empty()) loadHostConfigFile(c.configFile, c);

  config::Args args(argc, argv, "mien-host");
  std::vector<forward::ForwardSpec> forward;
  bool forwardGiven = false;
  // A flag names an input: it replaces the file's, whichever kind it was.
  bool inputGiven = false;
  auto input = [&](std::string& which) {
    if (!inputGiven) c.listen.clear(), c.replay.clear();
    inputGiven = true;
    which = args.value();
  };
  while (args.next()) {
    if (args.is("--help") || args.is("-h")) {
      c.help = true;
      return c;
    } else if (args.is("--config")) {
      args.value();  // read above
    } else if (args.is("--listen")) {
      input(c.listen);
    } else if (args.is("--replay")) {
      input(c.replay);
    } else if (args.is("--key")) {
      c.keyFile = args.value();
    } else if (args.is("--speed")) {
      const std::string v = args.value();
      if (v == "max") {
        c.speed = 0;
      } else {
        try {
          c.speed = config::parseNumber("--speed", v, 1e-3, 1000);
        } catch (const ConfigError& e) {
          args.fail(std::string(e.what()) + " (or max)");
        }
      }
    } else if (args.is("--forward")) {
      try {
        forward.push_back(forwardTarget(args.value(), "--forward"));
      } catch (const ConfigError& e) {
        args.fail(e.what());
      }
      forwardGiven = true;
    } else if (args.is("--render-device")) {
      c.renderDevice = int(args.whole(0, 65535));
    } else if (args.is("--stats")) {
      c.statsEverySec = args.number(1e-3, kMaxSeconds);
    } else if (args.is("--latency")) {
      c.latency = true;
    } else if (args.is("--record")) {
      c.record = args.value();
    } else if (args.is("--frames")) {
      c.frames = args.whole(1, 1LL << 40);
    } else if (args.is("--idle-exit")) {
      c.idleExitSec = args.number(1e-3, kMaxSeconds);
    } else if (args.is("--timeout")) {
      c.timeoutSec = args.number(1e-3, kMaxSeconds);
    } else if (args.is("--quiet")) {
      c.quiet = true;
    } else if (args.is("--render")) {
      c.renderMode = args.value();
      try {
        checkRenderMode(c.renderMode, "--render");
      } catch (const ConfigError& e) {
        args.fail(e.what());
      }
    } else if (args.is("--avatar")) {
      c.avatar = args.value();
    } else if (args.is("--side-by-side")) {
      c.sideBySide = args.value();
    } else if (args.is("--mirror")) {
      c.mirror = true;
    } else if (args.is("--size")) {
      std::tie(c.width, c.height) = args.size(16, 4096);
    } else if (args.is("--video-fps")) {
      c.videoFps = args.number(1, 999);
    } else {
      args.fail("unknown argument '" + args.flag() + "'");
    }
  }
  if (forwardGiven) c.forward = forward;
  if (c.listen.empty() && c.replay.empty()) {
    args.fail("--listen is required (or --replay FILE, or [input] in the config)");
  }
  if (!c.listen.empty() && !c.replay.empty()) args.fail("--listen and --replay exclude each other");
  if (!c.sideBySide.empty()) {
    if (c.renderMode.empty()) args.fail("--side-by-side needs --render");
    if (c.renderMode == "window" || c.renderMode == "fullscreen") {
      args.fail("--side-by-side needs --render offscreen:DIR or video:PATH");
    }
  }
  return c;
}

}  // namespace mien::host
