// Landmarks per frame: the fixed-point core predictor against dlib's float
// predictor, on the same frames and boxes (the astronaut photo and, when
// present, frames of ../shared/data/videos, boxes from tracking them).
//
//   bench_landmarks                      Google Benchmark runs, then the
//                                        median dlib/fixed and fixed/fixed-on-
//                                        huge-pages ratios of 9 interleaved
//                                        rounds
//   bench_landmarks --callgrind=fixed|dlib   N frames with callgrind
//     instrumentation on only around the predictions; run as
//     valgrind --tool=callgrind --instr-atstart=no build/.../bench_landmarks --callgrind=fixed
#include <benchmark/benchmark.h>
#include <valgrind/callgrind.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>
#include <string>
#include <vector>

#include "huge_page_memory.h"
#include "reference/dlib_landmarks.h"
#include "face_detector.h"
#include "device_pipeline.h"
#include "track/landmark_tracker.h"

namespace {

using namespace mien;

struct Sample {
  cv::Mat grey;
  PixelBox box;
};

struct Fixture {
  std::vector<Sample> samples;
  std::unique_ptr<reference::DlibLandmarks> dlib;
  std::unique_ptr<track::ErtPredictor> fixed;
  // The same model with its leaves on transparent huge pages, as mien-device
  // loads it (firmware/app/huge_page_memory.h).
  std::unique_ptr<track::ErtPredictor> fixedHuge;
};

GreyView viewOf(const cv::Mat& m) {
  return {m.data, m.cols, m.rows, int(m.step[0])};
}

reference::FaceBox faceBox(const PixelBox& b) {
  // DlibLandmarks::predict rounds this back to exactly b.
  return {float(b.left), float(b.top), float(b.width()), float(b.height())};
}

PixelBox pixelBox(const reference::FaceBox& b) {
  return {int32_t(std::lround(b.x)), int32_t(std::lround(b.y)),
          int32_t(std::lround(b.x + b.width)) - 1, int32_t(std::lround(b.y + b.height)) - 1};
}

Fixture& fixture() {
  static Fixture f = [] {
    Fixture f;
    const ModelPaths paths;
    f.dlib = std::make_unique<reference::DlibLandmarks>(paths.landmarkModel);
    track::LandmarkTracker tracker(track::loadLandmarkModel(paths.fixedLandmarkModel));
    CascadeDetector detector(paths.cascade);
    auto add = [&](const cv::Mat& grey) {
      track::TrackResult r = tracker.track(viewOf(grey));
      if (!r.found) {
        const auto box = detector.detect(viewOf(grey));
        if (box) r = tracker.start(viewOf(grey), pixelBox(*box));
      }
      if (r.found) f.samples.push_back({grey.clone(), r.box});
    };
    add(cv::imread(std::string(MIEN_SOURCE_DIR) + "/config/samples/astronaut.png",
                   cv::IMREAD_GRAYSCALE));
    const std::string dir = std::string(MIEN_SHARED_DATA) + "/videos";
    std::vector<std::string> clips;
    if (std::filesystem::is_directory(dir))
      for (const auto& e : std::filesystem::directory_iterator(dir))
        if (e.path().extension() == ".mp4") clips.push_back(e.path().string());
    std::sort(clips.begin(), clips.end());
    for (const auto& clip : clips) {
      cv::VideoCapture cap(clip);
      cv::Mat bgr, grey;
      tracker.reset();
      for (int k = 0; k < 20 && cap.read(bgr); ++k) {
        cv::cvtColor(bgr, grey, cv::COLOR_BGR2GRAY);
        add(grey);
      }
    }
    f.fixed =
        std::make_unique<track::ErtPredictor>(track::loadLandmarkModel(paths.fixedLandmarkModel));
    f.fixedHuge = std::make_unique<track::ErtPredictor>(
        track::loadLandmarkModel(paths.fixedLandmarkModel, hugePageMemory()));
    std::printf("bench_landmarks: %zu frames with boxes (astronaut + %zu clips); huge pages %s\n",
                f.samples.size(), clips.size(),
                hugePageMemory()->lastAdviceTaken() ? "advised" : "refused (normal pages)");
    return f;
  }();
  return f;
}

void runDlib(const Sample& s) {
  benchmark::DoNotOptimize(fixture().dlib->predict(viewOf(s.grey), faceBox(s.box)));
}
void runFixed(const Sample& s) {
  Landmarks68 out;
  fixture().fixed->predict(viewOf(s.grey), s.box, out);
  benchmark::DoNotOptimize(out);
}
void runFixedHuge(const Sample& s) {
  Landmarks68 out;
  fixture().fixedHuge->predict(viewOf(s.grey), s.box, out);
  benchmark::DoNotOptimize(out);
}

void BM_DlibLandmarks(benchmark::State& state) {
  const auto& samples = fixture().samples;
  size_t i = 0;
  for (auto _ : state) runDlib(samples[i++ % samples.size()]);
  state.SetItemsProcessed(state.iterations());
}
void BM_FixedLandmarks(benchmark::State& state) {
  const auto& samples = fixture().samples;
  size_t i = 0;
  for (auto _ : state) runFixed(samples[i++ % samples.size()]);
  state.SetItemsProcessed(state.iterations());
}
void BM_FixedLandmarksHugePages(benchmark::State& state) {
  const auto& samples = fixture().samples;
  size_t i = 0;
  for (auto _ : state) runFixedHuge(samples[i++ % samples.size()]);
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_DlibLandmarks)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_FixedLandmarks)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_FixedLandmarksHugePages)->Unit(benchmark::kMicrosecond);

double secondsFor(void (*run)(const Sample&)) {
  const auto t0 = std::chrono::steady_clock::now();
  for (const auto& s : fixture().samples) run(s);
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace

int main(int argc, char** argv) {
  for (int i = 1; i < argc; ++i) {
    if (std::strncmp(argv[i], "--callgrind=", 12) == 0) {
      const bool dlib = std::strcmp(argv[i] + 12, "dlib") == 0;
      const auto& samples = fixture().samples;
      const size_t n = std::min<size_t>(samples.size(), 40);
      CALLGRIND_START_INSTRUMENTATION;
      for (size_t k = 0; k < n; ++k) dlib ? runDlib(samples[k]) : runFixed(samples[k]);
      CALLGRIND_STOP_INSTRUMENTATION;
      std::printf("callgrind: %zu frames of %s; divide the Ir total by %zu\n", n,
                  dlib ? "dlib" : "fixed", n);
      return 0;
    }
  }
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  // Side by side in one run: rounds alternate so both see the same machine state.
  std::vector<double> ratios, hugeRatios, dlibMs, fixedMs, hugeMs;
  const double frames = double(fixture().samples.size());
  for (int round = 0; round < 9; ++round) {
    // The two fixed variants swap order every round: neither always runs on
    // the caches the other left.
    const double d = secondsFor(runDlib);
    double f = 0, h = 0;
    if (round % 2 == 0) {
      f = secondsFor(runFixed);
      h = secondsFor(runFixedHuge);
    } else {
      h = secondsFor(runFixedHuge);
      f = secondsFor(runFixed);
    }
    ratios.push_back(d / f);
    hugeRatios.push_back(f / h);
    dlibMs.push_back(1e3 * d / frames);
    fixedMs.push_back(1e3 * f / frames);
    hugeMs.push_back(1e3 * h / frames);
  }
  auto median = [](std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v[v.size() / 2];
  };
  std::printf(
      "per frame, median of 9 rounds over %.0f frames: dlib %.3f ms, fixed %.3f ms, "
      "fixed on huge pages %.3f ms, dlib/fixed ratio %.2f, fixed/huge-pages ratio %.2f\n",
      frames, median(dlibMs), median(fixedMs), median(hugeMs), median(ratios), median(hugeRatios));
  benchmark::Shutdown();
  return 0;
}
