// Renderer speed per frame (Google Benchmark), at the two resolutions RESULTS.md reports.
#include <benchmark/benchmark.h>

#include "monotag/synth/renderer.h"
#include "monotag/synth/scenarios.h"

namespace {

void RenderDeskLoop(benchmark::State& state) {
  monotag::synth::Scene scene = monotag::synth::MakeScenario("desk_loop", 1);
  scene.camera.width = static_cast<int>(state.range(0));
  scene.camera.height = static_cast<int>(state.range(1));
  const monotag::synth::Renderer renderer(scene, static_cast<int>(state.range(2)));
  int frame = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(renderer.Render(frame));
    frame = (frame + 7) % scene.frames;
  }
  state.SetItemsProcessed(state.iterations());
}

BENCHMARK(RenderDeskLoop)
    ->Args({640, 480, 1})
    ->Args({640, 480, 2})
    ->Args({1280, 720, 2})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
