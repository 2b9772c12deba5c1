#include "mfvins/geometry/se3.h"

namespace mfvins {

SE3 SE3::FromMatrix(const Mat4& T) {
  return SE3(Quat(Mat3(T.topLeftCorner<3, 3>())), Vec3(T.topRightCorner<3, 1>()));
}

SE3 SE3::Exp(const Vec6& xi) {
  const Vec3 rho = xi.head<3>();
  const Vec3 phi = xi.tail<3>();
  return SE3(ExpQuat(phi), LeftJacobianSO3(phi) * rho);
}

Vec6 SE3::Log() const {
  const Vec3 phi = LogQuat(q_);
  Vec6 xi;
  xi.head<3>() = LeftJacobianInvSO3(phi) * t_;
  xi.tail<3>() = phi;
  return xi;
}

Mat4 SE3::Matrix() const {
  Mat4 T = Mat4::Identity();
  T.topLeftCorner<3, 3>() = q_.toRotationMatrix();
  T.topRightCorner<3, 1>() = t_;
  return T;
}

}  // namespace mfvins
