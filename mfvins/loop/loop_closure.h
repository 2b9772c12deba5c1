#pragma once
// Loop closure and relocalization on one camera (the front camera, paper section 4.2).
//
// Every keyframe that leaves the estimator's window arrives here with its image, its body
// pose and its solved tracks (pixel and world point). It is described by BRIEF at its
// tracked features and at FAST corners of the whole image, turned into a bag of words, and
// queried against the older keyframes (at least `min_age_s` before it):
//   1. candidates: the best L1 scores, normalized by the score against the previous
//      keyframe, above `min_normalized_score`;
//   2. temporal consistency: `consistency` consecutive keyframes must find candidates within
//      `consistency_window` keyframes of each other;
//   3. geometric verification: the new keyframe's tracked points (3-D) are matched by
//      descriptor to the candidate's features (bearings), and RANSAC absolute pose on bearing
//      vectors (OpenGV P3P) must leave `min_inliers`; the candidate's pose so found must agree
//      with its odometry in roll and pitch and lie within the drift bounds.
// An accepted loop adds an edge to the 4-DoF pose graph, which is optimized (in its own
// thread unless `threaded` is false, so the odometry never waits); its correction of the
// newest keyframe maps the live odometry into the loop-corrected frame (relocalization).

#include <condition_variable>
#include <cstdint>
#include <deque>
#include <memory>
#include <mutex>
#include <opencv2/core.hpp>
#include <string>
#include <thread>
#include <tuple>
#include <vector>

#include "mfvins/camera/camera_model.h"
#include "mfvins/estimator/estimator.h"
#include "mfvins/eval/trajectory_eval.h"
#include "mfvins/frontend/feature_detector.h"
#include "mfvins/io/kalibr_yaml.h"
#include "mfvins/loop/brief.h"
#include "mfvins/loop/pose_graph.h"
#include "mfvins/loop/vocabulary.h"

namespace mfvins {

struct LoopOptions {
  bool enabled = false;
  int camera = 0;                                        // rig index of the loop camera
  std::string vocabulary = "vocab/garage_k10_l5.mfvoc";  // relative to the repository root
  bool threaded = true;
  int corners = 600;  // FAST corners per keyframe for the database
  int fast_threshold = 20;
  double min_age_s = 20.0;  // candidates at least this much older than the query
  double min_normalized_score = 0.35;
  int candidates = 3;          // best scores tried per query
  int consistency = 2;         // consecutive keyframes that must agree
  int consistency_window = 6;  // [keyframes] how close their candidates must lie
  int max_hamming = 60;        // descriptor match threshold (of 256 bits)
  double ratio = 1.0;          // best / second best Hamming distance (1: no ratio test;
                               // the garage repeats itself, and RANSAC sorts the matches)
  int min_inliers = 25;
  double ransac_px = 2.0;           // P3P inlier threshold, in pixels of the focal length
  double max_roll_pitch_deg = 3.0;  // candidate's tilt from PnP against its odometry tilt
  double max_drift_yaw_deg = 30.0;
  double max_drift_m = 15.0;
  double max_distance_m = 6.0;  // between the two keyframes' bodies
  PoseGraphOptions pose_graph;
};

struct LoopCandidateLog {  // one geometric verification, for tests and result.json
  int64_t query_ns = 0, match_ns = 0;
  double score = 0.0;
  int matches = 0, inliers = 0;
  SE3 T_match_query;  // the verified edge: the query's body in the match's body frame
  bool accepted = false;
  std::string why;  // why it was refused
};

struct LoopStats {
  int keyframes = 0, queries = 0, candidates = 0, verified = 0, accepted = 0;
  int pose_graph_runs = 0;
  double describe_ms = 0, query_ms = 0, verify_ms = 0, pose_graph_ms = 0;
};

class LoopClosure {
 public:
  // `camera`: the loop camera's calibration; `root`: what a relative vocabulary path is
  // relative to. Throws (one line) when the vocabulary cannot be loaded.
  LoopClosure(const CameraCalibration& camera, const LoopOptions& options,
              const std::string& root = ".");
  ~LoopClosure();

  // A keyframe leaving the window; `image` is the loop camera's image of that frame and
  // `camera_index` the loop camera's index in the keyframe's points.
  void AddKeyframe(const WindowKeyframe& keyframe, const cv::Mat& image, int camera_index);
  // Processes everything queued and optimizes the graph a last time.
  void Finish();

  // Maps odometry poses of now into the loop-corrected frame (identity until a loop).
  SE3 Correction() const;
  // Every keyframe's pose after the latest optimization, and its correction.
  std::vector<StampedPose> Keyframes() const;
  // The loop-corrected pose of each odometry pose: the correction of the latest keyframe
  // at or before its stamp (poses before the first keyframe keep the first correction).
  std::vector<StampedPose> CorrectTrajectory(const std::vector<StampedPose>& odometry) const;
  LoopStats stats() const;
  std::vector<LoopCandidateLog> log() const;

 private:
  struct Keyframe;
  void Worker();
  void Process(const WindowKeyframe& kf, const cv::Mat& image, int camera_index);
  bool Verify(const Keyframe& query, const Keyframe& match, SE3* T_match_query,
              LoopCandidateLog* log) const;

  LoopOptions options_;
  std::unique_ptr<CameraModel> model_;
  SE3 T_b_c_;
  double focal_ = 196.0;
  Vocabulary vocabulary_;
  BriefExtractor brief_;
  std::unique_ptr<FeatureDetector> detector_;

  // Only the worker (or the caller, unthreaded) touches the keyframes and the graph until
  // Finish(); mutex_ guards what the odometry's thread reads meanwhile.
  mutable std::mutex mutex_;
  std::vector<std::unique_ptr<Keyframe>> keyframes_;
  std::vector<std::vector<std::pair<int, float>>> inverted_;  // word -> (keyframe, weight)
  PoseGraph graph_;
  std::vector<int> last_candidates_;  // of the previous query
  int consistent_ = 0;
  SE3 correction_;
  LoopStats stats_;
  std::vector<LoopCandidateLog> log_;

  std::mutex queue_mutex_;  // guards the queue and the worker's flags
  std::deque<std::tuple<WindowKeyframe, cv::Mat, int>> queue_;
  std::condition_variable cv_;
  bool stop_ = false;
  int busy_ = 0;
  std::thread worker_;
};

}  // namespace mfvins
