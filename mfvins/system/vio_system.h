#pragma once
// The odometry as one object: the configured cameras of a rig, the frontend on them and the
// sliding-window estimator behind it. Frames wait in a short queue until the IMU has passed
// their latest exposure (stamp + largest time shift), so both the IMU-aided tracker and the
// preintegration see every sample of the interval; Finish() drains what is left.
//
// Pipelined (config `pipeline`, the default): while the estimator takes frame k in a worker
// thread, the calling thread runs the frontend (and learned depth) on frame k + 1, so a
// frame's pose is out once the next frame has arrived. Nothing else runs beside the stages:
// every public call returns with both stages joined, so the object is used from one thread.

#include <climits>
#include <cstdint>
#include <deque>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "mfvins/estimator/estimator.h"
#include "mfvins/eval/trajectory_eval.h"
#include "mfvins/io/sensor_stream.h"
#include "mfvins/system/system_config.h"

namespace mfvins {
namespace depth {
class LearnedDepth;
}

struct VioTimings {
  double frontend_ms = 0.0, estimator_ms = 0.0;
  double depth_ms = 0.0;  // learned depth inference (all cameras), counted apart
  // Wall time of the odometry: the stages above, overlapped when pipelined (without the
  // pipeline it is about their sum).
  double wall_ms = 0.0;
  int frames = 0;
  int depth_images = 0;  // camera images the depth network ran on
};

// Input faults the system saw and what it did with them (result.json "faults").
struct InputFaults {
  int imu_duplicates = 0, imu_out_of_order = 0;  // dropped
  int imu_non_finite = 0, imu_saturated = 0;     // dropped, never reach the optimizer
  int imu_gaps = 0;                              // bridged, interval marked uncertain
  double imu_longest_gap_s = 0.0;
  int frames_out_of_order = 0;        // dropped
  int frames_without_imu = 0;         // a frame the IMU never covered (at the end)
  std::vector<std::string> warnings;  // the first few, one line each
};

class VioSystem {
 public:
  // `rig`: the full rig of the data; the configuration picks its cameras.
  VioSystem(const CameraRig& rig, const ImuCalibration& imu, const SystemConfig& config);
  ~VioSystem();

  void AddImu(const ImuSample& sample);
  void AddFrame(const FrameBundle& frame);
  void Finish();

  // Body pose at every processed frame once initialized (seconds of the data's clock).
  const std::vector<StampedPose>& trajectory() const { return trajectory_; }
  // The estimator's full state (velocity, biases) at the same frames as trajectory().
  const std::vector<EstimatorState>& states() const { return states_; }
  const Estimator& estimator() const { return *estimator_; }
  const Frontend& frontend() const { return *frontend_; }
  const VioTimings& timings() const { return timings_; }
  const InputFaults& faults() const { return faults_; }
  const CameraRig& rig() const { return rig_; }  // the configured cameras
  // First frame stamp [s] and the stamp at which the estimator first initialized (< 0: never).
  double first_frame_s() const { return first_frame_s_; }
  double initialized_at_s() const { return initialized_at_s_; }
  // Loop closure (null unless the configuration enables it). After Finish(), the odometry's
  // trajectory moved by the final pose graph; meanwhile, the live (relocalized) poses.
  const LoopClosure* loop() const { return loop_.get(); }
  std::vector<StampedPose> LoopTrajectory() const;
  const std::vector<StampedPose>& relocalized_trajectory() const { return relocalized_; }
  // Called after every processed frame with its frontend output (for debug views).
  std::function<void(const FrameBundle&, const FeatureFrame&)> on_frame;
  // Called with every frame's frontend output before the estimator takes it, and free to
  // change it (a probe that screens or replaces the tracks: mfvins/eval/track_oracle.h).
  std::function<void(const FrameBundle&, FeatureFrame*)> feature_filter;

 private:
  // A frame through the frontend (and learned depth), waiting for the estimator.
  struct Tracked {
    FrameBundle frame;
    FeatureFrame features;
    std::vector<cv::Mat> ranges;  // learned depth, when it runs
  };
  void Process(const FrameBundle& frame);
  Tracked Track(const FrameBundle& frame, const Vec3& gyro_bias);  // frontend stage
  void EndSlidTracks();             // the estimator's newly ended sliders, out of the frontend too
  void Estimate(const Tracked& t);  // estimator stage
  std::optional<Tracked> tracked_;  // pipelined: tracked, not yet estimated

  SystemConfig config_;
  CameraRig rig_;
  std::unique_ptr<Frontend> frontend_;
  std::unique_ptr<Estimator> estimator_;
  std::vector<ImuSample> imu_;
  std::deque<FrameBundle> pending_;
  int64_t max_shift_ns_ = 0;
  int64_t last_frame_ns_ = INT64_MIN;
  std::vector<StampedPose> trajectory_;
  std::vector<EstimatorState> states_;
  std::unique_ptr<LoopClosure> loop_;
  std::unique_ptr<depth::LearnedDepth> learned_depth_;  // depth.source learned
  int loop_camera_ = -1;                                // position among the configured cameras
  std::map<int64_t, cv::Mat> loop_images_;              // the loop camera's images of window frames
  std::vector<StampedPose> relocalized_;
  VioTimings timings_;
  InputFaults faults_;
  void Warn(const std::string& what);
  double first_frame_s_ = -1.0, initialized_at_s_ = -1.0;
};

// Runs a stream; `progress` (may be null) is called every 100 frames. `keep_going` (may be
// null) is called after every frame: when it returns false the run stops there, the frames
// already read are finished (VioSystem::Finish) and RunVio returns false. Returns true when
// the whole stream was read.
bool RunVio(SensorStream& stream, VioSystem& system,
            const std::function<void(int frames, double t_s)>& progress = nullptr,
            const std::function<bool()>& keep_going = nullptr);

}  // namespace mfvins
