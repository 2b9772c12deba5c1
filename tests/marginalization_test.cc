// Marginalization: eliminating the oldest state of an IMU chain into a prior leaves the
// solution of the kept states what the full problem gives.
#include "mfvins/estimator/marginalization.h"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cstdlib>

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

// r = sum_b A_b x_b - c over Euclidean blocks: a linear residual, whose H and g are known.
class LinearResidual final : public ceres::CostFunction {
 public:
  LinearResidual(std::vector<Eigen::MatrixXd> A, Eigen::VectorXd c) : A_(std::move(A)), c_(c) {
    set_num_residuals(static_cast<int>(c_.size()));
    for (const auto& a : A_) mutable_parameter_block_sizes()->push_back(static_cast<int>(a.cols()));
  }
  bool Evaluate(double const* const* x, double* residuals, double** jac) const override {
    Eigen::Map<Eigen::VectorXd> r(residuals, c_.size());
    r = -c_;
    for (size_t b = 0; b < A_.size(); ++b) {
      r += A_[b] * Eigen::Map<const Eigen::VectorXd>(x[b], A_[b].cols());
      if (jac && jac[b])
        Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(
            jac[b], A_[b].rows(), A_[b].cols()) = A_[b];
    }
    return true;
  }

 private:
  std::vector<Eigen::MatrixXd> A_;
  Eigen::VectorXd c_;
};

// The window's oldest-frame case: a dropped 6-vector (the frame) and dropped scalars (inverse
// depths anchored in it), each scalar sharing residuals with the frame and the kept blocks but
// with no other scalar. The prior must be the dense Schur complement H_kk - H_kd H_dd^-1 H_dk.
TEST(Marginalization, DroppedScalarsGiveTheDenseSchurComplement) {
  std::srand(3);
  const int kScalars = 12;
  std::vector<double> frame(6, 0.1), kept_a(6, -0.2), kept_b(3, 0.3), depth(kScalars, 0.5);
  std::vector<LinearizableResidual> res;
  auto add = [&](std::vector<double*> blocks, std::vector<int> sizes, int rows) {
    std::vector<Eigen::MatrixXd> A;
    for (int s : sizes) A.push_back(Eigen::MatrixXd::Random(rows, s));
    res.push_back(
        {std::make_shared<LinearResidual>(A, Eigen::VectorXd::Random(rows)), nullptr, blocks});
  };
  add({frame.data()}, {6}, 6);                    // earlier information on the frame
  add({frame.data(), kept_a.data()}, {6, 6}, 9);  // an IMU-like link to the next frame
  for (int i = 0; i < kScalars; ++i) {
    add({frame.data(), kept_a.data(), &depth[i]}, {6, 6, 1}, 2);
    add({frame.data(), kept_b.data(), &depth[i]}, {6, 3, 1}, 2);
  }
  std::set<double*> drop = {frame.data()};
  for (double& d : depth) drop.insert(&d);
  const auto prior = MarginalizationPrior::Build(res, drop, {});
  ASSERT_EQ(prior->kept_blocks(), (std::vector<double*>{kept_a.data(), kept_b.data()}));

  // The dense reference, in the order frame, scalars, kept_a, kept_b.
  std::map<double*, int> at = {
      {frame.data(), 0}, {kept_a.data(), 6 + kScalars}, {kept_b.data(), 12 + kScalars}};
  for (int i = 0; i < kScalars; ++i) at[&depth[i]] = 6 + i;
  const int n = 15 + kScalars, m = 6 + kScalars;
  Eigen::MatrixXd H = Eigen::MatrixXd::Zero(n, n);
  Eigen::VectorXd g = Eigen::VectorXd::Zero(n);
  for (const auto& r : res) {
    const int rows = r.cost->num_residuals();
    Eigen::MatrixXd J = Eigen::MatrixXd::Zero(rows, n);
    std::vector<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>> jb;
    std::vector<double*> jp;
    for (size_t b = 0; b < r.blocks.size(); ++b) {
      jb.emplace_back(rows, r.cost->parameter_block_sizes()[b]);
      jp.push_back(jb.back().data());
    }
    Eigen::VectorXd e(rows);
    r.cost->Evaluate(r.blocks.data(), e.data(), jp.data());
    for (size_t b = 0; b < r.blocks.size(); ++b)
      J.middleCols(at[r.blocks[b]], jb[b].cols()) = jb[b];
    H += J.transpose() * J;
    g += J.transpose() * e;
  }
  const Eigen::MatrixXd Hdd_inv = H.topLeftCorner(m, m).inverse();
  const Eigen::MatrixXd Hs = H.bottomRightCorner(15 - 6, 15 - 6) -
                             H.bottomLeftCorner(9, m) * Hdd_inv * H.topRightCorner(m, 9);
  const Eigen::VectorXd gs = g.tail(9) - H.bottomLeftCorner(9, m) * Hdd_inv * g.head(m);

  // The prior at its linearization point: r = r0, J = J*; so J*^T J* = H* and J*^T r0 = b*.
  std::vector<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>> jb = {
      Eigen::MatrixXd(prior->dimension(), 6), Eigen::MatrixXd(prior->dimension(), 3)};
  double* jp[2] = {jb[0].data(), jb[1].data()};
  const double* x[2] = {kept_a.data(), kept_b.data()};
  Eigen::VectorXd r0(prior->dimension());
  ASSERT_TRUE(prior->Evaluate(x, r0.data(), jp));
  Eigen::MatrixXd Js(prior->dimension(), 9);
  Js << jb[0], jb[1];
  EXPECT_LT((Js.transpose() * Js - Hs).norm(), 1e-8 * Hs.norm());
  EXPECT_LT((Js.transpose() * r0 - gs).norm(), 1e-8 * gs.norm());
}

// MarginalInformation: the information a whole problem holds on some of its blocks, every
// other one eliminated (the scalars through their diagonal), is the inverse of those blocks'
// covariance: the dense Schur complement of the full Hessian.
TEST(Marginalization, MarginalInformationIsTheInverseOfTheKeptBlocksCovariance) {
  std::srand(5);
  const int kScalars = 10;
  std::vector<double> a(6, 0.1), b(6, -0.2), k(3, 0.3), depth(kScalars, 0.5);
  std::vector<std::shared_ptr<ceres::CostFunction>> costs;
  ceres::Problem::Options po;
  po.cost_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  ceres::Problem problem(po);
  std::vector<std::pair<ceres::CostFunction*, std::vector<double*>>> all;
  auto add = [&](std::vector<double*> blocks, std::vector<int> sizes, int rows) {
    std::vector<Eigen::MatrixXd> A;
    for (int s : sizes) A.push_back(Eigen::MatrixXd::Random(rows, s));
    costs.push_back(std::make_shared<LinearResidual>(A, Eigen::VectorXd::Random(rows)));
    problem.AddResidualBlock(costs.back().get(), nullptr, blocks);
    all.push_back({costs.back().get(), blocks});
  };
  add({a.data()}, {6}, 6);
  add({a.data(), b.data()}, {6, 6}, 9);
  add({k.data()}, {3}, 1);  // a weak prior: k is told mostly through the others
  for (int i = 0; i < kScalars; ++i) {
    add({a.data(), k.data(), &depth[i]}, {6, 3, 1}, 2);
    add({b.data(), k.data(), &depth[i]}, {6, 3, 1}, 2);
  }
  std::set<double*> scalars;
  for (double& d : depth) scalars.insert(&d);
  const Eigen::MatrixXd info = MarginalInformation(&problem, {k.data()}, scalars);

  // The dense reference, in the order a, b, scalars, k.
  std::map<double*, int> at = {{a.data(), 0}, {b.data(), 6}, {k.data(), 12 + kScalars}};
  for (int i = 0; i < kScalars; ++i) at[&depth[i]] = 12 + i;
  const int n = 15 + kScalars;
  Eigen::MatrixXd H = Eigen::MatrixXd::Zero(n, n);
  for (const auto& [cost, blocks] : all) {
    const int rows = cost->num_residuals();
    Eigen::MatrixXd J = Eigen::MatrixXd::Zero(rows, n);
    std::vector<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>> jb;
    std::vector<double*> jp;
    for (size_t i = 0; i < blocks.size(); ++i) {
      jb.emplace_back(rows, cost->parameter_block_sizes()[i]);
      jp.push_back(jb.back().data());
    }
    Eigen::VectorXd e(rows);
    cost->Evaluate(blocks.data(), e.data(), jp.data());
    for (size_t i = 0; i < blocks.size(); ++i) J.middleCols(at[blocks[i]], jb[i].cols()) = jb[i];
    H += J.transpose() * J;
  }
  const Eigen::MatrixXd covariance_k = H.inverse().bottomRightCorner(3, 3);
  ASSERT_EQ(info.rows(), 3);
  EXPECT_LT((info - covariance_k.inverse()).norm(), 1e-7 * info.norm());

  // A constant block counts as known: its columns leave the elimination.
  problem.SetParameterBlockConstant(b.data());
  const Eigen::MatrixXd known_b = MarginalInformation(&problem, {k.data()}, scalars);
  std::vector<int> keep;
  for (int i = 0; i < n; ++i)
    if (i < 6 || i >= 12) keep.push_back(i);
  Eigen::MatrixXd Hr(keep.size(), keep.size());
  for (size_t i = 0; i < keep.size(); ++i)
    for (size_t j = 0; j < keep.size(); ++j) Hr(i, j) = H(keep[i], keep[j]);
  const Eigen::MatrixXd expected = Hr.inverse().bottomRightCorner(3, 3).inverse();
  EXPECT_LT((known_b - expected).norm(), 1e-7 * expected.norm());
  EXPECT_GT((known_b - info).norm(), 1e-3 * info.norm());  // knowing b tells k more
}

}  // namespace
}  // namespace mfvins
