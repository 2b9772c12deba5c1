// Loop closure on rendered datasets whose truth is exact: loop_smoke (an 89 m loop whose end
// drives over its first straight and corner again, written by the sim_loop_dataset fixture) must
// accept a loop, every accepted loop must be true, and the pose graph must lower the ATE; the
// straight driving_case1_smoke (no revisit, but rows of similar pillars and bays) must accept none.
// Both datasets are in $MFVINS_BENCH_CACHE, rendered by the ctest fixtures.
#include <gtest/gtest.h>

#include <cstdlib>

#include "mfvins/io/euroc_dataset.h"
#include "mfvins/system/vio_system.h"
#include "support/test_paths.h"

namespace mfvins {
namespace {

struct LoopRun {
  int accepted = 0, false_loops = 0;
  double worst_distance_m = 0, worst_yaw_deg = 0;
  double ate_odometry = -1, ate_loop = -1;
  LoopStats stats;
};

LoopRun RunWithLoops(const std::string& dataset) {
  const EurocDataset ds = LoadEurocDataset(dataset);
  std::vector<StampedPose> gt;
  for (const auto& s : ds.ground_truth) gt.push_back({s.t_ns * 1e-9, s.T_w_b});
  EurocStream stream(ds);
  SystemConfig config = LoadSystemConfig(test::SourceDir() + "/config/omni.yaml");
  config.loop.enabled = true;
  VioSystem vio(stream.rig(), stream.imu_calibration(), config);
  RunVio(stream, vio);
  LoopRun r;
  r.stats = vio.loop()->stats();
  for (const LoopCandidateLog& c : vio.loop()->log()) {
    if (!c.accepted) continue;
    ++r.accepted;
    const auto a = InterpolatePose(gt, c.query_ns * 1e-9),
               b = InterpolatePose(gt, c.match_ns * 1e-9);
    if (!a || !b) {
      ++r.false_loops;
      continue;
    }
    const double d = (a->translation() - b->translation()).norm();
    const double yaw =
        std::abs(std::remainder(YawOf(a->R()) - YawOf(b->R()), 2 * M_PI)) * 180.0 / M_PI;
    r.worst_distance_m = std::max(r.worst_distance_m, d);
    r.worst_yaw_deg = std::max(r.worst_yaw_deg, yaw);
    if (d >= 1.0 || yaw >= 10.0) ++r.false_loops;
    // The edge against the truth: the query's body in the match's, as measured and as true.
    const SE3 truth = b->Inverse() * *a;
    const double edge_m = (c.T_match_query.translation() - truth.translation()).norm();
    const double edge_yaw =
        std::abs(std::remainder(YawOf(c.T_match_query.R()) - YawOf(truth.R()), 2 * M_PI)) * 180.0 /
        M_PI;
    std::printf(
        "loop: keyframe at %.2f s matches %.2f s (%d inliers), truly %.3f m and %.2f deg apart; "
        "edge off by %.3f m and %.2f deg\n",
        c.query_ns * 1e-9 - gt.front().t, c.match_ns * 1e-9 - gt.front().t, c.inliers, d, yaw,
        edge_m, edge_yaw);
  }
  if (vio.trajectory().size() > 10) {
    r.ate_odometry = EvaluateTrajectory(vio.trajectory(), gt, AlignMode::kPosYaw).ate_rmse_m;
    r.ate_loop = EvaluateTrajectory(vio.LoopTrajectory(), gt, AlignMode::kPosYaw).ate_rmse_m;
  }
  std::printf(
      "%s: %d keyframes, %d candidates, %d verified, %d accepted (%d false); ATE odometry %.3f m, "
      "after the pose graph %.3f m\n",
      dataset.c_str(), r.stats.keyframes, r.stats.candidates, r.stats.verified, r.accepted,
      r.false_loops, r.ate_odometry, r.ate_loop);
  return r;
}

std::string Env(const char* name) {
  const char* d = std::getenv(name);
  return d ? d : "";
}

TEST(LoopSmoke, RevisitIsFoundEveryLoopIsTrueAndThePoseGraphLowersAte) {
  if (Env("MFVINS_BENCH_CACHE").empty())
    GTEST_SKIP() << "MFVINS_BENCH_CACHE not set (run through ctest)";
  const LoopRun r = RunWithLoops(Env("MFVINS_BENCH_CACHE") + "/loop_smoke");
  EXPECT_GE(r.accepted, 1);
  EXPECT_EQ(r.false_loops, 0);
  EXPECT_LT(r.worst_distance_m, 1.0);
  EXPECT_LT(r.worst_yaw_deg, 10.0);
  ASSERT_GT(r.ate_odometry, 0.0);
  EXPECT_LT(r.ate_loop, r.ate_odometry);
}

TEST(LoopSmoke, NoRevisitAcceptsNoLoop) {
  if (Env("MFVINS_BENCH_CACHE").empty())
    GTEST_SKIP() << "MFVINS_BENCH_CACHE not set (run through ctest)";
  const LoopRun r = RunWithLoops(Env("MFVINS_BENCH_CACHE") + "/driving_case1_smoke");
  EXPECT_GT(r.stats.queries, 20);  // the database was really queried
  EXPECT_EQ(r.accepted, 0);
}

}  // namespace
}  // namespace mfvins
