#pragma once
// Pictures of the frontend for people debugging it: the four cameras 2x2 with the new
// corners in blue, the tracked features in red and where the IMU predicted them in green
// (the paper's figure), a line from each prediction to its tracked position; cross-camera
// matches in magenta, a line from the feature to its match in the other tile. Pure drawing:
// writing files is the caller's business.

#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "mfvins/frontend/feature_tracker.h"

namespace mfvins {

cv::Mat DrawFrontendMosaic(const std::vector<cv::Mat>& images, const FeatureFrame& frame,
                           const std::vector<std::string>& labels = {});

}  // namespace mfvins
