#include "mfvins/estimator/structure_from_motion.h"

#include <ceres/ceres.h>

#include <Eigen/SVD>
#include <algorithm>
#include <opengv/absolute_pose/CentralAbsoluteAdapter.hpp>
#include <opengv/absolute_pose/methods.hpp>
#include <opengv/relative_pose/CentralRelativeAdapter.hpp>
#include <opengv/relative_pose/methods.hpp>
#include <opengv/sac/Ransac.hpp>
#include <opengv/sac_problems/absolute_pose/AbsolutePoseSacProblem.hpp>
#include <opengv/sac_problems/relative_pose/CentralRelativePoseSacProblem.hpp>

#include "mfvins/estimator/reprojection_factor.h"
#include "mfvins/imu/imu_factor.h"

namespace mfvins {

std::optional<Vec3> TriangulateBearings(const std::vector<SE3>& T_w_c, const std::vector<Vec3>& f,
                                        double min_parallax) {
  if (T_w_c.size() < 2 || f.size() != T_w_c.size()) return std::nullopt;
  // [f]x (R_c_w P + t_c_w) = 0 for every view: rows of A [P; 1] = 0.
  Eigen::MatrixXd A(3 * f.size(), 4);
  double max_angle = 0;
  for (size_t k = 0; k < f.size(); ++k) {
    const SE3 T_c_w = T_w_c[k].Inverse();
    Eigen::Matrix<double, 3, 4> P;
    P << T_c_w.R(), T_c_w.translation();
    A.block<3, 4>(3 * k, 0) = Hat(f[k].normalized()) * P;
    for (size_t j = 0; j < k; ++j) {
      const Vec3 a = T_w_c[k].R() * f[k], b = T_w_c[j].R() * f[j];
      max_angle =
          std::max(max_angle, std::acos(std::clamp(a.normalized().dot(b.normalized()), -1.0, 1.0)));
    }
  }
  if (max_angle < min_parallax) return std::nullopt;
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(A, Eigen::ComputeFullV);
  const Eigen::Vector4d h = svd.matrixV().col(3);
  if (std::abs(h[3]) < 1e-12) return std::nullopt;
  const Vec3 p = h.head<3>() / h[3];
  for (size_t k = 0; k < f.size(); ++k) {
    if ((T_w_c[k].Inverse() * p).dot(f[k]) <= 0) return std::nullopt;  // behind a camera
  }
  return p;
}

namespace {

// Relative pose T_a_b from bearings (RANSAC + refinement); unit baseline.
std::optional<SE3> RelativePose(const std::vector<Vec3>& fa, const std::vector<Vec3>& fb,
                                double threshold) {
  opengv::bearingVectors_t a(fa.begin(), fa.end()), b(fb.begin(), fb.end());
  opengv::relative_pose::CentralRelativeAdapter adapter(a, b);
  using Problem = opengv::sac_problems::relative_pose::CentralRelativePoseSacProblem;
  opengv::sac::Ransac<Problem> ransac;
  ransac.sac_model_ = std::make_shared<Problem>(adapter, Problem::STEWENIUS, false);
  ransac.threshold_ = 1.0 - std::cos(threshold);
  ransac.max_iterations_ = 300;
  if (!ransac.computeModel() || ransac.inliers_.size() < 0.5 * fa.size()) return std::nullopt;
  adapter.sett12(ransac.model_coefficients_.col(3));
  adapter.setR12(ransac.model_coefficients_.block<3, 3>(0, 0));
  const opengv::transformation_t T =
      opengv::relative_pose::optimize_nonlinear(adapter, ransac.inliers_);
  Vec3 t = T.col(3);
  if (t.norm() < 1e-9) return std::nullopt;
  return SE3(Mat3(T.block<3, 3>(0, 0)), Vec3(t.normalized()));
}

// Camera pose T_w_c from bearings and world points (P3P RANSAC + refinement).
std::optional<SE3> AbsolutePose(const std::vector<Vec3>& f, const std::vector<Vec3>& p,
                                double threshold) {
  if (f.size() < 6) return std::nullopt;
  opengv::bearingVectors_t b(f.begin(), f.end());
  opengv::points_t pts(p.begin(), p.end());
  opengv::absolute_pose::CentralAbsoluteAdapter adapter(b, pts);
  using Problem = opengv::sac_problems::absolute_pose::AbsolutePoseSacProblem;
  opengv::sac::Ransac<Problem> ransac;
  ransac.sac_model_ = std::make_shared<Problem>(adapter, Problem::KNEIP, false);
  ransac.threshold_ = 1.0 - std::cos(threshold);
  ransac.max_iterations_ = 200;
  if (!ransac.computeModel() || ransac.inliers_.size() < 0.6 * f.size()) return std::nullopt;
  adapter.sett(ransac.model_coefficients_.col(3));
  adapter.setR(ransac.model_coefficients_.block<3, 3>(0, 0));
  const opengv::transformation_t T =
      opengv::absolute_pose::optimize_nonlinear(adapter, ransac.inliers_);
  return SE3(Mat3(T.block<3, 3>(0, 0)), Vec3(T.col(3)));
}

struct PointResidual {
  PointResidual(const Vec3& f, double sigma) : f_(f.normalized()), B_(TangentBasis(f) / sigma) {}
  template <typename T>
  bool operator()(const T* pose, const T* point, T* r) const {
    const Eigen::Map<const Eigen::Matrix<T, 3, 1>> t(pose), P(point);
    const Eigen::Map<const Eigen::Quaternion<T>> q(pose + 3);
    const Eigen::Matrix<T, 3, 1> p_c = q.conjugate() * (P - t);
    Eigen::Map<Eigen::Matrix<T, 2, 1>> out(r);
    out = B_.cast<T>() * (p_c.normalized() - f_.cast<T>());
    return true;
  }
  Vec3 f_;
  Eigen::Matrix<double, 2, 3> B_;
};

// Holds |t_last - t_ref| at its value: the scale gauge of the adjustment.
struct BaselineResidual {
  explicit BaselineResidual(double length) : length_(length) {}
  template <typename T>
  bool operator()(const T* pose_ref, const T* pose_last, T* r) const {
    const Eigen::Map<const Eigen::Matrix<T, 3, 1>> a(pose_ref), b(pose_last);
    r[0] = T(1e3) * ((b - a).norm() - T(length_));
    return true;
  }
  double length_;
};

}  // namespace

SfmResult SolveStructureFromMotion(const std::vector<std::map<uint64_t, Vec3>>& obs,
                                   const SfmOptions& o) {
  SfmResult res;
  const int n = static_cast<int>(obs.size());
  if (n < 3) {
    res.why = "fewer than three frames";
    return res;
  }
  const int last = n - 1;
  // 1. Reference frame: the earliest with enough shared features and parallax.
  std::optional<SE3> T_ref_last;
  for (int l = 0; l < last && !T_ref_last; ++l) {
    std::vector<Vec3> fa, fb;
    for (const auto& [id, f] : obs[l]) {
      const auto it = obs[last].find(id);
      if (it != obs[last].end()) {
        fa.push_back(f);
        fb.push_back(it->second);
      }
    }
    if (static_cast<int>(fa.size()) < o.min_shared) continue;
    const auto T = RelativePose(fa, fb, o.ransac_threshold_rad);
    if (!T) continue;
    // Parallax after removing the rotation.
    std::vector<double> par;
    for (size_t i = 0; i < fa.size(); ++i)
      par.push_back(std::acos(std::clamp(fa[i].dot(T->R() * fb[i]), -1.0, 1.0)));
    std::nth_element(par.begin(), par.begin() + par.size() / 2, par.end());
    if (par[par.size() / 2] * 180 / M_PI < o.min_parallax_deg) continue;
    res.reference = l;
    T_ref_last = T;
  }
  if (!T_ref_last) {
    res.why = "no frame pair with enough shared features and parallax yet";
    return res;
  }
  // Poses in the reference frame during construction.
  std::vector<std::optional<SE3>> T_ref_c(n);
  T_ref_c[res.reference] = SE3();
  T_ref_c[last] = *T_ref_last;
  std::map<uint64_t, Vec3> points;
  auto triangulate_new = [&]() {
    std::map<uint64_t, std::pair<std::vector<SE3>, std::vector<Vec3>>> views;
    for (int k = 0; k < n; ++k) {
      if (!T_ref_c[k]) continue;
      for (const auto& [id, f] : obs[k]) {
        views[id].first.push_back(*T_ref_c[k]);
        views[id].second.push_back(f);
      }
    }
    for (const auto& [id, v] : views) {
      if (points.count(id) || v.first.size() < 2) continue;
      if (const auto p = TriangulateBearings(v.first, v.second)) points[id] = *p;
    }
  };
  triangulate_new();
  // 2. Register the other frames, nearest to the known ones first.
  for (int pass = 0; pass < 2; ++pass) {
    for (int k = 0; k < n; ++k) {
      if (T_ref_c[k]) continue;
      std::vector<Vec3> f, p;
      for (const auto& [id, b] : obs[k]) {
        const auto it = points.find(id);
        if (it != points.end()) {
          f.push_back(b);
          p.push_back(it->second);
        }
      }
      if (const auto T = AbsolutePose(f, p, 2 * o.ransac_threshold_rad)) {
        T_ref_c[k] = *T;
        triangulate_new();
      }
    }
  }
  for (int k = 0; k < n; ++k) {
    if (!T_ref_c[k]) {
      res.why = "frame " + std::to_string(k) + " could not be registered";
      return res;
    }
  }
  // 3. Bundle adjustment.
  std::vector<std::array<double, 7>> poses(n);
  for (int k = 0; k < n; ++k) {
    const Vec3& t = T_ref_c[k]->translation();
    const Quat& q = T_ref_c[k]->rotation();
    poses[k] = {t.x(), t.y(), t.z(), q.x(), q.y(), q.z(), q.w()};
  }
  std::map<uint64_t, std::array<double, 3>> pts;
  for (const auto& [id, p] : points) pts[id] = {p.x(), p.y(), p.z()};
  ceres::Problem problem;
  for (int k = 0; k < n; ++k) {
    for (const auto& [id, f] : obs[k]) {
      auto it = pts.find(id);
      if (it == pts.end()) continue;
      problem.AddResidualBlock(new ceres::AutoDiffCostFunction<PointResidual, 2, 7, 3>(
                                   new PointResidual(f, o.sigma_rad)),
                               new ceres::HuberLoss(2.0), poses[k].data(), it->second.data());
    }
  }
  for (int k = 0; k < n; ++k) {
    if (problem.HasParameterBlock(poses[k].data()))
      problem.SetManifold(poses[k].data(), MakePoseManifold());
  }
  if (!problem.HasParameterBlock(poses[res.reference].data()) ||
      !problem.HasParameterBlock(poses[last].data())) {
    res.why = "reference or newest frame sees no triangulated point";
    return res;
  }
  problem.SetParameterBlockConstant(poses[res.reference].data());
  problem.AddResidualBlock(
      new ceres::AutoDiffCostFunction<BaselineResidual, 1, 7, 7>(new BaselineResidual(1.0)),
      nullptr, poses[res.reference].data(), poses[last].data());
  ceres::Solver::Options so;
  so.max_num_iterations = 50;
  so.linear_solver_type = ceres::SPARSE_SCHUR;
  ceres::Solver::Summary summary;
  ceres::Solve(so, &problem, &summary);
  if (!summary.IsSolutionUsable()) {
    res.why = "bundle adjustment failed";
    return res;
  }
  // Back to the frame of window frame 0.
  auto to_se3 = [](const std::array<double, 7>& a) {
    return SE3(Quat(a[6], a[3], a[4], a[5]), Vec3(a[0], a[1], a[2]));
  };
  const SE3 T_c0_ref = to_se3(poses[0]).Inverse();
  for (int k = 0; k < n; ++k) res.T_c0_c.push_back(T_c0_ref * to_se3(poses[k]));
  for (const auto& [id, p] : pts) res.points[id] = T_c0_ref * Vec3(p[0], p[1], p[2]);
  res.ok = true;
  return res;
}

}  // namespace mfvins
