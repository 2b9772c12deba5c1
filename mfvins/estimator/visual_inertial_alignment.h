#pragma once
// Visual-inertial alignment of the initialization (VINS-Mono, section V-B), in this
// project's conventions: given up-to-scale camera poses from structure from motion (in the
// frame of the first camera, c0) and the IMU preintegrated between the same frames,
//   1. the gyroscope bias from the relative rotations,
//   2. velocities (each in its own body frame), gravity in c0 and the metric scale from a
//      linear least-squares problem, with b_k the body at frame k, T the interval and
//      t_bc the camera's position in the body:
//        alpha_k + R_k^T (R_k+1 - R_k) t_bc = -T v_k - T^2/2 R_k^T g + s R_k^T (pc_k+1 - pc_k)
//        beta_k                             = -v_k + R_k^T R_k+1 v_k+1 - T R_k^T g
//   3. gravity refined on the sphere of radius |g| (two tangent unknowns per iteration).
// Refuses (returns ok = false) when the scale comes out non-positive or gravity's norm is
// far from 9.81: the motion did not excite the problem enough, and initialization waits.

#include <string>
#include <vector>

#include "mfvins/geometry/se3.h"
#include "mfvins/imu/imu_preintegration.h"

namespace mfvins {

struct AlignmentInput {
  std::vector<SE3> T_c0_c;              // camera poses from SfM, up to scale
  std::vector<ImuPreintegration*> pre;  // pre[k]: frame k -> k+1 (size n - 1)
  SE3 T_b_c;                            // extrinsic of the SfM camera
  // > 0: the metric scale is known (from landmarks two cameras saw at once) and held there;
  // the accelerations then only have to give velocities and gravity.
  double known_scale = 0.0;
};

struct AlignmentResult {
  bool ok = false;
  std::string why;  // when not ok
  Vec3 gyro_bias = Vec3::Zero();
  double scale = 0.0;
  // The scale's standard deviation relative to it, from the least squares (its inverse
  // normal matrix, scaled by the residual variance); 0 when a known scale held it.
  double scale_rel_sigma = 0.0;
  Vec3 gravity_c0 = Vec3::Zero();
  std::vector<Vec3> velocities_b;  // v_k in body frame k
};

// Solves the gyro bias (and re-propagates every preintegration at it).
Vec3 SolveGyroBias(const std::vector<SE3>& T_c0_c, const SE3& T_b_c,
                   std::vector<ImuPreintegration*>& pre);

AlignmentResult AlignVisualInertial(AlignmentInput& in, double gravity = 9.81);

}  // namespace mfvins
