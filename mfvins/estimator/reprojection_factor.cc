#include "mfvins/estimator/reprojection_factor.h"

#include <memory>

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

// The time-offset factors' common part: two measured bearings f_a, f_b with their rates
// g = df/d(dt), each moved along its rate, and the residual on the plane tangent to the
// sphere at the measured f_b: r = B (P / |P| - u_b).
struct MovedBearings {
  MovedBearings(const Vec3& f_a, const Vec3& g_a, const Vec3& f_b, const Vec3& g_b, double sigma)
      : f_a_(f_a), g_a_(g_a), f_b_(f_b), g_b_(g_b), B_(TangentBasis(f_b) / sigma) {}
  template <typename T>
  Eigen::Matrix<T, 3, 1> A(const T& dt) const {
    return (f_a_.cast<T>() + g_a_.cast<T>() * dt).normalized();
  }
  template <typename T>
  void Residual(const Eigen::Matrix<T, 3, 1>& P_cb, const T& dt_b, T* residual) const {
    const Eigen::Matrix<T, 3, 1> u_b = (f_b_.cast<T>() + g_b_.cast<T>() * dt_b).normalized();
    Eigen::Map<Eigen::Matrix<T, 2, 1>> r(residual);
    r = B_.cast<T>() * (P_cb.normalized() - u_b);
  }
  Vec3 f_a_, g_a_, f_b_, g_b_;
  Eigen::Matrix<double, 2, 3> B_;
};

// SameCameraResidual with the time offset (see MakeTimeOffsetReprojectionFactor).
struct TimeOffsetResidual : MovedBearings {
  using MovedBearings::MovedBearings;
  template <typename T>
  bool operator()(const T* pose_i, const T* pose_j, const T* ex, const T* lambda, const T* dt,
                  T* residual) const {
    using V3 = Eigen::Matrix<T, 3, 1>;
    using Q = Eigen::Quaternion<T>;
    const Eigen::Map<const V3> p_i(pose_i), p_j(pose_j), t_c(ex);
    const Eigen::Map<const Q> q_i(pose_i + 3), q_j(pose_j + 3), q_c(ex + 3);
    const V3 P_w = q_i * (q_c * (A(dt[0]) / lambda[0]) + t_c) + p_i;
    Residual<T>(q_c.conjugate() * (q_j.conjugate() * (P_w - p_j) - t_c), dt[0], residual);
    return true;
  }
};

// A cross-camera match in its anchor frame with both cameras' time offsets (see
// MakeSameFrameTimeOffsetFactor): blocks T_b_ca, T_b_cb, lambda, dt_a, dt_b.
struct SameFrameTimeOffsetResidual : MovedBearings {
  using MovedBearings::MovedBearings;
  template <typename T>
  bool operator()(const T* ex_a, const T* ex_b, const T* lambda, const T* dt_a, const T* dt_b,
                  T* residual) const {
    using V3 = Eigen::Matrix<T, 3, 1>;
    using Q = Eigen::Quaternion<T>;
    const Eigen::Map<const V3> t_a(ex_a), t_b(ex_b);
    const Eigen::Map<const Q> q_a(ex_a + 3), q_b(ex_b + 3);
    Residual<T>(q_b.conjugate() * (q_a * (A(dt_a[0]) / lambda[0]) + t_a - t_b), dt_b[0], residual);
    return true;
  }
};

// The same with the extrinsics held: blocks lambda, dt_a, dt_b.
struct FixedRigTimeOffsetResidual : MovedBearings {
  FixedRigTimeOffsetResidual(const Vec3& f_a, const Vec3& g_a, const Vec3& f_b, const Vec3& g_b,
                             const SE3& T_cb_ca, double sigma)
      : MovedBearings(f_a, g_a, f_b, g_b, sigma),
        R_(T_cb_ca.rotation().toRotationMatrix()),
        t_(T_cb_ca.translation()) {}
  template <typename T>
  bool operator()(const T* lambda, const T* dt_a, const T* dt_b, T* residual) const {
    Residual<T>(R_.cast<T>() * (A(dt_a[0]) / lambda[0]) + t_.cast<T>(), dt_b[0], residual);
    return true;
  }
  Mat3 R_;
  Vec3 t_;
};

// Two cameras of one frame (a cross-camera match): the body pose cancels, blocks T_b_ca,
// T_b_cb and lambda.
struct SameFrameResidual {
  SameFrameResidual(const Vec3& f_i, const Vec3& f_j, double sigma) : r_(f_i, f_j, sigma) {}
  template <typename T>
  bool operator()(const T* ex_a, const T* ex_b, const T* lambda, T* residual) const {
    const T identity[7] = {T(0), T(0), T(0), T(0), T(0), T(0), T(1)};
    return r_(identity, identity, ex_a, ex_b, lambda, residual);
  }
  ReprojectionResidual r_;
};

// SameFrameResidual with the extrinsics held: the inverse depth alone, analytic.
//   u = R_b_a f_a / lambda + t_b_a,  r = B (u / |u| - f_b),
//   dr/dlambda = B (I - n n^T) / |u| (-R_b_a f_a / lambda^2),  n = u / |u|.
class FixedRigDepthFactor final : public ceres::SizedCostFunction<2, 1> {
 public:
  FixedRigDepthFactor(const Vec3& f_a, const Vec3& f_b, const SE3& T_cb_ca, double sigma)
      : Rf_(T_cb_ca.rotation() * f_a.normalized()),
        t_(T_cb_ca.translation()),
        f_b_(f_b.normalized()),
        B_(TangentBasis(f_b) / sigma) {}
  bool Evaluate(double const* const* x, double* residuals, double** jac) const override {
    const double lambda = x[0][0];
    if (!(std::abs(lambda) > 1e-12)) return false;
    const Vec3 u = Rf_ / lambda + t_;
    const double norm = u.norm();
    if (!(norm > 1e-12)) return false;
    const Vec3 n = u / norm;
    Eigen::Map<Vec2> r(residuals);
    r = B_ * (n - f_b_);
    if (jac && jac[0]) {
      const Vec3 du = -Rf_ / (lambda * lambda);
      Eigen::Map<Vec2> J(jac[0]);
      J = B_ * ((du - n * n.dot(du)) / norm);
    }
    return true;
  }

 private:
  Vec3 Rf_, t_, f_b_;
  Eigen::Matrix<double, 2, 3> B_;
};

// Ambient (x, y, z, w) Jacobian of a quaternion block from the Jacobian J_theta w.r.t. a
// left rotation perturbation R <- Exp(theta) R. EigenQuaternionManifold's Plus is
// q <- [cos|d|, sin|d| d/|d|] q, i.e. theta = 2 d, with PlusJacobian P (4 x 3, orthonormal
// columns e_k q at d = 0); the ambient Jacobian 2 J_theta P^T then satisfies J P = J_d.
Eigen::Matrix<double, 2, 4> QuatAmbient(const Eigen::Matrix<double, 2, 3>& J_theta, const Quat& q) {
  Eigen::Matrix<double, 4, 3> P;
  const Vec3 v = q.vec();
  for (int k = 0; k < 3; ++k) {
    const Vec3 e = Vec3::Unit(k);
    P.block<3, 1>(0, k) = q.w() * e + e.cross(v);
    P(3, k) = -e.dot(v);
  }
  return 2.0 * J_theta * P.transpose();
}

// The two body-pose blocks of a reprojection factor, from M = dr/dP_w: pose_i moves the
// point by R_i P_bi (its rotation) and P_w itself; pose_j moves the frame it is seen from.
void BodyPoseJacobians(const Eigen::Matrix<double, 2, 3>& M, const Vec3& RP_bi, const Quat& q_i,
                       const Vec3& P_w_minus_p_j, const Quat& q_j, double* jac_i, double* jac_j) {
  using RowJ = Eigen::Matrix<double, 2, 7, Eigen::RowMajor>;
  if (jac_i) {
    Eigen::Map<RowJ> J(jac_i);
    J.leftCols<3>() = M;
    J.rightCols<4>() = QuatAmbient(-M * Hat(RP_bi), q_i);
  }
  if (jac_j) {
    Eigen::Map<RowJ> J(jac_j);
    J.leftCols<3>() = -M;
    J.rightCols<4>() = QuatAmbient(M * Hat(P_w_minus_p_j), q_j);
  }
}

// The point chain both analytic reprojection factors share: the anchor's point
// P_ca = f_i / lambda in camera a of frame i, into the body, the world, the body of frame j
// and camera b; n = P_cb / |P_cb|, and A = B (I - n n^T) / |P_cb| = d r / d P_cb,
// A_b = d r / d P_bj, M = d r / d P_w. Blocks are [p, q x y z w].
struct PointChain {
  PointChain(const Vec3& f_i, const Eigen::Matrix<double, 2, 3>& B, const double* pose_i,
             const double* pose_j, const double* ex_a, const double* ex_b, double lambda)
      : p_i(pose_i),
        p_j(pose_j),
        t_a(ex_a),
        t_b(ex_b),
        q_i(pose_i[6], pose_i[3], pose_i[4], pose_i[5]),
        q_j(pose_j[6], pose_j[3], pose_j[4], pose_j[5]),
        q_a(ex_a[6], ex_a[3], ex_a[4], ex_a[5]),
        q_b(ex_b[6], ex_b[3], ex_b[4], ex_b[5]),
        R_i(q_i.toRotationMatrix()),
        R_j(q_j.toRotationMatrix()),
        R_a(q_a.toRotationMatrix()),
        R_b(q_b.toRotationMatrix()),
        P_ca(f_i / lambda),
        P_bi(R_a * P_ca + t_a),
        P_w(R_i * P_bi + p_i),
        P_bj(R_j.transpose() * (P_w - p_j)),
        P_cb(R_b.transpose() * (P_bj - t_b)),
        norm(P_cb.norm()),
        n(P_cb / norm),
        B_(B) {}
  // The Jacobian factors (only when asked for).
  void Linearize() {
    A = B_ * (Mat3::Identity() - n * n.transpose()) / norm;
    A_b = A * R_b.transpose();
    M = A_b * R_j.transpose();
  }
  const Eigen::Map<const Vec3> p_i, p_j, t_a, t_b;
  const Quat q_i, q_j, q_a, q_b;
  const Mat3 R_i, R_j, R_a, R_b;
  const Vec3 P_ca, P_bi, P_w, P_bj, P_cb;
  const double norm;
  const Vec3 n;
  const Eigen::Matrix<double, 2, 3>& B_;
  Eigen::Matrix<double, 2, 3> A, A_b, M;
};

// SameCameraResidual with analytic Jacobians, for bearings f_i, f_j (unit) and the whitened
// basis B: the residual, the Jacobians of the blocks jac[0..3] asks for, and (if not null)
// d r / d P_ci, the anchor camera's point.
bool EvaluateSameCamera(const Vec3& f_i, const Vec3& f_j, const Eigen::Matrix<double, 2, 3>& B,
                        double const* const* x, double* residuals, double** jac,
                        Eigen::Matrix<double, 2, 3>* dr_dP_ci) {
  const double lambda = x[3][0];
  PointChain c(f_i, B, x[0], x[1], x[2], x[2], lambda);
  Eigen::Map<Vec2>{residuals} = B * (c.n - f_j);
  if (!jac && !dr_dP_ci) return true;
  c.Linearize();
  if (dr_dP_ci) *dr_dP_ci = c.M * c.R_i * c.R_a;
  if (!jac) return true;
  BodyPoseJacobians(c.M, c.R_i * c.P_bi, c.q_i, c.P_w - c.p_j, c.q_j, jac[0], jac[1]);
  using RowJ = Eigen::Matrix<double, 2, 7, Eigen::RowMajor>;
  if (jac[2]) {
    Eigen::Map<RowJ> J(jac[2]);
    J.leftCols<3>() = c.M * c.R_i - c.A_b;
    J.rightCols<4>() =
        QuatAmbient(-c.M * c.R_i * Hat(c.R_a * c.P_ca) + c.A_b * Hat(c.P_bj - c.t_a), c.q_a);
  }
  if (jac[3]) {
    Eigen::Map<Vec2>{jac[3]} = c.M * c.R_i * c.R_a * (-f_i / (lambda * lambda));
  }
  return true;
}

// Analytic version of SameCameraResidual (the window's hot loop): the same residual with
// hand-derived Jacobians, checked against the automatic ones in the tests.
class SameCameraFactor final : public ceres::SizedCostFunction<2, 7, 7, 7, 1> {
 public:
  SameCameraFactor(const Vec3& f_i, const Vec3& f_j, double sigma)
      : f_i_(f_i.normalized()), f_j_(f_j.normalized()), B_(TangentBasis(f_j) / sigma) {}

  bool Evaluate(double const* const* x, double* residuals, double** jac) const override {
    return EvaluateSameCamera(f_i_, f_j_, B_, x, residuals, jac, nullptr);
  }

 private:
  Vec3 f_i_, f_j_;
  Eigen::Matrix<double, 2, 3> B_;
};

// Analytic version of TimeOffsetResidual: SameCameraFactor at the moved bearings, and the
// offset's column through them: d u / d dt = (I - u u^T) g / |f + g dt| for u = (f + g dt) / |.|,
//   d r / d dt = (d r / d P_ci) (d f_i / d dt) / lambda - B (d f_j / d dt).
class TimeOffsetFactor final : public ceres::SizedCostFunction<2, 7, 7, 7, 1, 1> {
 public:
  TimeOffsetFactor(const Vec3& f_i, const Vec3& g_i, const Vec3& f_j, const Vec3& g_j, double sigma)
      : f_i_(f_i), g_i_(g_i), f_j_(f_j), g_j_(g_j), B_(TangentBasis(f_j) / sigma) {}

  bool Evaluate(double const* const* x, double* residuals, double** jac) const override {
    const double dt = x[4][0];
    const Vec3 a = f_i_ + g_i_ * dt, b = f_j_ + g_j_ * dt;
    const double na = a.norm(), nb = b.norm();
    if (!(na > 1e-12) || !(nb > 1e-12)) return false;
    const Vec3 u_i = a / na, u_j = b / nb;
    Eigen::Matrix<double, 2, 3> dr_dP_ci;
    const bool want_dt = jac && jac[4];
    if (!EvaluateSameCamera(u_i, u_j, B_, x, residuals, jac, want_dt ? &dr_dP_ci : nullptr))
      return false;
    if (want_dt) {
      const Vec3 du_i = (g_i_ - u_i * u_i.dot(g_i_)) / na;
      const Vec3 du_j = (g_j_ - u_j * u_j.dot(g_j_)) / nb;
      Eigen::Map<Vec2>{jac[4]} = dr_dP_ci * du_i / x[3][0] - B_ * du_j;
    }
    return true;
  }

 private:
  Vec3 f_i_, g_i_, f_j_, g_j_;
  Eigen::Matrix<double, 2, 3> B_;
};

// Analytic ReprojectionResidual: camera a in frame i to camera b in frame j (a cross-camera
// view later than its landmark's anchor), blocks pose_i, pose_j, T_b_ca, T_b_cb, lambda.
// SameCameraFactor's derivation, with the two extrinsics apart.
class TwoCameraFactor final : public ceres::SizedCostFunction<2, 7, 7, 7, 7, 1> {
 public:
  TwoCameraFactor(const Vec3& f_i, const Vec3& f_j, double sigma)
      : f_i_(f_i.normalized()), f_j_(f_j.normalized()), B_(TangentBasis(f_j) / sigma) {}

  bool Evaluate(double const* const* x, double* residuals, double** jac) const override {
    const double lambda = x[4][0];
    PointChain c(f_i_, B_, x[0], x[1], x[2], x[3], lambda);
    Eigen::Map<Vec2>{residuals} = B_ * (c.n - f_j_);
    if (!jac) return true;
    c.Linearize();
    BodyPoseJacobians(c.M, c.R_i * c.P_bi, c.q_i, c.P_w - c.p_j, c.q_j, jac[0], jac[1]);
    using RowJ = Eigen::Matrix<double, 2, 7, Eigen::RowMajor>;
    if (jac[2]) {
      Eigen::Map<RowJ> J(jac[2]);
      J.leftCols<3>() = c.M * c.R_i;
      J.rightCols<4>() = QuatAmbient(-c.M * c.R_i * Hat(c.R_a * c.P_ca), c.q_a);
    }
    if (jac[3]) {
      Eigen::Map<RowJ> J(jac[3]);
      J.leftCols<3>() = -c.A_b;
      J.rightCols<4>() = QuatAmbient(c.A_b * Hat(c.P_bj - c.t_b), c.q_b);
    }
    if (jac[4]) {
      Eigen::Map<Vec2>{jac[4]} = c.M * c.R_i * c.R_a * (-f_i_ / (lambda * lambda));
    }
    return true;
  }

 private:
  Vec3 f_i_, f_j_;
  Eigen::Matrix<double, 2, 3> B_;
};

}  // namespace

ceres::CostFunction* MakeSameCameraReprojectionFactor(const Vec3& f_i, const Vec3& f_j,
                                                      double sigma_rad) {
  return new SameCameraFactor(f_i, f_j, sigma_rad);
}

ceres::CostFunction* MakeSameCameraReprojectionFactorAutoDiff(const Vec3& f_i, const Vec3& f_j,
                                                              double sigma_rad) {
  return new ceres::AutoDiffCostFunction<SameCameraResidual, 2, 7, 7, 7, 1>(
      new SameCameraResidual(f_i, f_j, sigma_rad));
}

ceres::CostFunction* MakeReprojectionFactor(const Vec3& f_i, const Vec3& f_j, double sigma_rad) {
  return new TwoCameraFactor(f_i, f_j, sigma_rad);
}

ceres::CostFunction* MakeReprojectionFactorAutoDiff(const Vec3& f_i, const Vec3& f_j,
                                                    double sigma_rad) {
  return new ceres::AutoDiffCostFunction<ReprojectionResidual, 2, 7, 7, 7, 7, 1>(
      new ReprojectionResidual(f_i, f_j, sigma_rad));
}

ceres::CostFunction* MakeSameFrameReprojectionFactor(const Vec3& f_a, const Vec3& f_b,
                                                     double sigma_rad) {
  return new ceres::AutoDiffCostFunction<SameFrameResidual, 2, 7, 7, 1>(
      new SameFrameResidual(f_a, f_b, sigma_rad));
}

ceres::CostFunction* MakeFixedRigDepthFactor(const Vec3& f_a, const Vec3& f_b, const SE3& T_cb_ca,
                                             double sigma_rad) {
  return new FixedRigDepthFactor(f_a, f_b, T_cb_ca, sigma_rad);
}

Vec2 ReprojectionResidualAt(const Vec3& f_i, const Vec3& f_j, double sigma_rad,
                            const double* pose_i, const double* pose_j, const double* ex_a,
                            const double* ex_b, double lambda) {
  Vec2 r;
  ReprojectionResidual(f_i, f_j, sigma_rad)(pose_i, pose_j, ex_a, ex_b, &lambda, r.data());
  return r;
}

ceres::CostFunction* MakeTimeOffsetReprojectionFactor(const Vec3& f_i, const Vec3& g_i,
                                                      const Vec3& f_j, const Vec3& g_j,
                                                      double sigma_rad) {
  return new TimeOffsetFactor(f_i, g_i, f_j, g_j, sigma_rad);
}

ceres::CostFunction* MakeTimeOffsetReprojectionFactorAutoDiff(const Vec3& f_i, const Vec3& g_i,
                                                              const Vec3& f_j, const Vec3& g_j,
                                                              double sigma_rad) {
  return new ceres::AutoDiffCostFunction<TimeOffsetResidual, 2, 7, 7, 7, 1, 1>(
      new TimeOffsetResidual(f_i, g_i, f_j, g_j, sigma_rad));
}

ceres::CostFunction* MakeSameFrameTimeOffsetFactor(const Vec3& f_a, const Vec3& g_a,
                                                   const Vec3& f_b, const Vec3& g_b,
                                                   double sigma_rad) {
  return new ceres::AutoDiffCostFunction<SameFrameTimeOffsetResidual, 2, 7, 7, 1, 1, 1>(
      new SameFrameTimeOffsetResidual(f_a, g_a, f_b, g_b, sigma_rad));
}

ceres::CostFunction* MakeFixedRigDepthTimeOffsetFactor(const Vec3& f_a, const Vec3& g_a,
                                                       const Vec3& f_b, const Vec3& g_b,
                                                       const SE3& T_cb_ca, double sigma_rad) {
  return new ceres::AutoDiffCostFunction<FixedRigTimeOffsetResidual, 2, 1, 1, 1>(
      new FixedRigTimeOffsetResidual(f_a, g_a, f_b, g_b, T_cb_ca, sigma_rad));
}

namespace {

class WhitenedFactor final : public ceres::CostFunction {
 public:
  WhitenedFactor(ceres::CostFunction* inner, const Eigen::Matrix2d& W) : inner_(inner), W_(W) {
    set_num_residuals(2);
    *mutable_parameter_block_sizes() = inner->parameter_block_sizes();
  }
  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override {
    if (!inner_->Evaluate(parameters, residuals, jacobians)) return false;
    Eigen::Map<Vec2> r(residuals);
    r = W_ * r;
    if (jacobians == nullptr) return true;
    const std::vector<int32_t>& sizes = parameter_block_sizes();
    for (size_t b = 0; b < sizes.size(); ++b) {
      if (jacobians[b] == nullptr) continue;
      Eigen::Map<Eigen::Matrix<double, 2, Eigen::Dynamic, Eigen::RowMajor>> J(jacobians[b], 2,
                                                                              sizes[b]);
      J = W_ * J;
    }
    return true;
  }

 private:
  std::unique_ptr<ceres::CostFunction> inner_;
  Eigen::Matrix2d W_;
};

}  // namespace

ceres::CostFunction* MakeWhitenedFactor(ceres::CostFunction* inner, const Eigen::Matrix2d& W) {
  return new WhitenedFactor(inner, W);
}

Eigen::Matrix2d AlongFlowWhitening(const Vec3& f_j, const Vec3& d, double factor) {
  const Vec2 a = TangentBasis(f_j) * d;
  if (!(a.norm() > 0) || !(factor > 0)) return Eigen::Matrix2d::Identity();
  const Vec2 u = a.normalized();
  return Eigen::Matrix2d::Identity() + (1.0 / factor - 1.0) * u * u.transpose();
}

Eigen::Matrix2d PixelWhitening(const Vec3& f_j, const Eigen::Matrix<double, 2, 3>& d_px_d_p,
                               double fx) {
  return d_px_d_p * TangentBasis(f_j).transpose() / fx;
}

}  // namespace mfvins
