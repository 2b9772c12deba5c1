#include "renderer/render_rig.h"

#include <opencv2/imgproc.hpp>
#include <stdexcept>

#include "mfvins/camera/kannala_brandt.h"

namespace mfvins::render {

std::vector<RigCamera> MakeRenderRig(const CameraRig& rig, const TrueLensOptions& lens) {
  std::vector<RigCamera> out;
  const char* names[] = {"front", "rear", "left", "right"};
  for (size_t i = 0; i < rig.cameras.size(); ++i) {
    const auto model = MakeCameraModel(rig.cameras[i]);
    const auto* kb4 = dynamic_cast<const KannalaBrandt4*>(model.get());
    if (!kb4) {
      throw std::invalid_argument(rig.cameras[i].label +
                                  ": the renderer images fisheye (equidistant) cameras only");
    }
    out.push_back(RigCamera{i < 4 ? names[i] : rig.cameras[i].label, TrueFisheyeLens(*kb4, lens),
                            rig.cameras[i].T_b_c()});
  }
  return out;
}

cv::Mat MakeMosaic(const std::vector<CameraFrame>& frames, const std::vector<std::string>& labels,
                   float max_range_m) {
  if (frames.empty()) return cv::Mat();
  const int w = frames[0].gray.cols, h = frames[0].gray.rows;
  cv::Mat mosaic(2 * h, 4 * w, CV_8UC3, cv::Scalar(0, 0, 0));
  for (size_t i = 0; i < frames.size() && i < 4; ++i) {
    const int col = static_cast<int>(i % 2), row = static_cast<int>(i / 2);
    cv::Mat gray_bgr;
    cv::cvtColor(frames[i].gray, gray_bgr, cv::COLOR_GRAY2BGR);
    gray_bgr.copyTo(mosaic(cv::Rect(col * w, row * h, w, h)));
    // Range as inverse depth through a colour map: near is warm, far is cold.
    cv::Mat inv(h, w, CV_8U, cv::Scalar(0));
    for (int v = 0; v < h; ++v) {
      for (int u = 0; u < w; ++u) {
        const float r = frames[i].range.at<float>(v, u);
        if (r > 0)
          inv.at<unsigned char>(v, u) = static_cast<unsigned char>(std::clamp(
              255.0f * (0.3f / std::max(r, 0.3f)) * (max_range_m > 0 ? 1.0f : 1.0f), 1.0f, 255.0f));
      }
    }
    cv::Mat colored;
    cv::applyColorMap(inv, colored, cv::COLORMAP_TURBO);
    colored.setTo(cv::Scalar(0, 0, 0), frames[i].range <= 0);
    colored.copyTo(mosaic(cv::Rect((2 + col) * w, row * h, w, h)));
    if (i < labels.size()) {
      for (int k : {0, 2}) {
        cv::putText(mosaic, labels[i] + (k ? " range" : ""),
                    cv::Point((k + col) * w + 8, row * h + 22), cv::FONT_HERSHEY_SIMPLEX, 0.6,
                    cv::Scalar(0, 255, 255), 1, cv::LINE_AA);
      }
    }
  }
  return mosaic;
}

}  // namespace mfvins::render
