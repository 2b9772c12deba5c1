// The trained fisheye depth network (models/fisheye_depth.pt) on rendered frames of garages
// it never saw (driving_case1_smoke, seed 101, and the test-only garage 916; training used
// seeds 911-914, 917 and 918, validation 915): AbsRel and
// delta < 1.25 against the renderer's exact range, with thresholds set from the measured
// values with margin (docs/results.md lists them), and its uncertainty output against the
// errors it makes.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "mfvins/depth/learned_depth.h"
#include "sim/depth_training.h"
#include "tests/support/test_paths.h"

namespace mfvins::depth {
namespace {

struct Figures {
  double abs_rel = 0, delta1 = 0, bias = 0;
  // The uncertainty output, over the same pixels: AbsRel where the predicted relative sigma is
  // at most 0.1 and where it is above, the share at most 0.1, and the share whose |log error|
  // lies within its sigma (0.757 for a Laplace distribution).
  double abs_rel_certain = 0, abs_rel_uncertain = 0, certain_share = 0, within_sigma = 0;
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
  double nc = 0, nu = 0, covered = 0;
  for (const auto& f : frames) {
    std::vector<cv::Mat> sigmas;
    const std::vector<cv::Mat> ranges = ld.Infer(f.images, &sigmas);
    for (size_t i = 0; i < ranges.size(); ++i) {
      for (int v = 0; v < ranges[i].rows && !sigmas[i].empty(); ++v)
        for (int u = 0; u < ranges[i].cols; ++u) {
          const float d = ranges[i].at<float>(v, u), g = f.truth[i].at<float>(v, u),
                      s = sigmas[i].at<float>(v, u);
          if (!(d > 0 && g > 0 && g <= max_range)) continue;
          const double e = std::abs(d - g) / g;
          if (s <= 0.1) {
            r.abs_rel_certain += e, ++nc;
          } else {
            r.abs_rel_uncertain += e, ++nu;
          }
          covered += std::abs(std::log(d / g)) <= s ? 1 : 0;
        }
      const DepthErrors e = CompareDepth(ranges[i], f.truth[i], max_range);
      EXPECT_GT(e.pixels, 40000u);
      r.abs_rel += e.abs_rel * e.pixels;
      r.delta1 += e.delta1 * e.pixels;
      r.bias += e.log_bias * e.pixels;
      n += e.pixels;
    }
  }
  r.abs_rel /= n, r.delta1 /= n, r.bias /= n;
  if (nc + nu > 0) {
    r.abs_rel_certain /= std::max(nc, 1.0), r.abs_rel_uncertain /= std::max(nu, 1.0);
    r.certain_share = nc / (nc + nu), r.within_sigma = covered / (nc + nu);
    std::printf(
        "  sigma <= 0.1 on %.1f %% of pixels: AbsRel %.3f there, %.3f elsewhere; %.3f within "
        "their sigma\n",
        100 * r.certain_share, r.abs_rel_certain, r.abs_rel_uncertain, r.within_sigma);
  }
  std::printf(
      "%s: AbsRel %.3f, delta<1.25 %.3f, log bias %+.3f within %.0f m; %.1f ms per camera\n",
      scenario.c_str(), r.abs_rel, r.delta1, r.bias, max_range, ld.ms_per_camera());
  return r;
}

TEST(LearnedDepthAccuracy, HeldOutGarageAgainstTheRenderedRange) {
  if (!HaveTorch()) GTEST_SKIP() << "built without LibTorch";
  // Frames at 3, 12, 21, 30 s: straight aisle, the turn, the north lane.
  const Figures f = Evaluate("scenarios/driving_case1_smoke.yaml", 3.0, 9.0, 20.0);
  // Measured 0.052, 0.942, -0.001 with the uncertainty output (2026-12-25; 0.048, 0.949, -0.007
  // without it; 0.059 and -0.037 before the front-surface targets).
  EXPECT_LT(f.abs_rel, 0.065);
  EXPECT_GT(f.delta1, 0.92);
  EXPECT_LT(std::abs(f.bias), 0.025);
}

TEST(LearnedDepthAccuracy, TestOnlyGarageWithinTenMetres) {
  if (!HaveTorch()) GTEST_SKIP() << "built without LibTorch";
  // Garage 916: no training, validation or scored scenario uses it (the depth issue's measure,
  // within 10 m, on four frames along its lanes).
  const Figures f = Evaluate("scenarios/training/depth_garage916.yaml", 10.0, 40.0, 10.0);
  // Measured 0.039, 0.963, +0.004 with the uncertainty output (0.035, 0.974, +0.001 without
  // it; -0.026 bias before the front-surface targets, on 44 frames).
  EXPECT_LT(f.abs_rel, 0.06);
  EXPECT_GT(f.delta1, 0.95);
  EXPECT_LT(std::abs(f.bias), 0.02);
}

TEST(LearnedDepthAccuracy, ItsUncertaintySaysWhereItErrs) {
  if (!HaveTorch()) GTEST_SKIP() << "built without LibTorch";
  // The same frames of garage 916: the pixels the network is sure of (sigma <= 0.1, the depth
  // hook's gate in the _depth rows) must err far less than the others, and most pixels'
  // errors must lie within their sigma without every one doing so (an uninformative, huge
  // sigma would cover them all).
  // Measured: 86.4 % of pixels at sigma <= 0.1, AbsRel 0.015 there and 0.190 elsewhere, 0.814
  // within their sigma.
  const Figures f = Evaluate("scenarios/training/depth_garage916.yaml", 10.0, 40.0, 10.0);
  EXPECT_GT(f.certain_share, 0.7);
  EXPECT_LT(f.abs_rel_certain, 0.3 * f.abs_rel_uncertain);
  EXPECT_GT(f.within_sigma, 0.6);
  EXPECT_LT(f.within_sigma, 0.97);
}

}  // namespace
}  // namespace mfvins::depth
