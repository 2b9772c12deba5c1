#pragma once
// The ground robot's motion: a two-wheeled UGV driving a planar path through waypoints.
//
// Path: a uniform cubic B-spline (C2) whose control points are the waypoint polyline
// resampled every `control_spacing` metres, so straight runs stay straight and corners are
// rounded over a few metres. The ends are reflected (c_-1 = 2 c_0 - c_1), so the path
// starts exactly at the first waypoint, heading along the first leg.
// Speed: v(s) = min(v_max, sqrt(a_lat / kappa(s))), widened ahead of turns and smoothed
// (C1 in s), times a start ramp from rest. The arc length s(t) solves ds/dt = v(s) r(t) and
// is stored as a quintic Hermite interpolant in time, so s, s', s'' are continuous (C2)
// and every derivative the IMU needs comes in closed form from the chain rule.
// Attitude: yaw along the path tangent, plus small roll/pitch vibration and height bounce
// (sums of sines). Body frame x forward, y left, z up; world z up.

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "mfvins/geometry/se3.h"

namespace mfvins::sim {

struct TrajectoryOptions {
  std::vector<Eigen::Vector2d> waypoints;  // [m], at least two
  double speed = 1.3;                      // cruise speed [m/s]
  double lateral_accel = 0.5;              // turns are taken at sqrt(a_lat / kappa) [m/s^2]
  double control_spacing = 2.5;            // spline control point spacing [m]
  double body_height = 0.45;               // IMU above the floor [m]
  double start_ramp = 2.0;                 // seconds to accelerate from rest
  double vibration_deg = 0.3;              // roll/pitch vibration amplitude [deg]
  double bounce = 0.003;                   // height vibration amplitude [m]
  uint64_t seed = 1;                       // phases of the vibration
};

struct BodyState {
  double t = 0.0;
  SE3 T_w_b;
  Vec3 v_w = Vec3::Zero();      // velocity in the world
  Vec3 a_w = Vec3::Zero();      // acceleration in the world (no gravity)
  Vec3 omega_b = Vec3::Zero();  // angular velocity in the body frame
};

class Trajectory {
 public:
  explicit Trajectory(const TrajectoryOptions& options);

  BodyState StateAt(double t) const;
  SE3 Pose(double t) const { return StateAt(t).T_w_b; }
  double duration() const { return knot_t_.back(); }  // time to drive the whole path [s]
  double length() const { return arc_.back(); }       // path length [m]
  // Arc length driven by time t.
  double DistanceAt(double t) const;

 private:
  struct PathPoint {
    Eigen::Vector2d p, dp, ddp;  // derivatives w.r.t. the spline parameter u
  };
  PathPoint EvalPath(double u) const;
  double ArcLengthAt(double u) const;
  double ParamAtArcLength(double s) const;
  double SpeedLimit(double s, double* dv_ds) const;
  void ArcLengthAtTime(double t, double* s, double* ds, double* dds) const;

  TrajectoryOptions options_;
  std::vector<Eigen::Vector2d> ctrl_;
  std::vector<double> arc_;      // arc length at integer u
  std::vector<double> speed_s_;  // smoothed speed limit sampled every kSpeedStep metres
  std::vector<double> knot_t_, knot_s_, knot_ds_, knot_dds_;
  double phase_[6] = {0, 0, 0, 0, 0, 0};
};

}  // namespace mfvins::sim
