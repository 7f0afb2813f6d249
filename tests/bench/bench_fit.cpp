// Time per frame of the fixed-point fit (Algorithm 1, both modes) and of the
// Ceres reference on the recorded astronaut landmark sequence.
//   build/release/tests/bench/bench_fit
#include <benchmark/benchmark.h>

#include <cstdlib>
#include <string>

#include "anim/au_smoother.h"
#include "fit/face_fitter.h"
#include "reference/recorded_landmarks.h"
#include "reference/state_aware_reference.h"

namespace {

using namespace mien;
using fixed::Q15_16;

struct Data {
  fit::CandideModel model;
  fit::AuBasis aus;
  std::vector<fit::LandmarkVertex> map;
  fit::FitModel fitModel;
  std::vector<Landmarks68> seq;
  std::vector<reference::Landmarks> seqFloat;

  Data() {
    const std::string c = std::string(MIEN_SOURCE_DIR) + "/config/";
    model = fit::parseCandide(fit::readTextFile(c + "candide3.wfm"), "c");
    aus = fit::buildAuBasis(model, fit::readTextFile(c + "candide3_aus.txt"), "a");
    map = fit::parseLandmarkMap(model, fit::readTextFile(c + "candide3_landmarks.txt"), "l");
    fitModel = fit::buildFitModel(model, aus, map);
    seq = testing::readRecordedLandmarks(std::string(MIEN_SOURCE_DIR) +
                                         "/tests/data/landmarks/astronaut_640x480_30.txt");
    for (const Landmarks68& lm : seq) {
      reference::Landmarks lf;
      for (int i = 0; i < 68; ++i) lf[i] = {float(lm[i].x.toDouble()), float(lm[i].y.toDouble())};
      seqFloat.push_back(lf);
    }
  }
};

const Data& data() {
  static const Data d;
  return d;
}

FaceStates smiling() {
  FaceStates s;
  s.mouthEmotion = Tristate::Positive;
  return s;
}

void fixedFit(benchmark::State& state, fit::FitMode mode) {
  const Data& d = data();
  fit::FitterConfig cfg;
  cfg.mode = mode;
  fit::FaceFitter fitter(d.fitModel, cfg);
  anim::AuSmoother smoother;
  const fit::PinholeCamera camera{Q15_16(640.0), Q15_16(320.0), Q15_16(240.0)};
  for (int k = 0; k < 6; ++k)
    fitter.process(d.seq[k], 640, 480, camera, smiling());  // shape frozen
  size_t t = 0;
  for (auto _ : state) {
    fit::FitResult r = fitter.process(d.seq[t++ % d.seq.size()], 640, 480, camera, smiling());
    smoother.process(r.au);
    benchmark::DoNotOptimize(r);
  }
}

void BM_FitStateAwareFixed(benchmark::State& s) {
  fixedFit(s, fit::FitMode::StateAware);
}
void BM_FitDirectFixed(benchmark::State& s) {
  fixedFit(s, fit::FitMode::Direct);
}

void BM_FitStateAwareCeres(benchmark::State& state) {
  const Data& d = data();
  reference::StateAwareReference ref(d.model, d.aus, d.map, fit::FitterConfig{});
  for (int k = 0; k < 6; ++k) ref.process(d.seqFloat[k], 640, 320, 240, smiling());
  size_t t = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(
        ref.process(d.seqFloat[t++ % d.seqFloat.size()], 640, 320, 240, smiling()));
  }
}

BENCHMARK(BM_FitStateAwareFixed);
BENCHMARK(BM_FitDirectFixed);
BENCHMARK(BM_FitStateAwareCeres);

// For instruction counts: `bench_fit --callgrind N` fits N frames in
// measuredFrames() only, so that
//   valgrind --tool=callgrind --toggle-collect='*measuredFrames*' bench_fit --callgrind 300
// counts exactly those N frames (divide the total by N).
__attribute__((noinline)) void measuredFrames(fit::FaceFitter& fitter, anim::AuSmoother& smoother,
                                              int frames) {
  const Data& d = data();
  const fit::PinholeCamera camera{Q15_16(640.0), Q15_16(320.0), Q15_16(240.0)};
  for (int t = 0; t < frames; ++t) {
    fit::FitResult r = fitter.process(d.seq[t % d.seq.size()], 640, 480, camera, smiling());
    smoother.process(r.au);
    benchmark::DoNotOptimize(r);
  }
}

}  // namespace

int main(int argc, char** argv) {
  if (argc == 3 && std::string(argv[1]) == "--callgrind") {
    const Data& d = data();
    fit::FaceFitter fitter(d.fitModel, fit::FitterConfig{});
    anim::AuSmoother smoother;
    const fit::PinholeCamera camera{Q15_16(640.0), Q15_16(320.0), Q15_16(240.0)};
    for (int k = 0; k < 6; ++k) fitter.process(d.seq[k], 640, 480, camera, smiling());
    measuredFrames(fitter, smoother, std::atoi(argv[2]));
    return 0;
  }
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  return 0;
}
