#pragma once
// Rigid transforms. An SE3 named T_a_b maps points from frame b into frame a:
// p_a = T_a_b * p_b (see ../shared/DESIGN.md, conventions). Composition follows the
// names: T_a_c = T_a_b * T_b_c.
//
// Tangent vectors are ordered [rho; phi] (translation part first), and
// Exp([rho; phi]) = [Exp(phi), Jl(phi) rho; 0, 1].

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "mfvins/geometry/so3.h"

namespace mfvins {

using Vec6 = Eigen::Matrix<double, 6, 1>;
using Mat4 = Eigen::Matrix4d;

class SE3 {
 public:
  SE3() : q_(Quat::Identity()), t_(Vec3::Zero()) {}
  SE3(const Quat& q, const Vec3& t) : q_(q.normalized()), t_(t) {}
  SE3(const Mat3& R, const Vec3& t) : q_(Quat(R).normalized()), t_(t) {}

  // From a 4x4 homogeneous matrix; the rotation block must be orthonormal.
  static SE3 FromMatrix(const Mat4& T);
  static SE3 Exp(const Vec6& xi);

  Vec6 Log() const;
  Mat4 Matrix() const;
  SE3 Inverse() const { return SE3(q_.conjugate(), -(q_.conjugate() * t_)); }

  SE3 operator*(const SE3& other) const { return SE3(q_ * other.q_, q_ * other.t_ + t_); }
  Vec3 operator*(const Vec3& p) const { return q_ * p + t_; }

  const Quat& rotation() const { return q_; }
  Mat3 R() const { return q_.toRotationMatrix(); }
  const Vec3& translation() const { return t_; }

 private:
  Quat q_;
  Vec3 t_;
};

}  // namespace mfvins
