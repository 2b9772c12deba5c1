#pragma once
// IMU measurements derived analytically from a trajectory:
//   gyro  = omega_b + b_g + n_g
//   accel = R_w_b^T (a_w - g_w) + b_a + n_a,   g_w = (0, 0, -9.81)
// Noise from the Kalibr continuous-time densities, discretised as Kalibr and VINS do at
// sample period dt:
//   white noise   n ~ N(0, sigma_c^2 / dt)             (sigma_c: *_noise_density)
//   bias walk     b_{k+1} = b_k + N(0, sigma_b^2 dt)   (sigma_b: *_random_walk)
// One RNG stream for the IMU, from the scenario seed.

#include <cstdint>
#include <vector>

#include "mfvins/io/kalibr_yaml.h"
#include "sim/trajectory.h"

namespace mfvins::sim {

struct ImuSimOptions {
  ImuCalibration noise;                    // densities and rate (config/imu.yaml)
  bool add_noise = true;                   // false: exact measurements (biases still applied)
  Vec3 initial_gyro_bias = Vec3::Zero();   // [rad/s]
  Vec3 initial_accel_bias = Vec3::Zero();  // [m/s^2]
  uint64_t seed = 1;
  double gravity = 9.81;
};

struct ImuMeasurement {
  double t = 0.0;  // IMU clock [s]
  Vec3 gyro = Vec3::Zero();
  Vec3 accel = Vec3::Zero();
  Vec3 gyro_bias = Vec3::Zero();  // true biases at t (ground truth)
  Vec3 accel_bias = Vec3::Zero();
};

// Samples at t = k / rate for k = 0 .. floor(duration * rate).
std::vector<ImuMeasurement> SimulateImu(const Trajectory& trajectory, const ImuSimOptions& options,
                                        double duration);

}  // namespace mfvins::sim
