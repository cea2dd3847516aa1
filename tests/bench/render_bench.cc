// Frames per second of the offscreen renderer (EGL surfaceless, llvmpipe) at 640x480 and 84x84,
// with the still-picture settings (4x anti-aliasing, shadows) and the observation settings
// (neither). Each frame is scene update + draw + readback + flip: what Render() costs a caller.
//
//   build/bin/render_bench [--benchmark_min_time=2]
#include <benchmark/benchmark.h>

#include <cstdio>
#include <memory>
#include <string>

#include "base/mujoco/mujoco_handles.h"
#include "env/render/renderer.h"

namespace {

const std::string kArmPath = std::string(ARMENV_SOURCE_DIR) + "/tests/testdata/render_arm5.xml";

// args: width, height, anti-aliasing samples, shadow map size (0: no shadows)
void BM_Render(benchmark::State& state) {
  armenv::ModelPtr m = armenv::LoadModelFile(kArmPath);
  armenv::DataPtr d = armenv::MakeData(m.get());
  armenv::render::RenderOptions options;
  options.width = static_cast<int>(state.range(0));
  options.height = static_cast<int>(state.range(1));
  options.camera = armenv::render::kCameraReach;
  options.samples = static_cast<int>(state.range(2));
  options.shadows = state.range(3) > 0;
  if (options.shadows) options.shadow_size = static_cast<int>(state.range(3));
  std::unique_ptr<armenv::render::Renderer> renderer;
  armenv::render::Status s = armenv::render::Renderer::Create(m.get(), options, &renderer);
  if (!s.ok()) {
    state.SkipWithError(s.message().c_str());
    return;
  }
  armenv::render::Image image;
  int frame = 0;
  for (auto _ : state) {
    // move one joint a little each frame so nothing can be cached
    d->qpos[0] = 0.01 * (frame++ % 300);
    mj_kinematics(m.get(), d.get());
    if (!renderer->Render(d.get(), &image).ok()) {
      state.SkipWithError("render failed");
      break;
    }
    benchmark::DoNotOptimize(image.rgb.data());
  }
  state.counters["frames/s"] =
      benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
  state.SetLabel(options.samples == 0 && !options.shadows ? "observation settings"
                                                          : "still-picture settings");
}
BENCHMARK(BM_Render)
    ->Args({640, 480, 4, 1024})
    ->Args({640, 480, 4, 0})
    ->Args({640, 480, 0, 1024})
    ->Args({640, 480, 0, 0})
    ->Args({84, 84, 4, 1024})
    ->Args({84, 84, 0, 0})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
