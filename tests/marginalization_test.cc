// Marginalization: eliminating the oldest state of an IMU chain into a prior leaves the
// solution of the kept states what the full problem gives.
#include "mfvins/estimator/marginalization.h"

#include <gtest/gtest.h>

#include "mfvins/imu/imu_factor.h"
#include "sim/imu_simulator.h"
#include "sim/scenario.h"
#include "support/sim_state.h"
#include "support/test_paths.h"

namespace mfvins {
namespace {

// Ties a block to a value with standard deviation sigma (a stand-in for earlier information).
struct Anchor {
  Anchor(const double* value, int n, double sigma) : v(value, value + n), sigma(sigma) {}
  template <typename T>
  bool operator()(const T* x, T* r) const {
    for (size_t i = 0; i < v.size(); ++i) r[i] = (x[i] - T(v[i])) / T(sigma);
    return true;
  }
  std::vector<double> v;
  double sigma;
};

TEST(Marginalization, PriorReproducesTheFullSolution) {
  const auto sc =
      sim::LoadScenario(test::SourceDir() + "/scenarios/driving_case1.yaml", test::SourceDir());
  const sim::Trajectory traj(sc.trajectory);
  sim::ImuSimOptions o;
  o.noise = LoadImuCalibration(test::SourceDir() + "/config/imu.yaml");
  o.seed = 4;
  const auto imu = sim::SimulateImu(traj, o, 12.0);
  const size_t ks[3] = {2000, 2100, 2200};
  std::vector<std::unique_ptr<ImuPreintegration>> pre;
  for (int i = 0; i < 2; ++i) {
    pre.push_back(
        std::make_unique<ImuPreintegration>(o.noise, imu[ks[i]].accel_bias, imu[ks[i]].gyro_bias));
    for (size_t k = ks[i]; k <= ks[i + 1]; ++k)
      pre.back()->Add(imu[k].t, imu[k].accel, imu[k].gyro);
  }
  double truth[3][16];
  for (int i = 0; i < 3; ++i) test::TrueStateBlocks(traj, imu[ks[i]], truth[i], truth[i] + 7);
  auto manifold = std::shared_ptr<ceres::Manifold>(MakePoseManifold());
  auto solve = [&](bool marginalize, double out[3][16]) {
    double x[3][16];
    for (int i = 0; i < 3; ++i) std::copy(truth[i], truth[i] + 16, x[i]);
    double* pose[3] = {x[0], x[1], x[2]};
    double* sb[3] = {x[0] + 7, x[1] + 7, x[2] + 7};
    auto anchor_pose =
        std::make_shared<ceres::AutoDiffCostFunction<Anchor, 7, 7>>(new Anchor(truth[0], 7, 0.01));
    auto anchor_sb = std::make_shared<ceres::AutoDiffCostFunction<Anchor, 9, 9>>(
        new Anchor(truth[0] + 7, 9, 0.01));
    auto imu01 = std::shared_ptr<ceres::CostFunction>(MakeImuFactor(pre[0].get()));
    ceres::Problem::Options po;
    po.cost_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    po.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    ceres::Problem problem(po);
    std::shared_ptr<MarginalizationPrior> prior;
    std::unique_ptr<ceres::CostFunction> prior_factor;
    if (marginalize) {
      prior = MarginalizationPrior::Build({{anchor_pose, nullptr, {pose[0]}},
                                           {anchor_sb, nullptr, {sb[0]}},
                                           {imu01, nullptr, {pose[0], sb[0], pose[1], sb[1]}}},
                                          {pose[0], sb[0]},
                                          {{pose[0], manifold.get()}, {pose[1], manifold.get()}});
      EXPECT_EQ(prior->kept_blocks().size(), 2u);
      EXPECT_EQ(prior->dimension(), 15);
      prior_factor.reset(prior->MakeFactor());
      problem.AddResidualBlock(prior_factor.get(), nullptr, prior->kept_blocks());
    } else {
      problem.AddResidualBlock(anchor_pose.get(), nullptr, pose[0]);
      problem.AddResidualBlock(anchor_sb.get(), nullptr, sb[0]);
      problem.AddResidualBlock(imu01.get(), nullptr, pose[0], sb[0], pose[1], sb[1]);
      problem.SetManifold(pose[0], manifold.get());
    }
    auto imu12 = std::unique_ptr<ceres::CostFunction>(MakeImuFactor(pre[1].get()));
    problem.AddResidualBlock(imu12.get(), nullptr, pose[1], sb[1], pose[2], sb[2]);
    problem.SetManifold(pose[1], manifold.get());
    problem.SetManifold(pose[2], manifold.get());
    // Start the newest state away from the truth.
    x[2][0] += 0.2;
    x[2][8] -= 0.1;
    ceres::Solver::Options so;
    so.max_num_iterations = 30;
    so.function_tolerance = 1e-14;
    so.gradient_tolerance = 1e-14;
    so.parameter_tolerance = 1e-14;
    ceres::Solver::Summary summary;
    ceres::Solve(so, &problem, &summary);
    EXPECT_TRUE(summary.IsSolutionUsable());
    for (int i = 0; i < 3; ++i) std::copy(x[i], x[i] + 16, out[i]);
  };
  double full[3][16], reduced[3][16];
  solve(false, full);
  solve(true, reduced);
  for (int i = 1; i < 3; ++i) {
    for (int j = 0; j < 16; ++j)
      EXPECT_NEAR(reduced[i][j], full[i][j], 1e-5) << "state " << i << " entry " << j;
  }
  // And the solution moved the perturbed state back near the truth.
  EXPECT_LT(std::abs(full[2][0] - truth[2][0]), 0.01);
}

}  // namespace
}  // namespace mfvins
