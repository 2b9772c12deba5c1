// The trained fisheye depth network (models/fisheye_depth.pt) on rendered frames of garages
// it never saw (driving_case1_smoke, seed 101, and the test-only garage 916; training used
// seeds 911-914, 917 and 918, validation 915): AbsRel and
// delta < 1.25 against the renderer's exact range, with thresholds set from the measured
// values with margin (docs/results.md lists them).
#include <gtest/gtest.h>

#include "mfvins/depth/learned_depth.h"
#include "sim/depth_training.h"
#include "tests/support/test_paths.h"

namespace mfvins::depth {
namespace {

struct Figures {
  double abs_rel = 0, delta1 = 0, bias = 0;
};

// The network on a scenario's frames at start, start + every, ..., against the rendered range
// within max_range.
Figures Evaluate(const std::string& scenario, double start, double every, double max_range) {
  DepthNetwork::SetThreads(1);
  DepthNetwork net = DepthNetwork::Load(test::SourceDir() + "/models/fisheye_depth.pt");
  const DepthNetworkOptions opts = net.options();
  sim::SimulationOptions so;
  so.imu = false;
  sim::Simulation sim(sim::LoadScenario(test::SourceDir() + "/" + scenario, test::SourceDir()), so);
  sim::DepthDataOptions d;
  d.start = start;
  d.every = every;
  d.accumulate_s = 0.0;
  d.keep_truth = d.keep_images = true;
  const std::vector<sim::DepthDataFrame> frames = sim::MakeDepthData(sim, opts, d);
  EXPECT_GE(frames.size(), 3u);
  LearnedDepth ld(std::move(net), sim.rig());
  Figures r;
  size_t n = 0;
  for (const auto& f : frames) {
    const std::vector<cv::Mat> ranges = ld.Infer(f.images);
    for (size_t i = 0; i < ranges.size(); ++i) {
      const DepthErrors e = CompareDepth(ranges[i], f.truth[i], max_range);
      EXPECT_GT(e.pixels, 40000u);
      r.abs_rel += e.abs_rel * e.pixels;
      r.delta1 += e.delta1 * e.pixels;
      r.bias += e.log_bias * e.pixels;
      n += e.pixels;
    }
  }
  r.abs_rel /= n, r.delta1 /= n, r.bias /= n;
  std::printf(
      "%s: AbsRel %.3f, delta<1.25 %.3f, log bias %+.3f within %.0f m; %.1f ms per camera\n",
      scenario.c_str(), r.abs_rel, r.delta1, r.bias, max_range, ld.ms_per_camera());
  return r;
}

TEST(LearnedDepthAccuracy, HeldOutGarageAgainstTheRenderedRange) {
  if (!HaveTorch()) GTEST_SKIP() << "built without LibTorch";
  // Frames at 3, 12, 21, 30 s: straight aisle, the turn, the north lane.
  const Figures f = Evaluate("scenarios/driving_case1_smoke.yaml", 3.0, 9.0, 20.0);
  EXPECT_LT(f.abs_rel, 0.065);         // measured 0.048 (0.059 before the front-surface targets)
  EXPECT_GT(f.delta1, 0.92);           // measured 0.949
  EXPECT_LT(std::abs(f.bias), 0.025);  // measured -0.007 (-0.037 before)
}

TEST(LearnedDepthAccuracy, TestOnlyGarageWithinTenMetres) {
  if (!HaveTorch()) GTEST_SKIP() << "built without LibTorch";
  // Garage 916: no training, validation or scored scenario uses it (the depth issue's measure,
  // within 10 m, on four frames along its lanes).
  const Figures f = Evaluate("scenarios/training/depth_garage916.yaml", 10.0, 40.0, 10.0);
  EXPECT_LT(f.abs_rel, 0.06);         // measured 0.035 (0.044 before, on 44 frames)
  EXPECT_GT(f.delta1, 0.95);          // measured 0.974
  EXPECT_LT(std::abs(f.bias), 0.02);  // measured +0.001 (-0.026 before, on 44 frames)
}

}  // namespace
}  // namespace mfvins::depth
