#include "sim/imu_simulator.h"

#include <cmath>
#include <random>

#include "sim/procedural_textures.h"

namespace mfvins::sim {

std::vector<ImuMeasurement> SimulateImu(const Trajectory& trajectory, const ImuSimOptions& o,
                                        double duration) {
  const double rate = o.noise.update_rate;
  const double dt = 1.0 / rate;
  const int n = static_cast<int>(std::floor(duration * rate + 1e-9)) + 1;
  Rng rng = StreamFor(o.seed, "sensor.imu");
  std::normal_distribution<double> normal(0.0, 1.0);
  auto gauss3 = [&]() { return Vec3(normal(rng), normal(rng), normal(rng)); };
  const double sg = o.noise.gyroscope_noise_density / std::sqrt(dt);
  const double sa = o.noise.accelerometer_noise_density / std::sqrt(dt);
  const double sbg = o.noise.gyroscope_random_walk * std::sqrt(dt);
  const double sba = o.noise.accelerometer_random_walk * std::sqrt(dt);
  const Vec3 g_w(0.0, 0.0, -o.gravity);

  std::vector<ImuMeasurement> out;
  out.reserve(n);
  Vec3 bg = o.initial_gyro_bias, ba = o.initial_accel_bias;
  for (int k = 0; k < n; ++k) {
    const double t = k * dt;
    const BodyState s = trajectory.StateAt(t);
    ImuMeasurement m;
    m.t = t;
    m.gyro_bias = bg;
    m.accel_bias = ba;
    m.gyro = s.omega_b + bg;
    m.accel = s.T_w_b.R().transpose() * (s.a_w - g_w) + ba;
    if (o.add_noise) {
      m.gyro += sg * gauss3();
      m.accel += sa * gauss3();
      bg += sbg * gauss3();
      ba += sba * gauss3();
    }
    out.push_back(m);
  }
  return out;
}

}  // namespace mfvins::sim
