#include "mfvins/loop/pose_graph.h"

#include <ceres/ceres.h>

#include <chrono>
#include <cmath>
#include <map>

namespace mfvins {
namespace {

template <typename T>
T WrapAngle(T a) {
  using std::atan2, std::cos, std::sin;
  return atan2(sin(a), cos(a));
}

// Roll-pitch part of R: Rz(yaw)^T R.
Mat3 RollPitch(const Mat3& R) { return RotZ(YawOf(R)).transpose() * R; }

struct FourDofEdge {
  FourDofEdge(const Vec3& t_ij, double yaw_ij, const Mat3& rp_i, double sigma_t, double sigma_yaw)
      : t_ij(t_ij), yaw_ij(yaw_ij), rp_i(rp_i), w_t(1.0 / sigma_t), w_yaw(1.0 / sigma_yaw) {}

  template <typename T>
  bool operator()(const T* xi, const T* xj, T* r) const {
    using std::cos, std::sin;
    const T c = cos(xi[3]), s = sin(xi[3]);
    const T d[3] = {xj[0] - xi[0], xj[1] - xi[1], xj[2] - xi[2]};
    // Rz(yaw_i)^T d, then R_rp^T.
    const T u[3] = {c * d[0] + s * d[1], -s * d[0] + c * d[1], d[2]};
    for (int a = 0; a < 3; ++a) {
      const T v = T(rp_i(0, a)) * u[0] + T(rp_i(1, a)) * u[1] + T(rp_i(2, a)) * u[2];
      r[a] = (v - T(t_ij[a])) * T(w_t);
    }
    r[3] = WrapAngle(xj[3] - xi[3] - T(yaw_ij)) * T(w_yaw);
    return true;
  }

  static ceres::CostFunction* Make(const SE3& T_w_i, const SE3& T_i_j, double sigma_t,
                                   double sigma_yaw) {
    const Mat3 rp = RollPitch(T_w_i.R());
    // t_ij in i's roll-pitch frame: R_rp,i^T (R_z,i^T (p_j - p_i)) = (R_i^T (p_j - p_i)) = T_i_j.t
    const double yaw_ij = WrapAngle(YawOf(T_w_i.R() * T_i_j.R()) - YawOf(T_w_i.R()));
    return new ceres::AutoDiffCostFunction<FourDofEdge, 4, 4, 4>(
        new FourDofEdge(T_i_j.translation(), yaw_ij, rp, sigma_t, sigma_yaw));
  }

  Vec3 t_ij;
  double yaw_ij;
  Mat3 rp_i;
  double w_t, w_yaw;
};

}  // namespace

double YawOf(const Mat3& R) { return std::atan2(R(1, 0), R(0, 0)); }

Mat3 RotZ(double yaw) { return Eigen::AngleAxisd(yaw, Vec3::UnitZ()).toRotationMatrix(); }

int PoseGraph::AddNode(int64_t t_ns, const SE3& vio, int segment, const SE3& initial) {
  Node n;
  n.t_ns = t_ns;
  n.vio = vio;
  n.segment = segment;
  n.x[0] = initial.translation().x();
  n.x[1] = initial.translation().y();
  n.x[2] = initial.translation().z();
  n.x[3] = YawOf(initial.R());
  nodes_.push_back(n);
  return static_cast<int>(nodes_.size()) - 1;
}

void PoseGraph::AddLoop(int i, int j, const SE3& T_i_j) { loops_.push_back({i, j, T_i_j}); }

SE3 PoseGraph::Pose(int i) const {
  const Node& n = nodes_[i];
  return SE3(Mat3(RotZ(n.x[3]) * RollPitch(n.vio.R())), Vec3(n.x[0], n.x[1], n.x[2]));
}

SE3 PoseGraph::Correction(int i) const {
  const Node& n = nodes_[i];
  const double dyaw = n.x[3] - YawOf(n.vio.R());
  const Mat3 Rz = RotZ(dyaw);
  return SE3(Rz, Vec3(n.x[0], n.x[1], n.x[2]) - Rz * n.vio.translation());
}

double PoseGraph::Optimize() {
  const auto t0 = std::chrono::steady_clock::now();
  if (nodes_.empty()) return 0.0;
  ceres::Problem::Options po;
  ceres::Problem problem(po);
  const double sy = options_.sigma_yaw_deg * M_PI / 180.0;
  for (size_t j = 0; j < nodes_.size(); ++j) {
    problem.AddParameterBlock(nodes_[j].x, 4);
    for (int k = 1; k <= options_.sequential_edges && k <= static_cast<int>(j); ++k) {
      const Node &a = nodes_[j - k], &b = nodes_[j];
      if (a.segment != b.segment) break;
      const SE3 T_a_b = a.vio.Inverse() * b.vio;
      const double d = T_a_b.translation().norm();
      problem.AddResidualBlock(
          FourDofEdge::Make(
              a.vio, T_a_b, std::hypot(options_.sigma_t, options_.odometry_drift * d),
              std::hypot(sy, options_.odometry_yaw_drift_deg_per_m * d * M_PI / 180.0)),
          nullptr, nodes_[j - k].x, nodes_[j].x);
    }
  }
  // Segments tied to an earlier one by a loop move with it; the others hold their first node.
  std::map<int, int> first_of_segment;
  for (size_t j = 0; j < nodes_.size(); ++j) first_of_segment.emplace(nodes_[j].segment, j);
  std::map<int, bool> tied;
  const double loop_t = options_.loop_sigma_t > 0 ? options_.loop_sigma_t : options_.sigma_t;
  const double loop_yaw =
      options_.loop_sigma_yaw_deg > 0 ? options_.loop_sigma_yaw_deg * M_PI / 180.0 : sy;
  for (const Loop& l : loops_) {
    const SE3 T_w_i = nodes_[l.i].vio;
    problem.AddResidualBlock(FourDofEdge::Make(T_w_i, l.T_i_j, loop_t, loop_yaw),
                             new ceres::HuberLoss(options_.loop_huber), nodes_[l.i].x,
                             nodes_[l.j].x);
    const int si = nodes_[l.i].segment, sj = nodes_[l.j].segment;
    if (si != sj) tied[std::max(si, sj)] = true;
  }
  bool first = true;
  for (const auto& [segment, node] : first_of_segment) {
    if (first || !tied[segment]) problem.SetParameterBlockConstant(nodes_[node].x);
    first = false;
  }
  ceres::Solver::Options so;
  so.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
  so.max_num_iterations = options_.max_iterations;
  so.num_threads = 1;
  ceres::Solver::Summary summary;
  ceres::Solve(so, &problem, &summary);
  for (Node& n : nodes_) n.x[3] = WrapAngle(n.x[3]);
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace mfvins
