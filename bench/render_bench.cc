// Whole-rig rendering speed: four 640x360 fisheye cameras, image + range, per backend, on
// the driving_case1 garage, poses moving along its trajectory. Also the cost of encoding the
// eight PNGs (4 images + 4 16-bit range maps) of one frame, and the whole dataset export.
// Run with --benchmark_repetitions=5 for the figures the README reports.
#include <benchmark/benchmark.h>
#include <unistd.h>

#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <string>

#include "renderer/render_rig.h"
#include "sim/euroc_writer.h"
#include "sim/scenario.h"
#include "sim/simulation.h"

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

constexpr int64_t kPoses = 40;

void RenderRig(benchmark::State& state, render::Backend backend) {
  World& w = TheWorld();
  auto renderer = render::MakeRenderer(backend, w.scene, w.rig);
  // The same 40 poses (5 to 9 s along the path, 0.1 s apart) in turn, so that every
  // repetition and every build averages over the same views: a frame's cost depends on what
  // it sees.
  int64_t i = 0;
  for (auto _ : state) {
    const double t = 5.0 + 0.1 * static_cast<double>(i++ % kPoses);
    auto frames = renderer->Render(w.trajectory.Pose(t), t);
    benchmark::DoNotOptimize(frames.data());
  }
  state.counters["rig_frames_per_s"] =
      benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
  state.counters["triangles"] = static_cast<double>(w.scene.TriangleCount());
}

void BM_RenderRigEmbree(benchmark::State& state) { RenderRig(state, render::Backend::kEmbree); }
BENCHMARK(BM_RenderRigEmbree)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(2 * kPoses);

void BM_RenderRigOsmesa(benchmark::State& state) { RenderRig(state, render::Backend::kOsmesa); }
BENCHMARK(BM_RenderRigOsmesa)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(2 * kPoses);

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

// The whole export path of `mfvins sim` (EuRoC writer: render, sensor model with read noise,
// PNG encoding of the images and range maps beside the rendering, csv rows): the first 2 s
// (40 four-camera frames) of driving_case1_smoke into a scratch folder per iteration.
void BM_ExportEuroc(benchmark::State& state) {
  const bool depth = state.range(0) != 0;
  const std::filesystem::path out = std::filesystem::temp_directory_path() /
                                    ("mfvins_render_bench_export_" + std::to_string(::getpid()));
  int frames = 0;
  for (auto _ : state) {
    state.PauseTiming();
    sim::Scenario scenario = sim::LoadScenario(
        MFVINS_BENCH_SOURCE_DIR "/scenarios/driving_case1_smoke.yaml", MFVINS_BENCH_SOURCE_DIR);
    sim::SimulationOptions so;
    so.duration = 2.0;
    sim::Simulation simulation(std::move(scenario), so);
    std::filesystem::remove_all(out);
    sim::ExportOptions eo;
    eo.out = out.string();
    eo.depth = depth;
    eo.lidar = false;
    eo.progress = false;
    state.ResumeTiming();
    frames += sim::ExportEuroc(simulation, eo).frames;
  }
  std::filesystem::remove_all(out);
  state.counters["rig_frames_per_s"] =
      benchmark::Counter(static_cast<double>(frames), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_ExportEuroc)
    ->ArgName("range_images")
    ->Arg(1)
    ->Arg(0)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->Iterations(3);

}  // namespace
}  // namespace mfvins

BENCHMARK_MAIN();
