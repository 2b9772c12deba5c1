#pragma once
// The depth source of MFVINS(D): the network run on every camera's image, its output
// brought back to the camera's resolution as a range map [m] (CV_32F, 0 outside the lens),
// the form the estimator's depth hook takes from any depth source.

#include <memory>
#include <vector>

#include "mfvins/depth/depth_network.h"
#include "mfvins/io/kalibr_yaml.h"

namespace mfvins::depth {

class LearnedDepth {
 public:
  // cameras: the lens model of every camera that will be asked for (copied).
  LearnedDepth(DepthNetwork network, const std::vector<const CameraModel*>& cameras);
  // Every camera of a rig, in its order.
  LearnedDepth(DepthNetwork network, const CameraRig& rig);

  // One range map per image (an empty Mat for an empty image), all cameras in one batch.
  // With `sigma_rel`, also each pixel's relative standard deviation of its range, at the same
  // resolution (empty Mats when the network has no uncertainty output).
  std::vector<cv::Mat> Infer(const std::vector<cv::Mat>& images,
                             std::vector<cv::Mat>* sigma_rel = nullptr);
  // The network says how uncertain each range is.
  bool has_uncertainty() const { return network_.options().uncertainty; }

  const DepthNetwork& network() const { return network_; }
  // Mean milliseconds per camera image over every call so far.
  double ms_per_camera() const { return images_ ? total_ms_ / images_ : 0.0; }
  size_t images() const { return images_; }

 private:
  void AddCameras(const std::vector<const CameraModel*>& cameras);

  DepthNetwork network_;
  std::vector<std::unique_ptr<CameraModel>> cameras_;
  std::vector<DepthInputMaker> makers_;
  std::vector<cv::Mat> valid_;  // CV_8U at camera resolution
  double total_ms_ = 0.0;
  size_t images_ = 0;
};

}  // namespace mfvins::depth
