#include "mfvins/estimator/visual_inertial_alignment.h"

#include <Eigen/Dense>
#include <cmath>

namespace mfvins {
namespace {

// Body rotation at frame k in c0: R_c0_bk = R_c0_ck R_c_b.
Mat3 BodyRotation(const SE3& T_c0_c, const SE3& T_b_c) {
  return T_c0_c.R() * T_b_c.R().transpose();
}

}  // namespace

Vec3 SolveGyroBias(const std::vector<SE3>& T_c0_c, const SE3& T_b_c,
                   std::vector<ImuPreintegration*>& pre) {
  Mat3 A = Mat3::Zero();
  Vec3 b = Vec3::Zero();
  for (size_t k = 0; k + 1 < T_c0_c.size(); ++k) {
    const Quat q_k(BodyRotation(T_c0_c[k], T_b_c)), q_k1(BodyRotation(T_c0_c[k + 1], T_b_c));
    const Mat3 J = pre[k]->jacobian().block<3, 3>(ImuPreintegration::kR, ImuPreintegration::kBg);
    // gamma Exp(J dbg) = q_k^-1 q_k+1  =>  J dbg = Log(gamma^-1 q_k^-1 q_k+1)
    const Vec3 r = LogQuat(pre[k]->gamma().conjugate() * (q_k.conjugate() * q_k1));
    A += J.transpose() * J;
    b += J.transpose() * r;
  }
  const Vec3 dbg = A.ldlt().solve(b);
  Vec3 bg = Vec3::Zero();
  for (ImuPreintegration* p : pre) {
    bg = p->gyro_bias() + dbg;
    p->Repropagate(p->accel_bias(), bg);
  }
  return bg;
}

AlignmentResult AlignVisualInertial(AlignmentInput& in, double gravity) {
  AlignmentResult res;
  const size_t n = in.T_c0_c.size();
  if (n < 4 || in.pre.size() != n - 1) {
    res.why = "need at least four frames with preintegration between them";
    return res;
  }
  res.gyro_bias = SolveGyroBias(in.T_c0_c, in.T_b_c, in.pre);
  const Vec3 t_bc = in.T_b_c.translation();

  // Unknowns x = [v_0 .. v_n-1 (3 each), g (3), s (1)]; optionally g = |g| (g0 + B w).
  // The last solve's normal matrix, and its sum of squared residuals and row count.
  Eigen::MatrixXd H_last;
  double zz = 0.0;
  int rows = 0;
  auto solve = [&](const Vec3* g_dir, Eigen::MatrixXd* B_out) -> Eigen::VectorXd {
    zz = 0.0;
    rows = 0;
    const int ng = g_dir ? 2 : 3;
    const int dim = 3 * static_cast<int>(n) + ng + 1;
    Eigen::MatrixXd H = Eigen::MatrixXd::Zero(dim, dim);
    Eigen::VectorXd rhs = Eigen::VectorXd::Zero(dim);
    Eigen::Matrix<double, 3, 2> B;
    if (g_dir) {
      const Vec3 a = g_dir->normalized();
      const Vec3 seed = std::abs(a.z()) < 0.9 ? Vec3::UnitZ() : Vec3::UnitX();
      B.col(0) = a.cross(seed).normalized();
      B.col(1) = a.cross(B.col(0));
      *B_out = B;
    }
    for (size_t k = 0; k + 1 < n; ++k) {
      const ImuPreintegration& p = *in.pre[k];
      const double T = p.dt();
      const Mat3 Rk = BodyRotation(in.T_c0_c[k], in.T_b_c),
                 Rk1 = BodyRotation(in.T_c0_c[k + 1], in.T_b_c);
      const Vec3 dpc = in.T_c0_c[k + 1].translation() - in.T_c0_c[k].translation();
      // 6 x (v_k, v_k+1, g, s)
      Eigen::Matrix<double, 6, 10> A = Eigen::Matrix<double, 6, 10>::Zero();
      Eigen::Matrix<double, 6, 1> z;
      A.block<3, 3>(0, 0) = -T * Mat3::Identity();
      A.block<3, 3>(0, 6) = -0.5 * T * T * Rk.transpose();
      A.block<3, 1>(0, 9) = Rk.transpose() * dpc;
      z.head<3>() = p.alpha() + Rk.transpose() * (Rk1 - Rk) * t_bc;
      A.block<3, 3>(3, 0) = -Mat3::Identity();
      A.block<3, 3>(3, 3) = Rk.transpose() * Rk1;
      A.block<3, 3>(3, 6) = -T * Rk.transpose();
      z.tail<3>() = p.beta();
      // Weighting: velocity rows and position rows on a common footing.
      Eigen::MatrixXd Ak;
      Eigen::VectorXd zk = z;
      if (g_dir) {
        // g = |g| g0 + B w: move the known part to the right-hand side.
        const Vec3 g0 = gravity * g_dir->normalized();
        zk -= A.block<6, 3>(0, 6) * g0;
        Ak.resize(6, 9);
        Ak << A.block<6, 6>(0, 0), A.block<6, 3>(0, 6) * B, A.block<6, 1>(0, 9);
      } else {
        Ak = A;
      }
      // Scatter into the global system.
      std::vector<int> idx;
      for (int i = 0; i < 3; ++i) idx.push_back(3 * static_cast<int>(k) + i);
      for (int i = 0; i < 3; ++i) idx.push_back(3 * static_cast<int>(k + 1) + i);
      for (int i = 0; i < ng; ++i) idx.push_back(3 * static_cast<int>(n) + i);
      idx.push_back(3 * static_cast<int>(n) + ng);
      zz += zk.squaredNorm();
      rows += 6;
      const Eigen::MatrixXd AtA = Ak.transpose() * Ak;
      const Eigen::VectorXd Atz = Ak.transpose() * zk;
      for (int r = 0; r < Ak.cols(); ++r) {
        rhs[idx[r]] += Atz[r];
        for (int c = 0; c < Ak.cols(); ++c) H(idx[r], idx[c]) += AtA(r, c);
      }
    }
    if (in.known_scale > 0) {
      // The scale held by a prior far stiffer than the IMU rows.
      const int is = dim - 1;
      const double w = 1e8 * (1.0 + H(is, is));
      H(is, is) += w;
      rhs[is] += w * in.known_scale;
    }
    const Eigen::VectorXd x = H.ldlt().solve(rhs);
    H_last = H;
    zz += x.dot(H * x) - 2.0 * x.dot(rhs);  // sum |A x - z|^2 (the prior's rows included)
    return x;
  };

  Eigen::VectorXd x = solve(nullptr, nullptr);
  Vec3 g = x.segment<3>(3 * n);
  double s = x[3 * n + 3];
  if (!(s > 0.0) || !std::isfinite(s)) {
    res.why = "non-positive scale: not enough excitation yet";
    return res;
  }
  if (std::abs(g.norm() - gravity) > 0.3 * gravity) {
    res.why = "gravity norm " + std::to_string(g.norm()) + " far from " + std::to_string(gravity);
    return res;
  }
  for (int it = 0; it < 4; ++it) {
    Eigen::MatrixXd B;
    x = solve(&g, &B);
    g = gravity * g.normalized() + B * x.segment<2>(3 * n);
    g = gravity * g.normalized();
    s = x[3 * n + 2];
  }
  if (!(s > 0.0)) {
    res.why = "non-positive scale after gravity refinement";
    return res;
  }
  res.ok = true;
  res.scale = s;
  if (in.known_scale <= 0 && rows > H_last.rows()) {
    const int is = static_cast<int>(H_last.rows()) - 1;
    Eigen::VectorXd e = Eigen::VectorXd::Zero(H_last.rows());
    e[is] = 1.0;
    const double var_s = H_last.ldlt().solve(e)[is] * std::max(zz, 0.0) / (rows - H_last.rows());
    res.scale_rel_sigma = std::sqrt(std::max(var_s, 0.0)) / s;
  }
  res.gravity_c0 = g;
  for (size_t k = 0; k < n; ++k) res.velocities_b.push_back(x.segment<3>(3 * k));
  return res;
}

}  // namespace mfvins
