// The trained fisheye depth network (models/fisheye_depth.pt) on rendered frames of a garage
// it never saw (driving_case1_smoke, seed 101; training used seeds 911-914): AbsRel and
// delta < 1.25 against the renderer's exact range, with thresholds set from the measured
// values with margin (docs/results.md lists them).
#include <gtest/gtest.h>

#include "mfvins/depth/learned_depth.h"
#include "sim/depth_training.h"
#include "tests/support/test_paths.h"

namespace mfvins::depth {
namespace {

TEST(LearnedDepthAccuracy, HeldOutGarageAgainstTheRenderedRange) {
  if (!HaveTorch()) GTEST_SKIP() << "built without LibTorch";
  DepthNetwork::SetThreads(1);
  DepthNetwork net = DepthNetwork::Load(test::SourceDir() + "/models/fisheye_depth.pt");
  const DepthNetworkOptions opts = net.options();
  sim::SimulationOptions so;
  so.imu = false;
  sim::Simulation sim(sim::LoadScenario(test::SourceDir() + "/scenarios/driving_case1_smoke.yaml",
                                        test::SourceDir()),
                      so);
  sim::DepthDataOptions d;
  d.start = 3.0;
  d.every = 9.0;  // frames at 3, 12, 21, 30 s: straight aisle, the turn, the north lane
  d.accumulate_s = 0.0;
  d.keep_truth = d.keep_images = true;
  const std::vector<sim::DepthDataFrame> frames = sim::MakeDepthData(sim, opts, d);
  ASSERT_GE(frames.size(), 3u);
  LearnedDepth ld(std::move(net), sim.rig());
  double abs_rel = 0, delta1 = 0, bias = 0;
  size_t n = 0;
  for (const auto& f : frames) {
    const std::vector<cv::Mat> r = ld.Infer(f.images);
    for (size_t i = 0; i < r.size(); ++i) {
      const DepthErrors e = CompareDepth(r[i], f.truth[i], 20.0);
      ASSERT_GT(e.pixels, 50000u);
      abs_rel += e.abs_rel * e.pixels;
      delta1 += e.delta1 * e.pixels;
      bias += e.log_bias * e.pixels;
      n += e.pixels;
    }
  }
  abs_rel /= n, delta1 /= n, bias /= n;
  std::printf(
      "held-out frames: AbsRel %.3f, delta<1.25 %.3f, log bias %+.3f within 20 m; %.1f ms "
      "per camera\n",
      abs_rel, delta1, bias, ld.ms_per_camera());
  EXPECT_LT(abs_rel, 0.10);  // measured 0.059

  EXPECT_GT(delta1, 0.90);         // measured 0.946
  EXPECT_LT(std::abs(bias), 0.1);  // measured -0.037: 3.6 % short
}

}  // namespace
}  // namespace mfvins::depth
