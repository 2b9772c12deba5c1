// Trajectory evaluation against cases computed by hand: known transforms and noise, each
// alignment mode, RPE of a known scale drift, interpolation, and the file readers.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <random>

#include "mfvins/eval/trajectory_eval.h"
#include "mfvins/io/config_error.h"

namespace mfvins {
namespace {

std::vector<StampedPose> Loop(int n = 600) {
  std::vector<StampedPose> gt;
  for (int i = 0; i < n; ++i) {
    const double t = 0.1 * i, a = 0.05 * t;
    const Vec3 p(10 * std::cos(a), 6 * std::sin(a), 0.5 + 0.2 * std::sin(0.3 * t));
    gt.push_back({t, SE3(ExpQuat(Vec3(0.02 * std::sin(t), 0.01, a + M_PI / 2)), p)});
  }
  return gt;
}

// est = S^-1 (gt + noise): after a perfect alignment the residual is the noise.
std::vector<StampedPose> Transformed(const std::vector<StampedPose>& gt, double s, const Mat3& R,
                                     const Vec3& t, double sigma, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> n(0.0, sigma);
  std::vector<StampedPose> est;
  for (const auto& g : gt) {
    const Vec3 p = g.T_w_b.translation() + Vec3(n(rng), n(rng), n(rng));
    est.push_back({g.t, SE3(Mat3(R.transpose() * g.T_w_b.R()), Vec3(R.transpose() * (p - t) / s))});
  }
  return est;
}

TEST(TrajectoryEval, NoneModeGivesTheRawErrorComputedByHand) {
  std::vector<StampedPose> gt, est;
  const Vec3 offsets[3] = {Vec3(0, 0, 0), Vec3(3, 0, 0), Vec3(0, 0, 4)};
  for (int i = 0; i < 3; ++i) {
    const SE3 T(Quat::Identity(), Vec3(i, 0, 0));
    gt.push_back({double(i), T});
    est.push_back({double(i), SE3(Quat::Identity(), T.translation() + offsets[i])});
  }
  const EvalResult r = EvaluateTrajectory(est, gt, AlignMode::kNone, {});
  EXPECT_NEAR(r.ate_rmse_m, std::sqrt(25.0 / 3.0), 1e-12);
  EXPECT_NEAR(r.ate_mean_m, 7.0 / 3.0, 1e-12);
  EXPECT_NEAR(r.ate_max_m, 4.0, 1e-12);
  EXPECT_NEAR(r.path_length_m, 2.0, 1e-12);
}

TEST(TrajectoryEval, Se3AlignmentUndoesAKnownTransform) {
  const auto gt = Loop();
  const Mat3 R = ExpSO3(Vec3(0.3, -0.2, 1.1));
  const Vec3 t(5, -3, 2);
  const double sigma = 0.01;
  const auto est = Transformed(gt, 1.0, R, t, sigma, 1);
  const EvalResult r = EvaluateTrajectory(est, gt, AlignMode::kSe3);
  EXPECT_NEAR(r.ate_rmse_m, sigma * std::sqrt(3.0), 0.1 * sigma * std::sqrt(3.0));
  EXPECT_LT((r.alignment.R - R).norm(), 1e-2);
  EXPECT_LT((r.alignment.t - t).norm(), 2e-2);
  EXPECT_LT(r.rot_rmse_deg, 0.05);
  // Without alignment the same estimate is metres off.
  EXPECT_GT(EvaluateTrajectory(est, gt, AlignMode::kNone).ate_rmse_m, 3.0);
}

TEST(TrajectoryEval, Sim3RecoversScale) {
  const auto gt = Loop();
  const auto est = Transformed(gt, 0.7, ExpSO3(Vec3(0.0, 0.4, -0.5)), Vec3(1, 2, 3), 0.01, 2);
  const EvalResult r = EvaluateTrajectory(est, gt, AlignMode::kSim3);
  EXPECT_NEAR(r.alignment.scale, 0.7, 1e-3);
  EXPECT_NEAR(r.ate_rmse_m, 0.01 * std::sqrt(3.0), 0.002);
  EXPECT_GT(EvaluateTrajectory(est, gt, AlignMode::kSe3).ate_rmse_m, 0.5);  // scale left in
}

TEST(TrajectoryEval, PosYawAlignsYawAndTranslationOnly) {
  const auto gt = Loop();
  const Mat3 yaw = Eigen::AngleAxisd(2.0, Vec3::UnitZ()).toRotationMatrix();
  const EvalResult a =
      EvaluateTrajectory(Transformed(gt, 1.0, yaw, Vec3(4, 4, -1), 0.0, 3), gt, AlignMode::kPosYaw);
  EXPECT_LT(a.ate_rmse_m, 1e-9);
  EXPECT_LT((a.alignment.R - yaw).norm(), 1e-9);
  // A roll is observable for VIO: posyaw leaves it, se3 removes it.
  const Mat3 roll = ExpSO3(Vec3(0.1, 0, 0)) * yaw;
  const auto rolled = Transformed(gt, 1.0, roll, Vec3::Zero(), 0.0, 4);
  EXPECT_GT(EvaluateTrajectory(rolled, gt, AlignMode::kPosYaw).ate_rmse_m, 0.05);
  EXPECT_LT(EvaluateTrajectory(rolled, gt, AlignMode::kSe3).ate_rmse_m, 1e-9);
}

TEST(TrajectoryEval, RpeOfAOnePercentScaleDrift) {
  std::vector<StampedPose> gt, est;
  for (int i = 0; i <= 1000; ++i) {
    gt.push_back({0.1 * i, SE3(Quat::Identity(), Vec3(0.1 * i, 0, 0))});
    est.push_back({0.1 * i, SE3(Quat::Identity(), Vec3(0.101 * i, 0, 0))});
  }
  const EvalResult r = EvaluateTrajectory(est, gt, AlignMode::kNone, {10.0, 50.0});
  ASSERT_EQ(r.rpe.size(), 2u);
  EXPECT_NEAR(r.rpe[0].trans_rmse_m, 0.1, 1e-9);
  EXPECT_NEAR(r.rpe[0].trans_mean_pct, 1.0, 1e-6);
  EXPECT_NEAR(r.rpe[1].trans_rmse_m, 0.5, 1e-9);
  EXPECT_EQ(r.rpe[0].pairs, 901);
  EXPECT_NEAR(r.rpe[0].rot_rmse_deg, 0.0, 1e-9);
}

TEST(TrajectoryEval, GroundTruthIsInterpolatedAtEstimateStamps) {
  const std::vector<StampedPose> gt = {{0.0, SE3(Quat::Identity(), Vec3(0, 0, 0))},
                                       {1.0, SE3(ExpQuat(Vec3(0, 0, 1.0)), Vec3(2, 0, 0))},
                                       {5.0, SE3(Quat::Identity(), Vec3(2, 0, 0))}};
  const auto p = InterpolatePose(gt, 0.25, 2.0);
  ASSERT_TRUE(p);
  EXPECT_LT((p->translation() - Vec3(0.5, 0, 0)).norm(), 1e-12);
  EXPECT_NEAR(LogQuat(p->rotation()).z(), 0.25, 1e-12);
  EXPECT_FALSE(InterpolatePose(gt, 3.0, 2.0).has_value());  // across a 4 s gap
  EXPECT_FALSE(InterpolatePose(gt, 0.25).has_value());      // the default gap is 0.1 s
  EXPECT_FALSE(InterpolatePose(gt, -0.1, 2.0).has_value());
  EXPECT_TRUE(InterpolatePose(gt, 3.0, 10.0).has_value());
  EXPECT_TRUE(InterpolatePose(gt, 1.0).has_value());  // on a sample: no gap to bridge
}

TEST(TrajectoryEval, ReadersRoundTripAndNameBadLines) {
  const auto dir =
      std::filesystem::temp_directory_path() / ("mfvins_eval_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const auto gt = Loop(50);
  const std::string tum = (dir / "t.tum").string();
  WriteTumTrajectory(tum, gt);
  const auto back = ReadTrajectory(tum);
  ASSERT_EQ(back.size(), gt.size());
  for (size_t i = 0; i < gt.size(); ++i) {
    EXPECT_NEAR(back[i].t, gt[i].t, 1e-9);
    EXPECT_LT((back[i].T_w_b.Matrix() - gt[i].T_w_b.Matrix()).norm(), 1e-8);
  }
  const std::string euroc = (dir / "gt.csv").string();
  std::ofstream(euroc) << "#timestamp, p_RS_R_x [m], ...\n1403715273262142976,1,2,3,1,0,0,0,0,0,0\n"
                          "1403715273312143104,1.5,2,3,1,0,0,0,0,0,0\n";
  const auto e = ReadTrajectory(euroc);
  ASSERT_EQ(e.size(), 2u);
  EXPECT_NEAR(e[1].t - e[0].t, 0.050000128, 1e-6);  // seconds in a double: ~0.2 us at 1.4e9 s
  EXPECT_EQ(e[1].T_w_b.translation(), Vec3(1.5, 2, 3));
  std::ofstream(dir / "bad.tum") << "0 0 0 0 0 0 0 1\n1 0 0 zero 0 0 0 1\n";
  try {
    ReadTrajectory((dir / "bad.tum").string());
    ADD_FAILURE();
  } catch (const ConfigError& err) {
    EXPECT_NE(std::string(err.what()).find("line 2"), std::string::npos) << err.what();
  }
  std::ofstream(dir / "back.tum") << "1 0 0 0 0 0 0 1\n0.5 0 0 0 0 0 0 1\n";
  EXPECT_THROW(ReadTrajectory((dir / "back.tum").string()), ConfigError);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace mfvins
