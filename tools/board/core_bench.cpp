// mien-core-bench: the core's three per-frame stages (landmarks, states,
// fit) on a clip of grey frames, each stage repeated on its own, for
// instruction counts that need no board (docs/board.md, "Instructions per
// frame"). It links the core only, so the aarch64 cross build has it too;
// tools/board/instruction_budget.py runs it under callgrind (x86-64) and
// qemu-aarch64 with an instruction-counting plugin, twice with different
// --repeat, and divides the difference by the extra frames: what is left is
// the stage alone, without start-up and model loading.
//
//   mien-core-bench --clip DIR --landmark-model FILE --config-dir DIR
//                   [--stage landmarks|states|fit|all] [--repeat R]
//                   [--states personal|c3|c2|c1] [--fit direct|state-aware]
//   mien-core-bench --synthetic N [--stage ...] [--repeat R]
//
// DIR holds frame_NNNNN.pgm (8-bit grey, P5; mien-make-sequence --pgm) and
// landmarks.txt (the first frame's 68 landmarks, raw Q15_16 "index x0 y0 ...",
// mien-record-landmarks), from which tracking starts. --synthetic runs N
// generated frames with the core's synthetic landmark model instead (no
// files; a smoke test of the tool, not a face).
//
// Every pass starts each stage afresh (the tracker from the first frame's
// landmarks, the states and the fit reset), so every pass must give the same
// outputs: their checksum is printed, and a pass that differs from the first
// is an error (exit 1). The checksum of the same clip is the same on every
// architecture (the core is bit-identical).

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "fit/candide_model.h"
#include "fit/face_fitter.h"
#include "fit/fit_model.h"
#include "pipeline/pipeline.h"
#include "pipeline/stages.h"
#include "reference/recorded_landmarks.h"
#include "states/state_model.h"
#include "states/state_recogniser.h"
#include "track/landmark_model.h"
#include "track/landmark_tracker.h"
#include "track/synthetic_model.h"

namespace {

using namespace mien;

[[noreturn]] void fail(const std::string& what) {
  std::fprintf(stderr, "mien-core-bench: %s\n", what.c_str());
  std::exit(2);
}

struct Frame {
  std::vector<uint8_t> pixels;
  int width = 0, height = 0;
  GreyView view() const { return {pixels.data(), width, height, width}; }
};

// An 8-bit binary PGM (P5), comments allowed in the header.
Frame readPgm(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) fail("cannot open " + path);
  std::string magic;
  in >> magic;
  auto number = [&]() {
    while (in >> std::ws && in.peek() == '#') in.ignore(1 << 20, '\n');
    long v = -1;
    in >> v;
    return v;
  };
  const long w = number(), h = number(), maxval = number();
  if (magic != "P5" || w < 16 || h < 16 || w > 8192 || h > 8192 || maxval != 255) {
    fail(path + ": not an 8-bit binary PGM (P5) of 16..8192 px");
  }
  in.get();  // the single whitespace after maxval
  Frame f;
  f.width = int(w);
  f.height = int(h);
  f.pixels.resize(size_t(w) * size_t(h));
  if (!in.read(reinterpret_cast<char*>(f.pixels.data()), std::streamsize(f.pixels.size()))) {
    fail(path + ": cut short");
  }
  return f;
}

std::vector<Frame> readClip(const std::string& dir) {
  std::vector<std::string> names;
  std::error_code ec;
  for (const auto& e : std::filesystem::directory_iterator(dir, ec)) {
    const std::string n = e.path().filename().string();
    if (n.rfind("frame_", 0) == 0 && e.path().extension() == ".pgm") names.push_back(n);
  }
  if (ec) fail("cannot list " + dir + ": " + ec.message());
  if (names.empty()) fail(dir + ": no frame_*.pgm (mien-make-sequence --pgm makes them)");
  std::sort(names.begin(), names.end());
  std::vector<Frame> frames;
  for (const auto& n : names) frames.push_back(readPgm(dir + "/" + n));
  return frames;
}

// Deterministic frames for --synthetic: a smooth pattern that moves.
std::vector<Frame> syntheticClip(int n) {
  std::vector<Frame> frames{size_t(n)};
  for (int k = 0; k < n; ++k) {
    Frame& f = frames[size_t(k)];
    f.width = 320;
    f.height = 240;
    f.pixels.resize(size_t(f.width) * f.height);
    for (int y = 0; y < f.height; ++y) {
      for (int x = 0; x < f.width; ++x) {
        f.pixels[size_t(y) * f.width + x] = uint8_t((x * 7 + y * 3 + k * 5 + (x * y >> 6)) & 0xFF);
      }
    }
  }
  return frames;
}

// FNV-1a over the raw integers of the outputs.
struct Checksum {
  uint64_t h = 0xcbf29ce484222325ull;
  void add(int64_t v) {
    for (int i = 0; i < 8; ++i) {
      h ^= uint8_t(uint64_t(v) >> (8 * i));
      h *= 0x100000001b3ull;
    }
  }
};

int64_t nowNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

struct Options {
  std::string clip, landmarkModel, configDir, stage = "all";
  int synthetic = 0, repeat = 1;
  states::StateMode states = states::StateMode::Personal;
  fit::FitMode fit = fit::FitMode::Direct;
};

Options parseArgs(int argc, char** argv) {
  Options o;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) fail(a + " needs a value");
      return argv[++i];
    };
    if (a == "--clip") {
      o.clip = value();
    } else if (a == "--landmark-model") {
      o.landmarkModel = value();
    } else if (a == "--config-dir") {
      o.configDir = value();
    } else if (a == "--stage") {
      o.stage = value();
      if (o.stage != "landmarks" && o.stage != "states" && o.stage != "fit" && o.stage != "all") {
        fail("--stage must be landmarks, states, fit or all");
      }
    } else if (a == "--repeat") {
      o.repeat = std::atoi(value().c_str());
      if (o.repeat < 1 || o.repeat > 1000) fail("--repeat must be 1..1000");
    } else if (a == "--synthetic") {
      o.synthetic = std::atoi(value().c_str());
      if (o.synthetic < 2 || o.synthetic > 10000) fail("--synthetic must be 2..10000 frames");
    } else if (a == "--states") {
      const std::string v = value();
      o.states = v == "personal" ? states::StateMode::Personal
                 : v == "c3"     ? states::StateMode::Templates
                 : v == "c2"     ? states::StateMode::Prior
                 : v == "c1"     ? states::StateMode::Classifiers
                                 : (fail("--states must be personal, c3, c2 or c1"),
                                states::StateMode::Personal);
    } else if (a == "--fit") {
      const std::string v = value();
      if (v != "direct" && v != "state-aware") fail("--fit must be direct or state-aware");
      o.fit = v == "direct" ? fit::FitMode::Direct : fit::FitMode::StateAware;
    } else {
      fail("unknown argument '" + a + "'");
    }
  }
  if (o.synthetic == 0 && (o.clip.empty() || o.landmarkModel.empty() || o.configDir.empty())) {
    fail("give --clip DIR --landmark-model FILE --config-dir DIR, or --synthetic N");
  }
  return o;
}

}  // namespace

int main(int argc, char** argv) {
  const Options o = parseArgs(argc, argv);
  try {
    // Everything is loaded and allocated before the first pass.
    const std::vector<Frame> frames = o.synthetic ? syntheticClip(o.synthetic) : readClip(o.clip);
    track::LandmarkModel model = o.synthetic ? track::makeSyntheticModel(7, 15, 500, 500, 4)
                                             : track::loadLandmarkModel(o.landmarkModel);
    track::LandmarkTracker tracker(std::move(model));
    pipeline::TrackerStage landmarks(tracker);
    Landmarks68 first{};
    if (o.synthetic) {
      // The synthetic model's mean shape in a box in the middle of the frame.
      const PixelBox box{100, 60, 220, 180};
      first = tracker.start(frames[0].view(), box).landmarks;
    } else {
      // mien-record-landmarks' file: the first frame's landmarks.
      const std::string path = o.clip + "/landmarks.txt";
      const auto recorded = testing::readRecordedLandmarks(path);
      if (recorded.empty()) fail(path + ": no line with 68 points");
      first = recorded.front();
    }

    std::optional<states::StateRecogniser> recogniser;
    std::optional<fit::CandideModel> candide;
    std::optional<fit::FitModel> fitModel;
    std::optional<fit::FaceFitter> fitter;
    std::optional<pipeline::FitterStage> fitStage;
    const bool withStatesAndFit = !o.synthetic;
    if (withStatesAndFit) {
      const std::string dir = o.configDir;
      states::StateOptions so;
      so.mode = o.states;
      recogniser.emplace(states::loadStateModel(dir + "/states/state_model.bin"), so);
      candide = fit::parseCandide(fit::readTextFile(dir + "/candide3.wfm"), dir + "/candide3.wfm");
      const fit::AuBasis aus = fit::buildAuBasis(
          *candide, fit::readTextFile(dir + "/candide3_aus.txt"), dir + "/candide3_aus.txt");
      const auto map =
          fit::parseLandmarkMap(*candide, fit::readTextFile(dir + "/candide3_landmarks.txt"),
                                dir + "/candide3_landmarks.txt");
      fitModel = fit::buildFitModel(*candide, aus, map);
      fit::FitterConfig config;
      config.mode = o.fit;
      fitter.emplace(*fitModel, config);
      fitStage.emplace(*fitter, pipeline::CameraOptions{});
    }

    const size_t n = frames.size();
    std::vector<pipeline::LandmarkResult> tracked(n);
    std::vector<states::StateOutput> stateOut(n);
    std::vector<pipeline::FitOutput> fitOut(n);
    const states::ProbQ sure = pipeline::PipelineOptions{}.minStateProbability;

    auto runLandmarks = [&](Checksum& c) {
      tracker.continueFrom(first);
      for (size_t i = 0; i < n; ++i) {
        tracked[i] = landmarks.track(frames[i].view());
        c.add(tracked[i].found);
        for (const auto& p : tracked[i].landmarks) c.add(p.x.raw()), c.add(p.y.raw());
      }
    };
    auto runStates = [&](Checksum& c) {
      recogniser->forgetPerson();
      for (size_t i = 0; i < n; ++i) {
        stateOut[i] = recogniser->process(frames[i].view(), tracked[i].landmarks);
        c.add(stateOut[i].validMask);
        for (const auto& probs : stateOut[i].probs) {
          for (const auto& p : probs) c.add(p.raw());
        }
      }
    };
    auto runFit = [&](Checksum& c) {
      fitStage->reset();
      for (size_t i = 0; i < n; ++i) {
        const states::StateOutput& so = stateOut[i];
        fitOut[i] = fitStage->fit(tracked[i].landmarks, tracked[i].box, frames[i].width,
                                  frames[i].height, so.states, so.sureMask(sure));
        c.add(fitOut[i].ok);
        for (const auto& a : fitOut[i].au) c.add(a.raw());
        c.add(fitOut[i].pose.rx.raw());
        c.add(fitOut[i].pose.ry.raw());
        c.add(fitOut[i].pose.rz.raw());
        c.add(fitOut[i].pose.tz.raw());
      }
    };

    // Pass 0 makes every stage's input; the counted passes then repeat only
    // the stage asked for (all three for "all").
    Checksum c0;
    runLandmarks(c0);
    if (withStatesAndFit) {
      runStates(c0);
      runFit(c0);
    }
    const bool doLandmarks = o.stage == "landmarks" || o.stage == "all";
    const bool doStates = withStatesAndFit && (o.stage == "states" || o.stage == "all");
    const bool doFit = withStatesAndFit && (o.stage == "fit" || o.stage == "all");
    std::vector<double> usPerFrame;
    uint64_t firstSum = 0;
    for (int pass = 0; pass < o.repeat; ++pass) {
      Checksum c;
      const int64_t t0 = nowNs();
      if (doLandmarks) runLandmarks(c);
      if (doStates) runStates(c);
      if (doFit) runFit(c);
      usPerFrame.push_back(double(nowNs() - t0) / 1e3 / double(n));
      if (pass == 0) {
        firstSum = c.h;
      } else if (c.h != firstSum) {
        std::fprintf(stderr,
                     "mien-core-bench: pass %d gave other outputs than pass 1 (%016llx, %016llx)\n",
                     pass + 1, (unsigned long long)c.h, (unsigned long long)firstSum);
        return 1;
      }
    }
    std::sort(usPerFrame.begin(), usPerFrame.end());
    size_t faces = 0;
    for (const auto& t : tracked) faces += t.found;
    std::printf(
        "stage %s: %zu frames (%zu with a face) x %d passes, checksum %016llx, all stages %016llx, "
        "median %.1f us per frame\n",
        o.stage.c_str(), n, faces, o.repeat, (unsigned long long)firstSum, (unsigned long long)c0.h,
        usPerFrame[usPerFrame.size() / 2]);
    return 0;
  } catch (const std::exception& e) {
    fail(e.what());
  }
}
