#include "mfvins/geometry/so3.h"

#include <Eigen/SVD>
#include <cmath>

namespace mfvins {
namespace {
constexpr double kSmallAngle = 1e-8;
}

Mat3 Hat(const Vec3& v) {
  Mat3 m;
  m << 0.0, -v.z(), v.y(),  //
      v.z(), 0.0, -v.x(),   //
      -v.y(), v.x(), 0.0;
  return m;
}

Vec3 Vee(const Mat3& m) {
  return 0.5 * Vec3(m(2, 1) - m(1, 2), m(0, 2) - m(2, 0), m(1, 0) - m(0, 1));
}

Mat3 ExpSO3(const Vec3& phi) {
  const double theta2 = phi.squaredNorm();
  const double theta = std::sqrt(theta2);
  const Mat3 K = Hat(phi);
  double a, b;
  if (theta < kSmallAngle) {
    a = 1.0 - theta2 / 6.0;
    b = 0.5 - theta2 / 24.0;
  } else {
    a = std::sin(theta) / theta;
    b = (1.0 - std::cos(theta)) / theta2;
  }
  return Mat3::Identity() + a * K + b * K * K;
}

Quat ExpQuat(const Vec3& phi) {
  const double theta = phi.norm();
  const double half = 0.5 * theta;
  const double s = theta < kSmallAngle ? 0.5 - theta * theta / 48.0 : std::sin(half) / theta;
  Quat q(std::cos(half), s * phi.x(), s * phi.y(), s * phi.z());
  return q.normalized();
}

Vec3 LogQuat(const Quat& q_in) {
  Quat q = q_in.normalized();
  if (q.w() < 0.0) q.coeffs() = -q.coeffs();  // shortest rotation, angle in [0, pi]
  const Vec3 v = q.vec();
  const double s = v.norm();
  if (s < kSmallAngle) {
    // angle = 2 asin(s) ~ 2 s (1 + s^2/6); phi = angle * v / s
    return 2.0 / q.w() * (1.0 - s * s / (3.0 * q.w() * q.w())) * v;
  }
  const double angle = 2.0 * std::atan2(s, q.w());
  return angle / s * v;
}

Vec3 LogSO3(const Mat3& R) {
  // Through the quaternion: Eigen's conversion is stable over the whole range, including
  // angles near pi where the trace formula loses the axis.
  return LogQuat(Quat(R));
}

Mat3 RightJacobianSO3(const Vec3& phi) {
  const double theta2 = phi.squaredNorm();
  const double theta = std::sqrt(theta2);
  const Mat3 K = Hat(phi);
  if (theta < 1e-5) return Mat3::Identity() - 0.5 * K + K * K / 6.0;
  return Mat3::Identity() - (1.0 - std::cos(theta)) / theta2 * K +
         (theta - std::sin(theta)) / (theta2 * theta) * K * K;
}

Mat3 RightJacobianInvSO3(const Vec3& phi) {
  const double theta2 = phi.squaredNorm();
  const double theta = std::sqrt(theta2);
  const Mat3 K = Hat(phi);
  if (theta < 1e-5) return Mat3::Identity() + 0.5 * K + K * K / 12.0;
  // (1 + cos) / sin = 1 / tan(theta / 2): the half-angle form stays accurate near pi.
  const double c = 1.0 / theta2 - 1.0 / (2.0 * theta * std::tan(0.5 * theta));
  return Mat3::Identity() + 0.5 * K + c * K * K;
}

Mat3 LeftJacobianSO3(const Vec3& phi) { return RightJacobianSO3(-phi); }
Mat3 LeftJacobianInvSO3(const Vec3& phi) { return RightJacobianInvSO3(-phi); }

Mat3 NormalizeRotation(const Mat3& R) {
  Eigen::JacobiSVD<Mat3> svd(R, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Mat3 out = svd.matrixU() * svd.matrixV().transpose();
  if (out.determinant() < 0.0) {
    Mat3 D = Mat3::Identity();
    D(2, 2) = -1.0;
    out = svd.matrixU() * D * svd.matrixV().transpose();
  }
  return out;
}

}  // namespace mfvins
