#pragma once
// A D455-class RGB-D depth sensor on top of exact range images (DESIGN.md section 2): range
// only within 0.6-6 m and the central field of view of a pinhole colour camera, error growing
// with the square of the range (sigma = k r^2, k = 0.005 / m: 2 % at 4 m, the datasheet's
// figure), and a few dropped pixels. The RGB-D pinhole baseline (config front_pinhole_depth)
// reads its depth through this, never the renderer's exact range.

#include <cstdint>
#include <memory>
#include <vector>

#include "mfvins/io/sensor_stream.h"

namespace mfvins::sim {

struct DepthSensorModel {
  double min_range = 0.6, max_range = 6.0;  // [m]
  double k = 0.005;                         // [1/m]: sigma = k r^2
  double fov_deg = 90.0;                    // full angle about the optical axis
  double dropout = 0.02;                    // share of pixels without a range
  double bias_rel = 0.0;                    // every range scaled by 1 + bias_rel
  double sigma_rel = 0.0;                   // plus noise of this share of the range
  uint64_t seed = 455;
};

// Wraps a stream: every depth image it carries is passed through the sensor model.
class DepthSensorStream : public SensorStream {
 public:
  DepthSensorStream(SensorStream& inner, const DepthSensorModel& model);
  std::optional<SensorEvent> Next() override;
  const CameraRig& rig() const override { return inner_.rig(); }
  const ImuCalibration& imu_calibration() const override { return inner_.imu_calibration(); }

 private:
  SensorStream& inner_;
  DepthSensorModel model_;
  std::vector<cv::Mat> inside_;  // CV_8U per camera: within the sensor's field of view
  uint64_t frames_ = 0;
};

// The depth source `rendered` (an oracle for the depth hook): every range scaled by 1 + bias_rel,
// Gaussian noise of sigma_rel times the range, `dropout` of the pixels without a range.
struct RenderedDepthError {
  double bias_rel = 0.0, sigma_rel = 0.0, dropout = 0.0;
  bool exact() const { return bias_rel == 0.0 && sigma_rel == 0.0 && dropout == 0.0; }
};
DepthSensorModel RenderedDepthModel(const RenderedDepthError& e, uint64_t seed);

cv::Mat ApplyDepthSensor(const cv::Mat& range, const cv::Mat& inside, const DepthSensorModel& m,
                         uint64_t seed);

}  // namespace mfvins::sim
