// The simulated motion and IMU: derivatives consistent with the poses, dead reckoning from
// the noiseless IMU reproduces the ground truth, and the noise has the yaml's statistics.
#include <gtest/gtest.h>

#include "sim/imu_simulator.h"
#include "sim/scenario.h"
#include "support/numeric_diff.h"
#include "support/test_paths.h"

namespace mfvins {
namespace {

sim::TrajectoryOptions PathWithStops() {
  sim::TrajectoryOptions o;
  o.waypoints = {{2, 2}, {14, 2}, {14, 10}, {4, 12}, {10, 20}};
  o.stops = {1, 3};
  o.seed = 5;
  return o;
}

TEST(Trajectory, DerivativesMatchThePoses) {
  const sim::Trajectory traj(PathWithStops());
  ASSERT_GT(traj.duration(), 20.0);
  const double h = 1e-5;
  int checked = 0;
  for (double t = 0.05; t < traj.duration() - 0.05; t += 0.173) {
    const sim::BodyState s = traj.StateAt(t);
    const sim::BodyState sp = traj.StateAt(t + h), sm = traj.StateAt(t - h);
    const Vec3 v_num = (sp.T_w_b.translation() - sm.T_w_b.translation()) / (2 * h);
    const Vec3 a_num = (sp.v_w - sm.v_w) / (2 * h);
    // R(t + h) = R(t) Exp(omega_b h)
    const Vec3 w_num = (LogSO3(sm.T_w_b.R().transpose() * sp.T_w_b.R())) / (2 * h);
    EXPECT_LT((v_num - s.v_w).norm(), 1e-6) << t;
    EXPECT_LT((a_num - s.a_w).norm(), 2e-4) << t;
    EXPECT_LT((w_num - s.omega_b).norm(), 1e-6) << t;
    ++checked;
  }
  EXPECT_GT(checked, 100);
}

TEST(Trajectory, StartsAtRestTurnsInPlaceAndKeepsToItsSpeed) {
  const sim::Trajectory traj(PathWithStops());
  const sim::BodyState s0 = traj.StateAt(0.0);
  EXPECT_LT(s0.v_w.norm(), 1e-9);
  EXPECT_LT(s0.a_w.head<2>().norm(), 1e-6);
  EXPECT_LT(s0.a_w.norm(), 1e-3);  // the height vibration starts with the motion
  EXPECT_LT((s0.T_w_b.translation().head<2>() - Eigen::Vector2d(2, 2)).norm(), 1e-9);
  double max_speed = 0, max_yaw_rate_at_rest = 0;
  for (double t = 0; t < traj.duration(); t += 0.05) {
    const sim::BodyState s = traj.StateAt(t);
    max_speed = std::max(max_speed, s.v_w.head<2>().norm());
    if (s.v_w.head<2>().norm() < 1e-6)
      max_yaw_rate_at_rest = std::max(max_yaw_rate_at_rest, std::abs(s.omega_b.z()));
  }
  EXPECT_LE(max_speed, 1.3 + 1e-6);
  EXPECT_GT(max_speed, 1.2);
  EXPECT_GT(max_yaw_rate_at_rest, 0.8);  // turns in place at the stops
  // The path length is what the waypoints and corners give.
  EXPECT_GT(traj.length(), 38.0);
  EXPECT_LT(traj.length(), 12 + 8 + std::hypot(10, 2) + std::hypot(6, 8) + 0.01);
}

// Dead reckoning through the measurements with RK4; between samples the bias-free signal
// is a Catmull-Rom cubic through the four nearest samples (O(dt^4), so the 200 Hz sampling
// of the few-Hz vibration does not limit the check).
struct NavState {
  Quat q;
  Vec3 p, v;
};

struct Signal {
  Vec3 w, f;
};

Signal Interpolate(const std::vector<sim::ImuMeasurement>& m, size_t k, double tau) {
  auto at = [&](long i) {
    const auto& s = m[std::clamp<long>(i, 0, static_cast<long>(m.size()) - 1)];
    return Signal{s.gyro - s.gyro_bias, s.accel - s.accel_bias};
  };
  const Signal p0 = at(long(k) - 1), p1 = at(long(k)), p2 = at(long(k) + 1), p3 = at(long(k) + 2);
  const double t2 = tau * tau, t3 = t2 * tau;
  const double c0 = -0.5 * t3 + t2 - 0.5 * tau, c1 = 1.5 * t3 - 2.5 * t2 + 1,
               c2 = -1.5 * t3 + 2 * t2 + 0.5 * tau, c3 = 0.5 * t3 - 0.5 * t2;
  return {c0 * p0.w + c1 * p1.w + c2 * p2.w + c3 * p3.w,
          c0 * p0.f + c1 * p1.f + c2 * p2.f + c3 * p3.f};
}

NavState Propagate(const NavState& x, const std::vector<sim::ImuMeasurement>& m, size_t k) {
  const double dt = m[k + 1].t - m[k].t;
  const Vec3 g(0, 0, -9.81);
  // State derivative: attitude as a rotation-vector increment on top of x.q.
  struct D {
    Vec3 dth, dv, dp;
  };
  auto deriv = [&](const Vec3& theta, const Vec3& v, double tau) {
    const Signal s = Interpolate(m, k, tau);
    const Quat q = x.q * ExpQuat(theta);
    return D{RightJacobianInvSO3(theta) * s.w, q * s.f + g, v};
  };
  const D k1 = deriv(Vec3::Zero(), x.v, 0.0);
  const D k2 = deriv(k1.dth * dt / 2, x.v + k1.dv * dt / 2, 0.5);
  const D k3 = deriv(k2.dth * dt / 2, x.v + k2.dv * dt / 2, 0.5);
  const D k4 = deriv(k3.dth * dt, x.v + k3.dv * dt, 1.0);
  NavState out;
  out.q = (x.q * ExpQuat((k1.dth + 2 * k2.dth + 2 * k3.dth + k4.dth) * dt / 6)).normalized();
  out.v = x.v + (k1.dv + 2 * k2.dv + 2 * k3.dv + k4.dv) * dt / 6;
  out.p = x.p + (k1.dp + 2 * k2.dp + 2 * k3.dp + k4.dp) * dt / 6;
  return out;
}

void ExpectDeadReckoningMatches(const sim::Trajectory& traj, double t0, double seconds) {
  sim::ImuSimOptions o;
  o.noise = LoadImuCalibration(test::SourceDir() + "/config/imu.yaml");
  o.add_noise = false;
  o.initial_gyro_bias = Vec3(0.002, -0.001, 0.003);
  o.initial_accel_bias = Vec3(0.05, -0.02, 0.03);
  const auto imu = sim::SimulateImu(traj, o, t0 + seconds);
  const int k0 = static_cast<int>(std::round(t0 * o.noise.update_rate));
  const sim::BodyState s0 = traj.StateAt(imu[k0].t);
  NavState x{s0.T_w_b.rotation(), s0.T_w_b.translation(), s0.v_w};
  for (size_t k = k0; k + 1 < imu.size(); ++k) x = Propagate(x, imu, k);
  const sim::BodyState s1 = traj.StateAt(imu.back().t);
  const double dp = (x.p - s1.T_w_b.translation()).norm();
  const double dq = LogQuat(x.q.conjugate() * s1.T_w_b.rotation()).norm() * 180.0 / M_PI;
  EXPECT_LT(dp, 1e-3) << "position error after " << seconds << " s from t=" << t0;
  EXPECT_LT(dq, 0.01) << "attitude error [deg]";
  std::printf("dead reckoning %.0f s from t=%.0f: %.2e m, %.2e deg (path %.1f m)\n", seconds, t0,
              dp, dq, traj.DistanceAt(t0 + seconds) - traj.DistanceAt(t0));
}

TEST(ImuSimulator, NoiselessImuIntegratesToTheGroundTruth) {
  const sim::Scenario sc =
      sim::LoadScenario(test::SourceDir() + "/scenarios/driving_case1.yaml", test::SourceDir());
  const sim::Trajectory driving(sc.trajectory);
  ExpectDeadReckoningMatches(driving, 0.0, 10.0);
  ExpectDeadReckoningMatches(driving, 40.0, 10.0);
  ExpectDeadReckoningMatches(sim::Trajectory(PathWithStops()), 5.0, 10.0);
}

TEST(ImuSimulator, NoiseMatchesTheKalibrDensities) {
  sim::TrajectoryOptions t;
  t.waypoints = {{0, 0}, {30, 0}};
  const sim::Trajectory traj(t);
  sim::ImuSimOptions o;
  o.noise = LoadImuCalibration(test::SourceDir() + "/config/imu.yaml");
  const double dt = 1.0 / o.noise.update_rate, duration = 100.0;
  std::vector<double> gyro_noise, accel_noise, gyro_step, accel_step, gyro_lag, accel_lag;
  const int lag = 20;  // 0.1 s
  for (uint64_t seed = 1; seed <= 3; ++seed) {
    o.seed = seed;
    o.add_noise = true;
    const auto noisy = sim::SimulateImu(traj, o, duration);
    o.add_noise = false;
    const auto exact = sim::SimulateImu(traj, o, duration);
    for (size_t k = 0; k < noisy.size(); ++k) {
      for (int i = 0; i < 3; ++i) {
        gyro_noise.push_back(noisy[k].gyro[i] - exact[k].gyro[i] - noisy[k].gyro_bias[i]);
        accel_noise.push_back(noisy[k].accel[i] - exact[k].accel[i] - noisy[k].accel_bias[i]);
        if (k + 1 < noisy.size()) {
          gyro_step.push_back(noisy[k + 1].gyro_bias[i] - noisy[k].gyro_bias[i]);
          accel_step.push_back(noisy[k + 1].accel_bias[i] - noisy[k].accel_bias[i]);
        }
        if (k % lag == 0 && k + lag < noisy.size()) {
          gyro_lag.push_back(noisy[k + lag].gyro_bias[i] - noisy[k].gyro_bias[i]);
          accel_lag.push_back(noisy[k + lag].accel_bias[i] - noisy[k].accel_bias[i]);
        }
      }
    }
  }
  auto rms = [](const std::vector<double>& v) {
    double s = 0;
    for (double x : v) s += x * x;
    return std::sqrt(s / v.size());
  };
  auto expect_ratio = [](double measured, double expected, const char* what) {
    EXPECT_NEAR(measured / expected, 1.0, 0.05) << what << ": " << measured << " vs " << expected;
  };
  expect_ratio(rms(gyro_noise), o.noise.gyroscope_noise_density / std::sqrt(dt),
               "gyro white noise");
  expect_ratio(rms(accel_noise), o.noise.accelerometer_noise_density / std::sqrt(dt),
               "accel white noise");
  expect_ratio(rms(gyro_step), o.noise.gyroscope_random_walk * std::sqrt(dt), "gyro bias step");
  expect_ratio(rms(accel_step), o.noise.accelerometer_random_walk * std::sqrt(dt),
               "accel bias step");
  expect_ratio(rms(gyro_lag), o.noise.gyroscope_random_walk * std::sqrt(lag * dt),
               "gyro bias growth");
  expect_ratio(rms(accel_lag), o.noise.accelerometer_random_walk * std::sqrt(lag * dt),
               "accel bias growth");
}

}  // namespace
}  // namespace mfvins
