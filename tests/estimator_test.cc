// The estimator alone, on synthetic feature tracks over a simulated drive (no images): it
// must initialize from the moving start and follow the true trajectory closely, so that the
// errors of full runs can be attributed to the frontend and the lens rather than the backend.
#include "mfvins/estimator/estimator.h"

#include <gtest/gtest.h>

#include "mfvins/eval/trajectory_eval.h"
#include "support/synthetic_tracks.h"
#include "support/test_paths.h"

namespace mfvins {
namespace {

struct BackendRun {
  EvalResult eval;
  double init_after_s = -1.0;
  int resets = 0;
  std::vector<EstimatorEvent> events;
};

BackendRun RunBackend(const std::string& scenario, double duration,
                      const test::SyntheticTrackOptions& to, EstimatorOptions eo = {}) {
  sim::SimulationOptions so;
  so.render = false;
  so.duration = duration;
  sim::Simulation sim(sim::LoadScenario(test::SourceDir() + "/scenarios/" + scenario,
                                        test::SourceDir()),
                      so);
  test::SyntheticTracks tracks(sim, to);
  Estimator est(tracks.rig(), sim.imu_calibration(), eo);
  std::vector<StampedPose> traj, gt;
  size_t imu_i = 0;
  BackendRun run;
  const auto& imu = sim.imu();
  for (double t_cam : sim.FrameTimes()) {
    // The IMU up to the latest exposure of this frame (the largest shift is below 5 ms).
    while (imu_i < imu.size() && imu[imu_i].t <= t_cam + 0.005) {
      est.AddImu({sim.ToNs(imu[imu_i].t), imu[imu_i].gyro, imu[imu_i].accel});
      ++imu_i;
    }
    est.AddFrame(tracks.Frame(t_cam));
    const EstimatorState s = est.State();
    if (s.initialized) {
      if (run.init_after_s < 0) {
        run.init_after_s = t_cam - sim.FrameTimes().front();
        const auto w = est.WindowStates();
        const double t0 = (w.front().t_ns - sim.ToNs(0)) * 1e-9;
        for (const auto& x : w) {
          const double t = (x.t_ns - sim.ToNs(0)) * 1e-9;
          const double d_est = (x.T_w_b.translation() - w.front().T_w_b.translation()).norm();
          const double d_true =
              (sim.trajectory().Pose(t).translation() - sim.trajectory().Pose(t0).translation())
                  .norm();
          if (getenv("SYN_DEBUG"))
            std::printf("  window t %.2f: travelled %.3f m, true %.3f m, speed %.3f true %.3f\n", t,
                        d_est, d_true, x.v_w.norm(), sim.trajectory().StateAt(t).v_w.norm());
        }
      }
      traj.push_back({t_cam, s.T_w_b});
      if (getenv("SYN_DEBUG") && traj.size() % 20 == 1) {
        const Vec3 e = LogQuat(traj.front().T_w_b.rotation().conjugate() * s.T_w_b.rotation() *
                               (sim.trajectory().Pose(traj.front().t).rotation().conjugate() *
                                sim.trajectory().Pose(t_cam).rotation()).conjugate());
        const size_t k = std::min(imu.size() - 1, imu_i);
        const Vec3 up_est = s.T_w_b.rotation().conjugate() * Vec3::UnitZ();
        const Vec3 up_true = sim.trajectory().Pose(t_cam).rotation().conjugate() * Vec3::UnitZ();
        const sim::BodyState bs = sim.trajectory().StateAt(t_cam);
        std::printf("tilt err %.3f deg, speed %.3f true %.3f\n",
                    std::acos(std::min(1.0, up_est.dot(up_true))) * 57.3, s.v_w.norm(),
                    bs.v_w.norm());
        std::printf("t %.2f rot err since init [%.3f %.3f %.3f] deg, ba [%.4f %.4f %.4f] true "
                    "[%.4f %.4f %.4f], bg err %.5f\n",
                    t_cam, e.x() * 57.3, e.y() * 57.3, e.z() * 57.3, s.accel_bias.x(),
                    s.accel_bias.y(), s.accel_bias.z(), imu[k].accel_bias.x(), imu[k].accel_bias.y(),
                    imu[k].accel_bias.z(), (s.gyro_bias - imu[k].gyro_bias).norm());
      }
    }
  }
  for (double t = 0; t <= sim.duration(); t += 0.01) gt.push_back({t, sim.trajectory().Pose(t)});
  run.resets = est.resets();
  run.events = est.events();
  if (traj.size() > 10) run.eval = EvaluateTrajectory(traj, gt, AlignMode::kPosYaw);
  return run;
}

TEST(EstimatorBackend, FollowsASmokeDriveFromSyntheticTracks) {
  test::SyntheticTrackOptions to;
  if (getenv("SYN_NOSHIFT")) to.time_shifts = false;
  if (getenv("SYN_NONOISE")) to.pixel_sigma = 0.0;
  if (getenv("SYN_CAMS")) to.cameras = {0};
  const BackendRun r = RunBackend("driving_case1_smoke.yaml", 30.0, to);
  for (const auto& e : r.events) std::printf("  %.2f %s\n", e.t_ns * 1e-9 - 1.7e9, e.what.c_str());
  std::printf("%s, initialized after %.2f s\n", EvalSummaryLine(r.eval).c_str(), r.init_after_s);
  EXPECT_GE(r.init_after_s, 0.0);
  EXPECT_EQ(r.resets, 0);
  EXPECT_LT(r.eval.ate_rmse_m, 0.5);
}

}  // namespace
}  // namespace mfvins
