#include "mfvins/estimator/reprojection_factor.h"

namespace mfvins {

Eigen::Matrix<double, 2, 3> TangentBasis(const Vec3& f_in) {
  const Vec3 f = f_in.normalized();
  // Any vector not parallel to f seeds the basis.
  const Vec3 seed = std::abs(f.z()) < 0.9 ? Vec3::UnitZ() : Vec3::UnitX();
  const Vec3 b1 = f.cross(seed).normalized();
  const Vec3 b2 = f.cross(b1);
  Eigen::Matrix<double, 2, 3> B;
  B.row(0) = b1.transpose();
  B.row(1) = b2.transpose();
  return B;
}

namespace {

struct ReprojectionResidual {
  ReprojectionResidual(const Vec3& f_i, const Vec3& f_j, double sigma)
      : f_i_(f_i.normalized()), f_j_(f_j.normalized()), B_(TangentBasis(f_j) / sigma) {}

  template <typename T>
  bool operator()(const T* pose_i, const T* pose_j, const T* ex_a, const T* ex_b, const T* lambda,
                  T* residual) const {
    using V3 = Eigen::Matrix<T, 3, 1>;
    using Q = Eigen::Quaternion<T>;
    const Eigen::Map<const V3> p_i(pose_i), p_j(pose_j), t_a(ex_a), t_b(ex_b);
    const Eigen::Map<const Q> q_i(pose_i + 3), q_j(pose_j + 3), q_a(ex_a + 3), q_b(ex_b + 3);
    const V3 P_ca = f_i_.cast<T>() / lambda[0];
    const V3 P_bi = q_a * P_ca + t_a;
    const V3 P_w = q_i * P_bi + p_i;
    const V3 P_bj = q_j.conjugate() * (P_w - p_j);
    const V3 P_cb = q_b.conjugate() * (P_bj - t_b);
    const V3 err = P_cb.normalized() - f_j_.cast<T>();
    Eigen::Map<Eigen::Matrix<T, 2, 1>> out(residual);
    out = B_.cast<T>() * err;
    return true;
  }

  Vec3 f_i_, f_j_;
  Eigen::Matrix<double, 2, 3> B_;
};

// The same camera in both frames: one extrinsic block (Ceres forbids passing it twice).
struct SameCameraResidual {
  SameCameraResidual(const Vec3& f_i, const Vec3& f_j, double sigma) : r_(f_i, f_j, sigma) {}
  template <typename T>
  bool operator()(const T* pose_i, const T* pose_j, const T* ex, const T* lambda,
                  T* residual) const {
    return r_(pose_i, pose_j, ex, ex, lambda, residual);
  }
  ReprojectionResidual r_;
};

}  // namespace

ceres::CostFunction* MakeSameCameraReprojectionFactor(const Vec3& f_i, const Vec3& f_j,
                                                      double sigma_rad) {
  return new ceres::AutoDiffCostFunction<SameCameraResidual, 2, 7, 7, 7, 1>(
      new SameCameraResidual(f_i, f_j, sigma_rad));
}

ceres::CostFunction* MakeReprojectionFactor(const Vec3& f_i, const Vec3& f_j, double sigma_rad) {
  return new ceres::AutoDiffCostFunction<ReprojectionResidual, 2, 7, 7, 7, 7, 1>(
      new ReprojectionResidual(f_i, f_j, sigma_rad));
}

Vec2 ReprojectionResidualAt(const Vec3& f_i, const Vec3& f_j, double sigma_rad,
                            const double* pose_i, const double* pose_j, const double* ex_a,
                            const double* ex_b, double lambda) {
  Vec2 r;
  ReprojectionResidual(f_i, f_j, sigma_rad)(pose_i, pose_j, ex_a, ex_b, &lambda, r.data());
  return r;
}

}  // namespace mfvins
