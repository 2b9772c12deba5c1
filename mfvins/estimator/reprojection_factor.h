#pragma once
// Visual factor of the sliding window for any camera of the rig, on the tangent plane of
// the unit sphere (valid for rays past 90 deg, where a normalized-plane residual breaks):
// a feature first seen by camera a in frame i with bearing f_i, anchored by its inverse
// depth lambda in that camera, observed by camera b in frame j with bearing f_j:
//   P_ca_i = f_i / lambda
//   P_cb_j = (T_w_bj T_b_cb)^-1 T_w_bi T_b_ca P_ca_i
//   r      = B(f_j) (P_cb_j / |P_cb_j| - f_j)          (2-vector)
// with B(f_j) two orthonormal rows spanning the plane tangent to the sphere at f_j, and r
// whitened by the angular noise sigma (pixel noise / focal length).
// Parameter blocks: pose_i, pose_j, T_b_ca, T_b_cb (each [p, q x y z w] on
// MakePoseManifold()) and lambda (1). Automatic differentiation.

#include <ceres/ceres.h>

#include "mfvins/geometry/se3.h"
#include "mfvins/geometry/so3.h"

namespace mfvins {

// Rows of an orthonormal basis of the plane tangent to the unit sphere at f.
Eigen::Matrix<double, 2, 3> TangentBasis(const Vec3& f);

// Camera a in frame i, camera b != a in frame j: blocks pose_i, pose_j, T_b_ca, T_b_cb, lambda.
// Analytic Jacobians; the AutoDiff twin is the tests' reference.
ceres::CostFunction* MakeReprojectionFactor(const Vec3& f_i, const Vec3& f_j, double sigma_rad);
ceres::CostFunction* MakeReprojectionFactorAutoDiff(const Vec3& f_i, const Vec3& f_j,
                                                    double sigma_rad);
// The same camera in both frames: blocks pose_i, pose_j, T_b_c, lambda. Analytic Jacobians
// (the window's hot loop); the AutoDiff twin is the reference the tests compare them with.
ceres::CostFunction* MakeSameCameraReprojectionFactor(const Vec3& f_i, const Vec3& f_j,
                                                      double sigma_rad);
ceres::CostFunction* MakeSameCameraReprojectionFactorAutoDiff(const Vec3& f_i, const Vec3& f_j,
                                                              double sigma_rad);

// The same-camera factor with the camera's time offset as a fifth block (VINS-Mono's
// ProjectionTdFactor, on the unit sphere): the bearings are those of the image's stamp, dt
// [s] the camera's shift to the IMU clock, and each bearing moves along its rate
// g = df/d(dt) (from the window's states, see Estimator::BearingRate), the anchor's and the
// observation's alike:
//   f_i(dt) = (f_i + g_i dt) / |.|,  f_j(dt) = (f_j + g_j dt) / |.|
// Blocks pose_i, pose_j, T_b_c, lambda, dt. Analytic Jacobians (B stays the basis at the
// measured f_j); the AutoDiff twin is the tests' reference.
ceres::CostFunction* MakeTimeOffsetReprojectionFactor(const Vec3& f_i, const Vec3& g_i,
                                                      const Vec3& f_j, const Vec3& g_j,
                                                      double sigma_rad);
ceres::CostFunction* MakeTimeOffsetReprojectionFactorAutoDiff(const Vec3& f_i, const Vec3& g_i,
                                                              const Vec3& f_j, const Vec3& g_j,
                                                              double sigma_rad);

// Camera a and camera b != a in the same frame (a cross-camera match, bearing f_a anchoring
// the track and f_b its sighting by b): the body pose cancels; blocks T_b_ca, T_b_cb, lambda.
// With the extrinsics held it constrains the inverse depth alone: metric depth at once.
ceres::CostFunction* MakeSameFrameReprojectionFactor(const Vec3& f_a, const Vec3& f_b,
                                                     double sigma_rad);

// The same with the extrinsics held (T_cb_ca = T_b_cb^-1 T_b_ca): one block, lambda, with an
// analytic Jacobian (checked against MakeSameFrameReprojectionFactor in the tests).
ceres::CostFunction* MakeFixedRigDepthFactor(const Vec3& f_a, const Vec3& f_b, const SE3& T_cb_ca,
                                             double sigma_rad);

// The two cross-camera factors of a landmark's anchor frame with both cameras' time offsets
// (estimate_time_offsets): each bearing moved along its rate as in
// MakeTimeOffsetReprojectionFactor. Blocks T_b_ca, T_b_cb, lambda, dt_a, dt_b; and, with the
// extrinsics held, lambda, dt_a, dt_b. Automatic differentiation (one factor per landmark).
ceres::CostFunction* MakeSameFrameTimeOffsetFactor(const Vec3& f_a, const Vec3& g_a,
                                                   const Vec3& f_b, const Vec3& g_b,
                                                   double sigma_rad);
ceres::CostFunction* MakeFixedRigDepthTimeOffsetFactor(const Vec3& f_a, const Vec3& g_a,
                                                       const Vec3& f_b, const Vec3& g_b,
                                                       const SE3& T_cb_ca, double sigma_rad);

// `inner` (any factor above, taken over) with its 2-vector residual and Jacobians multiplied by
// W: a whitening of the tangent plane's two axes beyond the factor's own sigma. The rows of W
// are in the basis TangentBasis(f_j) of the observed bearing. AlongFlowWhitening gives the W
// that divides the part of the residual along the tangent direction `d` (3-vector at f_j,
// any length) by `factor`, and leaves the part across it.
ceres::CostFunction* MakeWhitenedFactor(ceres::CostFunction* inner, const Eigen::Matrix2d& W);
Eigen::Matrix2d AlongFlowWhitening(const Vec3& f_j, const Vec3& d, double factor);
// estimator.pixel_whitening: the W that takes a factor whitened on the sphere at sigma_px / fx
// to one whitened in the image at sigma_px, from the lens's 2 x 3 Jacobian d_px_d_p at the
// unit bearing f_j: J B(f_j)^T / fx (orthonormal at the centre of an ideal lens; near a
// fisheye's rim it weighs the direction across the radius up to theta_d / sin(theta) more).
Eigen::Matrix2d PixelWhitening(const Vec3& f_j, const Eigen::Matrix<double, 2, 3>& d_px_d_p,
                               double fx);

// The whitened residual at given states (tests, consistency checks).
Vec2 ReprojectionResidualAt(const Vec3& f_i, const Vec3& f_j, double sigma_rad,
                            const double* pose_i, const double* pose_j, const double* ex_a,
                            const double* ex_b, double lambda);

}  // namespace mfvins
