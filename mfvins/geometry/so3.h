#pragma once
// Rotation helpers on Eigen: the SO(3) exponential and logarithm maps, the hat
// (skew) operator of paper eq. (2) and the right Jacobian of SO(3).
//
// Conventions: a rotation vector phi (axis * angle, radians) maps to
// R = Exp(phi) = I + sin|phi|/|phi| [phi]x + (1 - cos|phi|)/|phi|^2 [phi]x^2.
// The right Jacobian Jr(phi) satisfies Exp(phi + dphi) ~ Exp(phi) Exp(Jr(phi) dphi).

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace mfvins {

using Vec2 = Eigen::Vector2d;
using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;
using Quat = Eigen::Quaterniond;

// [v]x: the skew-symmetric matrix with [v]x w = v x w.
Mat3 Hat(const Vec3& v);
// Inverse of Hat for a skew-symmetric matrix (the antisymmetric part of m).
Vec3 Vee(const Mat3& m);

// Exponential map so(3) -> SO(3) (Rodrigues), exact to machine precision
// for small angles through a Taylor expansion below 1e-8 rad.
Mat3 ExpSO3(const Vec3& phi);
Quat ExpQuat(const Vec3& phi);
// Logarithm SO(3) -> so(3), returns angle in [0, pi]. Stable near 0 and pi.
Vec3 LogSO3(const Mat3& R);
Vec3 LogQuat(const Quat& q);

// Right Jacobian of SO(3) and its inverse.
Mat3 RightJacobianSO3(const Vec3& phi);
Mat3 RightJacobianInvSO3(const Vec3& phi);
// Left Jacobian Jl(phi) = Jr(-phi), used by the SE(3) exponential.
Mat3 LeftJacobianSO3(const Vec3& phi);
Mat3 LeftJacobianInvSO3(const Vec3& phi);

// Projects a nearly orthonormal matrix onto SO(3) (SVD), for matrices read from files.
Mat3 NormalizeRotation(const Mat3& R);

}  // namespace mfvins
