#pragma once
// The frontend's tracks screened or replaced with the truth, between the frontend and the
// estimator, so that the estimator's share of an error can be told from the tracker's
// (DESIGN.md section 5b). It needs what TrackAccuracy needs: the dataset's ground truth and a
// range image per camera and frame. Every mode keeps the tracker's features, their births and
// their lifetimes; only the features whose first pixel can be lifted (a range there; depth
// edges are lifted too unless max_range_spread says otherwise) pass, so the three modes see
// the same subset:
//   subset   the tracker's own pixels (the control for the others);
//   exact    each pixel replaced by its true one, plus white Gaussian noise of noise_px per axis
//            (drawn per observation from `seed`), velocity taken from consecutive true pixels;
//   inliers  the tracker's pixels, but a track ends at its first observation more than
//            max_error_px from the truth (a feature on a mover ends there as well);
//   flipped  the true pixel plus the tracker's error e = tracker - truth, negated on a random
//            half of the tracks (drawn once per track from `seed`): each track keeps its
//            error's size and its course over the track's life, but what the tracks share in
//            direction (a lag behind the motion, a radial pull) cancels on average;
//   along    the true pixel plus the part of the tracker's error along the true flow (the
//            true pixel's motion since the frame before);
//   across   the true pixel plus the part across it;
//   walk     the true pixel plus a random walk that starts at zero at the track's birth and
//            takes a step of noise_px per axis (white, from `seed`) at each observation: an
//            error correlated over the track's life, of no direction that tracks share.
// The last four change the camera's own pixels only; cross-camera matches stay the
// tracker's (as in subset). In subset, flipped, along and across, `error_on` can keep the
// tracker's error to the tracks born on an outline (a jump of the range under their first
// pixel, TrackTruth::OnRangeJump) or to those born on a surface, and `error_cameras` to the
// tracks of the cameras listed; the others are handed as in exact.
#include <cstdint>
#include <limits>
#include <map>
#include <random>
#include <string>
#include <vector>

#include "mfvins/eval/track_accuracy.h"

namespace mfvins {

enum class TrackOracleMode { kSubset, kExact, kInliers, kFlipped, kAlong, kAcross, kWalk };
enum class TrackErrorOn { kAll, kOutline, kSurface };
// "all", "outline", "surface"; throws std::invalid_argument on anything else.
TrackErrorOn ParseTrackErrorOn(const std::string& name);
// "subset", "exact", "inliers", "flipped", "along", "across", "walk"; throws std::invalid_argument
// on anything else.
TrackOracleMode ParseTrackOracleMode(const std::string& name);
std::string TrackOracleModeName(TrackOracleMode mode);

struct TrackOracleOptions {
  TrackOracleMode mode = TrackOracleMode::kExact;
  double noise_px = 0.0;      // exact: per-axis sigma of the added noise; walk: of each step
  double max_error_px = 2.0;  // inliers: a track ends beyond this
  uint64_t seed = 1;          // exact: the noise's draw; flipped: which tracks are negated
  TrackErrorOn error_on = TrackErrorOn::kAll;  // subset, flipped, along, across: see above
  std::vector<int> error_cameras;              // the same, by camera; empty: every camera
  // > 1: a track ends once its point's true range has changed by more than this factor since
  // its birth (its patch has shrunk or grown that much), in every mode. 0: off.
  double max_scale_change = 0.0;
  // A first pixel is lifted only where its 3x3 range neighbourhood spans at most this (relative);
  // 0.02 keeps the corners on smooth surfaces and drops those on depth edges (T-junctions).
  double max_range_spread = std::numeric_limits<double>::infinity();
};

struct TrackOracleStats {
  int64_t features = 0, passed = 0;  // features seen, and those whose first pixel was lifted
  int64_t observations = 0;          // observations handed on
  int64_t cut = 0;                   // inliers: tracks ended against the truth
  int64_t cut_by_scale = 0;          // max_scale_change: tracks ended
};

class TrackOracle {
 public:
  TrackOracle(const CameraRig& rig, std::vector<StampedPose> truth,
              const TrackOracleOptions& options);
  // Rewrites `frame` in place; `range`: one CV_32F range image per camera of the frame.
  void Apply(FeatureFrame* frame, const std::vector<cv::Mat>& range);
  const TrackOracleStats& stats() const { return stats_; }
  const TrackOracleOptions& options() const { return options_; }

 private:
  struct Feature {
    bool ok = false;       // lifted, and not cut
    bool outline = false;  // its first pixel lies on a jump of the range
    Vec3 P_w = Vec3::Zero();
    double birth_range = 0.0;           // [m] from the camera at birth
    Vec2 last_px = Vec2::Zero();        // the pixel handed on last
    Vec2 last_truth_px = Vec2::Zero();  // the true pixel there
    bool has_truth = false;             // last_truth_px is set
    double sign = 1.0;                  // flipped: +1 or -1 for the whole track
    Vec2 walk = Vec2::Zero();           // walk: the error so far
    int64_t last_t_ns = 0;
  };
  TrackTruth truth_;
  TrackOracleOptions options_;
  std::mt19937_64 rng_;
  std::map<uint64_t, Feature> features_;
  TrackOracleStats stats_;
};

}  // namespace mfvins
