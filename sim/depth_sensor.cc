#include "sim/depth_sensor.h"

#include <cmath>
#include <limits>
#include <random>

namespace mfvins::sim {

cv::Mat ApplyDepthSensor(const cv::Mat& range, const cv::Mat& inside, const DepthSensorModel& m,
                         uint64_t seed) {
  cv::Mat out(range.size(), CV_32F, cv::Scalar(0));
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> n01(0.0, 1.0);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  for (int v = 0; v < range.rows; ++v) {
    for (int u = 0; u < range.cols; ++u) {
      if (!inside.empty() && inside.at<uint8_t>(v, u) == 0) continue;
      const double r = range.at<float>(v, u);
      if (!(r >= m.min_range && r <= m.max_range)) continue;
      if (u01(rng) < m.dropout) continue;
      const double sigma = m.k * r * r + m.sigma_rel * r;
      out.at<float>(v, u) =
          static_cast<float>(std::max(m.min_range, r * (1.0 + m.bias_rel) + sigma * n01(rng)));
    }
  }
  return out;
}

DepthSensorModel RenderedDepthModel(const RenderedDepthError& e, uint64_t seed) {
  DepthSensorModel m;
  m.min_range = 1e-3;
  m.max_range = std::numeric_limits<double>::infinity();
  m.k = 0.0;
  m.fov_deg = 360.0;  // every pixel the lens sees
  m.dropout = e.dropout;
  m.bias_rel = e.bias_rel;
  m.sigma_rel = e.sigma_rel;
  m.seed = seed;
  return m;
}

DepthSensorStream::DepthSensorStream(SensorStream& inner, const DepthSensorModel& model)
    : inner_(inner), model_(model) {
  const double half = 0.5 * model.fov_deg * M_PI / 180.0;
  for (const CameraCalibration& c : inner.rig().cameras) {
    const auto cam = MakeCameraModel(c);
    cv::Mat in(c.height, c.width, CV_8U, cv::Scalar(0));
    for (int v = 0; v < c.height; ++v)
      for (int u = 0; u < c.width; ++u) {
        const auto f = cam->Unproject(Vec2(u, v));
        if (f && IncidenceAngle(*f) <= half) in.at<uint8_t>(v, u) = 255;
      }
    inside_.push_back(in);
  }
}

std::optional<SensorEvent> DepthSensorStream::Next() {
  std::optional<SensorEvent> e = inner_.Next();
  if (!e || e->type != SensorEvent::Type::kFrame) return e;
  ++frames_;
  for (size_t i = 0; i < e->frame.depth.size(); ++i) {
    if (e->frame.depth[i].empty()) continue;
    e->frame.depth[i] =
        ApplyDepthSensor(e->frame.depth[i], i < inside_.size() ? inside_[i] : cv::Mat(), model_,
                         model_.seed * 1000003u + frames_ * 16u + i);
  }
  return e;
}

}  // namespace mfvins::sim
