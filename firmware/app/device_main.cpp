// mien-device: config -> frame source -> pipeline -> link. Reads frames from
// a camera or file, runs the core's pipeline (device_pipeline.h) and sends one
// wire packet per frame over UDP or serial, optionally recording JSON lines.
// A lost camera keeps the link alive with "no face" packets at the frame rate
// while the source reopens it with back-off (camera/reopening_source.h).

#include <time.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "camera/frame_source.h"
#include "camera/reopening_source.h"
#include "device_config.h"
#include "device_pipeline.h"
#include "device_stats.h"
#include "gpio/status_leds.h"
#include "link/link_spec.h"
#include "link/packet_link.h"
#include "wire/recorder.h"

namespace {

using Clock = std::chrono::steady_clock;

std::atomic<bool> gStop{false};
std::atomic<bool> gCalibrate{false};
void onSignal(int) {
  gStop = true;
}
void onCalibrate(int) {
  gCalibrate = true;
}

// SIGINT/SIGTERM without SA_RESTART, so that a blocking wait in a driver
// returns at once; SIGUSR1: "this is my neutral face".
void installSignals() {
  struct sigaction sa {};
  sa.sa_handler = onSignal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
  struct sigaction su {};
  su.sa_handler = onCalibrate;
  sigemptyset(&su.sa_mask);
  su.sa_flags = SA_RESTART;
  sigaction(SIGUSR1, &su, nullptr);
}

int64_t nowUs() {
  return std::chrono::duration_cast<std::chrono::microseconds>(Clock::now().time_since_epoch())
      .count();
}

uint64_t monotonicNowUs() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return uint64_t(ts.tv_sec) * 1000000u + uint64_t(ts.tv_nsec) / 1000u;
}

// Sleeps up to `us`, in slices, returning early on a stop request.
void sleepFor(int64_t us) {
  const int64_t until = nowUs() + us;
  while (!gStop && nowUs() < until)
    std::this_thread::sleep_for(
        std::chrono::microseconds(std::min<int64_t>(20000, until - nowUs())));
}

int fail(const std::string& what) {
  std::fprintf(stderr, "mien-device: %s\n", what.c_str());
  return 1;
}

// The status LEDs the config asks for: console, GPIO, or none (a board
// without its LEDs still runs when the config says they are optional).
struct Leds {
  std::vector<mien::gpio::LedSpec> specs;
  std::unique_ptr<mien::gpio::Indicator> indicator;
  std::unique_ptr<mien::gpio::LedController> controller;
};

bool openLeds(const mien::DeviceConfig& cfg, Leds& leds, std::string& error) {
  leds.specs = cfg.leds;
  if (cfg.ledMode == mien::LedMode::Console) {
    if (leds.specs.empty()) {
      for (auto s : {mien::gpio::LedSignal::Tracking, mien::gpio::LedSignal::NoFace,
                     mien::gpio::LedSignal::Streaming, mien::gpio::LedSignal::Error}) {
        mien::gpio::LedSpec spec;
        spec.signal = s;
        spec.name = mien::gpio::name(s);
        spec.line = unsigned(leds.specs.size());
        leds.specs.push_back(spec);
      }
    }
    // Blinking on a console is a line every half-period: show errors steady there.
    for (auto& s : leds.specs) s.pattern = mien::gpio::Pattern::Steady;
    leds.indicator = std::make_unique<mien::gpio::ConsoleIndicator>(leds.specs);
  } else if (cfg.ledMode == mien::LedMode::Gpio) {
    leds.indicator = mien::gpio::openGpiodIndicator(leds.specs, "mien-device", error);
    if (!leds.indicator) {
      if (!cfg.ledsOptional) return false;
      std::fprintf(stderr, "mien-device: running without LEDs: %s\n", error.c_str());
    }
  }
  if (leds.indicator)
    leds.controller = std::make_unique<mien::gpio::LedController>(leds.specs, *leds.indicator);
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  // Config.
  mien::DeviceConfig cfg;
  try {
    cfg = mien::parseDeviceArgs(argc, argv);
  } catch (const mien::ConfigError& e) {
    std::fprintf(stderr, "mien-device: %s\n", e.what());
    return 2;
  }
  if (cfg.help) {
    std::fputs(mien::kDeviceUsage, stdout);
    return 0;
  }
  if (cfg.listCameras) {
    const auto cams = mien::listCameras();
    if (cams.empty()) std::puts("no cameras found (no V4L2 capture node, no libcamera camera)");
    for (const auto& c : cams) std::puts(c.c_str());
    return 0;
  }

  std::string error;
  if (!cfg.newKeyFile.empty()) {
    if (!mien::link::writeNewPacketKey(cfg.newKeyFile, error)) return fail(error);
    std::printf(
        "wrote a new key to %s (mode 0600): give it to mien-device and mien-host"
        " with --key\n",
        cfg.newKeyFile.c_str());
    return 0;
  }
  // The link's key, checked before anything slow starts.
  mien::link::PacketKey key;
  if (!cfg.keyFile.empty() && !mien::link::loadPacketKey(cfg.keyFile, key, error)) {
    return fail(error);
  }

  // Source: the camera, reopened with back-off when it goes away.
  auto first = mien::openFrameSource(cfg.camera, cfg.capture, error);
  if (!first) return fail(error);
  mien::ReopeningSource source(
      std::move(first),
      [&cfg](std::string& e) { return mien::openFrameSource(cfg.camera, cfg.capture, e); },
      {cfg.reopenMinMs, cfg.reopenMaxMs}, nowUs,
      [&cfg](const std::string& line) {
        if (!cfg.quiet || line.rfind("camera lost", 0) == 0)
          std::fprintf(stderr, "mien-device: %s\n", line.c_str());
      });

  // Pipeline.
  std::unique_ptr<mien::DevicePipeline> chain;
  try {
    mien::ModelPaths paths = mien::ModelPaths::fromConfigDir(cfg.configDir);
    paths.landmarkModel = cfg.landmarkModel;
    paths.fixedLandmarkModel = cfg.fixedLandmarkModel;
    paths.cascade = cfg.cascade;
    if (!cfg.stateModel.empty()) paths.stateModel = cfg.stateModel;
    mien::ChainOptions options = cfg.chain;
    options.deviceId = cfg.deviceId;
    // Files and the emulated camera give the same packets on every run
    // (tests and recordings rely on it); a camera's frames never wait for
    // the detector's re-check.
    if (options.verify == mien::VerifyMode::Auto) {
      const bool reproducible =
          cfg.camera.rfind("file:", 0) == 0 || cfg.camera.rfind("synth:", 0) == 0;
      options.verify = reproducible ? mien::VerifyMode::Inline : mien::VerifyMode::Background;
    }
    chain = std::make_unique<mien::DevicePipeline>(paths, options);
  } catch (const std::exception& e) {
    return fail(e.what());
  }
  mien::pipeline::Pipeline& pipeline = chain->pipeline();

  // Link, recording and LEDs.
  std::unique_ptr<mien::link::PacketSender> sender;
  if (!cfg.send.empty()) {
    const auto spec = mien::link::parseLinkSpec(cfg.send, mien::link::LinkRole::Sender, error);
    if (spec) {
      sender = mien::link::makePacketSender(*spec, error, cfg.keyFile.empty() ? nullptr : &key);
    }
    if (!sender) return fail(error);
  }
  // One flushed line per frame: a kill -9 loses nothing that was sent.
  mien::wire::Recorder recorder;
  if (!cfg.record.empty() && !recorder.open(cfg.record, error)) return fail(error);
  bool recordFailed = false;
  std::string lastSendError;
  Leds leds;
  if (!openLeds(cfg, leds, error)) return fail(error);

  installSignals();
  if (!cfg.quiet) std::fprintf(stderr, "mien-device: %s\n", source.describe().c_str());

  mien::DeviceStats stats;
  uint32_t sequence = 0;
  const int64_t start = nowUs();
  int64_t nextStats = start + int64_t(cfg.statsEverySec * 1e6);
  mien::gpio::LedInputs ledIn;
  const double nominalFps = source.fps() > 0 ? source.fps() : 30;
  const int64_t framePeriodUs = int64_t(1e6 / nominalFps);
  // The neutral-face calibration: the configured seconds, or one second when
  // asked for by SIGUSR1 without a configured length.
  const int calibrationFrames = int(
      std::lround((cfg.neutralCalibrationSec > 0 ? cfg.neutralCalibrationSec : 1.0) * nominalFps));
  if (cfg.neutralCalibrationSec > 0) pipeline.calibrateNeutral(calibrationFrames);

  auto emit = [&](mien::AuFrame& out) {
    out.sequence = sequence++;
    const int64_t t = nowUs();
    const bool ok = !sender || sender->send(out);
    stats.sendUs.add(nowUs() - t);
    if (!ok) {
      ++stats.linkErrors;
      lastSendError = sender->lastError();
    }
    if (sender) {
      const std::string notice = sender->takeNotice();
      if (!notice.empty()) std::fprintf(stderr, "mien-device: %s\n", notice.c_str());
    }
    ledIn.streaming = sender && ok;
    if (!cfg.record.empty() && !recordFailed && !recorder.write(out)) {
      std::fprintf(stderr, "mien-device: %s\n", recorder.lastError().c_str());
      recordFailed = true;  // every write error is an error: stop, exit non-zero
      gStop = true;
    }
  };
  auto sync = [&] {
    stats.cameraLost = source.timesLost();
    stats.reopened = source.timesReopened();
    stats.dropped = source.droppedFrames();
    stats.detectorRuns = pipeline.detectorRuns();
    stats.templates = pipeline.templateStats();
  };

  while (!gStop && (cfg.frames < 0 || long(sequence) < cfg.frames)) {
    if (gCalibrate.exchange(false)) {
      pipeline.calibrateNeutral(calibrationFrames);
      if (!cfg.quiet) {
        std::fprintf(stderr, "mien-device: neutral face: the next %d frames with a face\n",
                     calibrationFrames);
      }
    }
    const int64_t t0 = nowUs();
    mien::Frame frame;
    const mien::FrameStatus st = source.next(frame);
    for (const std::string& w : source.takeWarnings()) {
      std::fprintf(stderr, "mien-device: warning: %s\n", w.c_str());
    }
    if (st == mien::FrameStatus::End) break;
    if (st == mien::FrameStatus::Error) {
      if (gStop) break;
      // The camera is lost: a "no face" packet every frame period keeps the
      // host's stream (and its sequence tracking) alive.
      mien::AuFrame out;
      out.deviceId = cfg.deviceId;
      out.captureTimeUs = source.lostTimeUs();
      emit(out);
      ++stats.noFacePackets;
      ledIn.status = mien::gpio::DeviceStatus::CameraLost;
      if (leds.controller) leds.controller->update(ledIn, (nowUs() - start) / 1000);
      sleepFor(framePeriodUs);
      continue;
    }
    ++stats.captured;
    stats.captureUs.add(nowUs() - t0);
    if (cfg.realtime && source.fps() > 0) {
      std::this_thread::sleep_until(Clock::time_point(std::chrono::microseconds(start)) +
                                    std::chrono::microseconds(frame.captureTimeUs));
    }
    const int64_t t1 = nowUs();
    mien::AuFrame out = chain->process(frame);
    stats.pipelineUs.add(nowUs() - t1);
    ++stats.processed;
    const mien::pipeline::StageTimes& t = pipeline.lastTimes();
    if (t.detectUs) stats.detectUs.add(t.detectUs);
    if (t.landmarksUs) stats.landmarksUs.add(t.landmarksUs);
    if (t.fitUs) stats.fitUs.add(t.fitUs);
    if (t.statesUs) stats.statesUs.add(t.statesUs);
    if (out.facePresent()) ++stats.faces;
    emit(out);
    // A camera's timestamp is when the driver had the frame; a file's frame
    // is "captured" when next() starts decoding it, or with --realtime when
    // it is due (decoded before, as a camera delivers a finished frame; a
    // decode that runs late counts, as a camera's queue would).
    if (source.monotonicTimestamps()) {
      stats.latencyUs.add(int64_t(monotonicNowUs() - frame.captureTimeUs));
    } else if (cfg.realtime && source.fps() > 0) {
      stats.latencyUs.add(nowUs() - (start + int64_t(frame.captureTimeUs)));
    } else {
      stats.latencyUs.add(nowUs() - t0);
    }
    const int64_t done = nowUs();
    ledIn.status =
        out.facePresent() ? mien::gpio::DeviceStatus::Tracking : mien::gpio::DeviceStatus::NoFace;
    if (sender && !ledIn.streaming) ledIn.status = mien::gpio::DeviceStatus::Error;
    ledIn.statesValid = out.flags & mien::frame_flags::kStatesValid;
    ledIn.states = out.states;
    if (leds.controller) leds.controller->update(ledIn, (done - start) / 1000);
    if (cfg.stats && cfg.statsEverySec > 0 && done >= nextStats) {
      sync();
      mien::printStats(stats, double(done - start) / 1e6, false);
      nextStats += int64_t(cfg.statsEverySec * 1e6);
    }
  }
  if (leds.controller) leds.controller->allOff();
  sync();
  if (!cfg.quiet) mien::printSummary(stats, sequence, gStop && !recordFailed);
  if (cfg.stats) mien::printStats(stats, double(nowUs() - start) / 1e6, true);
  if (recordFailed) return 1;
  if (stats.linkErrors > 0) {
    // Said even with --quiet: the stream has holes.
    std::fprintf(stderr, "mien-device: %llu of %u frames were not sent (last: %s)\n",
                 (unsigned long long)stats.linkErrors, sequence, lastSendError.c_str());
    return 3;
  }
  return 0;
}
