#pragma once
// The renderer's rig from a Kalibr camchain: each calibrated KB4 camera becomes the true
// lens it was calibrated from (TrueFisheyeLens), mounted at T_b_c. And a mosaic for people:
// the four cameras 2x2 on the left, their range images 2x2 (colour-mapped) on the right.

#include <opencv2/core.hpp>
#include <vector>

#include "mfvins/io/kalibr_yaml.h"
#include "renderer/renderer.h"

namespace mfvins::render {

std::vector<RigCamera> MakeRenderRig(const CameraRig& rig, const TrueLensOptions& lens = {});

// BGR mosaic; `labels` names the tiles (camera names) when given.
cv::Mat MakeMosaic(const std::vector<CameraFrame>& frames, const std::vector<std::string>& labels,
                   float max_range_m = 20.0f);

}  // namespace mfvins::render
