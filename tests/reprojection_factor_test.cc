// The unit-sphere reprojection factor: tangent basis, chi-square at the truth with rays past
// 90 deg, and a two-frame, four-camera adjustment that recovers a perturbed pose.
#include "mfvins/estimator/reprojection_factor.h"

#include <gtest/gtest.h>

#include <random>

#include "mfvins/camera/kannala_brandt.h"
#include "mfvins/imu/imu_factor.h"
#include "mfvins/io/kalibr_yaml.h"
#include "support/test_paths.h"

namespace mfvins {
namespace {

void ToBlock(const SE3& T, double* b) {
  Eigen::Map<Vec3>{b} = T.translation();
  Eigen::Map<Quat>{b + 3} = T.rotation();
}

Vec3 Noisy(const Vec3& f, double sigma, std::mt19937& rng) {
  if (sigma <= 0.0) return f;
  std::normal_distribution<double> n(0.0, sigma);
  const Eigen::Matrix<double, 2, 3> B = TangentBasis(f);
  return (f + B.transpose() * Vec2(n(rng), n(rng))).normalized();
}

TEST(TangentBasis, IsOrthonormalAndTangentEverywhere) {
  std::mt19937 rng(1);
  std::normal_distribution<double> n;
  for (int i = 0; i < 1000; ++i) {
    const Vec3 f = i == 0 ? Vec3(0, 0, -1) : Vec3(n(rng), n(rng), n(rng)).normalized();
    const auto B = TangentBasis(f);
    EXPECT_LT((B * B.transpose() - Eigen::Matrix2d::Identity()).norm(), 1e-12);
    EXPECT_LT((B * f).norm(), 1e-12);
  }
}

struct Scene {
  CameraRig rig = LoadCamchain(test::SourceDir() + "/config/camchain-imucam.yaml");
  SE3 T_w_bi = SE3(ExpQuat(Vec3(0.01, -0.02, 0.3)), Vec3(1, 2, 0.45));
  SE3 T_w_bj = SE3(ExpQuat(Vec3(-0.01, 0.02, 0.45)), Vec3(1.6, 2.3, 0.46));
  struct Obs {
    int a, b;
    Vec3 f_i, f_j;
    double lambda;
  };
  // Points all around the robot; each seen by the camera whose axis is closest, in both
  // frames (some cross-camera pairs), bearings to past 90 deg.
  std::vector<Obs> Make(int n, double sigma, unsigned seed) const {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> u(-1, 1), d(1.5, 12.0);
    std::vector<Obs> out;
    while (static_cast<int>(out.size()) < n) {
      const Vec3 dir = Vec3(u(rng), u(rng), 0.6 * u(rng)).normalized();
      const Vec3 p_w = T_w_bi * (dir * d(rng));
      auto best = [&](const SE3& T_w_b) {
        int c = 0;
        double score = -2;
        for (int k = 0; k < 4; ++k) {
          const Vec3 p_c = (T_w_b * rig.cameras[k].T_b_c()).Inverse() * p_w;
          if (p_c.normalized().z() > score) {
            score = p_c.normalized().z();
            c = k;
          }
        }
        return c;
      };
      // Frame i: the camera facing the point. Frame j: any camera within 95 deg of it, so
      // a share of the observations lies past 90 deg.
      const int a = best(T_w_bi);
      std::vector<int> seeing;
      for (int k = 0; k < 4; ++k) {
        const Vec3 p_c = (T_w_bj * rig.cameras[k].T_b_c()).Inverse() * p_w;
        if (p_c.normalized().z() > std::cos(95.0 * M_PI / 180.0)) seeing.push_back(k);
      }
      const int b = seeing.empty() ? best(T_w_bj) : seeing[rng() % seeing.size()];
      const Vec3 p_a = (T_w_bi * rig.cameras[a].T_b_c()).Inverse() * p_w;
      const Vec3 p_b = (T_w_bj * rig.cameras[b].T_b_c()).Inverse() * p_w;
      out.push_back(
          {a, b, p_a.normalized(), Noisy(p_b.normalized(), sigma, rng), 1.0 / p_a.norm()});
    }
    return out;
  }
};

TEST(ReprojectionFactor, WhitenedResidualAtTheTruthIsChiSquare2) {
  const Scene s;
  const double sigma = 1.5 / 196.05;  // 1.5 px on the default lens
  const auto obs = s.Make(3000, sigma, 2);
  double pi[7], pj[7], ex[4][7];
  ToBlock(s.T_w_bi, pi);
  ToBlock(s.T_w_bj, pj);
  for (int c = 0; c < 4; ++c) ToBlock(s.rig.cameras[c].T_b_c(), ex[c]);
  double sum = 0;
  int past_90 = 0;
  for (const auto& o : obs) {
    sum += ReprojectionResidualAt(o.f_i, o.f_j, sigma, pi, pj, ex[o.a], ex[o.b], o.lambda)
               .squaredNorm();
    past_90 += o.f_j.z() < 0;
  }
  EXPECT_GT(past_90, 50);
  EXPECT_NEAR(sum / obs.size(), 2.0, 0.15);
}

// Returns the pose error after adjusting frame j, observations with `noise_px` of noise.
std::pair<double, double> AdjustSecondFrame(double noise_px) {
  const Scene s;
  const double sigma = 1.0 / 196.05;
  const auto obs = s.Make(400, noise_px * sigma, 3);
  double pi[7], pj[7], ex[4][7];
  ToBlock(s.T_w_bi, pi);
  ToBlock(s.T_w_bj * SE3(ExpQuat(Vec3(0.02, -0.03, 0.05)), Vec3(0.2, -0.1, 0.05)), pj);
  for (int c = 0; c < 4; ++c) ToBlock(s.rig.cameras[c].T_b_c(), ex[c]);
  std::vector<double> lambda;
  for (const auto& o : obs) lambda.push_back(o.lambda * 1.3);
  ceres::Problem problem;
  int cross = 0;
  for (size_t k = 0; k < obs.size(); ++k) {
    if (obs[k].a == obs[k].b) {
      problem.AddResidualBlock(MakeSameCameraReprojectionFactor(obs[k].f_i, obs[k].f_j, sigma),
                               new ceres::HuberLoss(1.0), pi, pj, ex[obs[k].a], &lambda[k]);
    } else {
      problem.AddResidualBlock(MakeReprojectionFactor(obs[k].f_i, obs[k].f_j, sigma),
                               new ceres::HuberLoss(1.0), pi, pj, ex[obs[k].a], ex[obs[k].b],
                               &lambda[k]);
      ++cross;
    }
  }
  EXPECT_GT(cross, 20);
  problem.SetManifold(pi, MakePoseManifold());
  problem.SetManifold(pj, MakePoseManifold());
  problem.SetParameterBlockConstant(pi);
  for (int c = 0; c < 4; ++c) {
    if (problem.HasParameterBlock(ex[c])) {
      problem.SetManifold(ex[c], MakePoseManifold());
      problem.SetParameterBlockConstant(ex[c]);
    }
  }
  // Two views fix everything but scale: five depths known (as from a depth sensor) fix it.
  for (size_t k = 0; k < 5; ++k) {
    lambda[k] = obs[k].lambda;
    problem.SetParameterBlockConstant(&lambda[k]);
  }
  ceres::Solver::Options opts;
  opts.max_num_iterations = 50;
  ceres::Solver::Summary summary;
  ceres::Solve(opts, &problem, &summary);
  EXPECT_TRUE(summary.IsSolutionUsable());
  const SE3 est(Eigen::Map<Quat>(pj + 3), Eigen::Map<Vec3>(pj));
  const SE3 err = s.T_w_bj.Inverse() * est;
  return {err.translation().norm(), LogQuat(err.rotation()).norm() * 180 / M_PI};
}

TEST(ReprojectionFactor, TwoFramesFourCamerasRecoverAPerturbedPose) {
  // Exact observations: the perturbation (0.23 m, 3.5 deg) is undone exactly.
  const auto exact = AdjustSecondFrame(0.0);
  EXPECT_LT(exact.first, 1e-6);
  EXPECT_LT(exact.second, 1e-5);
  // 1 px of noise, scale held by five known depths: centimetre level.
  const auto noisy = AdjustSecondFrame(1.0);
  EXPECT_LT(noisy.first, 0.03);
  EXPECT_LT(noisy.second, 0.1);
  std::printf("two-frame adjustment with 1 px noise: %.4f m, %.4f deg\n", noisy.first,
              noisy.second);
}

// An analytic factor against its automatic-differentiation twin at one state: the residuals'
// difference and the worst relative difference of the tangent-space Jacobians (ambient
// Jacobian times the manifold's PlusJacobian; the last block is the inverse depth).
// Blocks of size 7 are poses (compared in their tangent space), the others Euclidean.
std::pair<double, double> AnalyticVersusAutomatic(const ceres::CostFunction& a,
                                                  const ceres::CostFunction& b,
                                                  const std::vector<const double*>& params) {
  std::unique_ptr<ceres::Manifold> manifold(MakePoseManifold());
  const std::vector<int32_t>& sizes = a.parameter_block_sizes();
  std::vector<std::vector<double>> Ja(sizes.size()), Jb(sizes.size());
  std::vector<double*> jac_a, jac_b;
  for (size_t k = 0; k < sizes.size(); ++k) {
    Ja[k].assign(2 * sizes[k], 0.0);
    Jb[k].assign(2 * sizes[k], 0.0);
    jac_a.push_back(Ja[k].data());
    jac_b.push_back(Jb[k].data());
  }
  Vec2 ra, rb;
  EXPECT_TRUE(a.Evaluate(params.data(), ra.data(), jac_a.data()));
  EXPECT_TRUE(b.Evaluate(params.data(), rb.data(), jac_b.data()));
  double worst_j = 0.0;
  for (size_t k = 0; k < sizes.size(); ++k) {
    if (sizes[k] == 7) {
      using RowJ = Eigen::Matrix<double, 2, 7, Eigen::RowMajor>;
      Eigen::Matrix<double, 7, 6, Eigen::RowMajor> P;
      manifold->PlusJacobian(params[k], P.data());
      const Eigen::Matrix<double, 2, 6> ta = Eigen::Map<RowJ>(Ja[k].data()) * P,
                                        tb = Eigen::Map<RowJ>(Jb[k].data()) * P;
      worst_j = std::max(worst_j, (ta - tb).norm() / std::max(1.0, tb.norm()));
    } else {
      const Eigen::Map<Eigen::VectorXd> ja(Ja[k].data(), Ja[k].size()),
          jb(Jb[k].data(), Jb[k].size());
      worst_j = std::max(worst_j, (ja - jb).norm() / std::max(1.0, jb.norm()));
    }
  }
  return {(ra - rb).norm(), worst_j};
}

// The analytic same-camera factor against its twin on random states, rays past 90 deg
// included; then the two-camera factor (a cross-camera view in a later frame) with two
// random extrinsics.
TEST(ReprojectionFactor, AnalyticJacobiansMatchAutomaticDifferentiation) {
  std::mt19937 rng(7);
  std::normal_distribution<double> n;
  double worst_r[2] = {0, 0}, worst_j[2] = {0, 0};
  for (int trial = 0; trial < 200; ++trial) {
    auto random_pose = [&](double s) {
      return SE3(ExpQuat(Vec3(n(rng), n(rng), n(rng)) * 0.7), Vec3(n(rng), n(rng), n(rng)) * s);
    };
    double pi[7], pj[7], ex_a[7], ex_b[7];
    ToBlock(random_pose(2.0), pi);
    ToBlock(random_pose(2.0), pj);
    ToBlock(random_pose(0.3), ex_a);
    ToBlock(random_pose(0.3), ex_b);
    const Vec3 f_i = Vec3(n(rng), n(rng), n(rng)).normalized();
    const Vec3 f_j = Vec3(n(rng), n(rng), n(rng)).normalized();
    const double lambda = 0.05 + 0.5 * std::abs(n(rng));
    std::unique_ptr<ceres::CostFunction> same(MakeSameCameraReprojectionFactor(f_i, f_j, 0.005));
    std::unique_ptr<ceres::CostFunction> same_ad(
        MakeSameCameraReprojectionFactorAutoDiff(f_i, f_j, 0.005));
    std::unique_ptr<ceres::CostFunction> two(MakeReprojectionFactor(f_i, f_j, 0.005));
    std::unique_ptr<ceres::CostFunction> two_ad(MakeReprojectionFactorAutoDiff(f_i, f_j, 0.005));
    const auto d_same = AnalyticVersusAutomatic(*same, *same_ad, {pi, pj, ex_a, &lambda});
    const auto d_two = AnalyticVersusAutomatic(*two, *two_ad, {pi, pj, ex_a, ex_b, &lambda});
    worst_r[0] = std::max(worst_r[0], d_same.first);
    worst_j[0] = std::max(worst_j[0], d_same.second);
    worst_r[1] = std::max(worst_r[1], d_two.first);
    worst_j[1] = std::max(worst_j[1], d_two.second);
    // Blocks held constant get no Jacobian, and the others do not change.
    Eigen::Matrix<double, 2, 7, Eigen::RowMajor> J1, J1_all[4];
    Vec2 r1, r_all, l_all;
    const double* params[5] = {pi, pj, ex_a, ex_b, &lambda};
    double* all[5] = {J1_all[0].data(), J1_all[1].data(), J1_all[2].data(), J1_all[3].data(),
                      l_all.data()};
    double* some[5] = {nullptr, J1.data(), nullptr, nullptr, nullptr};
    ASSERT_TRUE(two->Evaluate(params, r_all.data(), all));
    ASSERT_TRUE(two->Evaluate(params, r1.data(), some));
    EXPECT_EQ(r1, r_all);
    EXPECT_EQ(J1, J1_all[1]);
  }
  for (int k = 0; k < 2; ++k) {
    EXPECT_LT(worst_r[k], 1e-12) << k;
    EXPECT_LT(worst_j[k], 1e-9) << k;
    std::printf("%s, analytic vs automatic: residual %.1e, tangent Jacobian %.1e (relative)\n",
                k == 0 ? "same camera" : "two cameras", worst_r[k], worst_j[k]);
  }
}

// The along-flow whitening: the residual's part along the given tangent direction shrinks by
// the factor, the part across stays, and the Jacobians follow the residual (a numeric
// derivative of the wrapped factor's residual matches them).
// pixel_whitening: on the axis of a fisheye the whitening is a rotation (a pixel is 1 / fx rad
// either way); 80 deg off it, the direction across the radius weighs theta_d / sin(theta) of
// the angle's weight and the radial one d(theta_d) / d(theta), as the lens maps them.
TEST(ReprojectionFactor, PixelWhiteningFollowsTheLensAtTheRim) {
  Kb4Intrinsics in;
  in.fx = in.fy = 196.05;
  in.cx = 319.5;
  in.cy = 179.5;
  in.k = {0.015, -0.004, 0.0006, -0.00004};
  const KannalaBrandt4 lens(640, 360, in);
  Mat23 J;
  const Vec3 axis = Vec3::UnitZ();
  ASSERT_TRUE(lens.Project(axis, &J));
  const Eigen::Matrix2d W0 = PixelWhitening(axis, J, in.fx);
  EXPECT_LT((W0.transpose() * W0 - Eigen::Matrix2d::Identity()).norm(), 1e-9);
  const double th = 80.0 * M_PI / 180.0;
  const Vec3 f(std::sin(th), 0.0, std::cos(th));
  ASSERT_TRUE(lens.Project(f, &J));
  const Eigen::Matrix2d W = PixelWhitening(f, J, in.fx);
  double td = 0.0, dtd = 0.0;
  for (int i = 0; i < 5; ++i) {
    const double k = i == 0 ? 1.0 : in.k[i - 1];
    td += k * std::pow(th, 2 * i + 1);
    dtd += k * (2 * i + 1) * std::pow(th, 2 * i);
  }
  const Eigen::JacobiSVD<Eigen::Matrix2d> svd(W);
  EXPECT_NEAR(svd.singularValues()(0), std::max(td / std::sin(th), dtd), 1e-6);
  EXPECT_NEAR(svd.singularValues()(1), std::min(td / std::sin(th), dtd), 1e-6);
  EXPECT_GT(td / std::sin(th), 1.4);  // the rim's tangential gain is not small
}

TEST(ReprojectionFactor, AlongFlowWhiteningScalesOnlyTheAlongPart) {
  std::mt19937 rng(3);
  std::normal_distribution<double> n;
  for (int trial = 0; trial < 50; ++trial) {
    const Vec3 f_i = Vec3(n(rng), n(rng), n(rng)).normalized();
    const Vec3 f_j = Vec3(n(rng), n(rng), n(rng)).normalized();
    const Eigen::Matrix<double, 2, 3> B = TangentBasis(f_j);
    const Vec3 flow = B.transpose() * Vec2(n(rng), n(rng)) + 0.3 * f_j;  // off-plane part ignored
    const Eigen::Matrix2d W = AlongFlowWhitening(f_j, flow, 3.0);
    const Vec2 u = (B * flow).normalized();
    const Vec2 v(-u.y(), u.x());
    EXPECT_LT((W * u - u / 3.0).norm(), 1e-12);
    EXPECT_LT((W * v - v).norm(), 1e-12);
    EXPECT_EQ(AlongFlowWhitening(f_j, Vec3::Zero(), 3.0), Eigen::Matrix2d::Identity());
    double pi[7], pj[7], ex[7];
    ToBlock(SE3(ExpQuat(Vec3(n(rng), n(rng), n(rng)) * 0.3), Vec3(n(rng), n(rng), n(rng))), pi);
    ToBlock(SE3(ExpQuat(Vec3(n(rng), n(rng), n(rng)) * 0.3), Vec3(n(rng), n(rng), n(rng))), pj);
    ToBlock(SE3(ExpQuat(Vec3(n(rng), n(rng), n(rng)) * 0.1), Vec3(n(rng), n(rng), n(rng)) * 0.1),
            ex);
    const double lambda = 0.2 + 0.3 * std::abs(n(rng));
    std::unique_ptr<ceres::CostFunction> plain(MakeSameCameraReprojectionFactor(f_i, f_j, 0.005));
    std::unique_ptr<ceres::CostFunction> white(
        MakeWhitenedFactor(MakeSameCameraReprojectionFactor(f_i, f_j, 0.005), W));
    ASSERT_EQ(white->parameter_block_sizes(), plain->parameter_block_sizes());
    const double* params[4] = {pi, pj, ex, &lambda};
    Eigen::Matrix<double, 2, 7, Eigen::RowMajor> Jp[3], Jw[3];
    Vec2 lp, lw, rp, rw;
    double* jp[4] = {Jp[0].data(), Jp[1].data(), Jp[2].data(), lp.data()};
    double* jw[4] = {Jw[0].data(), Jw[1].data(), Jw[2].data(), lw.data()};
    ASSERT_TRUE(plain->Evaluate(params, rp.data(), jp));
    ASSERT_TRUE(white->Evaluate(params, rw.data(), jw));
    EXPECT_LT((rw - W * rp).norm(), 1e-12 * (1 + rp.norm()));
    for (int b = 0; b < 3; ++b) EXPECT_LT((Jw[b] - W * Jp[b]).norm(), 1e-9 * (1 + Jp[b].norm()));
    EXPECT_LT((lw - W * lp).norm(), 1e-9 * (1 + lp.norm()));
    // The inverse depth's derivative, numerically, through the wrapper alone.
    const double h = 1e-7;
    const double up = lambda + h, down = lambda - h;
    Vec2 r_up, r_down;
    const double* p_up[4] = {pi, pj, ex, &up};
    const double* p_down[4] = {pi, pj, ex, &down};
    ASSERT_TRUE(white->Evaluate(p_up, r_up.data(), nullptr));
    ASSERT_TRUE(white->Evaluate(p_down, r_down.data(), nullptr));
    EXPECT_LT(((r_up - r_down) / (2 * h) - lw).norm(), 1e-4 * (1 + lw.norm()));
  }
}

// The time-offset factor (online per-camera offsets): analytic against its AutoDiff twin,
// the same as the same-camera factor at dt = 0, and zero where the offset moves both bearings
// onto the point's true rays.
TEST(ReprojectionFactor, TimeOffsetFactorMatchesItsTwinAndFindsTheOffset) {
  std::mt19937 rng(11);
  std::normal_distribution<double> n;
  double worst_r = 0, worst_j = 0;
  for (int trial = 0; trial < 200; ++trial) {
    auto random_pose = [&](double s) {
      return SE3(ExpQuat(Vec3(n(rng), n(rng), n(rng)) * 0.7), Vec3(n(rng), n(rng), n(rng)) * s);
    };
    double pi[7], pj[7], ex[7];
    ToBlock(random_pose(2.0), pi);
    ToBlock(random_pose(2.0), pj);
    ToBlock(random_pose(0.3), ex);
    const Vec3 f_i = Vec3(n(rng), n(rng), n(rng)).normalized();
    const Vec3 f_j = Vec3(n(rng), n(rng), n(rng)).normalized();
    const Vec3 g_i = Vec3(n(rng), n(rng), n(rng)) * 0.5, g_j = Vec3(n(rng), n(rng), n(rng)) * 0.5;
    const double lambda = 0.05 + 0.5 * std::abs(n(rng)), dt = 0.02 * n(rng);
    std::unique_ptr<ceres::CostFunction> f(
        MakeTimeOffsetReprojectionFactor(f_i, g_i, f_j, g_j, 0.005));
    std::unique_ptr<ceres::CostFunction> f_ad(
        MakeTimeOffsetReprojectionFactorAutoDiff(f_i, g_i, f_j, g_j, 0.005));
    const auto d = AnalyticVersusAutomatic(*f, *f_ad, {pi, pj, ex, &lambda, &dt});
    worst_r = std::max(worst_r, d.first);
    worst_j = std::max(worst_j, d.second);
    // At dt = 0 it is the same-camera factor.
    std::unique_ptr<ceres::CostFunction> same(MakeSameCameraReprojectionFactor(f_i, f_j, 0.005));
    const double zero = 0.0;
    const double* with_dt[5] = {pi, pj, ex, &lambda, &zero};
    const double* without[4] = {pi, pj, ex, &lambda};
    Vec2 r_dt, r_same;
    ASSERT_TRUE(f->Evaluate(with_dt, r_dt.data(), nullptr));
    ASSERT_TRUE(same->Evaluate(without, r_same.data(), nullptr));
    EXPECT_LT((r_dt - r_same).norm(), 1e-12);
  }
  EXPECT_LT(worst_r, 1e-12);
  EXPECT_LT(worst_j, 1e-9);
  std::printf("time offset, analytic vs automatic: residual %.1e, tangent Jacobian %.1e\n", worst_r,
              worst_j);
  // A point seen from two poses, each bearing measured 15 ms late along its rate: the residual
  // vanishes at dt = 0.015 and not at 0.
  const SE3 T_i(ExpQuat(Vec3(0.0, 0.1, 0.0)), Vec3(0, 0, 0)), T_j(Quat::Identity(), Vec3(1, 0, 0));
  const Vec3 P_w(0.5, 0.3, 4.0);
  const Vec3 b_i = (T_i.Inverse() * P_w).normalized(), b_j = (T_j.Inverse() * P_w).normalized();
  const Vec3 g_i = Vec3(0.3, -0.2, 0.1) - b_i * b_i.dot(Vec3(0.3, -0.2, 0.1));
  const Vec3 g_j = Vec3(-0.1, 0.4, 0.2) - b_j * b_j.dot(Vec3(-0.1, 0.4, 0.2));
  const double true_dt = 0.015;
  const Vec3 m_i = (b_i - g_i * true_dt).normalized(), m_j = (b_j - g_j * true_dt).normalized();
  std::unique_ptr<ceres::CostFunction> f(MakeTimeOffsetReprojectionFactor(m_i, g_i, m_j, g_j, 1.0));
  double pose_i[7], pose_j[7], ex[7];
  ToBlock(T_i, pose_i);
  ToBlock(T_j, pose_j);
  ToBlock(SE3(Quat::Identity(), Vec3::Zero()), ex);
  const double lambda = 1.0 / (T_i.Inverse() * P_w).norm();
  auto residual = [&](double dt) {
    const double* x[5] = {pose_i, pose_j, ex, &lambda, &dt};
    Vec2 r;
    EXPECT_TRUE(f->Evaluate(x, r.data(), nullptr));
    return r.norm();
  };
  EXPECT_GT(residual(0.0), 1e-3);
  EXPECT_LT(residual(true_dt), 2e-4);  // first order in dt: |g| dt^2 terms remain
}

// The cross-camera factors with both cameras' time offsets are the plain ones at zero
// offsets, and vanish at the offsets that moved each camera's bearing off the point.
TEST(ReprojectionFactor, CrossCameraTimeOffsetFactorsReduceToThePlainOnes) {
  const SE3 T_b_ca(ExpQuat(Vec3(0.0, 0.3, 0.1)), Vec3(0.1, 0.0, 0.0));
  const SE3 T_b_cb(ExpQuat(Vec3(0.0, -0.4, 0.0)), Vec3(-0.05, 0.1, 0.0));
  const Vec3 P_b(0.4, 2.0, 3.0);
  const Vec3 a = (T_b_ca.Inverse() * P_b).normalized(), b = (T_b_cb.Inverse() * P_b).normalized();
  const Vec3 g_a = Vec3(0.2, 0.1, -0.3) - a * a.dot(Vec3(0.2, 0.1, -0.3));
  const Vec3 g_b = Vec3(-0.3, 0.2, 0.1) - b * b.dot(Vec3(-0.3, 0.2, 0.1));
  const double dt_a = 0.012, dt_b = -0.008;
  const Vec3 m_a = (a - g_a * dt_a).normalized(), m_b = (b - g_b * dt_b).normalized();
  const SE3 T_cb_ca = T_b_cb.Inverse() * T_b_ca;
  const double lambda = 1.0 / (T_b_ca.Inverse() * P_b).norm();
  double ex_a[7], ex_b[7];
  ToBlock(T_b_ca, ex_a);
  ToBlock(T_b_cb, ex_b);
  std::unique_ptr<ceres::CostFunction> fixed(
      MakeFixedRigDepthTimeOffsetFactor(m_a, g_a, m_b, g_b, T_cb_ca, 0.01));
  std::unique_ptr<ceres::CostFunction> same(
      MakeSameFrameTimeOffsetFactor(m_a, g_a, m_b, g_b, 0.01));
  std::unique_ptr<ceres::CostFunction> plain(MakeFixedRigDepthFactor(m_a, m_b, T_cb_ca, 0.01));
  auto eval_fixed = [&](double da, double db) {
    const double* x[3] = {&lambda, &da, &db};
    Vec2 r;
    EXPECT_TRUE(fixed->Evaluate(x, r.data(), nullptr));
    return r;
  };
  auto eval_same = [&](double da, double db) {
    const double* x[5] = {ex_a, ex_b, &lambda, &da, &db};
    Vec2 r;
    EXPECT_TRUE(same->Evaluate(x, r.data(), nullptr));
    return r;
  };
  const double* xp[1] = {&lambda};
  Vec2 r_plain;
  ASSERT_TRUE(plain->Evaluate(xp, r_plain.data(), nullptr));
  EXPECT_LT((eval_fixed(0, 0) - r_plain).norm(), 1e-12);
  EXPECT_LT((eval_same(0, 0) - r_plain).norm(), 1e-9);
  EXPECT_GT(r_plain.norm(), 1e-2);
  EXPECT_LT(eval_fixed(dt_a, dt_b).norm(), 1e-2 * r_plain.norm());
  EXPECT_LT(eval_same(dt_a, dt_b).norm(), 1e-2 * r_plain.norm());
}

TEST(ReprojectionFactor, FixedRigDepthFactorMatchesTheTwoCameraSameFrameFactor) {
  // The analytic depth-only factor of a cross-camera match against the automatic one on the
  // two extrinsics and the depth: same residual, same derivative in lambda.
  std::mt19937 rng(9);
  std::normal_distribution<double> n;
  double worst_r = 0.0, worst_j = 0.0;
  for (int trial = 0; trial < 200; ++trial) {
    double ex_a[7], ex_b[7];
    ToBlock(SE3(ExpQuat(Vec3(n(rng), n(rng), n(rng))), Vec3(n(rng), n(rng), n(rng)) * 0.2), ex_a);
    ToBlock(SE3(ExpQuat(Vec3(n(rng), n(rng), n(rng))), Vec3(n(rng), n(rng), n(rng)) * 0.2), ex_b);
    const Vec3 f_a = Vec3(n(rng), n(rng), n(rng)).normalized();
    const Vec3 f_b = Vec3(n(rng), n(rng), n(rng)).normalized();
    double lambda = 0.05 + 0.5 * std::abs(n(rng));
    const SE3 T_b_ca(Quat(ex_a + 3), Vec3(ex_a)), T_b_cb(Quat(ex_b + 3), Vec3(ex_b));
    std::unique_ptr<ceres::CostFunction> fixed(
        MakeFixedRigDepthFactor(f_a, f_b, T_b_cb.Inverse() * T_b_ca, 0.005));
    std::unique_ptr<ceres::CostFunction> full(MakeSameFrameReprojectionFactor(f_a, f_b, 0.005));
    Vec2 r1, r2, j1;
    Eigen::Matrix<double, 2, 7, Eigen::RowMajor> Ja, Jb;
    Vec2 j2;
    const double* p1[1] = {&lambda};
    const double* p2[3] = {ex_a, ex_b, &lambda};
    double* jac1[1] = {j1.data()};
    double* jac2[3] = {Ja.data(), Jb.data(), j2.data()};
    ASSERT_TRUE(fixed->Evaluate(p1, r1.data(), jac1));
    ASSERT_TRUE(full->Evaluate(p2, r2.data(), jac2));
    worst_r = std::max(worst_r, (r1 - r2).norm());
    worst_j = std::max(worst_j, (j1 - j2).norm() / std::max(1.0, j2.norm()));
  }
  EXPECT_LT(worst_r, 1e-9);
  EXPECT_LT(worst_j, 1e-9);
}

}  // namespace
}  // namespace mfvins
