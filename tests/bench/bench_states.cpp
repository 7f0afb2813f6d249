// The face-state stage (firmware/core/states) on the astronaut photo with
// dlib's landmarks and the committed model: the whole stage per frame in
// C1 / C2 / C3 and the person-relative stage, and its kernels. Speed only;
// nothing is asserted.
//   build/release/tests/bench/bench_states

#include <benchmark/benchmark.h>

#include <opencv2/imgcodecs.hpp>

#include <cstdio>
#include <optional>
#include <string>

#include "reference/dlib_landmarks.h"
#include "face_detector.h"
#include "device_pipeline.h"
#include "states/state_recogniser.h"

namespace {

using namespace mien;
using namespace mien::states;

struct Scene {
  cv::Mat grey;
  Landmarks68 landmarks{};
  std::optional<StateModel> model;
};

const Scene& scene() {
  static const Scene s = [] {
    Scene sc;
    sc.grey = cv::imread(std::string(MIEN_SOURCE_DIR) + "/config/samples/astronaut.png",
                         cv::IMREAD_GRAYSCALE);
    const ModelPaths paths;
    const GreyView v{sc.grey.data, sc.grey.cols, sc.grey.rows, int(sc.grey.step)};
    CascadeDetector detector(paths.cascade);
    reference::DlibLandmarks dlib(paths.landmarkModel);
    reference::Landmarks lm = dlib.predict(v, *detector.detect(v));
    lm = dlib.predict(v, dlib.boxFromLandmarks(lm));
    for (int i = 0; i < kLandmarks; ++i) {
      sc.landmarks[i] = {fixed::Q15_16(double(lm[i].x)), fixed::Q15_16(double(lm[i].y))};
    }
    sc.model = loadStateModel(std::string(MIEN_SOURCE_DIR) + "/config/states/state_model.bin");
    return sc;
  }();
  return s;
}

GreyView view() {
  const cv::Mat& g = scene().grey;
  return {g.data, g.cols, g.rows, int(g.step)};
}

void stage(benchmark::State& state, StateMode mode) {
  StateRecogniser rec(*scene().model, StateOptions{mode});
  Landmarks68 lm = scene().landmarks;
  int64_t frame = 0;
  for (auto _ : state) {
    // Half a pixel of landmark jitter per frame, as tracking gives.
    lm[0].x = fixed::Q15_16::fromRaw(scene().landmarks[0].x.raw() + (frame++ & 1) * 32768);
    benchmark::DoNotOptimize(rec.process(view(), lm));
  }
  state.counters["template_hit_rate"] = rec.templateStats().hitRate();
}

void BM_StageC1(benchmark::State& s) {
  stage(s, StateMode::Classifiers);
}
void BM_StageC2(benchmark::State& s) {
  stage(s, StateMode::Prior);
}
void BM_StageC3(benchmark::State& s) {
  stage(s, StateMode::Templates);
}
void BM_StagePersonal(benchmark::State& s) {
  stage(s, StateMode::Personal);
}
BENCHMARK(BM_StageC1)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_StagePersonal)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_StageC2)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_StageC3)->Unit(benchmark::kMicrosecond);

void BM_PatchesAllRegions(benchmark::State& state) {
  const FaceFrame f = faceFrame(scene().landmarks);
  std::array<uint8_t, kMaxPatchPixels> p{};
  for (auto _ : state) {
    for (const RegionSpec& r : scene().model->regions)
      benchmark::DoNotOptimize(makePatch(view(), f, r, p));
  }
}
BENCHMARK(BM_PatchesAllRegions)->Unit(benchmark::kMicrosecond);

void BM_LbpHistogram44(benchmark::State& state) {
  std::array<uint8_t, kMaxPatchPixels> p{};
  makePatch(view(), faceFrame(scene().landmarks), scene().model->regions[0], p);
  std::array<int16_t, kMaxFeatureCount> h{};
  for (auto _ : state) {
    lbpGridHistogram(p, 44, 6, h);
    benchmark::DoNotOptimize(h.data());
  }
}
BENCHMARK(BM_LbpHistogram44)->Unit(benchmark::kMicrosecond);

void BM_MouthClassifiers(benchmark::State& state) {
  std::array<int16_t, kMaxFeatureCount> x{};
  for (size_t i = 0; i < x.size(); ++i) x[i] = int16_t(i % 7);
  std::array<ProbQ, 3> p{};
  const std::span<const int16_t> f(x.data(), size_t(featureCount(scene().model->regions[4])));
  for (auto _ : state) {
    for (Classifier c :
         {Classifier::MouthEmotion, Classifier::MouthShape, Classifier::MouthClosed}) {
      scene().model->classifier(c).probabilities(f, p);
    }
    benchmark::DoNotOptimize(p);
  }
}
BENCHMARK(BM_MouthClassifiers)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
