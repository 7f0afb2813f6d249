// Offscreen render speed at 640x480 per bundled avatar and the VRM character
// of ../shared/avatars, on Mesa's software rasteriser: one iteration = morph
// + draw + read back RGB (what mien-host does per frame for offscreen:/video:,
// and the emulated camera per frame); and the VRM character's load time.
// Run: build/release/tests/bench/bench_render --benchmark_repetitions=5

#include <benchmark/benchmark.h>

#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

#include "render/gl_context.h"
#include "render/puppet.h"
#include "render/renderer.h"

namespace {

const std::string kGodette = MIEN_SHARED_DATA "/../avatars/Godette_vrm_v4.vrm";

void renderAvatar(benchmark::State& state, const std::string& path) {
  constexpr int w = 640, h = 480;
  if (!std::filesystem::exists(path)) {
    state.SkipWithError(("absent: " + path).c_str());
    return;
  }
  mien::render::Puppet puppet = mien::render::Puppet::load(path);
  std::string error;
  auto ctx = mien::render::createOffscreenContext(w, h, error);
  if (!ctx) {
    state.SkipWithError(error.c_str());
    return;
  }
  mien::render::Renderer renderer(*ctx, puppet.avatar());
  mien::render::DrawParams p;
  p.pose = mien::render::framingPose(puppet.avatar(), w, h, p.camera);
  std::vector<uint8_t> rgb(w * h * 3);
  int frame = 0;
  for (auto _ : state) {
    // A moving expression and head, so morphing does real work each frame.
    const float t = 0.1f * float(frame++);
    mien::rig::AuValues au{};
    au[mien::index(mien::Au::CJV)] = 0.5f + 0.5f * std::sin(t);
    au[mien::index(mien::Au::LCV)] = std::sin(0.7f * t);
    au[mien::index(mien::Au::LBV)] = std::cos(t);
    p.weights = puppet.weights(au);
    p.uvTransforms = puppet.uvTransforms();
    p.pose.rotation = {0.1f * std::sin(t), 0.4f * std::sin(0.5f * t), 0.f};
    renderer.draw(p);
    renderer.readRgb(rgb);
    benchmark::DoNotOptimize(rgb.data());
  }
  state.counters["fps"] =
      benchmark::Counter(double(state.iterations()), benchmark::Counter::kIsRate);
  state.SetLabel(renderer.glDescription());
}

void loadVrm(benchmark::State& state) {
  if (!std::filesystem::exists(kGodette)) {
    state.SkipWithError(("absent: " + kGodette).c_str());
    return;
  }
  for (auto _ : state) {
    mien::render::Puppet puppet = mien::render::Puppet::load(kGodette);
    benchmark::DoNotOptimize(puppet.avatar().primitives.data());
  }
}

}  // namespace

#define MIEN_BUNDLED(name) std::string(MIEN_SOURCE_DIR "/config/avatars/" name ".glb")
BENCHMARK_CAPTURE(renderAvatar, human, MIEN_BUNDLED("human"))
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK_CAPTURE(renderAvatar, cartoon, MIEN_BUNDLED("cartoon"))
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK_CAPTURE(renderAvatar, box, MIEN_BUNDLED("box"))
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK_CAPTURE(renderAvatar, godette_vrm, kGodette)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK(loadVrm)->Unit(benchmark::kMillisecond)->UseRealTime();

BENCHMARK_MAIN();
