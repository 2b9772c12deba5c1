// Property tests of the SO(3)/SE(3) helpers: Exp/Log inverse, small-angle limits, and the
// right Jacobian against numeric differentiation of Log(Exp(phi)^-1 Exp(phi + d)).
#include <gtest/gtest.h>

#include <random>

#include "mfvins/geometry/se3.h"
#include "mfvins/geometry/so3.h"
#include "support/numeric_diff.h"

namespace mfvins {
namespace {

std::vector<Vec3> RotationVectors(int n, double max_angle, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> normal;
  std::uniform_real_distribution<double> angle(0.0, max_angle);
  std::vector<Vec3> out;
  for (int i = 0; i < n; ++i) {
    const Vec3 axis = Vec3(normal(rng), normal(rng), normal(rng)).normalized();
    out.push_back(axis * angle(rng));
  }
  // Edge cases: zero, tiny, near pi.
  out.push_back(Vec3::Zero());
  out.push_back(Vec3(1e-12, -2e-12, 3e-12));
  out.push_back(Vec3(3e-9, 0.0, -1e-9));
  out.push_back(Vec3(0.0, 0.0, 3.14159265));
  out.push_back(Vec3(1.0, 1.0, 0.0).normalized() * (M_PI - 1e-7));
  return out;
}

TEST(So3, HatVeeAndCrossProduct) {
  const Vec3 a(0.3, -1.2, 2.0), b(-0.7, 0.1, 0.4);
  EXPECT_LT((Hat(a) * b - a.cross(b)).norm(), 1e-15);
  EXPECT_LT((Vee(Hat(a)) - a).norm(), 1e-15);
  EXPECT_LT((Hat(a) + Hat(a).transpose()).norm(), 1e-15);
}

TEST(So3, ExpIsARotation) {
  for (const Vec3& phi : RotationVectors(200, M_PI, 1)) {
    const Mat3 R = ExpSO3(phi);
    EXPECT_LT((R * R.transpose() - Mat3::Identity()).norm(), 1e-14);
    EXPECT_NEAR(R.determinant(), 1.0, 1e-14);
    // Agrees with Eigen's angle-axis and with the quaternion exponential.
    if (phi.norm() > 0) {
      EXPECT_LT((R - Eigen::AngleAxisd(phi.norm(), phi.normalized()).toRotationMatrix()).norm(),
                1e-14);
    }
    EXPECT_LT((ExpQuat(phi).toRotationMatrix() - R).norm(), 1e-14);
  }
}

TEST(So3, LogInvertsExp) {
  for (const Vec3& phi : RotationVectors(500, M_PI - 1e-3, 2)) {
    const Vec3 back = LogSO3(ExpSO3(phi));
    EXPECT_LT((back - phi).norm(), 1e-12 * std::max(1.0, phi.norm())) << phi.transpose();
  }
  // Near pi the sign of the axis is ambiguous: compare rotations.
  const Vec3 near_pi = Vec3(0.0, 0.0, 3.14159265);
  EXPECT_LT((ExpSO3(LogSO3(ExpSO3(near_pi))) - ExpSO3(near_pi)).norm(), 1e-12);
  EXPECT_LE(LogSO3(ExpSO3(near_pi)).norm(), M_PI + 1e-12);
}

TEST(So3, SmallAngleLimits) {
  for (double a : {1e-14, 1e-10, 1e-8, 1e-6}) {
    const Vec3 phi = Vec3(0.6, -0.8, 0.0) * a;
    // Exp(phi) ~ I + [phi]x for tiny angles.
    EXPECT_LT((ExpSO3(phi) - (Mat3::Identity() + Hat(phi))).norm(), 1e-15 + a * a);
    EXPECT_LT((LogSO3(ExpSO3(phi)) - phi).norm(), 1e-20 + 1e-9 * a);
    EXPECT_LT((RightJacobianSO3(phi) - Mat3::Identity()).norm(), 2 * a);
  }
  EXPECT_EQ(LogSO3(Mat3::Identity()), Vec3::Zero());
}

TEST(So3, RightJacobianMatchesNumericDifferentiation) {
  for (const Vec3& phi : RotationVectors(100, 3.0, 3)) {
    // Exp(phi + d) = Exp(phi) Exp(Jr d)  =>  Jr = d/dd Log(Exp(phi)^T Exp(phi + d)).
    const Mat3 R_inv = ExpSO3(phi).transpose();
    const std::function<Vec3(const Vec3&)> f = [&](const Vec3& p) {
      return LogSO3(R_inv * ExpSO3(p));
    };
    const Mat3 J_num = test::NumericJacobian<3, 3>(f, phi);
    EXPECT_LT((RightJacobianSO3(phi) - J_num).norm(), 1e-7) << phi.transpose();
    EXPECT_LT((RightJacobianInvSO3(phi) * RightJacobianSO3(phi) - Mat3::Identity()).norm(), 1e-10);
    EXPECT_LT((LeftJacobianSO3(phi) - ExpSO3(phi) * RightJacobianSO3(phi)).norm(), 1e-12);
  }
}

TEST(Se3, ExpLogAndComposition) {
  std::mt19937 rng(4);
  std::normal_distribution<double> normal;
  const auto rot = RotationVectors(100, 3.0, 5);
  for (const Vec3& phi : rot) {
    Vec6 xi;
    xi << normal(rng), normal(rng), normal(rng), phi;
    const SE3 T = SE3::Exp(xi);
    EXPECT_LT((T.Log() - xi).norm(), 1e-10 * std::max(1.0, xi.norm()));
    // Matrix form agrees with the group operations.
    const Vec3 p(normal(rng), normal(rng), normal(rng));
    const Eigen::Vector4d ph = T.Matrix() * p.homogeneous();
    EXPECT_LT((ph.head<3>() - T * p).norm(), 1e-12);
    EXPECT_LT(((T * T.Inverse()).Matrix() - Mat4::Identity()).norm(), 1e-12);
    EXPECT_LT((SE3::FromMatrix(T.Matrix()).Matrix() - T.Matrix()).norm(), 1e-14);
  }
}

TEST(Se3, FrameNamesCompose) {
  // T_a_c = T_a_b * T_b_c maps points of c into a.
  const SE3 T_a_b(ExpQuat(Vec3(0.1, 0.2, -0.3)), Vec3(1, 2, 3));
  const SE3 T_b_c(ExpQuat(Vec3(-0.4, 0.0, 0.5)), Vec3(-1, 0.5, 0));
  const Vec3 p_c(0.3, -0.2, 4.0);
  EXPECT_LT(((T_a_b * T_b_c) * p_c - T_a_b * (T_b_c * p_c)).norm(), 1e-14);
}

TEST(So3, NormalizeRotationRepairsRoundedMatrices) {
  Mat3 R = ExpSO3(Vec3(0.3, -0.5, 1.1));
  R(0, 1) += 1e-7;
  const Mat3 Rn = NormalizeRotation(R);
  EXPECT_LT((Rn * Rn.transpose() - Mat3::Identity()).norm(), 1e-14);
  EXPECT_LT((Rn - R).norm(), 1e-6);
}

}  // namespace
}  // namespace mfvins
