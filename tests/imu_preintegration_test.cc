// Preintegration against the simulator's exact motion: the deltas predict the next state,
// the bias Jacobians correct to first order, the covariance explains the noise (chi-square
// of the whitened factor at the true states), and Ceres recovers a perturbed state.
#include <gtest/gtest.h>

#include "mfvins/imu/imu_factor.h"
#include "sim/imu_simulator.h"
#include "sim/scenario.h"
#include "support/numeric_diff.h"
#include "support/sim_state.h"
#include "support/test_paths.h"

namespace mfvins {
namespace {

struct Fixture {
  Fixture(bool noise, uint64_t seed = 7) {
    const auto sc = sim::LoadScenario(test::SourceDir() + "/scenarios/rotational_square.yaml",
                                      test::SourceDir());
    traj = std::make_unique<sim::Trajectory>(sc.trajectory);
    sim::ImuSimOptions o;
    o.noise = LoadImuCalibration(test::SourceDir() + "/config/imu.yaml");
    o.add_noise = noise;
    o.seed = seed;
    o.initial_gyro_bias = Vec3(0.003, -0.002, 0.001);
    o.initial_accel_bias = Vec3(0.04, 0.02, -0.03);
    calib = o.noise;
    imu = sim::SimulateImu(*traj, o, 60.0);
  }
  // Samples k0..k1 preintegrated at the true biases of sample k0.
  ImuPreintegration Preintegrate(size_t k0, size_t k1) const {
    ImuPreintegration pre(calib, imu[k0].accel_bias, imu[k0].gyro_bias);
    for (size_t k = k0; k <= k1; ++k) pre.Add(imu[k].t, imu[k].accel, imu[k].gyro);
    return pre;
  }
  // Parameter blocks of the true state at sample k.
  void State(size_t k, double pose[7], double sb[9]) const {
    test::TrueStateBlocks(*traj, imu[k], pose, sb);
  }
  std::unique_ptr<sim::Trajectory> traj;
  ImuCalibration calib;
  std::vector<sim::ImuMeasurement> imu;
};

TEST(ImuPreintegration, DeltasPredictTheNextState) {
  const Fixture f(false);
  for (size_t k0 : {400u, 2000u, 5000u}) {  // driving, ramping, turning in place
    const size_t k1 = k0 + 100;             // 0.5 s
    const ImuPreintegration pre = f.Preintegrate(k0, k1);
    EXPECT_NEAR(pre.dt(), 0.5, 1e-12);
    const sim::BodyState si = f.traj->StateAt(f.imu[k0].t), sj = f.traj->StateAt(f.imu[k1].t);
    Vec3 p, v;
    Quat q;
    pre.Predict(si.T_w_b.translation(), si.T_w_b.rotation(), si.v_w, &p, &q, &v);
    EXPECT_LT((p - sj.T_w_b.translation()).norm(), 1e-4) << k0;
    EXPECT_LT((v - sj.v_w).norm(), 5e-4) << k0;
    EXPECT_LT(LogQuat(q.conjugate() * sj.T_w_b.rotation()).norm(), 1e-5) << k0;
  }
}

TEST(ImuPreintegration, BiasJacobiansCorrectToFirstOrder) {
  const Fixture f(false);
  ImuPreintegration pre = f.Preintegrate(5000, 5100);
  const Vec3 dba(0.02, -0.01, 0.03), dbg(0.002, 0.001, -0.003);
  const Vec3 ba = pre.accel_bias() + dba, bg = pre.gyro_bias() + dbg;
  const Vec3 alpha_lin = pre.CorrectedAlpha(ba, bg), beta_lin = pre.CorrectedBeta(ba, bg);
  const Quat gamma_lin = pre.CorrectedGamma(bg);
  const Vec3 alpha0 = pre.alpha(), beta0 = pre.beta();
  pre.Repropagate(ba, bg);
  // The correction is large against what first order leaves.
  EXPECT_GT((alpha_lin - alpha0).norm(), 50 * (alpha_lin - pre.alpha()).norm());
  EXPECT_GT((beta_lin - beta0).norm(), 50 * (beta_lin - pre.beta()).norm());
  EXPECT_LT(LogQuat(gamma_lin.conjugate() * pre.gamma()).norm(), 1e-6);
}

TEST(ImuFactor, WhitenedResidualAtTheTruthIsChiSquare15) {
  // Over many 0.5 s intervals of noisy IMU, |r|^2 at the true states has mean 15 when the
  // propagated covariance is right (a wrong sign, convention or density would show here).
  double sum = 0;
  int n = 0;
  for (uint64_t seed : {1u, 2u}) {
    const Fixture f(true, seed);
    for (size_t k0 = 100; k0 + 100 < f.imu.size(); k0 += 100) {
      const ImuPreintegration pre = f.Preintegrate(k0, k0 + 100);
      double pi[7], si[9], pj[7], sj[9];
      f.State(k0, pi, si);
      f.State(k0 + 100, pj, sj);
      sum += ImuResidualAt(pre, pi, si, pj, sj).squaredNorm();
      ++n;
    }
  }
  const double mean = sum / n;
  std::printf("mean whitened IMU residual^2 at the truth: %.2f over %d intervals (chi-square 15)\n",
              mean, n);
  EXPECT_GT(mean, 12.0);
  EXPECT_LT(mean, 18.0);
}

TEST(ImuFactor, CeresRecoversAPerturbedState) {
  const Fixture f(false);
  const ImuPreintegration pre = f.Preintegrate(3000, 3100);
  double pi[7], si[9], pj[7], sj[9], pj_true[7], sj_true[9];
  f.State(3000, pi, si);
  f.State(3100, pj_true, sj_true);
  std::copy(pj_true, pj_true + 7, pj);
  std::copy(sj_true, sj_true + 9, sj);
  pj[0] += 0.3;
  pj[1] -= 0.2;
  Eigen::Map<Quat>(pj + 3) = Eigen::Map<Quat>(pj + 3) * ExpQuat(Vec3(0.05, -0.03, 0.1));
  sj[0] += 0.2;
  ceres::Problem problem;
  problem.AddResidualBlock(MakeImuFactor(&pre), nullptr, pi, si, pj, sj);
  problem.SetManifold(pi, MakePoseManifold());
  problem.SetManifold(pj, MakePoseManifold());
  problem.SetParameterBlockConstant(pi);
  problem.SetParameterBlockConstant(si);
  ceres::Solver::Options opts;
  opts.max_num_iterations = 20;
  ceres::Solver::Summary summary;
  ceres::Solve(opts, &problem, &summary);
  EXPECT_TRUE(summary.IsSolutionUsable());
  EXPECT_LT((Eigen::Map<Vec3>(pj) - Eigen::Map<Vec3>(pj_true)).norm(), 1e-3);
  EXPECT_LT(LogQuat(Eigen::Map<Quat>(pj + 3).conjugate() * Eigen::Map<Quat>(pj_true + 3)).norm(),
            1e-4);
  EXPECT_LT((Eigen::Map<Vec3>(sj) - Eigen::Map<Vec3>(sj_true)).norm(), 1e-3);
}

// The propagated covariance against a Monte-Carlo run of the simulator's own noise: 1000
// seeds of the same one-second interval, the spread of the deltas (alpha, theta, beta)
// around the noiseless ones matches the predicted variance of each block within 10 %.
TEST(ImuPreintegration, CovarianceMatchesMonteCarlo) {
  const auto sc =
      sim::LoadScenario(test::SourceDir() + "/scenarios/rotational_square.yaml", test::SourceDir());
  const sim::Trajectory traj(sc.trajectory);
  sim::ImuSimOptions o;
  o.noise = LoadImuCalibration(test::SourceDir() + "/config/imu.yaml");
  o.initial_gyro_bias = Vec3(0.003, -0.002, 0.001);
  o.initial_accel_bias = Vec3(0.04, 0.02, -0.03);
  const size_t k0 = 400, k1 = 600;  // 2 s to 3 s: accelerating out of rest
  auto preintegrate = [&](const std::vector<sim::ImuMeasurement>& imu) {
    ImuPreintegration pre(o.noise, imu[k0].accel_bias, imu[k0].gyro_bias);
    for (size_t k = k0; k <= k1; ++k) pre.Add(imu[k].t, imu[k].accel, imu[k].gyro);
    return pre;
  };
  o.add_noise = false;
  const ImuPreintegration exact = preintegrate(sim::SimulateImu(traj, o, 3.1));
  o.add_noise = true;
  const int n = 1000;
  Eigen::Matrix<double, 9, 9> C = Eigen::Matrix<double, 9, 9>::Zero();
  Mat15 predicted = Mat15::Zero();
  for (int s = 0; s < n; ++s) {
    o.seed = 1000 + s;
    const ImuPreintegration pre = preintegrate(sim::SimulateImu(traj, o, 3.1));
    Eigen::Matrix<double, 9, 1> e;
    e << pre.alpha() - exact.alpha(), LogQuat(exact.gamma().conjugate() * pre.gamma()),
        pre.beta() - exact.beta();
    C += e * e.transpose() / n;
    predicted += pre.covariance() / n;
  }
  const char* names[3] = {"alpha", "theta", "beta"};
  for (int b = 0; b < 3; ++b) {
    const double mc = C.block<3, 3>(3 * b, 3 * b).trace();
    const double pr = predicted.block<3, 3>(3 * b, 3 * b).trace();
    EXPECT_NEAR(mc / pr, 1.0, 0.10) << names[b];
    std::printf("%s: Monte-Carlo variance %.3e, predicted %.3e (ratio %.3f)\n", names[b], mc, pr,
                mc / pr);
  }
}

// The bias Jacobians of the deltas against central differences of re-integration:
// [alpha, theta, beta] w.r.t. [b_a, b_g] (theta: right perturbation of gamma).
TEST(ImuPreintegration, BiasJacobiansMatchNumericDifferentiation) {
  const Fixture f(true);
  const ImuPreintegration pre = f.Preintegrate(5000, 5100);
  Eigen::Matrix<double, 6, 1> b0;
  b0 << pre.accel_bias(), pre.gyro_bias();
  const std::function<Eigen::Matrix<double, 9, 1>(const Eigen::Matrix<double, 6, 1>&)> deltas =
      [&](const Eigen::Matrix<double, 6, 1>& b) {
        ImuPreintegration p = pre;
        p.Repropagate(b.head<3>(), b.tail<3>());
        Eigen::Matrix<double, 9, 1> d;
        d << p.alpha(), LogQuat(pre.gamma().conjugate() * p.gamma()), p.beta();
        return d;
      };
  const Eigen::Matrix<double, 9, 6> numeric = test::NumericJacobian<9, 6>(deltas, b0, 1e-5);
  Eigen::Matrix<double, 9, 6> analytic;
  const Mat15& J = pre.jacobian();
  for (int r = 0; r < 3; ++r) {
    const int row = r == 0   ? ImuPreintegration::kP
                    : r == 1 ? ImuPreintegration::kR
                             : ImuPreintegration::kV;
    analytic.block<3, 3>(3 * r, 0) = J.block<3, 3>(row, ImuPreintegration::kBa);
    analytic.block<3, 3>(3 * r, 3) = J.block<3, 3>(row, ImuPreintegration::kBg);
  }
  EXPECT_LT((analytic - numeric).norm(), 1e-3 * numeric.norm());
  std::printf("bias Jacobian: |analytic - numeric| / |numeric| = %.2e\n",
              (analytic - numeric).norm() / numeric.norm());
}

}  // namespace
}  // namespace mfvins
