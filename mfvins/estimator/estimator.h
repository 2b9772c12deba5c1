#pragma once
// The multi-camera sliding-window estimator (paper section 3.1.4, after VINS-Mono and MCVIO).
//
// The window holds up to `window + 1` frames. Each frame carries a body pose [p, q x y z w]
// and a speed-bias block [v, b_a, b_g]; consecutive frames are tied by an IMU factor on the
// preintegration between them. Every camera's features are tracks anchored in their first
// frame of the window by an inverse depth along the anchor bearing (a feature belongs to one
// camera), with one reprojection factor on the unit sphere's tangent plane per further
// observation. A cross-camera match (the frontend's cross_camera stage) adds the other
// camera's ray to the track's observation in that frame: in the anchor frame a factor on the
// two extrinsics and the inverse depth alone (the baseline gives metric depth), in a later
// frame the general two-camera factor. After each solve the window slides:
// when the second-newest frame was a keyframe (enough parallax, or too few tracks) the oldest
// frame is marginalized into the prior (Schur complement), otherwise the second-newest frame's
// visual measurements are dropped and its IMU interval merged into the next one.
//
// Initialization (section 3.1.3): structure from motion on one camera's tracks (the front
// camera first, the others if it fails), then visual-inertial alignment (gyro bias, gravity,
// velocities, scale); it refuses, and waits, without enough parallax or IMU excitation.
//
// Time: a frame's state lives at its stamp on the IMU clock. Camera c's image stamped t shows
// the world at IMU time t + shift_c (Kalibr), so each observation is moved back by its pixel
// velocity: px(t) = px - v * shift_c, before it becomes a bearing.
//
// Depth hook (section 4.1.4): an observation may carry a range D [m] from any depth source
// (RGB-D, learned, simulated); a track's inverse depth starts at 1/D when 0 < D < delta, else
// from triangulation, and optionally keeps a relative-sigma depth factor.

#include <ceres/ceres.h>

#include <array>
#include <cstdint>
#include <deque>
#include <functional>
#include <map>
#include <memory>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "mfvins/camera/camera_model.h"
#include "mfvins/estimator/marginalization.h"
#include "mfvins/frontend/feature_tracker.h"
#include "mfvins/imu/imu_preintegration.h"
#include "mfvins/io/kalibr_yaml.h"

namespace mfvins {

struct SfmResult;

struct EstimatorOptions {
  int window = 10;                     // keyframes (the window holds window + 1 frames)
  std::vector<int> sfm_cameras = {0};  // tried in order for initialization
  double sigma_px = 1.0;               // feature noise [px]
  // > 0: a track's own factor between its anchor and an observation g frames later weighs it
  // at sigma_px + sigma_px_per_frame * g [px]: a tracker's error against an earlier pixel of
  // its track grows with the frames between them (mfvins track --against-truth, by age).
  // Off in every configuration: measured in docs/results.md, "Old observations weighed by age".
  double sigma_px_per_frame = 0.0;
  // > 1: a track's own factor weighs the part of its residual along the track's image motion
  // (the tangent direction from its previous observation in the window to this one) at
  // sigma_px * along_flow_sigma_factor, the part across it at sigma_px. An error along the
  // flow moves a pixel along its epipolar line, where the window's geometry cannot tell it
  // from depth (docs/results.md, "Which part of the tracker's error does the damage").
  // 1: off, as in every configuration.
  double along_flow_sigma_factor = 1.0;
  // true: a track's own factor is whitened in pixels, by the lens's Jacobian at the observed
  // bearing (the tracker's noise is sigma_px in the image, not sigma_px / f on the sphere):
  // near a fisheye's rim one pixel across the radius spans less angle than one along it.
  // false: isotropic on the sphere at sigma_px / f.
  bool pixel_whitening = false;
  double robust_px = 1.5;  // Huber threshold [px] (Cauchy: its scale)
  // The visual factors' robust loss: "huber" (linear beyond robust_px: a residual of any size
  // still pulls with the same force) or "cauchy" (its pull falls off beyond robust_px, as
  // VINS-Mono's does: a track that slides off its landmark stops pulling the window).
  std::string robust_loss = "huber";
  double keyframe_parallax_px = 10.0;  // mean parallax (in px of the focal length)
  int keyframe_min_tracked = 20;       // fewer tracked features: keyframe
  int max_iterations = 8;
  double max_solver_time_s = 0.0;  // > 0: a wall-clock cap (results then vary by machine)
  int threads = 1;
  double min_depth = 0.1, max_depth = 80.0;  // [m] tracks outside are dropped
  double outlier_px = 4.0;                   // an observation this far off drops its track
  // > 0: a track whose newest observation lands this far [px] from its solved landmark has
  // begun to slide off it (a corner that is no surface point, a T-junction at a depth edge,
  // slowly followed by the tracker): it ends there, its earlier observations stay, and its id
  // is not taken up again while the frontend keeps following it (0: off).
  double slide_px = 0.0;
  // A track ends for slide_px only when its newest observation was beyond the limit on this
  // many solves in a row (1: at once). Against white pixel noise of sigma s a limit L is
  // crossed with probability exp(-L^2 / 2 s^2) per solve: 13.5 % for 1 px at 0.5 px, 0.25 %
  // three solves running.
  int slide_frames = 1;
  // > 0: ... and more than this many times the median residual of the newest frame's tracks,
  // so that a newest pose that is off as a whole (after an IMU gap) ends no track. Off: on
  // omni with an IMU gap it holds the ATE (0.110 m against 0.912 m without it), but at 3 it
  // raised omni_overlap's median on driving_case1_smoke from 0.016 to 0.123 m.
  double slide_median_factor = 0.0;
  // < 1: when more than this fraction of the newest frame's solved tracks lands beyond the
  // slide limit, it is the newest pose that is off, not its tracks: none ends in that frame.
  // A frame of ordinary tracking ends under 10 % of them. (While an IMU gap is bridged in the
  // window, none ends either, whatever this is.)
  double slide_max_fraction = 1.0;
  // > 1: a track whose landmark's range from the camera has changed by more than this factor
  // since the track's first solved sighting (range then / range now beyond [1/f, f]) ends
  // there, as a slider does (with frontend.end_slid_tracks its cell takes a new corner). A
  // translation-only tracker holds a patch that has shrunk or grown that much by a window
  // that now reaches onto other surfaces, and its track falls short of the point's flow
  // (docs/results.md, "Tracks that shrink"). 0: off.
  double max_scale_change = 0.0;
  // What the slide test measures a track's newest observation against:
  //  "anchor": its landmark as the window solved it, a depth along the anchor's ray. The
  //    anchor's own pixel noise is never fitted away, so against white noise of sigma s the
  //    newest residual spreads by s*sqrt(2) per axis, and by the same amount on every solve
  //    of the track: a noise-aware limit still ends good tracks by the hundred.
  //  "best_point": the static point that best explains all of the track's rays in the window
  //    (least squares of their angles, the window's poses held). The anchor's noise is averaged
  //    with the others, and what stays is what no static point explains: the slide.
  std::string slide_reference = "anchor";
  // When the oldest keyframe is marginalized, which of the tracks anchored in it enter the
  // prior. true (VINS-Mono): all of them, and those still tracked live on, re-anchored in the
  // next frame, so their later observations count twice: once in the prior, once as factors.
  // false: only tracks that have ended (not seen in the newest frame) enter the prior and go;
  // a live track gives up its observation in the leaving frame and enters no prior.
  bool marginalize_live_tracks = true;
  bool time_offset_compensation = true;  // px - v * shift
  // Cross-camera matches (FeatureFrame::cross) as further rays on their track's landmark: one
  // in the track's own frame constrains its depth through the extrinsic baseline alone.
  bool use_cross_camera = true;
  // Which of a track's cross-camera views enter the window: false, those of the earliest
  // frame that has any (in the anchor frame a factor on the inverse depth alone); true, every
  // frame's (each later one a factor on two poses, two extrinsics and the depth).
  bool cross_camera_all_views = false;
  // Initialization takes its scale from landmarks the structure-from-motion camera shares
  // with another camera in one frame, when at least this many agree (0: from the IMU alone).
  int init_min_cross_landmarks = 20;
  // Online calibration: the extrinsics T_b_c (estimate_extrinsics) and each camera's time
  // offset (estimate_time_offsets: VINS-Mono's td, one per camera, its timeshift_cam_imu,
  // seen through the bearing's rate under the frame's motion) are states of the window.
  // A prior holds each near the calibration it was given (after a reset: near its estimate
  // then) until the first marginalization absorbs it, so that what the motion does not observe
  // (a translation along a straight drive) stays where it was.
  bool estimate_extrinsics = false;
  bool estimate_time_offsets = false;  // replaces time_offset_compensation while on
  double time_offset_prior_ms = 30.0;  // sigma of each camera's offset about the given shift
  // The offsets become states this long after initialization [s]: the marginalization prior
  // keeps its linearization, and one made while the first window's states are still settling
  // holds the offsets near where they were then (0: at once).
  double time_offset_settle_s = 0.0;
  double extrinsic_prior_deg = 2.0;  // sigma per axis
  double extrinsic_prior_mm = 30.0;  // sigma per axis
  // Which directions of each camera's extrinsics a solve may move. "all": every one. "supported":
  // only those the window's information pins, every other state eliminated (the calibration's
  // marginal information, marginalization prior included, from the previous solve): a direction
  // moves once its standard deviation there is below extrinsic_support_deg and _mm (each axis
  // whitened by these). The others stay where they were, so what the motion does not tell (a
  // rotation about a straight drive's direction of travel, a lever arm along the only axis a
  // planar path turns about) is not spent on errors that are not calibration.
  std::string extrinsic_update = "all";
  double extrinsic_support_deg = 0.1;
  double extrinsic_support_mm = 5.0;
  // Depth hook.
  bool use_depth = false;
  double depth_delta = 20.0;     // [m] a range is adopted when 0 < D < delta
  double depth_sigma_rel = 0.0;  // > 0: depth factor with sigma = rel * D (0: init only)
  // A source that says how uncertain each range is (the learned network's uncertainty output):
  // with depth_sigma_from_source the depth factor takes that sigma (depth_sigma_rel then its
  // floor), and a range whose sigma exceeds depth_max_sigma_rel (> 0) is not adopted at all.
  bool depth_sigma_from_source = false;
  double depth_max_sigma_rel = 0.0;
  double depth_huber = 1.0;  // Huber scale of the depth factor, in sigmas (0: none)
  // > 0: once the window is initialized, a range initializes a track only when the track has
  // this many observations and the later ones reproject within depth_check_px of it. This
  // keeps moving people and cars out, but needs a window whose scale is already right, so it
  // suits several cameras and not one. 0: adopt at once, unchecked.
  int depth_check_observations = 0;
  double depth_check_px = 2.0;
  // A range is refused when its neighbourhood (depth_edge_radius_px around the pixel) spreads
  // by more than depth_edge_rel of its nearest value: the corner may lie on a depth edge.
  double depth_edge_rel = 0.05;
  int depth_edge_radius_px = 1;
  // Initialization.
  double init_min_accel_std = 0.1;  // [m/s^2] IMU excitation over the window
  double init_min_parallax_deg = 2.0;
  int init_min_shared = 30;
  int init_iterations = 100;  // the first window's adjustment
  double init_keyframe_interval_s = 0.25;
  double init_max_gyro_bias = 0.1;           // [rad/s]
  double init_max_rotation_error_deg = 1.0;  // SfM rotations against the gyroscope
  double init_min_travel_m = 0.5;            // window's first to last frame, metric
  // > 0: initialization waits while the alignment's scale is this uncertain (its standard
  // deviation relative to it): a window of straight driving at constant speed leaves the
  // scale unobservable whatever the excitation test says (0: no such wait).
  double init_max_scale_sigma = 0.0;
  // Before initialization, no two keyframes closer than this [s], also while the window fills
  // (0: parallax alone decides, and the window fills with the first frames). Equal to
  // init_keyframe_interval_s it takes a keyframe every 0.25 s: the first window then spans
  // 2.25 s, long enough for the accelerations to tell scale from accelerometer bias (see
  // docs/results.md, "The first window's keyframes").
  double init_min_keyframe_gap_s = 0.25;
  // Failure detection: any of these resets the estimator.
  double max_accel_bias = 2.5, max_gyro_bias = 1.0;  // [m/s^2], [rad/s]
  double max_step_m = 5.0, max_step_deg = 50.0;      // newest frame against its prediction
  // A ground vehicle on a level floor (off by default): > 0 holds every window frame's
  // world-frame vertical velocity to zero with this sigma [m/s]. Off for anything that climbs
  // (a MAV, a ramp), where it would pull the estimate down.
  double level_ground_sigma_vz = 0.0;
  // Prior on the biases when the estimator starts (per axis, absorbed into the
  // marginalization prior once the first frame leaves the window).
  double accel_bias_prior_sigma = 0.05;  // [m/s^2]
  double gyro_bias_prior_sigma = 0.01;   // [rad/s]
  double gravity = 9.81;
  // Standing still (off by default; config/euroc_stereo.yaml turns it on). An interval
  // between window frames is stationary when its tracked features move less than
  // zupt_max_px (median, at least zupt_min_tracks of them; a MAV on the ground with its
  // rotors on shakes its images by up to ~0.8 px) and its
  // IMU reads gravity and no turn on average (vibration is allowed: a MAV's rotors shake its
  // accelerometer by metres per second squared). A stationary start initializes at once,
  // gravity from the accelerometer and the gyro bias from the gyroscope; every stationary
  // interval gets zero-velocity and no-motion factors. Off for the garage rigs: with a
  // 196 px focal length a vehicle ramping off from rest moves its features by less than a
  // pixel per frame for its first half second, and pixels alone then call it stationary.
  bool zero_velocity = false;
  double zupt_max_px = 1.0;
  int zupt_min_tracks = 20;
  double zupt_max_accel_dev = 0.3;  // [m/s^2] | |mean accel| - g |
  double zupt_max_gyro = 0.15;      // [rad/s] |mean gyro| (the bias included)
  double static_init_min_s = 0.5;   // stationary this long before a static initialization
  double zupt_sigma_v = 0.005;      // [m/s]
  double zupt_sigma_p = 0.001;      // [m] between stationary frames
  double zupt_sigma_deg = 0.01;     // between stationary frames
  // IMU faults. Samples at the sensor's range (saturated) or not finite are dropped by the
  // system; a step between samples longer than max_imu_gap_s is a gap whose unseen motion
  // gets these sigmas on the held inputs.
  double accel_range = 200.0;  // [m/s^2] (MTi-100)
  double gyro_range = 7.85;    // [rad/s] (450 deg/s)
  double max_imu_gap_s = 0.05;
  double gap_accel_sigma = 0.5;  // [m/s^2]
  double gap_gyro_sigma = 0.05;  // [rad/s]
};

struct EstimatorTimings {
  double preintegration_ms = 0, triangulation_ms = 0, solve_ms = 0, marginalization_ms = 0,
         initialization_ms = 0;
  double build_ms = 0, jacobian_ms = 0, linear_solver_ms = 0;  // parts of solve_ms
  int frames = 0, solves = 0, iterations = 0;
  int keyframes = 0;  // slides that marginalized the oldest frame (the others drop the newest)
};

// How well the window's IMU factors agree with the solved states: after each solve, the mean
// over the window of r^T r / 15 (r the whitened 15-dimensional residual), which is about 1
// when the states fit the IMU as its noise predicts.
struct ImuConsistency {
  int solves = 0;
  double last = 0, sum = 0, max = 0;
  int above_10 = 0, above_100 = 0;  // solves with the mean above 10 and above 100
  double Mean() const { return solves ? sum / solves : 0.0; }
};

// Tracks the window gave up after a solve: dropped as outliers (outlier_px, or a depth out of
// range), and ended where they began to slide (slide_px).
struct TrackRejections {
  int outliers = 0, slid = 0;
  int scaled = 0;  // ended by max_scale_change
  // Frames where slide_px would have ended tracks but the newest pose was judged off instead
  // (an IMU gap bridged in the window, or slide_max_fraction).
  int slide_vetoed_frames = 0;
};

// What the depth hook did with the ranges it was offered, once per track at its birth.
struct DepthHookCounts {
  int offered = 0;        // tracks born with a range (0 < D, no depth edge under the pixel)
  int adopted = 0;        // of those, initialized from it (0 < D < delta, sigma gate passed)
  int refused_sigma = 0;  // refused by depth_max_sigma_rel (the source's own uncertainty)
};

struct EstimatorState {
  bool initialized = false;
  int64_t t_ns = 0;
  SE3 T_w_b;
  Vec3 v_w = Vec3::Zero();
  Vec3 accel_bias = Vec3::Zero(), gyro_bias = Vec3::Zero();
};

// A window frame as loop closure sees it: its stamp and body pose, and the solved tracks it
// saw with their pixel there and their world point (the window's estimate when it was taken).
struct KeyframePoint {
  uint64_t id = 0;
  int camera = 0;
  Vec2 px = Vec2::Zero();
  Vec3 p_w = Vec3::Zero();
};
struct WindowKeyframe {
  int64_t t_ns = 0;
  SE3 T_w_b;
  int segment = 0;  // counts resets: poses of different segments share no frame
  std::vector<KeyframePoint> points;
};

struct EstimatorEvent {
  int64_t t_ns = 0;
  std::string what;
};

class Estimator {
 public:
  // `cameras` are the rig's cameras used by this configuration; feature camera indices
  // refer to positions in that rig.
  Estimator(const CameraRig& rig, const ImuCalibration& imu, const EstimatorOptions& options);
  ~Estimator();

  // IMU samples must arrive in time order and cover each frame before the frame is added.
  void AddImu(const ImuSample& sample);
  // One frontend frame; `depth[c]` (optional) per camera: CV_32F range [m], or CV_32FC2 (range,
  // the source's relative standard deviation of that range).
  void AddFrame(const FeatureFrame& frame, const std::vector<cv::Mat>& depth = {});

  EstimatorState State() const;                      // the newest frame
  std::vector<EstimatorState> WindowStates() const;  // every frame of the window, oldest first
  bool initialized() const { return initialized_; }
  Vec3 gyro_bias() const;
  const EstimatorTimings& timings() const { return timings_; }
  const ImuConsistency& imu_consistency() const { return imu_consistency_; }
  const TrackRejections& track_rejections() const { return track_rejections_; }
  const DepthHookCounts& depth_hook_counts() const { return depth_hook_counts_; }
  // The ids slide_px ended since the last call, in the order they ended.
  std::vector<uint64_t> TakeEndedTracks() { return std::exchange(newly_ended_, {}); }
  // Initialization attempts, resets and other notable moments, in order.
  const std::vector<EstimatorEvent>& events() const { return events_; }
  int resets() const { return resets_; }
  // Called with every keyframe that leaves the window by marginalization (once initialized).
  std::function<void(const WindowKeyframe&)> on_keyframe_marginalized;
  // The frames still in the window (oldest first), as keyframes; empty before initialization.
  std::vector<WindowKeyframe> WindowKeyframes() const;
  // The calibration as the window has it, per camera: timeshift_cam_imu [s] (the given one
  // plus the estimated offset) and T_b_c. The given ones unless estimated.
  std::vector<double> TimeShifts() const;
  std::vector<SE3> Extrinsics() const;
  // extrinsic_update "supported": how many directions of each camera's extrinsics the last
  // solve could move (translation, rotation; 0-3 each, counted by the axis they lean on most).
  std::vector<std::array<int, 2>> ExtrinsicSupport() const;
  // Tracks with a solved depth in the current window (for debugging and tests).
  int SolvedTracks() const;
  // Inverse-depth anchored world points of the solved tracks (debug view).
  std::vector<Vec3> WindowPoints() const;

 private:
  struct Frame;
  struct Track;
  struct Observation;

  void Reset();
  std::unique_ptr<ImuPreintegration> Preintegrate(double t0, double t1) const;
  bool IsKeyframe() const;
  bool TryInitialize();
  // The metric scale of structure from motion on `camera` from its two-camera landmarks
  // (0: too few); *used gets their number.
  double CrossCameraScale(const SfmResult& sfm, int camera, int* used) const;
  bool TryStaticInitialize();
  bool Stationary(size_t k) const;  // the interval from window frame k-1 to k
  // Mean accelerometer and gyro readings of the samples in [t0, t1]; returns their number.
  int MeanImu(int64_t t0_ns, int64_t t1_ns, Vec3* accel, Vec3* gyro) const;
  void TriangulateTracks();
  struct CrossFactor {
    ceres::CostFunction* cost;
    std::vector<double*> blocks;
  };
  // The factors of a track's cross-camera views (see cross_camera_all_views); caller owns.
  std::vector<CrossFactor> CrossFactors(Track& track);
  // The factor of observation j > 0 of a track in its own camera; caller owns.
  CrossFactor TrackFactor(Track& track, size_t j);
  // The priors of the estimated calibration (empty once a marginalization absorbed them).
  std::vector<CrossFactor> CalibrationPriors();
  // d bearing / d offset of camera `camera` in window frame k looking at the static point P_w:
  // minus the bearing's rate of change under the frame's motion (its velocity, and its gyro
  // reading less the bias). From the states, not the tracker's image velocity: that one
  // carries the same pixel noise as the observation it would move, and the offset would fit
  // the noise (biased by +18 ms on synthetic tracks with 0.5 px of noise).
  //   dP_c/dt = -w_c x P_c - v_c,  df/dt = (I - f f^T) dP_c/dt / |P_c|
  Vec3 BearingRate(size_t k, int camera, const Vec3& P_w) const;
  // Observation j of a track at its camera's estimated time offset (P_w: its landmark).
  Vec3 Bearing(const Track& t, size_t j, const Vec3& P_w) const;
  void Optimize(int iterations = 0);
  void UpdateImuConsistency();  // after a solve of an initialized window
  void RejectOutliers();
  // The static point that best explains the track's rays through the window's poses (angular
  // least squares, from P0), and the newest observation's angle from it times the focal [px].
  double NewestResidualAgainstBestPoint(const Track& t, const Vec3& P0) const;
  bool FailureDetected(const SE3& predicted, std::string* why) const;
  void SlideWindow(bool keyframe);
  void MarginalizeOldest();
  void DropSecondNewest();
  void RemoveFrameFromPrior(size_t index);
  void Reanchor(Track& track, size_t new_anchor_frame_offset);
  void Event(const std::string& what);
  ceres::CostFunction* MakeBiasPrior() const;

  SE3 BodyPose(size_t k) const;
  SE3 CameraPose(size_t k, int camera) const;
  void AdoptAnchorRange(Track& t);
  // The relative sigma of a track's depth factor (0: no factor).
  double DepthFactorSigma(const Track& t) const;
  // Whether the track's later observations agree with range D at its anchor (once the window
  // has poses): a feature on a moving person or car has a range but no fixed point.
  bool RangeAgreesWithTrack(const Track& t, double D) const;
  // The anchor frame leaves: the track moves its anchor to its next observation (false: it
  // has none and must go). The track reads no range from then on (ranges at birth only).
  bool DropAnchor(Track& t);
  std::map<double*, const ceres::Manifold*> PoseManifolds();
  WindowKeyframe KeyframeAt(size_t k) const;

  CameraRig rig_;
  ImuCalibration imu_calibration_;
  EstimatorOptions options_;
  std::vector<std::unique_ptr<CameraModel>> models_;
  std::vector<double> shift_s_;
  std::vector<std::array<double, 7>> extrinsics_;  // T_b_c per camera
  std::vector<double> dt_;                         // estimate_time_offsets: each camera's shift [s]
  // The calibration priors' means, and whether the window still holds them as factors.
  std::vector<std::array<double, 7>> extrinsics_prior_;
  std::vector<double> dt_prior_;
  // The given shifts applied to every observation by its image velocity (px - v shift_c,
  // time_offset_compensation). Off while the offsets are estimated: the tracker's velocity is
  // a difference of the same noisy, lagging pixels, and with a shift 20 ms off it left the
  // estimated offsets 4-5 ms from the truth on driving_case1_smoke (0.7 ms without it).
  bool fixed_compensation_ = true;
  bool extrinsic_prior_pending_ = true, offset_prior_pending_ = true;
  // extrinsic_update "supported": per camera, the tangent directions ([translation, rotation],
  // body frame) the next solve may move, as columns (none: the block is held).
  std::vector<Eigen::MatrixXd> extrinsic_basis_;
  void UpdateExtrinsicSupport(ceres::Problem* problem);
  double initialized_t_ = -1.0;  // [s] the first solve of the initialized window
  // Whether the offsets are states now (estimate_time_offsets, after the settling time).
  bool OffsetsActive() const;
  double focal_ = 196.0;  // for pixel thresholds

  std::vector<ImuSample> imu_;  // recent samples
  std::deque<std::unique_ptr<Frame>> frames_;
  std::map<uint64_t, Track> tracks_;
  std::vector<uint64_t> newly_ended_;  // ended_'s additions since TakeEndedTracks
  std::set<uint64_t> ended_;           // slide_px: ids the frontend still tracks, no longer taken
  std::shared_ptr<MarginalizationPrior> prior_;
  std::unique_ptr<ceres::Manifold> pose_manifold_;
  std::unique_ptr<ceres::LossFunction> loss_;
  std::unique_ptr<ceres::LossFunction> depth_loss_;  // null: plain least squares
  double* bias_prior_sb_ = nullptr;  // the speed-bias block the bias prior is on, if any
  Vec3 gyro_prior_mean_ = Vec3::Zero();
  bool initialized_ = false;
  int resets_ = 0;
  EstimatorTimings timings_;
  ImuConsistency imu_consistency_;
  TrackRejections track_rejections_;
  DepthHookCounts depth_hook_counts_;
  std::vector<EstimatorEvent> events_;
  int64_t last_init_event_ns_ = 0;
};

}  // namespace mfvins
