#pragma once
// The ground robot's motion: a two-wheeled UGV driving a planar path through waypoints, with
// optional stops where it turns in place.
//
// The path is split at the stops into drive pieces, joined by turn-in-place pieces.
// Drive piece: a uniform cubic B-spline (C2) whose control points are the waypoint polyline
// resampled every `control_spacing` metres (straight runs stay straight, corners are rounded
// over a few metres); the ends are reflected (c_-1 = 2 c_0 - c_1) so it starts and ends
// exactly at its waypoints, heading along the legs. Speed along the arc length s:
//   v(s) = v_curve(s) * g(s / D) * g((L - s) / D),  g(x) = (x (2 - x))^(2/3) for x < 1, else 1
// where v_curve = min(v_max, sqrt(a_lat / kappa)) widened ahead of turns and smoothed, so
// v is C1 and the robot starts and stops at rest with zero acceleration. The arc length
// s(t) is stored as a quintic Hermite interpolant (values, first and second derivatives at
// knots every 20 ms), so s is C2 in time and position, velocity and acceleration follow in
// closed form by the chain rule.
// Turn piece: position fixed, yaw(t) = yaw0 + dyaw * quintic smoothstep, peak rate
// `turn_rate`. Attitude: yaw along the path tangent, plus small roll/pitch vibration and
// height bounce (sums of sines, scaled by the speed so a robot at rest is still).
// Body frame x forward, y left, z up; world z up.

#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <vector>

#include "mfvins/geometry/se3.h"

namespace mfvins::sim {

struct TrajectoryOptions {
  std::vector<Eigen::Vector2d> waypoints;  // [m], at least two
  std::vector<int> stops;                  // waypoint indices where the robot turns in place
  double speed = 1.3;                      // cruise speed [m/s]
  double lateral_accel = 0.5;              // turns are taken at sqrt(a_lat / kappa) [m/s^2]
  double control_spacing = 2.5;            // spline control point spacing [m]
  double ramp_distance = 1.5;              // distance to reach cruise speed from rest [m]
  double turn_rate = 0.9;                  // peak yaw rate of turns in place [rad/s]
  double body_height = 0.45;               // IMU above the floor [m]
  double vibration_deg = 0.25;             // roll/pitch vibration amplitude at cruise [deg]
  double bounce = 0.0005;                  // height vibration amplitude at cruise [m]
  double length = 0.0;                     // > 0: stop after this distance [m]
  uint64_t seed = 1;                       // phases of the vibration
};

struct BodyState {
  double t = 0.0;
  SE3 T_w_b;
  Vec3 v_w = Vec3::Zero();      // velocity in the world
  Vec3 a_w = Vec3::Zero();      // acceleration in the world (no gravity)
  Vec3 omega_b = Vec3::Zero();  // angular velocity in the body frame
};

class DrivePiece;

class Trajectory {
 public:
  explicit Trajectory(const TrajectoryOptions& options);
  ~Trajectory();
  Trajectory(Trajectory&&) noexcept;

  BodyState StateAt(double t) const;
  SE3 Pose(double t) const { return StateAt(t).T_w_b; }
  double duration() const;  // [s]
  double length() const;    // path length [m]
  double DistanceAt(double t) const;

 private:
  struct Piece {
    double t0 = 0, t1 = 0, s0 = 0;
    std::unique_ptr<DrivePiece> drive;  // null for a turn in place
    Eigen::Vector2d position = Eigen::Vector2d::Zero();
    double yaw0 = 0, dyaw = 0;
  };
  TrajectoryOptions options_;
  std::vector<Piece> pieces_;
  double phase_[9] = {};
};

}  // namespace mfvins::sim
