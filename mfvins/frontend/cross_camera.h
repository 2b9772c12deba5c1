#pragma once
// Cross-camera matching (DESIGN.md section 4, item 7; beyond the paper): the rig's lenses
// overlap, and a feature of camera a that camera b also sees in the same bundle is found
// there, so one landmark has two rays 0.1-0.3 m apart at one instant, a metric depth.
//
// Geometry. With R_b_a, t_b_a the pose of camera a in camera b (from the extrinsics), a ray
// f_a with inverse depth rho (point P_a = f_a / rho) is seen by b along
//   f_b(rho) ~ R_b_a f_a + rho t_b_a,                    rho in [0, 1 / min_depth]
// (rho = 0: the point at infinity, predicted by the rotation alone). The curve of those
// pixels is the epipolar curve; every match must lie within max_epipolar_px of it:
//   e = asin(|n . f_b|),  n = (R_b_a f_a) x t_b_a / |...|  (the epipolar plane's normal).
//
// Search. The patch around the feature in a is compared (weighted ZNCC, so the cameras'
// exposures do not matter) with b's image along the epipolar curve, warped by the lens
// models' local affine map from a to b (which, at 80 deg off one axis and 10 deg off the
// other, stretches by 40 %), one pixel apart; the best candidate, if it stands out from the
// second best away from it, is refined by affine Lucas-Kanade (reference_patch.h), must end
// on the curve and in front of both cameras, and must find its way back to the feature in a
// (the backward check).
//
// Time. Camera c's image stamped t shows IMU time t + shift_c. Pixels are moved to the
// bundle's time (px - v shift_c, v the feature's pixel velocity, mapped into b by the local
// affine) before the epipolar test, as the estimator does for every observation.

#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include "mfvins/camera/camera_model.h"
#include "mfvins/frontend/reference_patch.h"
#include "mfvins/io/kalibr_yaml.h"

namespace mfvins {

struct CrossCameraOptions {
  bool enabled = false;
  // A pair is used when the two lenses share directions at least margin_deg inside both
  // lens circles: the angle between their optical axes is below fov - 2 margin.
  double margin_deg = 10.0;
  // A feature is matched only where its ray is this far inside both lens circles.
  double max_incidence_deg = 85.0;
  double min_depth_m = 0.5;      // the far end of the epipolar search (rho = 1 / min_depth)
  double max_epipolar_px = 1.0;  // of the curve, after the refinement
  double min_zncc = 0.85;        // after the refinement
  double min_peak_ratio = 0.1;   // best ZNCC minus the second best (3+ px away) at least
  double backward_px = 1.0;      // back in a, within this of where the feature is
  int patch_half = 7;            // (2h+1)^2 patch
  int max_per_pair = 0;          // > 0: at most this many matches per ordered pair and frame
  // A track is searched for on its first frame and then every `every_frames` frames (1: every
  // frame). The estimator needs one sighting by a second camera to fix a landmark's depth.
  int every_frames = 1;
  // > 1: a track matched in this pair before is searched for only near its last range, at
  // inverse depths within this factor of the last one (a frame's motion changes a range by a
  // few per cent). 1.25 makes the frontend 8 % faster and matches 4-8 % more, of the same
  // pixel error against the truth, but measured worse on four of the five DRIVING smoke
  // medians (docs/results.md, "Real time of omni_overlap"): off, the whole curve every time.
  double prior_window = 0.0;
};

// An ordered pair of cameras (a's features searched for in b) and their relative pose.
struct CameraPair {
  int a = 0, b = 0;
  Mat3 R_b_a = Mat3::Identity();
  Vec3 t_b_a = Vec3::Zero();
  double axis_angle_deg = 0.0;
};

// Every ordered pair of the rig whose fields of view overlap usably (see margin_deg), from the
// extrinsics and lens_fov_deg alone.
std::vector<CameraPair> FindCameraPairs(const CameraRig& rig, double lens_fov_deg,
                                        double margin_deg);
// "0-2 0-3 1-2 ..." (each unordered pair once), or "none".
std::string DescribeCameraPairs(const std::vector<CameraPair>& pairs);

// Angle [rad] between f_b and the epipolar plane of ray f_a (of camera a) in camera b.
double EpipolarAngle(const CameraPair& pair, const Vec3& f_a, const Vec3& f_b);
// The point's range along f_a in camera a from rays f_a, f_b (midpoint of the closest
// approach); nothing when the rays are (near) parallel or the point is behind either camera.
std::optional<double> TriangulatePairRange(const CameraPair& pair, const Vec3& f_a,
                                           const Vec3& f_b);
// The local affine map from a's pixels near px_a to b's pixels, for a point at inverse depth
// rho (finite differences through both lens models); nothing near the lens rim.
std::optional<Mat2> LocalAffine(const CameraPair& pair, const CameraModel& cam_a,
                                const CameraModel& cam_b, const Vec2& px_a, double rho);

struct CrossMatch {
  bool ok = false;
  std::string why;  // when not ok: "outside", "no peak", "ambiguous", "fit", "epipolar", ...
  Vec2 px_b = Vec2::Zero();        // in b's image, as it was taken
  Vec2 velocity_b = Vec2::Zero();  // a's pixel velocity mapped into b [px/s]
  Vec3 bearing_b = Vec3::UnitZ();  // at the bundle's time (time offsets removed)
  double range_a = 0.0;            // triangulated along f_a [m]
  double epipolar_px = 0.0;
  double zncc = 0.0;
};

// One feature of camera a (pixel px_a in image_a, pixel velocity v_a) searched for in image_b.
// Both images 8-bit; shift_a, shift_b the cameras' time offsets [s]. With both half-resolution
// images given (cv::pyrDown of each), the epipolar search runs on those, with a patch of
// half the size, and only the refinement at full resolution. prior_range > 0 (the range of
// this track's last match in this pair) restricts the search to options.prior_window around it.
CrossMatch MatchAcross(const CameraPair& pair, const CameraModel& cam_a, const CameraModel& cam_b,
                       const cv::Mat& image_a, const cv::Mat& image_b, const Vec2& px_a,
                       const Vec2& v_a, double shift_a, double shift_b,
                       const CrossCameraOptions& options, const cv::Mat& half_a = cv::Mat(),
                       const cv::Mat& half_b = cv::Mat(), double prior_range = 0.0);

}  // namespace mfvins
