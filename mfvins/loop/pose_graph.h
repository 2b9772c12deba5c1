#pragma once
// The 4-DoF pose graph of loop closure (paper section 4.2, after VINS-Mono): one node per
// keyframe with its position and yaw free, roll and pitch held at the odometry's (gravity
// makes them observable, so they do not drift). Edges constrain the relative position in
// the older node's frame and the relative yaw:
//   r = [ R_i^T (p_j - p_i) - t_ij ;  wrap(yaw_j - yaw_i - yaw_ij) ]
// with R_i = Rz(yaw_i) R_rp,i. Sequential edges join each keyframe to the few before it,
// measured by the odometry; loop edges come from verified loops and sit under a robust
// loss. The first node of the first segment is held; a later segment (after an estimator
// reset) that no loop ties to an earlier one holds its own first node.

#include <cstdint>
#include <vector>

#include "mfvins/geometry/se3.h"

namespace mfvins {

double YawOf(const Mat3& R);  // z-y-x yaw
Mat3 RotZ(double yaw);

struct PoseGraphOptions {
  int sequential_edges = 4;    // each keyframe to this many before it
  double sigma_t = 0.1;        // [m] edge translation noise
  double sigma_yaw_deg = 1.0;  // edge yaw noise
  // Odometry drifts with the distance it covers: a sequential edge over d metres has
  // hypot(sigma_t, odometry_drift * d) and hypot(sigma_yaw_deg, odometry_yaw_drift_deg_per_m
  // * d) (0: every edge the same, as VINS-Mono's).
  double odometry_drift = 0.0;
  double odometry_yaw_drift_deg_per_m = 0.0;
  // A loop edge's noise (< 0: sigma_t and sigma_yaw_deg): a verified loop is one PnP, as
  // precise at the end of a long drive as at its start.
  double loop_sigma_t = -1.0;
  double loop_sigma_yaw_deg = -1.0;
  double loop_huber = 1.0;  // robust loss on loop edges (in sigmas)
  int max_iterations = 50;
};

class PoseGraph {
 public:
  explicit PoseGraph(const PoseGraphOptions& options = {}) : options_(options) {}

  // Returns the node index. A node starts at `initial` (the odometry pose moved by the
  // current correction); its odometry pose `T_w_b_vio` gives the sequential edges.
  int AddNode(int64_t t_ns, const SE3& T_w_b_vio, int segment, const SE3& initial);
  // A loop: T_i_j is body j's pose in body i's frame.
  void AddLoop(int i, int j, const SE3& T_i_j);
  // Returns the solve time [ms].
  double Optimize();

  size_t size() const { return nodes_.size(); }
  size_t loops() const { return loops_.size(); }
  SE3 Pose(int i) const;  // optimized (or initial) body pose
  SE3 VioPose(int i) const { return nodes_[i].vio; }
  int64_t Stamp(int i) const { return nodes_[i].t_ns; }
  // Maps an odometry pose of node i's time into the corrected frame: yaw and translation of
  // Pose(i) * VioPose(i)^-1 (roll and pitch are the odometry's).
  SE3 Correction(int i) const;

 private:
  struct Node {
    int64_t t_ns = 0;
    SE3 vio;
    int segment = 0;
    double x[4] = {0, 0, 0, 0};  // position, yaw
  };
  struct Loop {
    int i, j;
    SE3 T_i_j;
  };
  PoseGraphOptions options_;
  std::vector<Node> nodes_;
  std::vector<Loop> loops_;
};

}  // namespace mfvins
