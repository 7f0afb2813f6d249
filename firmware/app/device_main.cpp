// mien-device: reads frames from a camera or file, runs the chain, and sends
// one wire packet per frame over UDP or serial, optionally recording JSON
// lines. Settings come from a TOML file and flags (device_config.h). When the
// camera fails mid-stream the device says so, keeps the link alive with
// "no face" packets at the frame rate, and reopens the camera with back-off.

#include <time.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "camera/frame_source.h"
#include "device_config.h"
#include "device_pipeline.h"
#include "gpio/status_leds.h"
#include "link/link_spec.h"
#include "link/packet_link.h"
#include "wire/recording.h"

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

// Without SA_RESTART, so that a blocking wait in a driver returns at once.
void installSignals() {
  struct sigaction sa {};
  sa.sa_handler = onSignal;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = 0;
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
  // SIGUSR1: "this is my neutral face" (the personal states' calibration).
  struct sigaction su {};
  su.sa_handler = onCalibrate;
  sigemptyset(&su.sa_mask);
  su.sa_flags = SA_RESTART;
  sigaction(SIGUSR1, &su, nullptr);
}

int64_t usSince(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration_cast<std::chrono::microseconds>(b - a).count();
}

uint64_t monotonicNowUs() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return uint64_t(ts.tv_sec) * 1000000u + uint64_t(ts.tv_nsec) / 1000u;
}

// The last kCapacity samples of one timing, allocated once at start-up so
// that recording a sample never allocates.
class Samples {
 public:
  static constexpr size_t kCapacity = 1 << 15;
  Samples() { v_.reserve(kCapacity); }
  void add(int64_t us) {
    if (v_.size() < kCapacity) {
      v_.push_back(us);
    } else {
      v_[next_++ % kCapacity] = us;
    }
  }
  size_t count() const { return v_.size(); }
  // Quantile in ms (0.5: median); 0 without samples. Allocates: reporting only.
  double quantileMs(double q) const {
    if (v_.empty()) return 0;
    std::vector<int64_t> s = v_;
    const size_t k = std::min(s.size() - 1, size_t(q * double(s.size() - 1) + 0.5));
    std::nth_element(s.begin(), s.begin() + ptrdiff_t(k), s.end());
    return double(s[k]) / 1000.0;
  }

 private:
  std::vector<int64_t> v_;
  size_t next_ = 0;
};

struct Stats {
  uint64_t captured = 0, processed = 0, faces = 0, linkErrors = 0;
  uint64_t droppedBefore = 0;  // dropped frames of sources since closed
  uint64_t cameraLost = 0, reopened = 0, noFacePackets = 0;
  Samples captureUs, detectUs, landmarksUs, statesUs, fitUs, sendUs, latencyUs;
};

// Resident memory from /proc, in MiB: current and peak.
void residentMiB(double& rss, double& peak) {
  rss = peak = 0;
  std::ifstream in("/proc/self/status");
  std::string key;
  while (in >> key) {
    double kb = 0;
    if (key == "VmRSS:" && in >> kb) rss = kb / 1024;
    if (key == "VmHWM:" && in >> kb) peak = kb / 1024;
    in.ignore(1 << 12, '\n');
  }
}

void printStats(const Stats& s, uint64_t dropped, uint64_t detectorRuns,
                const mien::states::TemplateStats& templates, double seconds, bool final) {
  double rss = 0, peak = 0;
  residentMiB(rss, peak);
  char latency[96] = "n/a (a --realtime file has no capture clock)";
  if (s.latencyUs.count()) {
    std::snprintf(latency, sizeof latency, "median %.2f ms, p99 %.2f ms",
                  s.latencyUs.quantileMs(0.5), s.latencyUs.quantileMs(0.99));
  }
  std::fprintf(stderr,
               "mien-device: stats %s %.1f s: frames captured %llu, processed %llu, dropped %llu; "
               "camera lost %llu times, reopened %llu, %llu no-face packets while lost\n",
               final ? "at exit after" : "after", seconds, (unsigned long long)s.captured,
               (unsigned long long)s.processed, (unsigned long long)dropped,
               (unsigned long long)s.cameraLost, (unsigned long long)s.reopened,
               (unsigned long long)s.noFacePackets);
  std::fprintf(stderr,
               "mien-device: stats median ms: capture %.2f, detect %.2f (detector ran %llu times), "
               "landmarks %.2f, states %.2f, fit %.2f, send %.3f; capture-to-send %s\n",
               s.captureUs.quantileMs(0.5), s.detectUs.quantileMs(0.5),
               (unsigned long long)detectorRuns, s.landmarksUs.quantileMs(0.5),
               s.statesUs.quantileMs(0.5), s.fitUs.quantileMs(0.5), s.sendUs.quantileMs(0.5),
               latency);
  std::fprintf(stderr,
               "mien-device: stats template hit rate %.1f %% (%llu hits, %llu misses; "
               "%llu re-checked, %llu refuted), link errors %llu, resident memory %.1f MiB "
               "(peak %.1f MiB)\n",
               100.0 * templates.hitRate(), (unsigned long long)templates.hits,
               (unsigned long long)templates.misses, (unsigned long long)templates.checked,
               (unsigned long long)templates.refuted, (unsigned long long)s.linkErrors, rss, peak);
}

// Sleeps up to `us`, in slices, returning early on a stop request.
void sleepFor(int64_t us) {
  const auto until = Clock::now() + std::chrono::microseconds(us);
  while (!gStop && Clock::now() < until) {
    std::this_thread::sleep_for(
        std::min(std::chrono::microseconds(20000),
                 std::chrono::duration_cast<std::chrono::microseconds>(until - Clock::now())));
  }
}

}  // namespace

int main(int argc, char** argv) {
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
  auto source = mien::openFrameSource(cfg.camera, cfg.capture, error);
  if (!source) {
    std::fprintf(stderr, "mien-device: %s\n", error.c_str());
    return 1;
  }
  std::unique_ptr<mien::link::PacketSender> sender;
  if (!cfg.send.empty()) {
    const auto spec = mien::link::parseLinkSpec(cfg.send, mien::link::LinkRole::Sender, error);
    if (spec) sender = mien::link::makePacketSender(*spec, error);
    if (!sender) {
      std::fprintf(stderr, "mien-device: %s\n", error.c_str());
      return 1;
    }
  }
  std::ofstream recordFile;
  if (!cfg.record.empty()) {
    recordFile.open(cfg.record, std::ios::trunc);
    if (!recordFile) {
      std::fprintf(stderr, "mien-device: cannot write %s\n", cfg.record.c_str());
      return 1;
    }
  }
  std::unique_ptr<mien::DevicePipeline> chain;
  try {
    mien::ModelPaths paths = mien::ModelPaths::fromConfigDir(cfg.configDir);
    paths.landmarkModel = cfg.landmarkModel;
    paths.fixedLandmarkModel = cfg.fixedLandmarkModel;
    paths.cascade = cfg.cascade;
    if (!cfg.stateModel.empty()) paths.stateModel = cfg.stateModel;
    mien::ChainOptions options = cfg.chain;
    options.deviceId = cfg.deviceId;
    chain = std::make_unique<mien::DevicePipeline>(paths, options);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "mien-device: %s\n", e.what());
    return 1;
  }

  // LEDs: console, GPIO, or none. A board without its LEDs still runs when
  // the config says they are optional.
  std::unique_ptr<mien::gpio::Indicator> indicator;
  std::vector<mien::gpio::LedSpec> ledSpecs = cfg.leds;
  if (cfg.ledMode == mien::LedMode::Console) {
    if (ledSpecs.empty()) {
      for (auto s : {mien::gpio::LedSignal::Tracking, mien::gpio::LedSignal::NoFace,
                     mien::gpio::LedSignal::Streaming, mien::gpio::LedSignal::Error}) {
        mien::gpio::LedSpec spec;
        spec.signal = s;
        spec.name = mien::gpio::name(s);
        spec.line = unsigned(ledSpecs.size());
        ledSpecs.push_back(spec);
      }
    }
    // Blinking on a console is a line every half-period: show errors steady there.
    for (auto& s : ledSpecs) s.pattern = mien::gpio::Pattern::Steady;
    indicator = std::make_unique<mien::gpio::ConsoleIndicator>(ledSpecs);
  } else if (cfg.ledMode == mien::LedMode::Gpio) {
    indicator = mien::gpio::openGpiodIndicator(ledSpecs, "mien-device", error);
    if (!indicator) {
      if (!cfg.ledsOptional) {
        std::fprintf(stderr, "mien-device: %s\n", error.c_str());
        return 1;
      }
      std::fprintf(stderr, "mien-device: running without LEDs: %s\n", error.c_str());
    }
  }
  std::unique_ptr<mien::gpio::LedController> leds;
  if (indicator) leds = std::make_unique<mien::gpio::LedController>(ledSpecs, *indicator);

  installSignals();
  if (!cfg.quiet) std::fprintf(stderr, "mien-device: %s\n", source->describe().c_str());

  Stats stats;
  uint32_t sequence = 0;
  std::string line;
  line.reserve(1024);
  const auto start = Clock::now();
  auto nextStats = start + std::chrono::duration_cast<Clock::duration>(
                               std::chrono::duration<double>(cfg.statsEverySec));
  mien::gpio::LedInputs ledIn;
  const double nominalFps = source->fps() > 0 ? source->fps() : 30;
  const int64_t framePeriodUs = int64_t(1e6 / nominalFps);
  // The neutral-face calibration: the configured seconds, or one second when
  // asked for by SIGUSR1 without a configured length.
  const int calibrationFrames = int(
      std::lround((cfg.neutralCalibrationSec > 0 ? cfg.neutralCalibrationSec : 1.0) * nominalFps));
  if (cfg.neutralCalibrationSec > 0) chain->pipeline().calibrateNeutral(calibrationFrames);
  uint64_t lastCaptureUs = 0;
  auto lastFrameAt = start;
  auto paceStart = start;
  int backoffMs = cfg.reopenMinMs;
  auto nextReopen = start;
  std::string lastReopenError;

  auto emit = [&](mien::AuFrame& out) {
    out.sequence = sequence++;
    const auto t = Clock::now();
    const bool ok = !sender || sender->send(out);
    stats.sendUs.add(usSince(t, Clock::now()));
    if (!ok) ++stats.linkErrors;
    ledIn.streaming = sender && ok;
    if (recordFile) {
      line.clear();
      mien::wire::appendJsonLine(out, line);
      recordFile << line;
    }
  };
  auto elapsedS = [&] { return double(usSince(start, Clock::now())) / 1e6; };

  while (!gStop && (cfg.frames < 0 || long(sequence) < cfg.frames)) {
    if (gCalibrate.exchange(false)) {
      chain->pipeline().calibrateNeutral(calibrationFrames);
      if (!cfg.quiet) {
        std::fprintf(stderr, "mien-device: neutral face: the next %d frames with a face\n",
                     calibrationFrames);
      }
    }
    if (!source) {
      // The camera is lost: a "no face" packet every frame period keeps the
      // host's stream (and its sequence tracking) alive.
      const auto now = Clock::now();
      if (now >= nextReopen) {
        source = mien::openFrameSource(cfg.camera, cfg.capture, error);
        if (source) {
          ++stats.reopened;
          paceStart = Clock::now();  // a reopened file starts again at time 0
          backoffMs = cfg.reopenMinMs;
          lastReopenError.clear();
          if (!cfg.quiet) {
            std::fprintf(stderr, "mien-device: camera back: %s\n", source->describe().c_str());
          }
          continue;
        }
        if (error != lastReopenError && !cfg.quiet) {
          std::fprintf(stderr, "mien-device: still no camera: %s (retrying, up to every %d ms)\n",
                       error.c_str(), cfg.reopenMaxMs);
        }
        lastReopenError = error;
        nextReopen = now + std::chrono::milliseconds(backoffMs);
        backoffMs = std::min(backoffMs * 2, cfg.reopenMaxMs);
      }
      mien::AuFrame out;
      out.deviceId = cfg.deviceId;
      out.captureTimeUs = lastCaptureUs + uint64_t(usSince(lastFrameAt, now));
      emit(out);
      ++stats.noFacePackets;
      ledIn.status = mien::gpio::DeviceStatus::CameraLost;
      if (leds) leds->update(ledIn, usSince(start, now) / 1000);
      sleepFor(framePeriodUs);
      continue;
    }

    const auto t0 = Clock::now();
    mien::Frame frame;
    const mien::FrameStatus st = source->next(frame);
    if (st == mien::FrameStatus::End) break;
    if (st == mien::FrameStatus::Error) {
      if (gStop) break;
      std::fprintf(stderr,
                   "mien-device: camera lost: %s; sending no-face packets, reopening with "
                   "back-off\n",
                   source->error().c_str());
      stats.droppedBefore += source->droppedFrames();
      source.reset();
      ++stats.cameraLost;
      backoffMs = cfg.reopenMinMs;
      nextReopen = Clock::now() + std::chrono::milliseconds(backoffMs);
      lastReopenError.clear();
      continue;
    }
    const auto t1 = Clock::now();
    ++stats.captured;
    stats.captureUs.add(usSince(t0, t1));
    if (cfg.realtime && source->fps() > 0) {
      std::this_thread::sleep_until(paceStart + std::chrono::microseconds(frame.captureTimeUs));
    }
    mien::AuFrame out = chain->process(frame);
    ++stats.processed;
    const mien::pipeline::StageTimes& t = chain->pipeline().lastTimes();
    if (t.detectUs) stats.detectUs.add(t.detectUs);
    if (t.landmarksUs) stats.landmarksUs.add(t.landmarksUs);
    if (t.fitUs) stats.fitUs.add(t.fitUs);
    if (t.statesUs) stats.statesUs.add(t.statesUs);
    if (out.facePresent()) ++stats.faces;
    emit(out);
    // A camera's timestamp is when the driver had the frame; a file's frame
    // is "captured" when next() starts decoding it.
    // (--realtime sleeps in between on a file: no latency sample then.)
    if (source->monotonicTimestamps()) {
      stats.latencyUs.add(int64_t(monotonicNowUs() - frame.captureTimeUs));
    } else if (!cfg.realtime) {
      stats.latencyUs.add(usSince(t0, Clock::now()));
    }
    lastCaptureUs = frame.captureTimeUs;
    lastFrameAt = Clock::now();

    ledIn.status =
        out.facePresent() ? mien::gpio::DeviceStatus::Tracking : mien::gpio::DeviceStatus::NoFace;
    if (sender && !ledIn.streaming) ledIn.status = mien::gpio::DeviceStatus::Error;
    ledIn.statesValid = out.flags & mien::frame_flags::kStatesValid;
    ledIn.states = out.states;
    if (leds) leds->update(ledIn, usSince(start, lastFrameAt) / 1000);

    if (cfg.stats && cfg.statsEverySec > 0 && lastFrameAt >= nextStats) {
      printStats(stats, stats.droppedBefore + source->droppedFrames(),
                 chain->pipeline().detectorRuns(), chain->pipeline().templateStats(), elapsedS(),
                 false);
      nextStats += std::chrono::duration_cast<Clock::duration>(
          std::chrono::duration<double>(cfg.statsEverySec));
    }
  }
  recordFile.flush();
  if (leds) leds->allOff();
  const uint64_t dropped = stats.droppedBefore + (source ? source->droppedFrames() : 0);
  if (!cfg.quiet) {
    std::fprintf(stderr,
                 "mien-device: %u frames, %llu with a face, detector ran %llu times, "
                 "%llu send failures; median ms: detect %.2f, landmarks %.2f, states %.2f, "
                 "fit %.2f%s\n",
                 sequence, (unsigned long long)stats.faces,
                 (unsigned long long)chain->pipeline().detectorRuns(),
                 (unsigned long long)stats.linkErrors, stats.detectUs.quantileMs(0.5),
                 stats.landmarksUs.quantileMs(0.5), stats.statesUs.quantileMs(0.5),
                 stats.fitUs.quantileMs(0.5), gStop ? " (stopped by signal)" : "");
  }
  if (cfg.stats) {
    printStats(stats, dropped, chain->pipeline().detectorRuns(), chain->pipeline().templateStats(),
               elapsedS(), true);
  }
  return 0;
}
