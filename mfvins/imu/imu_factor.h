#pragma once
// The IMU factor between consecutive keyframes i and j for Ceres (VINS-Mono's IMU factor in
// this project's conventions, see imu_preintegration.h):
//   r_p  = q_i^-1 (p_j - p_i - v_i T - g_w T^2 / 2) - alpha(b_a,i, b_g,i)
//   r_q  = 2 vec(gamma(b_g,i)^-1 q_i^-1 q_j)
//   r_v  = q_i^-1 (v_j - v_i - g_w T) - beta(b_a,i, b_g,i)
//   r_ba = b_a,j - b_a,i,   r_bg = b_g,j - b_g,i
// whitened by the square root of the preintegrated information. Parameter blocks:
// pose [p (3), q (x, y, z, w)] on MakePoseManifold(), speed-bias [v (3), b_a (3), b_g (3)].
// Derivatives by automatic differentiation: a window holds ten such factors, so their cost
// is negligible beside the reprojection factors.

#include <ceres/ceres.h>

#include <memory>

#include "mfvins/imu/imu_preintegration.h"

namespace mfvins {

// p in R^3 times a unit quaternion (Eigen storage x, y, z, w), q <- q Exp(delta).
ceres::Manifold* MakePoseManifold();

// The factor keeps a pointer to `preintegration`, which must outlive it.
ceres::CostFunction* MakeImuFactor(const ImuPreintegration* preintegration, double gravity = 9.81);

// The whitened residual at given states (for tests and consistency checks).
Eigen::Matrix<double, 15, 1> ImuResidualAt(const ImuPreintegration& pre, const double* pose_i,
                                           const double* sb_i, const double* pose_j,
                                           const double* sb_j, double gravity = 9.81);

}  // namespace mfvins
