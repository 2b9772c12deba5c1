// Cost of the KB4 inverse per point: the paper's companion-matrix/Schur solver against
// Newton, and the forward projection for scale. Points cover the whole 183 deg image.
#include <benchmark/benchmark.h>

#include "mfvins/camera/kannala_brandt.h"
#include "mfvins/io/kalibr_yaml.h"

namespace mfvins {
namespace {

struct Fixture {
  Fixture() {
    const CameraRig rig = LoadCamchain(MFVINS_BENCH_SOURCE_DIR "/config/camchain-imucam.yaml");
    model = MakeCameraModel(rig.cameras[0]);
    cam = dynamic_cast<KannalaBrandt4*>(model.get());
    for (int v = 0; v < cam->height(); v += 7)
      for (int u = 0; u < cam->width(); u += 7)
        if (cam->Unproject(Vec2(u, v))) pixels.emplace_back(u, v);
    for (const Vec2& px : pixels) bearings.push_back(*cam->Unproject(px));
  }
  std::unique_ptr<CameraModel> model;
  KannalaBrandt4* cam = nullptr;
  std::vector<Vec2> pixels;
  std::vector<Vec3> bearings;
};

const Fixture& Data() {
  static const Fixture f;
  return f;
}

void BM_UnprojectCompanionSchur(benchmark::State& state) {
  const Fixture& f = Data();
  size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(f.cam->Unproject(f.pixels[i], Kb4Solver::kCompanionSchur));
    if (++i == f.pixels.size()) i = 0;
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_UnprojectCompanionSchur);

void BM_UnprojectNewton(benchmark::State& state) {
  const Fixture& f = Data();
  size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(f.cam->Unproject(f.pixels[i], Kb4Solver::kNewton));
    if (++i == f.pixels.size()) i = 0;
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_UnprojectNewton);

void BM_Project(benchmark::State& state) {
  const Fixture& f = Data();
  size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(f.cam->Project(f.bearings[i]));
    if (++i == f.bearings.size()) i = 0;
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_Project);

void BM_ProjectWithJacobian(benchmark::State& state) {
  const Fixture& f = Data();
  size_t i = 0;
  Mat23 J;
  for (auto _ : state) {
    benchmark::DoNotOptimize(f.cam->Project(f.bearings[i], &J));
    benchmark::DoNotOptimize(J);
    if (++i == f.bearings.size()) i = 0;
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_ProjectWithJacobian);

}  // namespace
}  // namespace mfvins

BENCHMARK_MAIN();
