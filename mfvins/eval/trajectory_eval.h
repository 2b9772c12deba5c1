#pragma once
// Trajectory evaluation as users know it from evo and rpg_trajectory_evaluation:
// association by timestamp (ground truth interpolated at each estimate stamp), alignment
// (Umeyama / Horn) in one of four modes, ATE RMSE, and RPE over travelled-distance segments.
//
// Alignment modes, estimate mapped into the ground-truth frame by S:
//   se3     rotation + translation (6 DoF)
//   posyaw  yaw + translation (4 DoF: roll and pitch are observable for VIO, so they are
//           not aligned away)
//   sim3    scale + rotation + translation (7 DoF, for monocular scale drift)
//   none    identity

#include <cstdio>
#include <optional>
#include <string>
#include <vector>

#include "mfvins/geometry/se3.h"

namespace mfvins {

struct StampedPose {
  double t = 0.0;  // [s]
  SE3 T_w_b;
};

enum class AlignMode { kSe3, kPosYaw, kSim3, kNone };
AlignMode ParseAlignMode(const std::string& name);  // se3 | posyaw | sim3 | none
std::string AlignModeName(AlignMode mode);

// TUM files: "t x y z qx qy qz qw" (seconds; '#' comments). Errors name file and line.
std::vector<StampedPose> ReadTumTrajectory(const std::string& path);
void WriteTumTrajectory(const std::string& path, const std::vector<StampedPose>& poses);

// A TUM file written as poses arrive, each line flushed at once, so that a run that is
// stopped or killed leaves every pose it gave (VINS-Mono's and OpenVINS's outputs do the same).
class TumTrajectoryWriter {
 public:
  explicit TumTrajectoryWriter(const std::string& path);  // truncates; throws ConfigError
  ~TumTrajectoryWriter();
  TumTrajectoryWriter(const TumTrajectoryWriter&) = delete;
  TumTrajectoryWriter& operator=(const TumTrajectoryWriter&) = delete;
  // Appends poses[written()..] and flushes.
  void Append(const std::vector<StampedPose>& poses);
  size_t written() const { return written_; }

 private:
  std::string path_;
  std::FILE* file_ = nullptr;
  size_t written_ = 0;
};
// EuRoC state_groundtruth_estimate0/data.csv (ns; p, q w-first, ...).
std::vector<StampedPose> ReadEurocGroundTruth(const std::string& path);
// Either of the two, told apart by content (a csv with ns stamps or a TUM file).
std::vector<StampedPose> ReadTrajectory(const std::string& path);

// Ground truth at time t by linear interpolation of position and slerp of rotation;
// nothing outside its span or across a gap longer than max_gap.
std::optional<SE3> InterpolatePose(const std::vector<StampedPose>& gt, double t,
                                   double max_gap = 0.1);

struct Association {
  std::vector<double> t;
  std::vector<SE3> est, gt;
};
Association Associate(const std::vector<StampedPose>& est, const std::vector<StampedPose>& gt,
                      double max_gap = 0.1);

struct Alignment {
  double scale = 1.0;
  Mat3 R = Mat3::Identity();
  Vec3 t = Vec3::Zero();
  Vec3 Apply(const Vec3& p) const { return scale * (R * p) + t; }
};
// Least-squares alignment of estimate positions onto ground-truth positions.
Alignment AlignTrajectories(const std::vector<Vec3>& est, const std::vector<Vec3>& gt,
                            AlignMode mode);

struct RpeSegment {
  double length_m = 0.0;
  int pairs = 0;
  double trans_rmse_m = 0.0;
  double trans_mean_pct = 0.0;  // mean translation error as % of the segment length
  double rot_rmse_deg = 0.0;
};

struct EvalResult {
  AlignMode mode = AlignMode::kPosYaw;
  int poses = 0;
  double path_length_m = 0.0;
  double ate_rmse_m = 0.0;
  double ate_mean_m = 0.0;
  double ate_max_m = 0.0;
  double rot_rmse_deg = 0.0;  // after alignment
  Alignment alignment;
  std::vector<RpeSegment> rpe;
};

EvalResult EvaluateTrajectory(const std::vector<StampedPose>& est,
                              const std::vector<StampedPose>& gt, AlignMode mode,
                              const std::vector<double>& rpe_lengths = {10, 20, 50},
                              double max_gap = 0.1);

std::string EvalSummaryLine(const EvalResult& r);
std::string EvalJson(const EvalResult& r, const std::string& est_path, const std::string& gt_path);

}  // namespace mfvins
