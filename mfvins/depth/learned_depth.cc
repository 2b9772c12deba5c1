#include "mfvins/depth/learned_depth.h"

#include <chrono>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

namespace mfvins::depth {

LearnedDepth::LearnedDepth(DepthNetwork network, const std::vector<const CameraModel*>& cameras)
    : network_(std::move(network)) {
  AddCameras(cameras);
}

void LearnedDepth::AddCameras(const std::vector<const CameraModel*>& cameras) {
  for (const CameraModel* c : cameras) {
    if (!c) throw std::invalid_argument("LearnedDepth: null camera model");
    cameras_.push_back(c->Clone());
    makers_.emplace_back(*c, network_.options());
    cv::Mat valid(c->height(), c->width(), CV_8U, cv::Scalar(0));
    for (int v = 0; v < c->height(); ++v)
      for (int u = 0; u < c->width(); ++u)
        if (c->Unproject(Vec2(u, v))) valid.at<uint8_t>(v, u) = 255;
    valid_.push_back(valid);
  }
}

LearnedDepth::LearnedDepth(DepthNetwork network, const CameraRig& rig)
    : network_(std::move(network)) {
  std::vector<std::unique_ptr<CameraModel>> models;
  std::vector<const CameraModel*> ptrs;
  for (const CameraCalibration& c : rig.cameras) {
    models.push_back(MakeCameraModel(c, "camera " + c.label));
    ptrs.push_back(models.back().get());
  }
  AddCameras(ptrs);
}

std::vector<cv::Mat> LearnedDepth::Infer(const std::vector<cv::Mat>& images,
                                         std::vector<cv::Mat>* sigma_rel) {
  if (images.size() > makers_.size())
    throw std::invalid_argument("LearnedDepth::Infer: more images than cameras");
  const auto t0 = std::chrono::steady_clock::now();
  std::vector<cv::Mat> inputs;
  std::vector<size_t> which;
  for (size_t i = 0; i < images.size(); ++i) {
    if (images[i].empty()) continue;
    inputs.push_back(makers_[i].Make(images[i]));
    which.push_back(i);
  }
  std::vector<cv::Mat> sigmas;
  const std::vector<cv::Mat> ranges = network_.Predict(inputs, sigma_rel ? &sigmas : nullptr);
  std::vector<cv::Mat> out(images.size());
  if (sigma_rel) sigma_rel->assign(images.size(), cv::Mat());
  for (size_t k = 0; k < which.size(); ++k) {
    const size_t i = which[k];
    // Interpolate inverse range (smooth across the image), then invert.
    cv::Mat inv = 1.0 / ranges[k], full;
    cv::resize(inv, full, cv::Size(cameras_[i]->width(), cameras_[i]->height()), 0, 0,
               cv::INTER_LINEAR);
    cv::Mat range = 1.0 / full;
    range.setTo(0.0f, valid_[i] == 0);
    out[i] = range;
    if (sigma_rel && !sigmas[k].empty()) {
      cv::Mat s;
      cv::resize(sigmas[k], s, range.size(), 0, 0, cv::INTER_LINEAR);
      s.setTo(0.0f, valid_[i] == 0);
      (*sigma_rel)[i] = s;
    }
  }
  total_ms_ +=
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  images_ += which.size();
  return out;
}

}  // namespace mfvins::depth
