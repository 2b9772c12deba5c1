#pragma once
// The seam between whatever produces sensor data (a dataset on disk, the in-memory
// simulator) and the pipeline: time-ordered IMU samples and multi-camera frames.
// Times are integer nanoseconds of each sensor's own clock (EuRoC convention); a frame
// stamped t_cam shows the world at IMU time t_cam + timeshift_cam_imu.

#include <cstdint>
#include <opencv2/core.hpp>
#include <optional>
#include <vector>

#include "mfvins/geometry/se3.h"
#include "mfvins/io/kalibr_yaml.h"

namespace mfvins {

struct ImuSample {
  int64_t t_ns = 0;
  Vec3 gyro = Vec3::Zero();   // [rad/s], body frame
  Vec3 accel = Vec3::Zero();  // [m/s^2], specific force in the body frame
};

struct GroundTruthState {
  int64_t t_ns = 0;
  SE3 T_w_b;
  Vec3 v_w = Vec3::Zero();
  Vec3 gyro_bias = Vec3::Zero();
  Vec3 accel_bias = Vec3::Zero();
};

// All cameras' images at one stamp. Empty Mats for cameras without an image at that stamp.
struct FrameBundle {
  int64_t t_ns = 0;
  std::vector<cv::Mat> images;  // CV_8U
  std::vector<cv::Mat> depth;   // CV_32F range along the ray [m], 0 = none; empty if absent
};

struct SensorEvent {
  enum class Type { kImu, kFrame };
  Type type = Type::kImu;
  ImuSample imu;
  FrameBundle frame;
};

class SensorStream {
 public:
  virtual ~SensorStream() = default;
  // The next event in time order (an IMU sample before a frame of the same stamp), or
  // nothing at the end.
  virtual std::optional<SensorEvent> Next() = 0;
  virtual const CameraRig& rig() const = 0;
  virtual const ImuCalibration& imu_calibration() const = 0;
};

}  // namespace mfvins
