#pragma once
// One odometry run, as `mfvins run` and `mfvins bench` do it: a dataset folder (or a
// scenario simulated in memory), a configuration file, and an output folder that receives
//   trajectory.tum   body pose in the estimator's world at every frame (TUM, seconds),
//                    written and flushed as the run goes
//   result.json      configuration, timings, real-time factor, feature metrics, ATE/RPE
//   trajectory.png   top view of the estimate (aligned, posyaw) against ground truth
// and, with loop closure on,
//   trajectory_loop.tum         every frame's pose moved by the final 4-DoF pose graph
//   trajectory_relocalized.tum  the live output: each frame moved by the correction known then
//   loop_keyframes.tum          the pose graph's keyframes after its final optimization

#include <cstdint>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include "mfvins/eval/trajectory_eval.h"
#include "mfvins/system/system_config.h"

namespace mfvins::app {

struct VioRunInput {
  std::string dataset;   // EuRoC/ASL folder, or
  std::string scenario;  // scenario YAML simulated in memory
  std::string root = ".";
  double duration = 0.0;    // scenario input: seconds to simulate (0: the scenario's)
  uint64_t noise_seed = 0;  // scenario input: sim/scenario.h ApplyNoiseSeed
  std::string config;
  std::vector<std::string> overrides;  // "section.key=value" over the configuration (--set)
  std::string out;
  std::string debug_frames;  // folder for frontend mosaics (empty: none)
  bool quiet = false;
  bool loop_log_all = false;  // result.json lists every verified loop candidate, not only accepted
  std::function<void(SystemConfig&)> tweak;  // ablations: changes to the loaded configuration
  // A probe (mfvins/eval/track_oracle.h): "subset", "exact" or "inliers" screens or replaces
  // the frontend's tracks with the truth before the estimator (needs ground truth and range
  // images); empty: none.
  std::string track_oracle;
  double track_noise_px = 0.0;      // exact: added white noise [px per axis]
  double track_max_error_px = 2.0;  // inliers: a track ends beyond this [px]
  double track_max_range_spread = std::numeric_limits<double>::infinity();  // see TrackOracle
  std::string track_error_on = "all";                                       // see TrackOracle
  double track_max_scale_change = 0.0;   // --track-max-scale-change; 0: off
  std::vector<int> track_error_cameras;  // --track-error-cameras; empty: every camera
  // Polled after every frame: a non-zero value (the signal received) stops the run there; what
  // it computed is written as after a whole run, and result.json says "interrupted".
  std::function<int()> stop_signal;
};

struct VioRunOutput {
  bool has_ground_truth = false;
  bool initialized = false;
  EvalResult eval;
  double wall_s = 0.0, data_s = 0.0, processing_s = 0.0, realtime_factor = 0.0;
  double init_after_s = -1.0;  // data seconds from the first frame to initialization
  int interrupted_by = 0;      // the signal that stopped the run before the data's end, or 0
  int resets = 0;
  std::string summary;  // one line
  std::string config_name;
  int64_t noise_seed =
      -1;  // the input's (a scenario's, or a simulated dataset's sim_info.yaml); -1: none
  double frontend_ms = 0.0, estimator_ms = 0.0, solve_ms = 0.0;  // per frame
  double depth_ms = 0.0, depth_ms_per_camera = 0.0;              // learned depth, per frame / image
  // Loop closure (when enabled).
  bool loop_enabled = false;
  LoopStats loop;
  int loops_false = 0;          // accepted loops the ground truth refutes (> 1 m or > 10 deg)
  double loop_max_error_m = 0;  // largest ground-truth distance between an accepted pair
  EvalResult eval_loop, eval_relocalized;
};

VioRunOutput RunVioJob(const VioRunInput& in);

}  // namespace mfvins::app
