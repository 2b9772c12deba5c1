#pragma once
// A top view (x-y) of an estimated trajectory against ground truth, the estimate mapped
// into the ground-truth frame by an alignment (as the paper's trajectory figures show them).

#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "mfvins/eval/trajectory_eval.h"

namespace mfvins {

// Ground truth in black, the aligned estimate in red, start marked; a metre scale bar and
// `title` at the top.
cv::Mat DrawTrajectoryPlot(const std::vector<StampedPose>& est, const std::vector<StampedPose>& gt,
                           const Alignment& alignment, const std::string& title, int size = 800);

}  // namespace mfvins
