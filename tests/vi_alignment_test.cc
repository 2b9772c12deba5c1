// Visual-inertial alignment on simulated motion: up-to-scale camera poses (as SfM gives
// them) and noisy preintegrated IMU recover the gyro bias, the scale, gravity and the
// velocities, while accelerating out of rest and through a corner.
#include <gtest/gtest.h>

#include <algorithm>
#include <string>

#include "mfvins/estimator/visual_inertial_alignment.h"
#include "sim/imu_simulator.h"
#include "sim/scenario.h"
#include "support/test_paths.h"

namespace mfvins {
namespace {

struct Window {
  AlignmentResult result;
  double true_scale;
  Vec3 true_gravity_c0, true_gyro_bias;
  std::vector<Vec3> true_velocities_b;
};

Window Align(const sim::Trajectory& traj, double t0, double t1, double true_scale,
             double known_scale = 0.0) {
  const CameraRig rig = LoadCamchain(test::SourceDir() + "/config/camchain-imucam.yaml");
  const SE3 T_b_c = rig.cameras[0].T_b_c();
  sim::ImuSimOptions o;
  o.noise = LoadImuCalibration(test::SourceDir() + "/config/imu.yaml");
  o.initial_gyro_bias = Vec3(0.004, -0.003, 0.002);
  o.initial_accel_bias = Vec3(0.01, -0.01, 0.01);
  o.seed = 9;
  const auto imu = sim::SimulateImu(traj, o, t1 + 0.1);
  Window w;
  w.true_scale = true_scale;
  w.true_gyro_bias = imu[static_cast<size_t>(t0 * 200)].gyro_bias;
  const SE3 T_c0_w = (traj.Pose(t0) * T_b_c).Inverse();
  w.true_gravity_c0 = T_c0_w.R() * Vec3(0, 0, -9.81);
  AlignmentInput in;
  in.T_b_c = T_b_c;
  in.known_scale = known_scale;
  std::vector<std::unique_ptr<ImuPreintegration>> store;
  const double dt = 0.1;
  for (double t = t0; t <= t1 + 1e-9; t += dt) {
    SE3 T_c0_c = T_c0_w * traj.Pose(t) * T_b_c;
    T_c0_c = SE3(T_c0_c.rotation(), T_c0_c.translation() / true_scale);  // SfM: up to scale
    in.T_c0_c.push_back(T_c0_c);
    const sim::BodyState s = traj.StateAt(t);
    w.true_velocities_b.push_back(s.T_w_b.R().transpose() * s.v_w);
    if (t + dt <= t1 + 1e-9) {
      store.push_back(std::make_unique<ImuPreintegration>(o.noise, Vec3::Zero(), Vec3::Zero()));
      const size_t k0 = static_cast<size_t>(std::llround(t * 200)),
                   k1 = static_cast<size_t>(std::llround((t + dt) * 200));
      for (size_t k = k0; k <= k1; ++k) store.back()->Add(imu[k].t, imu[k].accel, imu[k].gyro);
      in.pre.push_back(store.back().get());
    }
  }
  w.result = AlignVisualInertial(in);
  return w;
}

// scale_tol: the linear alignment ignores the accelerometer bias (0.017 m/s^2 here), which
// weighs more the weaker the excitation (0.5 m/s^2 in a corner against the start's ramp).
void ExpectRecovered(const Window& w, const char* what, double scale_tol) {
  ASSERT_TRUE(w.result.ok) << what << ": " << w.result.why;
  EXPECT_NEAR(w.result.scale / w.true_scale, 1.0, scale_tol) << what;
  const double g_err = std::acos(
      std::clamp(w.result.gravity_c0.normalized().dot(w.true_gravity_c0.normalized()), -1.0, 1.0));
  EXPECT_LT(g_err * 180 / M_PI, 1.0) << what;
  EXPECT_NEAR(w.result.gravity_c0.norm(), 9.81, 1e-9);
  EXPECT_LT((w.result.gyro_bias - w.true_gyro_bias).norm(), 1e-3) << what;
  double v_err = 0;
  for (size_t k = 0; k < w.true_velocities_b.size(); ++k) {
    v_err = std::max(v_err, (w.result.velocities_b[k] - w.true_velocities_b[k]).norm());
  }
  EXPECT_LT(v_err, 0.05) << what;
  std::printf(
      "%s: scale %.4f (true %.4f), gravity off by %.3f deg, gyro bias off by %.2e rad/s, velocity "
      "within "
      "%.3f m/s\n",
      what, w.result.scale, w.true_scale, g_err * 180 / M_PI,
      (w.result.gyro_bias - w.true_gyro_bias).norm(), v_err);
}

TEST(VisualInertialAlignment, RecoversScaleGravityBiasAndVelocities) {
  const auto sc =
      sim::LoadScenario(test::SourceDir() + "/scenarios/driving_case1.yaml", test::SourceDir());
  const sim::Trajectory traj(sc.trajectory);
  // Accelerating out of rest, and through the first corner (centripetal acceleration).
  ExpectRecovered(Align(traj, 0.3, 2.5, 2.7), "start", 0.01);
  double t_turn = 0, best = 0;
  for (double t = 5; t < 60; t += 0.05) {
    const double w = std::abs(traj.StateAt(t).omega_b.z());
    if (w > best) {
      best = w;
      t_turn = t;
    }
  }
  ExpectRecovered(Align(traj, t_turn - 1.5, t_turn + 1.5, 0.4), "turn", 0.05);
}

// The scale is observed through acceleration: on the ramp out of rest its standard deviation
// is small; at constant speed on a straight (the window an initialization on a moving start
// meets) it is large, whatever the scale found.
TEST(VisualInertialAlignment, TheScaleUncertaintyTellsARampFromConstantSpeed) {
  const auto sc =
      sim::LoadScenario(test::SourceDir() + "/scenarios/driving_case1.yaml", test::SourceDir());
  const sim::Trajectory traj(sc.trajectory);
  const Window ramp = Align(traj, 0.3, 2.5, 2.7);
  ASSERT_TRUE(ramp.result.ok) << ramp.result.why;
  // The steadiest 2.2 s: the smallest peak acceleration and yaw rate.
  double t_steady = -1, best = 1e9;
  for (double t = 5; t < 100; t += 0.5) {
    double worst = 0;
    for (double u = t; u <= t + 2.2; u += 0.05) {
      const sim::BodyState a = traj.StateAt(u), b = traj.StateAt(u + 0.05);
      worst = std::max({worst, (b.v_w - a.v_w).norm() / 0.05, 10 * std::abs(a.omega_b.z())});
    }
    if (worst < best) {
      best = worst;
      t_steady = t;
    }
  }
  ASSERT_GE(t_steady, 0);
  const Window steady = Align(traj, t_steady, t_steady + 2.2, 2.7);
  std::printf("scale sigma: ramp %.2f %%, constant speed at %.1f s (peak %.3f m/s^2) %s\n",
              100 * ramp.result.scale_rel_sigma, t_steady, best,
              steady.result.ok
                  ? (std::to_string(100 * steady.result.scale_rel_sigma) + " %").c_str()
                  : steady.result.why.c_str());
  EXPECT_LT(ramp.result.scale_rel_sigma, 0.02);
  if (steady.result.ok) {  // or the alignment refuses the window outright
    EXPECT_GT(steady.result.scale_rel_sigma, 5 * ramp.result.scale_rel_sigma);
  }
  // A known scale is no estimate: no uncertainty is claimed for it.
  EXPECT_EQ(Align(traj, 0.3, 1.3, 2.7, 2.7).result.scale_rel_sigma, 0.0);
}

TEST(VisualInertialAlignment, AKnownScaleIsHeldAndGravityFollowsOnAShortWindow) {
  // A metric scale from two-camera landmarks: the alignment keeps it and solves gravity and
  // the velocities from one second of the ramp out of rest.
  const auto sc =
      sim::LoadScenario(test::SourceDir() + "/scenarios/driving_case1.yaml", test::SourceDir());
  const sim::Trajectory traj(sc.trajectory);
  const Window w = Align(traj, 0.3, 1.3, 2.7, 2.7);
  ExpectRecovered(w, "start, 1 s, scale known", 1e-6);
  // A scale 2 % off stays 2 % off: the prior holds it, gravity still within a degree.
  const Window off = Align(traj, 0.3, 1.3, 2.7, 2.7 * 1.02);
  ASSERT_TRUE(off.result.ok);
  EXPECT_NEAR(off.result.scale / 2.7, 1.02, 1e-6);
}

}  // namespace
}  // namespace mfvins
