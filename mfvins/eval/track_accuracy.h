#pragma once
// The frontend's pixels against the truth, on a dataset that carries it (the simulator's:
// exact body poses and a range image per camera and frame). Each feature is lifted to a world
// point at its first observation, with the range rendered at its pixel, and every later
// observation is compared with that point projected through the true pose:
//   P_w    = T_w_b(t_0 + d) T_b_c (f(u_0) r(u_0))
//   e_k    = | u_k - pi(T_c_b T_w_b(t_k + d)^-1 P_w) |          [px]
// with f and pi the rig's calibrated camera model, d the camera's time shift
// (t_imu = t_cam + d) and r the range along the ray. A first pixel whose 3x3 neighbourhood
// spans more than 2 % in range (a depth edge: the corner there is where two surfaces meet,
// not a point) is not lifted and its feature is skipped. The calibrated model is the one
// the frontend uses; where it differs from the lens that rendered the images (the
// simulator's differs by up to 2 px at 90 deg), that difference shows in e_k.
#include <array>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <vector>

#include "mfvins/camera/camera_model.h"
#include "mfvins/eval/trajectory_eval.h"
#include "mfvins/frontend/feature_tracker.h"
#include "mfvins/io/kalibr_yaml.h"

namespace mfvins {

// Where a feature's pixel truly is: a first pixel lifted to a world point with the rendered
// range (refused on a depth edge: a 3x3 neighbourhood spanning more than `max_range_spread`),
// and that point projected into a later frame through the true pose. Shared by TrackAccuracy
// (which measures the frontend) and TrackOracle (which replaces or screens its pixels).
class TrackTruth {
 public:
  // `truth`: body poses (seconds, the IMU's clock). Throws std::invalid_argument when empty.
  TrackTruth(const CameraRig& rig, std::vector<StampedPose> truth, double max_range_spread = 0.02);
  ~TrackTruth();
  size_t cameras() const { return models_.size(); }
  const CameraModel& model(int camera) const { return *models_[camera]; }
  double timeshift(int camera) const { return rig_.cameras[camera].timeshift_cam_imu; }
  // T_w_c of `camera`'s image stamped t_ns (its time shift applied); none outside the truth.
  std::optional<SE3> CameraPose(int camera, int64_t t_ns) const;
  // The body's true position when `camera`'s image stamped t_ns was taken.
  std::optional<Vec3> BodyPosition(int camera, int64_t t_ns) const;
  // The world point seen at `px` (range image CV_32F metres along the ray, 0 = none).
  std::optional<Vec3> Lift(int camera, int64_t t_ns, const Vec2& px, const cv::Mat& range) const;
  // Where `P_w` appears in `camera`'s image stamped t_ns.
  std::optional<Vec2> Project(int camera, int64_t t_ns, const Vec3& P_w) const;
  // Whether the range image jumps at `px`: along a row, a column or a diagonal of its 3x3
  // neighbourhood the inverse range's second difference exceeds `rel` of its value. A plane
  // has (nearly) none however grazing it is seen, where the 3x3 range spread of Lift grows
  // with the grazing angle (a floor corner 2 m ahead of a camera 0.45 m above the floor spans
  // 4 % over 3 pixels); an occluding outline has one. No range there: true.
  static bool OnRangeJump(const Vec2& px, const cv::Mat& range, double rel = 0.02);

 private:
  CameraRig rig_;
  std::vector<std::unique_ptr<CameraModel>> models_;
  std::vector<StampedPose> truth_;
  double max_range_spread_;
};

struct TrackErrorBin {
  int min_age = 0, max_age = 0;  // frames since the feature's first observation
  int64_t observations = 0;
  double median_px = 0.0, p90_px = 0.0, rms_px = 0.0;
};

// Cross-camera matches of one ordered camera pair against the truth: each match's pixel in
// camera b against the true one (the feature's pixel in a lifted with a's rendered range and
// projected into b), and its triangulated range against the rendered one.
struct CrossPairAccuracy {
  int a = 0, b = 0;
  int64_t matched = 0, judged = 0;
  double median_px = 0.0, p90_px = 0.0;
  int64_t within_5m = 0, within_10m = 0;  // judged matches whose true range is within
  double range_rel_median_5m = 0.0, range_rel_median_10m = 0.0;  // |r - r_true| / r_true
  double range_bias_10m = 0.0;  // median of (r - r_true) / r_true within 10 m: a scale bias
};

class TrackAccuracy {
 public:
  // `truth`: body poses (seconds, the IMU's clock). Throws std::invalid_argument when it is
  // empty.
  TrackAccuracy(const CameraRig& rig, std::vector<StampedPose> truth);
  ~TrackAccuracy();

  // One frame: the frontend's features and the frame's range images (one per camera, CV_32F
  // metres, 0 = none; a missing or empty one leaves that camera's new features unlifted).
  void Add(const FeatureFrame& frame, const std::vector<cv::Mat>& range);

  // Errors by age: 1-4, 5-9, 10-19, 20-39 and 40 or more frames; camera -1 pools all.
  std::vector<TrackErrorBin> Bins(int camera = -1) const;
  // The same bins against the static world point that best explains each whole track (its
  // rays through the true poses, the least squares of their angular distances), for the
  // features seen in 3 frames or more: what no static landmark explains, a track that slides
  // or jumps, apart from which surface its first pixel's range belongs to (a corner tracked
  // on a near outline is lifted on the background behind it when its first pixel sits
  // there). By the first pixel: lifted (the features of Bins), on a depth edge that is a
  // grazing surface (no jump of the range, TrackTruth::OnRangeJump), or on an outline (a
  // jump). Ages as in Bins; the first frame counts as 1.
  enum class FirstPixel { kLifted = 0, kGrazing = 1, kOutline = 2 };
  std::vector<TrackErrorBin> StaticPointBins(FirstPixel group) const;
  // The lifted features' error split along and across the true flow (the true pixel's motion
  // since the feature's previous frame, where it moved at least 1 px): a tracker that lags
  // behind the motion has a negative along-flow error, white noise none either way. Two bins
  // per camera: ages 1-19 and 20+ (frames since the first observation); errors beyond 20 px
  // (lost tracks) are left out, so that the means say what the estimator's loss lets in.
  struct FlowBias {
    int min_age = 0, max_age = 0;
    int64_t observations = 0;
    double along_median_px = 0.0, along_mean_px = 0.0;
    double across_median_px = 0.0, across_mean_px = 0.0;
  };
  std::vector<FlowBias> FlowBiasBins(int camera) const;
  // What the tracks say about the travel's speed, apart from its scale. Over each window of
  // `window_s` in which the body travels at least `min_travel_m`, the true body path is warped
  // to p(t0) + (p(t) - p(t0)) (1 + alpha (t - t0) / 2), the speed growing by alpha per second
  // (an acceleration alpha |v|) while the rotations stay true, and every track seen in 4 or
  // more of the window's frames is triangulated through the warped camera centres. The alpha
  // of the least Cauchy cost (1 px) is what the tracks read as a change of speed: 0 on exact
  // pixels, and an estimator that believes them lets its speed drift by alpha per second,
  // which its IMU cannot see at constant speed (an accelerometer bias and a tilt absorb it).
  // `camera` -1 pools every camera.
  struct SpeedDrift {
    double t0_s = 0.0, travel_m = 0.0;
    int tracks = 0;
    double alpha_per_s = 0.0;
    std::vector<double> grid_cost;  // the cost at alpha = -0.1, -0.095, ..., 0.1 per second
  };
  // Which pixels: the tracker's on every track, or, on the lifted features' sightings alone
  // (those with a true pixel), the tracker's or the true ones (the probe's own floor).
  enum class DriftPixels { kAll = 0, kLiftedTracker = 1, kLiftedTruth = 2 };
  std::vector<SpeedDrift> SpeedDriftWindows(int camera = -1, DriftPixels pixels = DriftPixels::kAll,
                                            double window_s = 2.0, double min_travel_m = 1.0) const;
  // The alpha of the windows' summed cost: one reading for a whole run.
  static double PooledSpeedDrift(const std::vector<SpeedDrift>& windows);
  // Cross-camera matches by ordered pair (those seen at least once), and the frames added.
  std::vector<CrossPairAccuracy> CrossPairs() const;
  int64_t frames() const { return frames_; }
  int64_t lifted() const { return lifted_; }
  // Called with every judged observation, its true pixel, its error [px] and its scale: the
  // point's range at its first sighting over its range now (> 1: nearer, its patch has grown
  // by that factor since birth; a debug dump).
  std::function<void(int64_t t_ns, const FeatureObservation&, const Vec2& truth_px, double error,
                     double scale)>
      on_error;
  int64_t skipped() const { return skipped_; }  // first pixels on a depth edge or without range
  // First pixels on a jump of the range (TrackTruth::OnRangeJump), of all features, and of
  // the skipped ones: how many "depth edges" are outlines rather than grazing surfaces.
  int64_t on_jump() const { return on_jump_; }
  int64_t skipped_on_jump() const { return skipped_on_jump_; }

 private:
  struct Feature {
    int camera = 0;
    Vec3 P_w = Vec3::Zero();
    bool ok = false;
    bool jump = false;  // the first pixel is on a jump of the range
    bool has_last = false;
    Vec2 last_true_px = Vec2::Zero();  // for FlowBiasBins
    double birth_range = 0.0;          // [m] from the camera at the first sighting
  };

  // Every observation, for SpeedDriftWindows: its true camera pose and body position.
  struct Sighting {
    int64_t t_ns = 0;
    uint64_t id = 0;
    int camera = 0;
    SE3 T_w_c;
    Vec3 p_w_b = Vec3::Zero();
    Vec2 px;
    bool has_truth = false;
    Vec2 true_px = Vec2::Zero();
  };
  std::vector<Sighting> sightings_;
  // Every observation of a feature through the true pose, for StaticPointBins.
  struct Ray {
    int camera = 0;
    int age = 0;
    SE3 T_w_c;
    Vec2 px;
  };
  // Appends a track's residuals against its best static point to residuals[bin].
  // residuals[FirstPixel][bin].
  using StaticResiduals = std::vector<std::vector<std::vector<double>>>;
  void JudgeStatic(uint64_t id, const std::vector<Ray>& rays, StaticResiduals* residuals) const;

  TrackTruth truth_;
  std::map<uint64_t, Feature> features_;
  std::map<uint64_t, std::vector<Ray>> rays_;  // features still being followed
  StaticResiduals static_residuals_;           // of the closed tracks
  // errors_[camera][bin]
  std::vector<std::vector<std::vector<double>>> errors_;
  // flow_[camera][young, old]: (along, across) errors [px]
  std::vector<std::array<std::vector<Vec2>, 2>> flow_;
  int64_t lifted_ = 0, skipped_ = 0, frames_ = 0, on_jump_ = 0, skipped_on_jump_ = 0;
  struct CrossErrors {
    int64_t matched = 0;
    std::vector<double> px, rel_5m, rel_10m, signed_10m;
  };
  std::map<std::pair<int, int>, CrossErrors> cross_;
};

}  // namespace mfvins
