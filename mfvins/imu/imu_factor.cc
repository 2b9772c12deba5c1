#include "mfvins/imu/imu_factor.h"

#include <Eigen/Cholesky>

namespace mfvins {
namespace {

template <typename T>
Eigen::Quaternion<T> ExpQuatT(const Eigen::Matrix<T, 3, 1>& phi) {
  const T theta2 = phi.squaredNorm();
  if (theta2 < T(1e-16)) {
    // First order, differentiable at zero (the norm's derivative is not).
    return Eigen::Quaternion<T>(T(1), phi.x() / T(2), phi.y() / T(2), phi.z() / T(2)).normalized();
  }
  const T theta = ceres::sqrt(theta2);
  const T s = ceres::sin(theta / T(2)) / theta;
  return Eigen::Quaternion<T>(ceres::cos(theta / T(2)), s * phi.x(), s * phi.y(), s * phi.z());
}

struct ImuResidual {
  ImuResidual(const ImuPreintegration* pre, double gravity) : pre_(pre), g_w_(0.0, 0.0, -gravity) {
    const Mat15 info = pre_->covariance().inverse();
    sqrt_info_ = Eigen::LLT<Mat15>(0.5 * (info + info.transpose())).matrixL().transpose();
  }

  template <typename T>
  bool operator()(const T* pose_i, const T* sb_i, const T* pose_j, const T* sb_j,
                  T* residual) const {
    using V3 = Eigen::Matrix<T, 3, 1>;
    const Eigen::Map<const V3> p_i(pose_i), p_j(pose_j);
    const Eigen::Map<const Eigen::Quaternion<T>> q_i(pose_i + 3), q_j(pose_j + 3);
    const Eigen::Map<const V3> v_i(sb_i), ba_i(sb_i + 3), bg_i(sb_i + 6);
    const Eigen::Map<const V3> v_j(sb_j), ba_j(sb_j + 3), bg_j(sb_j + 6);
    const double dt = pre_->dt();
    const Mat15& J = pre_->jacobian();
    const V3 dba = ba_i - pre_->accel_bias().cast<T>(), dbg = bg_i - pre_->gyro_bias().cast<T>();
    const V3 alpha = pre_->alpha().cast<T>() +
                     J.block<3, 3>(ImuPreintegration::kP, ImuPreintegration::kBa).cast<T>() * dba +
                     J.block<3, 3>(ImuPreintegration::kP, ImuPreintegration::kBg).cast<T>() * dbg;
    const V3 beta = pre_->beta().cast<T>() +
                    J.block<3, 3>(ImuPreintegration::kV, ImuPreintegration::kBa).cast<T>() * dba +
                    J.block<3, 3>(ImuPreintegration::kV, ImuPreintegration::kBg).cast<T>() * dbg;
    const V3 dtheta = J.block<3, 3>(ImuPreintegration::kR, ImuPreintegration::kBg).cast<T>() * dbg;
    const Eigen::Quaternion<T> gamma = pre_->gamma().cast<T>() * ExpQuatT(dtheta);
    const Eigen::Quaternion<T> q_i_inv = q_i.conjugate();
    const V3 g = g_w_.cast<T>();

    Eigen::Matrix<T, 15, 1> r;
    r.template segment<3>(0) =
        q_i_inv * (p_j - p_i - v_i * T(dt) - T(0.5) * g * T(dt * dt)) - alpha;
    r.template segment<3>(3) = T(2) * (gamma.conjugate() * (q_i_inv * q_j)).vec();
    r.template segment<3>(6) = q_i_inv * (v_j - v_i - g * T(dt)) - beta;
    r.template segment<3>(9) = ba_j - ba_i;
    r.template segment<3>(12) = bg_j - bg_i;
    // sqrt_info_ is upper triangular; multiplying by its double entries directly spares the
    // 15 x 15 matrix of Jets that a cast would build on every evaluation.
    for (int i = 0; i < 15; ++i) {
      T sum = sqrt_info_(i, i) * r[i];
      for (int k = i + 1; k < 15; ++k) sum += sqrt_info_(i, k) * r[k];
      residual[i] = sum;
    }
    return true;
  }

  const ImuPreintegration* pre_;
  Vec3 g_w_;
  Mat15 sqrt_info_;
};

}  // namespace

ceres::Manifold* MakePoseManifold() {
  return new ceres::ProductManifold<ceres::EuclideanManifold<3>, ceres::EigenQuaternionManifold>();
}

ceres::CostFunction* MakeImuFactor(const ImuPreintegration* pre, double gravity) {
  return new ceres::AutoDiffCostFunction<ImuResidual, 15, 7, 9, 7, 9>(
      new ImuResidual(pre, gravity));
}

Eigen::Matrix<double, 15, 1> ImuResidualAt(const ImuPreintegration& pre, const double* pose_i,
                                           const double* sb_i, const double* pose_j,
                                           const double* sb_j, double gravity) {
  Eigen::Matrix<double, 15, 1> r;
  ImuResidual(&pre, gravity)(pose_i, sb_i, pose_j, sb_j, r.data());
  return r;
}

}  // namespace mfvins
