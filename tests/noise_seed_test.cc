// Noise seeds (sim/scenario.h ApplyNoiseSeed): K = 0 is the scenario as it always was; any
// other K redraws the sensor noise and nothing else. The statistics of a redrawn stream are
// those of config/imu.yaml; the world and the path are the same.
#include <gtest/gtest.h>

#include <cmath>
#include <opencv2/core.hpp>

#include "sim/simulation.h"
#include "support/test_paths.h"

namespace mfvins {
namespace {

sim::Scenario Smoke(uint64_t noise_seed) {
  sim::Scenario sc = sim::LoadScenario(test::SourceDir() + "/scenarios/driving_case1_smoke.yaml",
                                       test::SourceDir());
  sim::ApplyNoiseSeed(&sc, noise_seed);
  return sc;
}

sim::SimulationOptions ImuOnly() {
  sim::SimulationOptions o;
  o.render = false;
  return o;
}

TEST(NoiseSeed, ZeroIsTheScenarioAsLoaded) {
  const sim::Scenario plain = sim::LoadScenario(
      test::SourceDir() + "/scenarios/driving_case1_smoke.yaml", test::SourceDir());
  const sim::Scenario zero = Smoke(0);
  EXPECT_EQ(zero.trajectory.seed, plain.trajectory.seed);
  EXPECT_EQ(zero.world.noise_seed, 0u);
  EXPECT_EQ(zero.occluder.gait_phase, 0.0);
  const sim::Simulation a(plain, ImuOnly()), b(zero, ImuOnly());
  ASSERT_EQ(a.imu().size(), b.imu().size());
  for (size_t k = 0; k < a.imu().size(); ++k) {
    ASSERT_EQ(a.imu()[k].gyro, b.imu()[k].gyro) << k;
    ASSERT_EQ(a.imu()[k].accel, b.imu()[k].accel) << k;
  }
}

TEST(NoiseSeed, ApplyingTwiceIsRefused) {
  sim::Scenario sc = Smoke(3);
  EXPECT_THROW(sim::ApplyNoiseSeed(&sc, 4), std::logic_error);
}

// Continuous-time densities back from the samples: white noise from the measurement minus the
// true signal and the true bias, the random walk from the steps of the true bias.
struct Densities {
  double gyro_noise = 0, accel_noise = 0, gyro_walk = 0, accel_walk = 0;
};

Densities Measure(const sim::Simulation& s) {
  const double dt = 1.0 / s.imu_calibration().update_rate;
  const Vec3 g_w(0, 0, -9.81);
  double gn = 0, an = 0, gw = 0, aw = 0;
  int n = 0, m = 0;
  const auto& imu = s.imu();
  for (size_t k = 0; k < imu.size(); ++k) {
    const sim::BodyState st = s.trajectory().StateAt(imu[k].t);
    const Vec3 ng = imu[k].gyro - st.omega_b - imu[k].gyro_bias;
    const Vec3 na = imu[k].accel - st.T_w_b.R().transpose() * (st.a_w - g_w) - imu[k].accel_bias;
    gn += ng.squaredNorm();
    an += na.squaredNorm();
    n += 3;
    if (k > 0) {
      gw += (imu[k].gyro_bias - imu[k - 1].gyro_bias).squaredNorm();
      aw += (imu[k].accel_bias - imu[k - 1].accel_bias).squaredNorm();
      m += 3;
    }
  }
  return {std::sqrt(gn / n * dt), std::sqrt(an / n * dt), std::sqrt(gw / m / dt),
          std::sqrt(aw / m / dt)};
}

TEST(NoiseSeed, RedrawnImuNoiseHasTheCalibratedDensities) {
  const sim::Simulation s0(Smoke(0), ImuOnly()), s1(Smoke(1), ImuOnly()), s2(Smoke(2), ImuOnly());
  const ImuCalibration& cal = s0.imu_calibration();
  for (const sim::Simulation* s : {&s0, &s1, &s2}) {
    const Densities d = Measure(*s);
    EXPECT_NEAR(d.gyro_noise, cal.gyroscope_noise_density, 0.05 * cal.gyroscope_noise_density);
    EXPECT_NEAR(d.accel_noise, cal.accelerometer_noise_density,
                0.05 * cal.accelerometer_noise_density);
    EXPECT_NEAR(d.gyro_walk, cal.gyroscope_random_walk, 0.05 * cal.gyroscope_random_walk);
    EXPECT_NEAR(d.accel_walk, cal.accelerometer_random_walk, 0.05 * cal.accelerometer_random_walk);
  }
  // Different draws: the noise of seed 1 is not that of seed 0 or 2 (sample by sample, and in
  // the initial biases), and the three are uncorrelated.
  ASSERT_EQ(s0.imu().size(), s1.imu().size());
  ASSERT_EQ(s0.imu().size(), s2.imu().size());
  EXPECT_NE(s0.imu()[0].gyro_bias, s1.imu()[0].gyro_bias);
  EXPECT_NE(s1.imu()[0].accel_bias, s2.imu()[0].accel_bias);
  double c01 = 0, c12 = 0, v0 = 0, v1 = 0, v2 = 0;
  for (size_t k = 1; k < s0.imu().size(); ++k) {
    // First differences remove the (common) signal almost entirely, leaving the white noise.
    const double d0 = s0.imu()[k].accel.x() - s0.imu()[k - 1].accel.x();
    const double d1 = s1.imu()[k].accel.x() - s1.imu()[k - 1].accel.x();
    const double d2 = s2.imu()[k].accel.x() - s2.imu()[k - 1].accel.x();
    c01 += d0 * d1;
    c12 += d1 * d2;
    v0 += d0 * d0;
    v1 += d1 * d1;
    v2 += d2 * d2;
  }
  EXPECT_LT(std::abs(c01 / std::sqrt(v0 * v1)), 0.1);
  EXPECT_LT(std::abs(c12 / std::sqrt(v1 * v2)), 0.1);
}

TEST(NoiseSeed, ThePathStaysAndOnlyTheVibrationPhasesMove) {
  const sim::Simulation s0(Smoke(0), ImuOnly()), s1(Smoke(1), ImuOnly());
  EXPECT_DOUBLE_EQ(s0.duration(), s1.duration());
  EXPECT_NEAR(s0.trajectory().DistanceAt(s0.duration()), s1.trajectory().DistanceAt(s1.duration()),
              1e-3);
  double max_dp = 0, max_dyaw = 0;
  bool attitude_differs = false;
  for (double t = 0; t < s0.duration(); t += 0.1) {
    const SE3 a = s0.trajectory().Pose(t), b = s1.trajectory().Pose(t);
    max_dp = std::max(max_dp, (a.translation() - b.translation()).norm());
    const Mat3 R = a.R().transpose() * b.R();
    max_dyaw = std::max(max_dyaw, std::abs(std::atan2(R(1, 0), R(0, 0))));
    attitude_differs |= (a.R() - b.R()).norm() > 1e-6;
  }
  EXPECT_LT(max_dp, 0.002);               // the bounce, a millimetre at most
  EXPECT_LT(max_dyaw, 0.5 * M_PI / 180);  // roll/pitch vibration of 0.25 deg, no yaw
  EXPECT_TRUE(attitude_differs);          // the vibration phases were redrawn
}

TEST(NoiseSeed, TheWorldStaysAndOnlyWhatIsNoiseMoves) {
  const sim::Scenario sc0 = Smoke(0), sc1 = Smoke(1);
  const render::Scene w0 = sim::BuildParkingGarage(sc0.world),
                      w1 = sim::BuildParkingGarage(sc1.world);
  ASSERT_EQ(w0.static_meshes.size(), w1.static_meshes.size());
  for (size_t i = 0; i < w0.static_meshes.size(); ++i) {
    ASSERT_EQ(w0.static_meshes[i].vertices, w1.static_meshes[i].vertices) << i;
    ASSERT_EQ(w0.static_meshes[i].texture, w1.static_meshes[i].texture) << i;
  }
  ASSERT_EQ(w0.textures.size(), w1.textures.size());
  for (size_t i = 0; i < w0.textures.size(); ++i)
    ASSERT_EQ(cv::norm(w0.textures[i].levels[0], w1.textures[i].levels[0], cv::NORM_INF), 0.0)
        << w0.textures[i].name;
  // The walkers keep their routes and speeds but start elsewhere on them; the light keeps its
  // amplitudes but not its phases.
  ASSERT_EQ(w0.dynamic_objects.size(), w1.dynamic_objects.size());
  ASSERT_FALSE(w0.dynamic_objects.empty());
  const SE3 p0 = w0.dynamic_objects[0].T_w_o(3.0), p1 = w1.dynamic_objects[0].T_w_o(3.0);
  EXPECT_DOUBLE_EQ(p0.translation().x(), p1.translation().x());
  EXPECT_GT((p0.translation() - p1.translation()).norm(), 1e-3);
  double l0 = 0, l1 = 0;
  for (double t = 0; t < 30; t += 0.01) {
    l0 = std::max(l0, static_cast<double>(w0.light_scale(t)));
    l1 = std::max(l1, static_cast<double>(w1.light_scale(t)));
  }
  EXPECT_NEAR(l0, l1, 0.005);
  EXPECT_NE(w0.light_scale(1.0), w1.light_scale(1.0));
}

TEST(NoiseSeed, ImagesGetNewReadNoiseOfTheSameStrengthOverTheSameRange) {
  sim::SimulationOptions o;
  o.imu = false;
  sim::Simulation s0(Smoke(0), o), s1(Smoke(1), o);
  // Both garages seen from the same camera poses (seed 0's), so that only the noise, the
  // light's phases and the moving objects can differ.
  const double t = 0.5;
  std::vector<SE3> T_w_c;
  for (const auto& cam : s0.rig().cameras)
    T_w_c.push_back(s0.trajectory().Pose(t + cam.timeshift_cam_imu) * cam.T_b_c());
  const auto f0 = s0.renderer().RenderCameras(T_w_c, t), f1 = s1.renderer().RenderCameras(T_w_c, t);
  ASSERT_EQ(f0.size(), f1.size());
  const double sigma = s0.scenario().sensor.noise_std_dn;
  for (size_t c = 0; c < f0.size(); ++c) {
    int valid = 0, same_range = 0;
    // d = g1 - g0 = k g0 + (n1 - n0): the light's phase scales the image by (1 + k), the read
    // noise adds sqrt(2) sigma (and the two roundings to 8 bits, 1/12 DN^2 each).
    double sgg = 0, sgd = 0, sdd = 0;
    int n = 0;
    for (int v = 0; v < f0[c].gray.rows; ++v) {
      for (int u = 0; u < f0[c].gray.cols; ++u) {
        if (!f0[c].valid.at<uint8_t>(v, u)) continue;
        ++valid;
        const float r0 = f0[c].range.at<float>(v, u), r1 = f1[c].range.at<float>(v, u);
        same_range += r0 == r1;
        const double g0 = f0[c].gray.at<uint8_t>(v, u), g1 = f1[c].gray.at<uint8_t>(v, u);
        if (r0 != r1 || g0 < 8 || g0 > 247 || g1 < 8 || g1 > 247) continue;  // unclipped only
        sgg += g0 * g0;
        sgd += g0 * (g1 - g0);
        sdd += (g1 - g0) * (g1 - g0);
        ++n;
      }
    }
    ASSERT_GT(n, 1000) << "camera " << c;
    EXPECT_GT(static_cast<double>(same_range) / valid, 0.97) << "camera " << c;
    const double k = sgd / sgg;
    const double residual = std::sqrt((sdd - k * sgd) / n);
    const double expected = std::sqrt(2 * (sigma * sigma + 1.0 / 12));
    EXPECT_NEAR(residual, expected, 0.15 * expected) << "camera " << c << ", light scale " << k;
    EXPECT_LT(std::abs(k), 0.1) << "camera " << c;
  }
}

}  // namespace
}  // namespace mfvins
