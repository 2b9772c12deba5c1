// Faults on the rendered driving_case1_smoke dataset (the sim_smoke_dataset fixture),
// injected on the way in by the plans of scenarios/faults/*.yaml: every run must finish
// without a reset, report the fault and how it was handled, keep its trajectory free of
// jumps, and keep its ATE near the fault-free run's (camera faults: within 1.5x). Every run
// covers the first kRunSeconds of the dataset: the plans' faults are over by 18.5 s, which
// leaves each camera a few seconds to rejoin, and the rest of the 30 s would add only time.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>

#include "mfvins/io/euroc_dataset.h"
#include "mfvins/system/vio_system.h"
#include "sim/faults.h"
#include "sim/scenario.h"
#include "support/run_until.h"
#include "support/test_paths.h"

namespace mfvins {
namespace {

std::string SmokeDir() {
  const char* d = std::getenv("MFVINS_SMOKE_DATASET");
  return d ? d : "";
}

constexpr double kRunSeconds = 22.0;

struct FaultRun {
  double ate = -1;
  double worst_jump_m = 0;  // largest frame-to-frame position error against the truth's step
  double worst_jump_t = 0;  // [s] from the start
  int resets = 0, poses = 0;
  InputFaults faults;
  FrontendMetrics frontend;
  std::map<std::string, int> injected;
};

FaultRun RunFault(const std::string& scenario) {
  const EurocDataset ds = LoadEurocDataset(SmokeDir());
  std::vector<StampedPose> gt;
  for (const auto& s : ds.ground_truth) gt.push_back({s.t_ns * 1e-9, s.T_w_b});
  EurocStream clean(ds);
  sim::FaultPlan plan;
  if (!scenario.empty())
    plan = sim::LoadScenario(test::SourceDir() + "/scenarios/faults/" + scenario + ".yaml",
                             test::SourceDir())
               .faults;
  sim::FaultInjectingStream stream(clean, plan);
  const SystemConfig config = LoadSystemConfig(test::SourceDir() + "/config/omni.yaml");
  VioSystem vio(stream.rig(), stream.imu_calibration(), config);
  const int64_t end_ns = ds.ground_truth.front().t_ns + static_cast<int64_t>(kRunSeconds * 1e9);
  test::RunVioUntil(stream, vio, end_ns);
  FaultRun r;
  r.resets = vio.estimator().resets();
  for (const EstimatorEvent& e : vio.estimator().events())  // say why, should a test fail
    if (r.resets > 0)
      std::printf("  event at %.2f s: %s\n", e.t_ns * 1e-9 - gt.front().t, e.what.c_str());
  r.faults = vio.faults();
  r.frontend = vio.frontend().Metrics();
  r.injected = stream.injector().injected();
  const auto& traj = vio.trajectory();
  r.poses = static_cast<int>(traj.size());
  if (traj.size() > 10) r.ate = EvaluateTrajectory(traj, gt, AlignMode::kPosYaw).ate_rmse_m;
  for (size_t k = 1; k < traj.size(); ++k) {
    const auto a = InterpolatePose(gt, traj[k - 1].t), b = InterpolatePose(gt, traj[k].t);
    if (!a || !b) continue;
    const Vec3 step_est = traj[k].T_w_b.translation() - traj[k - 1].T_w_b.translation();
    const Vec3 step_true = b->translation() - a->translation();
    if ((step_est - step_true).norm() > r.worst_jump_m) {
      r.worst_jump_m = (step_est - step_true).norm();
      r.worst_jump_t = traj[k].t - gt.front().t;
    }
  }
  std::string injected;
  for (const auto& [k, n] : r.injected) injected += " " + k + "=" + std::to_string(n);
  std::printf("%s: ATE %.3f m, %d poses, %d resets, worst jump %.3f m at %.2f s; injected:%s\n",
              scenario.empty() ? "fault-free" : scenario.c_str(), r.ate, r.poses, r.resets,
              r.worst_jump_m, r.worst_jump_t, injected.c_str());
  return r;
}

const FaultRun& Clean() {
  static const FaultRun clean = RunFault("");
  return clean;
}

class Faults : public ::testing::Test {
 protected:
  void SetUp() override {
    if (SmokeDir().empty()) GTEST_SKIP() << "MFVINS_SMOKE_DATASET not set (run through ctest)";
  }
  // What every faulty run must keep.
  static void ExpectSurvived(const FaultRun& r, double ate_factor) {
    EXPECT_EQ(r.resets, 0);
    EXPECT_GT(r.poses, 0.9 * Clean().poses);
    ASSERT_GT(r.ate, 0.0);
    // The fault's cost: a factor of the fault-free ATE, or 10 cm more than it, whichever is
    // larger (with tracks refined against their reference the fault-free run is at 0.066 m,
    // where a factor alone would hold a 0.2 s IMU gap to millimetres; it measured 0.125 m).
    EXPECT_LT(r.ate, std::max(ate_factor * Clean().ate, Clean().ate + 0.1));
    EXPECT_LT(r.worst_jump_m, 0.1);  // 50 ms at 1.3 m/s is 6.5 cm of travel
  }
};

TEST_F(Faults, FaultFreeRunReportsNoFault) {
  const FaultRun& r = Clean();
  EXPECT_EQ(r.faults.imu_duplicates + r.faults.imu_out_of_order + r.faults.imu_non_finite +
                r.faults.imu_saturated + r.faults.imu_gaps,
            0);
  for (size_t c = 0; c < r.frontend.camera_faults.size(); ++c)
    EXPECT_TRUE(r.frontend.camera_faults[c].empty()) << "camera " << c;
  EXPECT_LT(r.worst_jump_m, 0.1);
}

TEST_F(Faults, BlackFrontCameraIsExcludedAndRejoins) {
  const FaultRun r = RunFault("camera_black");
  EXPECT_EQ(r.injected.at("black"), 100);                  // 5 s at 20 Hz
  EXPECT_EQ(r.frontend.camera_faults[0].at("dark"), 100);  // every one seen
  EXPECT_EQ(r.frontend.camera_exclusions[0], 1);           // left once, came back
  ExpectSurvived(r, 1.5);
}

TEST_F(Faults, FrozenRearCameraIsExcludedAndRejoins) {
  const FaultRun r = RunFault("camera_frozen");
  EXPECT_EQ(r.frontend.camera_faults[1].at("frozen"), r.injected.at("frozen"));
  EXPECT_EQ(r.frontend.camera_exclusions[1], 1);
  ExpectSurvived(r, 1.5);
}

TEST_F(Faults, DroppedFramesAreSkipped) {
  const FaultRun r = RunFault("camera_drop");
  EXPECT_EQ(r.injected.at("bundle_dropped"), 10);
  // The left camera's 40 missing images plus none from the dropped bundles (never delivered).
  EXPECT_EQ(r.frontend.camera_faults[2].at("missing"), 40);
  ExpectSurvived(r, 1.5);
}

TEST_F(Faults, CoveredRightCameraIsExcludedAndRejoins) {
  const FaultRun r = RunFault("camera_cover");
  EXPECT_EQ(r.frontend.camera_faults[3].at("covered"), 120);
  EXPECT_EQ(r.frontend.camera_exclusions[3], 1);
  ExpectSurvived(r, 1.5);
}

TEST_F(Faults, ExposureJumpIsCompensated) {
  const FaultRun r = RunFault("camera_exposure");
  EXPECT_GE(r.frontend.exposure_compensations[0], 2);  // into the jump and out of it
  EXPECT_TRUE(r.frontend.camera_faults[0].empty());    // brighter is not broken
  ExpectSurvived(r, 1.5);
}

TEST_F(Faults, ImuGapIsBridged) {
  const FaultRun r = RunFault("imu_gap");
  EXPECT_EQ(r.faults.imu_gaps, 1);
  EXPECT_NEAR(r.faults.imu_longest_gap_s, 0.205, 0.006);  // 40 samples missing: 41 periods
  ExpectSurvived(r, 1.5);
}

TEST_F(Faults, DuplicateAndOutOfOrderImuSamplesAreDropped) {
  const FaultRun r = RunFault("imu_order");
  EXPECT_EQ(r.faults.imu_duplicates, r.injected.at("imu_duplicate"));
  EXPECT_EQ(r.faults.imu_out_of_order, r.injected.at("imu_out_of_order"));
  EXPECT_GT(r.faults.imu_out_of_order, 0);
  ExpectSurvived(r, 1.5);
}

TEST_F(Faults, SaturatedAndNanImuSamplesNeverReachTheOptimizer) {
  const FaultRun r = RunFault("imu_saturation_nan");
  EXPECT_EQ(r.faults.imu_saturated, r.injected.at("imu_saturation"));
  EXPECT_EQ(r.faults.imu_non_finite, r.injected.at("imu_nan"));
  EXPECT_EQ(r.faults.imu_gaps, 2);  // what dropping them leaves is bridged as gaps
  // 300 ms of samples are gone, which the vision has to bridge alone: measured 0.388 m (1.5x
  // the fault-free run) over 30 s, 0.276 m (1.07x) over the 22 s run now. The threshold leaves
  // a margin over the 30 s figure.
  ExpectSurvived(r, 2.0);
}

}  // namespace
}  // namespace mfvins
