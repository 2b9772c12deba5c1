#pragma once
// The estimator's parameter blocks at the simulator's true state: pose [p, q x y z w] and
// speed-bias [v, b_a, b_g], for factor tests that evaluate at (or start from) the truth.

#include <algorithm>

#include "sim/imu_simulator.h"
#include "sim/trajectory.h"

namespace mfvins::test {

inline void TrueStateBlocks(const sim::Trajectory& traj, const sim::ImuMeasurement& m,
                            double pose[7], double speed_bias[9]) {
  const sim::BodyState s = traj.StateAt(m.t);
  const Vec3& p = s.T_w_b.translation();
  const Quat& q = s.T_w_b.rotation();
  const double v[16] = {p.x(),
                        p.y(),
                        p.z(),
                        q.x(),
                        q.y(),
                        q.z(),
                        q.w(),
                        s.v_w.x(),
                        s.v_w.y(),
                        s.v_w.z(),
                        m.accel_bias.x(),
                        m.accel_bias.y(),
                        m.accel_bias.z(),
                        m.gyro_bias.x(),
                        m.gyro_bias.y(),
                        m.gyro_bias.z()};
  std::copy(v, v + 7, pose);
  std::copy(v + 7, v + 16, speed_bias);
}

}  // namespace mfvins::test
