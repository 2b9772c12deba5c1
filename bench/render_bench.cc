// Whole-rig rendering speed: four 640x360 fisheye cameras, image + range, per backend, on
// the driving_case1 garage, poses moving along its trajectory. Also the cost of writing the
// eight PNGs (4 images + 4 16-bit range maps) of one frame, as the dataset export does.
#include <benchmark/benchmark.h>

#include <opencv2/imgcodecs.hpp>

#include "renderer/render_rig.h"
#include "sim/scenario.h"

namespace mfvins {
namespace {

struct World {
  World()
      : scenario(sim::LoadScenario(MFVINS_BENCH_SOURCE_DIR "/scenarios/driving_case1.yaml",
                                   MFVINS_BENCH_SOURCE_DIR)),
        trajectory(scenario.trajectory),
        scene(sim::BuildParkingGarage(scenario.world)),
        rig(render::MakeRenderRig(LoadCamchain(scenario.camchain))) {}
  sim::Scenario scenario;
  sim::Trajectory trajectory;
  render::Scene scene;
  std::vector<render::RigCamera> rig;
};

World& TheWorld() {
  static World w;
  return w;
}

void RenderRig(benchmark::State& state, render::Backend backend) {
  World& w = TheWorld();
  auto renderer = render::MakeRenderer(backend, w.scene, w.rig);
  double t = 5.0;
  for (auto _ : state) {
    auto frames = renderer->Render(w.trajectory.Pose(t), t);
    benchmark::DoNotOptimize(frames.data());
    t += 0.05;
  }
  state.counters["rig_frames_per_s"] =
      benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
  state.counters["triangles"] = static_cast<double>(w.scene.TriangleCount());
}

void BM_RenderRigEmbree(benchmark::State& state) { RenderRig(state, render::Backend::kEmbree); }
BENCHMARK(BM_RenderRigEmbree)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_RenderRigOsmesa(benchmark::State& state) { RenderRig(state, render::Backend::kOsmesa); }
BENCHMARK(BM_RenderRigOsmesa)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_WriteRigPngs(benchmark::State& state) {
  World& w = TheWorld();
  auto renderer = render::MakeRenderer(render::Backend::kEmbree, w.scene, w.rig);
  const auto frames = renderer->Render(w.trajectory.Pose(5.0), 5.0);
  std::vector<uchar> buf;
  for (auto _ : state) {
    for (const auto& f : frames) {
      cv::imencode(".png", f.gray, buf);
      cv::Mat mm;
      f.range.convertTo(mm, CV_16U, 1000.0);
      cv::imencode(".png", mm, buf);
    }
    benchmark::DoNotOptimize(buf.data());
  }
}
BENCHMARK(BM_WriteRigPngs)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
}  // namespace mfvins

BENCHMARK_MAIN();
