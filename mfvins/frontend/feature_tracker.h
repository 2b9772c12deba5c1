#pragma once
// The multi-camera frontend (paper section 4.1): per camera, IMU-aided pyramidal KLT of the
// existing features, a forward-backward check, the normalized-plane filter and RANSAC on
// bearings, then new corners from the configured detector where tracks are missing.
// Cameras are processed in parallel (TBB) or one after another; the results are the same
// either way (feature ids are assigned in camera order after the parallel part).

#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <unordered_map>
#include <vector>

#include "mfvins/camera/camera_model.h"
#include "mfvins/frontend/cross_camera.h"
#include "mfvins/frontend/feature_detector.h"
#include "mfvins/frontend/outlier_filter.h"
#include "mfvins/io/sensor_stream.h"

namespace mfvins {

enum class ReferenceRefine { kOff, kTranslation, kAffine };
// "off", "translation", "affine"; throws std::invalid_argument on anything else.
ReferenceRefine ParseReferenceRefine(const std::string& name);
std::string ReferenceRefineName(ReferenceRefine r);

struct FrontendOptions {
  DetectorOptions detector;
  int max_features = 150;      // per camera
  double mask_radius = 20.0;   // [px] no new corner this close to a track
  bool imu_prediction = true;  // IMU-aided initial flow (off: previous position)
  bool forward_backward = true;
  double fb_threshold_px = 1.0;
  bool ransac = true;
  RansacOptions ransac_options;
  bool normalized_plane_filter = true;
  double tau = 6.0;             // ||p_n|| threshold of the filter
  double lens_fov_deg = 183.0;  // detection and tracking only inside the lens circle
  int border_px = 8;            // and this far from the image edge
  int lk_window = 21;
  int lk_levels = 3;
  // LK's stop: an update under lk_epsilon_px, or lk_max_iterations per pyramid level. A
  // loose stop leaves each frame's track short of its target by up to about the last step,
  // always towards the initial guess (the IMU's rotation-only prediction), so on a drive a
  // track falls behind its flow by a little each frame.
  double lk_epsilon_px = 0.01;
  int lk_max_iterations = 30;
  // Drift: LK from frame to frame adds each frame's error to the track's, a random walk that
  // bends every long track. With reference_refine each track also keeps its reference, the
  // image and pixel where it was born, and after the frame-to-frame step it is refined against
  // it, so its error no longer accumulates:
  //   translation  one more LK at full resolution (lk_window), from the reference image to
  //                this one, started at the frame-to-frame position;
  //   affine       affine LK on a reference_window patch cut at birth
  //                (mfvins/frontend/reference_patch.h), started at the frame-to-frame position
  //                and the last warp; it must end with a ZNCC of reference_min_zncc.
  // A refinement that fails or moves the track more than reference_max_shift_px means the
  // patch no longer looks like its reference (a large change of view, an occlusion, a corner
  // that is not a surface point): the track keeps its frame-to-frame position and takes this
  // frame as its new reference, or, with reference_drop, ends. A reference older than
  // reference_max_age frames is renewed.
  ReferenceRefine reference_refine = ReferenceRefine::kOff;
  bool reference_drop = false;
  // A track the estimator ended as a slider (estimator.slide_px) ends here too, so that its
  // grid cell takes a new corner in the next frame (false: it is followed on, unused, until
  // the tracker loses it).
  bool end_slid_tracks = false;
  // Slow sliders: a corner that is not a surface point (a T-junction of a near outline and
  // the background behind it) moves a little unlike any landmark each frame, too little for
  // RANSAC between consecutive frames to see. With long_baseline_lags each frame also runs
  // BearingRansac between the tracks' bearings now and L frames ago, for every L listed
  // (a track younger than L frames is not in that test), with long_baseline_threshold_rad;
  // an outlier ends, or, with long_baseline_split, goes on as a new feature from this frame
  // (a new id: the landmark it followed ends, the corner's cell keeps its corner). Empty: off.
  std::vector<int> long_baseline_lags;
  double long_baseline_threshold_rad = 0.005;
  bool long_baseline_split = false;
  // > 0: a track that reaches split_age frames goes on as a new feature (a new id from this
  // frame, as long_baseline_split does), so that no landmark is held to one corner for longer
  // and an error that grows over a track's life starts again from zero. 0: off.
  int split_age = 0;
  int reference_window = 15;
  // The translation refinement's LK window [px, odd]; 0: lk_window. A window reaches beyond
  // the corner's own surface (a nearer outline, the background behind it), and what it holds
  // there moves unlike the corner: the wider the window, the farther old tracks slide off
  // their point (docs/results.md, "The LK window sets the slide").
  int reference_lk_window = 0;
  double reference_min_zncc = 0.9;
  double reference_max_shift_px = 1.0;
  int reference_max_age = 40;
  // Cross-camera matching (cross_camera.h): each feature also searched for in every camera
  // whose lens overlaps its own, in the same bundle (off in the paper's rows).
  CrossCameraOptions cross_camera;
  bool parallel = true;
  // Camera health: a camera whose image is missing, dark, frozen (identical to its previous
  // image) or covered (no large-scale contrast: a lens behind something close) gives no
  // features that frame and drops its tracks; it rejoins with fresh corners once it
  // recovers. A sudden brightness change is compensated on the previous image before LK.
  bool health_checks = true;
  double dark_mean = 8.0;             // [DN] mean below this: dark
  double covered_contrast = 4.0;      // [DN] std of a 40 x 23 thumbnail below this: covered
  double exposure_jump_ratio = 1.25;  // mean ratio beyond this (or its inverse): compensate
};

enum class CameraHealth { kOk, kMissing, kDark, kFrozen, kCovered };
std::string CameraHealthName(CameraHealth h);

struct FeatureObservation {
  uint64_t id = 0;
  int camera = 0;
  Vec2 px = Vec2::Zero();
  Vec3 bearing = Vec3::UnitZ();  // calibrated model, unit
  Vec2 velocity = Vec2::Zero();  // [px/s], zero on a feature's first frame
  int track_length = 1;          // frames this feature has been seen in, this one included
  // The smaller eigenvalue of the mean structure tensor over the LK window around the corner
  // where it was detected [(grey levels / px)^2]: how well its image pins it down in its
  // weaker direction (an edge: near 0). 0 where unknown (a frontend that does not say).
  double corner_strength = 0.0;
};

// What one camera did on one frame: the debugging view of the frontend.
struct CameraFrontendDebug {
  std::vector<Vec2> detected;   // new corners (blue)
  std::vector<Vec2> tracked;    // tracked features after all checks (red)
  std::vector<Vec2> predicted;  // where the IMU predicted the tracked ones (green)
  double detection_ms = 0.0;
  int rejected_fb = 0, rejected_tau = 0, rejected_ransac = 0, lost_klt = 0;
  int refined = 0, rereferenced = 0;  // reference_refine: refined, and given a new reference
  int rejected_reference = 0;         // reference_drop: ended, unlike their reference
  int rejected_long_baseline = 0;     // long_baseline_lags: ended, unlike any motion since
  CameraHealth health = CameraHealth::kOk;
  bool exposure_compensated = false;
};

// Feature `id` (of its own camera) found by cross-camera matching in another camera.
struct CrossObservation {
  uint64_t id = 0;
  int camera = 0;  // the other camera
  Vec2 px = Vec2::Zero();
  Vec3 bearing = Vec3::UnitZ();  // at the bundle's time (the other camera's offset removed)
  Vec2 velocity = Vec2::Zero();  // [px/s]
  double range = 0.0;            // triangulated along the feature's own ray [m]
};

// One ordered pair's cross-camera matching on one frame: features tried, and matched.
struct CrossPairDebug {
  int a = 0, b = 0;
  int tried = 0, matched = 0;
  std::map<std::string, int> rejected;  // by reason (cross_camera.h)
};

struct FeatureFrame {
  int64_t t_ns = 0;
  std::vector<FeatureObservation> features;
  std::vector<CameraFrontendDebug> cameras;
  std::vector<CrossObservation> cross;  // empty unless cross_camera is enabled
  std::vector<CrossPairDebug> pairs;
};

// The paper's metrics (Table 3): detection time per camera, features detected but never
// tracked into a second frame, and the average number of frames per tracked feature.
struct FrontendMetrics {
  int frames = 0;
  std::vector<double> detection_ms_total;  // per camera
  std::vector<int> detection_calls;        // per camera
  int64_t detected = 0;
  int64_t untracked = 0;
  int64_t tracked_features = 0;    // features seen in >= 2 frames
  int64_t tracked_frames_sum = 0;  // sum of their track lengths
  double duration_s = 0.0;         // time spanned by the frames
  // Per camera: frames by health (kOk excluded), times it left the window (became unusable
  // after a usable frame), and exposure jumps compensated.
  std::vector<std::map<std::string, int>> camera_faults;
  std::vector<int> camera_exclusions, exposure_compensations;
  // Cross-camera matching, per ordered pair (a, b): features tried and matched.
  std::map<std::pair<int, int>, std::pair<int64_t, int64_t>> cross_pairs;
  double MeanDetectionMs() const;
  double UntrackedPercent() const { return detected ? 100.0 * untracked / detected : 0.0; }
  double UntrackedPer100s() const { return duration_s > 0 ? untracked * 100.0 / duration_s : 0.0; }
  double AverageTrackedFrames() const {
    return tracked_features ? static_cast<double>(tracked_frames_sum) / tracked_features : 0.0;
  }
};

class Frontend {
 public:
  Frontend(const CameraRig& rig, const FrontendOptions& options);
  ~Frontend();

  // One multi-camera frame. `imu` holds the samples received so far (it must cover the
  // interval since the previous frame, offsets included); gyro_bias is the estimator's
  // latest estimate (zero before it has one).
  FeatureFrame Process(const FrameBundle& frame, const std::vector<ImuSample>& imu,
                       const Vec3& gyro_bias = Vec3::Zero());
  // Ends the tracks with these ids at once (those the estimator stopped taking), so that the
  // next frame may start new corners where they were; unknown ids are ignored.
  void EndTracks(const std::vector<uint64_t>& ids);
  // Metrics so far; live tracks count with their current length.
  FrontendMetrics Metrics() const;
  const FrontendOptions& options() const { return options_; }
  const CameraModel& camera(size_t i) const;
  // The ordered camera pairs cross-camera matching uses (empty when it is off).
  const std::vector<CameraPair>& camera_pairs() const { return pairs_; }

 private:
  struct CameraState;
  void MatchAcrossCameras(FeatureFrame* out);
  std::vector<CameraPair> pairs_;
  // Per pair: the range of each track's last cross-camera match (the search's prior).
  std::vector<std::unordered_map<uint64_t, double>> cross_prior_;
  FrontendOptions options_;
  CameraRig rig_;
  std::vector<std::unique_ptr<CameraState>> cams_;
  std::unique_ptr<FeatureDetector> detector_;
  uint64_t next_id_ = 0;
  FrontendMetrics metrics_;
  int64_t first_t_ns_ = -1, last_t_ns_ = -1;
};

// 8-bit grayscale from 8- or 16-bit input (16-bit is scaled by its own range so dim
// 16-bit frames keep their contrast).
cv::Mat ToGray8(const cv::Mat& image);
// FeatureObservation::corner_strength of the 8-bit image at p over (2 half + 1)^2 pixels.
double CornerStrength(const cv::Mat& gray, const cv::Point2f& p, int half);
// 255 where a pixel at least `border_px` from the image border sees the world less than
// max_theta_rad - 1 degree off the optical axis (one degree inside the lens limit, so corners
// never sit on the dark rim), 0 elsewhere: the frontend's lens circle.
cv::Mat LensMask(const CameraModel& model, double max_theta_rad, int border_px);

}  // namespace mfvins
