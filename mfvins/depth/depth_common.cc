// The parts of learned depth that need no Torch: inputs, targets and error figures.
#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "mfvins/depth/depth_network.h"

namespace mfvins::depth {

DepthInputMaker::DepthInputMaker(const CameraModel& camera, const DepthNetworkOptions& options)
    : width_(options.input_width), height_(options.input_height) {
  bearings_ = cv::Mat(height_, width_, CV_32FC3, cv::Scalar::all(0));
  input_valid_ = cv::Mat(height_, width_, CV_8U, cv::Scalar(0));
  const double sx = double(camera.width()) / width_, sy = double(camera.height()) / height_;
  for (int v = 0; v < height_; ++v) {
    for (int u = 0; u < width_; ++u) {
      // The centre of the input pixel in the camera image.
      const Vec2 px((u + 0.5) * sx - 0.5, (v + 0.5) * sy - 0.5);
      const std::optional<Vec3> f = camera.Unproject(px);
      if (!f) continue;
      bearings_.at<cv::Vec3f>(v, u) = cv::Vec3f(float(f->x()), float(f->y()), float(f->z()));
      input_valid_.at<uint8_t>(v, u) = 255;
    }
  }
  cv::resize(input_valid_, output_valid_, cv::Size(width_ / 2, height_ / 2), 0, 0,
             cv::INTER_NEAREST);
}

cv::Mat DepthInputMaker::Make(const cv::Mat& gray) const {
  cv::Mat g;
  cv::resize(gray, g, cv::Size(width_, height_), 0, 0, cv::INTER_AREA);
  g.convertTo(g, CV_32F);
  cv::Scalar mean, stddev;
  cv::meanStdDev(g, mean, stddev, input_valid_);
  g = (g - mean[0]) / (stddev[0] + 1.0);
  g.setTo(0.0f, input_valid_ == 0);
  std::vector<cv::Mat> ch;
  cv::split(bearings_, ch);
  ch.insert(ch.begin(), g);
  cv::Mat out;
  cv::merge(ch, out);
  return out;
}

cv::Mat MakeSparseTarget(const CameraModel& camera, const std::vector<Vec3>& points_c,
                         int out_width, int out_height, double min_range, double max_range) {
  // Per cell, every point that lands in it (log range), and its nearest.
  const double sx = double(out_width) / camera.width(), sy = double(out_height) / camera.height();
  std::vector<std::vector<float>> cells(static_cast<size_t>(out_width) * out_height);
  cv::Mat nearest(out_height, out_width, CV_32F, cv::Scalar(0));
  for (const Vec3& p : points_c) {
    const double r = p.norm();
    if (!(r >= min_range && r <= max_range)) continue;
    const std::optional<Vec2> px = camera.Project(p);
    if (!px || !camera.IsInImage(*px)) continue;
    const int u = static_cast<int>((px->x() + 0.5) * sx),
              v = static_cast<int>((px->y() + 0.5) * sy);
    if (u < 0 || v < 0 || u >= out_width || v >= out_height) continue;
    cells[static_cast<size_t>(v) * out_width + u].push_back(static_cast<float>(r));
    float& cell = nearest.at<float>(v, u);
    if (cell == 0.0f || r < cell) cell = static_cast<float>(r);
  }
  // The cell's front surface: its points within kFrontBand of the nearest (a farther surface
  // seen past an edge inside the cell is left out), averaged in log range. The nearest alone
  // is short wherever the range changes across the cell (a grazing floor: 2.7 % short on
  // garage 915); the front surface's mean samples the cell as the image does.
  constexpr float kFrontBand = 1.25f;
  cv::Mat front(out_height, out_width, CV_32F, cv::Scalar(0));
  for (int v = 0; v < out_height; ++v) {
    for (int u = 0; u < out_width; ++u) {
      const float r0 = nearest.at<float>(v, u);
      if (r0 == 0.0f) continue;
      double sum = 0.0;
      int n = 0;
      for (float r : cells[static_cast<size_t>(v) * out_width + u]) {
        if (r > kFrontBand * r0) continue;
        sum += std::log(r);
        ++n;
      }
      front.at<float>(v, u) = static_cast<float>(std::exp(sum / n));
    }
  }
  cv::Mat target = front.clone();
  for (int v = 0; v < out_height; ++v) {
    for (int u = 0; u < out_width; ++u) {
      const float r = nearest.at<float>(v, u);
      if (r == 0.0f) continue;
      for (int du = -1; du <= 1; du += 2) {
        const int n = u + du;
        if (n < 0 || n >= out_width) continue;
        const float rn = nearest.at<float>(v, n);
        if (rn > 0.0f && rn < 0.8f * r) target.at<float>(v, u) = 0.0f;
      }
    }
  }
  return target;
}

DepthErrors CompareDepth(const cv::Mat& predicted, const cv::Mat& truth, double max_range,
                         const cv::Mat& mask, double min_range) {
  DepthErrors e;
  if (predicted.size() != truth.size() || predicted.type() != CV_32F || truth.type() != CV_32F)
    return e;
  double abs_rel = 0, sq_rel = 0, sq = 0, log_sq = 0, log_sum = 0;
  size_t good = 0;
  for (int v = 0; v < truth.rows; ++v) {
    for (int u = 0; u < truth.cols; ++u) {
      if (!mask.empty() && mask.at<uint8_t>(v, u) == 0) continue;
      const double t = truth.at<float>(v, u), d = predicted.at<float>(v, u);
      if (!(t > 0 && t > min_range && t <= max_range && d > 0 && std::isfinite(d))) continue;
      abs_rel += std::abs(d - t) / t;
      sq_rel += (d - t) * (d - t) / t;
      sq += (d - t) * (d - t);
      log_sq += std::pow(std::log(d) - std::log(t), 2);
      log_sum += std::log(d) - std::log(t);
      if (std::max(d / t, t / d) < 1.25) ++good;
      ++e.pixels;
    }
  }
  if (e.pixels == 0) return e;
  const double n = static_cast<double>(e.pixels);
  e.abs_rel = abs_rel / n;
  e.sq_rel = sq_rel / n;
  e.rmse = std::sqrt(sq / n);
  e.log_rmse = std::sqrt(log_sq / n);
  e.log_bias = log_sum / n;
  e.delta1 = good / n;
  return e;
}

}  // namespace mfvins::depth
