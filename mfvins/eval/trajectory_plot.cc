#include "mfvins/eval/trajectory_plot.h"

#include <cmath>
#include <opencv2/imgproc.hpp>

namespace mfvins {

cv::Mat DrawTrajectoryPlot(const std::vector<StampedPose>& est, const std::vector<StampedPose>& gt,
                           const Alignment& alignment, const std::string& title, int size) {
  cv::Mat img(size, size, CV_8UC3, cv::Scalar(255, 255, 255));
  std::vector<Vec2> g, e;
  for (const auto& p : gt) g.push_back(p.T_w_b.translation().head<2>());
  for (const auto& p : est) e.push_back(alignment.Apply(p.T_w_b.translation()).head<2>());
  Vec2 lo(1e18, 1e18), hi(-1e18, -1e18);
  for (const auto* v : {&g, &e}) {
    for (const Vec2& p : *v) {
      lo = lo.cwiseMin(p);
      hi = hi.cwiseMax(p);
    }
  }
  if (g.empty() && e.empty()) return img;
  const double margin = 50.0;
  const double span = std::max({hi.x() - lo.x(), hi.y() - lo.y(), 1.0});
  const double s = (size - 2 * margin) / span;
  const Vec2 mid = 0.5 * (lo + hi);
  auto px = [&](const Vec2& p) {
    return cv::Point(static_cast<int>(size / 2 + (p.x() - mid.x()) * s),
                     static_cast<int>(size / 2 - (p.y() - mid.y()) * s));
  };
  auto polyline = [&](const std::vector<Vec2>& v, const cv::Scalar& color, int width) {
    for (size_t i = 1; i < v.size(); ++i)
      cv::line(img, px(v[i - 1]), px(v[i]), color, width, cv::LINE_AA);
  };
  polyline(g, cv::Scalar(0, 0, 0), 2);
  polyline(e, cv::Scalar(0, 0, 220), 2);
  if (!g.empty()) cv::circle(img, px(g.front()), 6, cv::Scalar(0, 160, 0), -1, cv::LINE_AA);
  // Scale bar: the largest power of ten (or 2, 5 times it) under a fifth of the view.
  double bar = std::pow(10.0, std::floor(std::log10(span / 5)));
  if (bar * 5 <= span / 5)
    bar *= 5;
  else if (bar * 2 <= span / 5)
    bar *= 2;
  const cv::Point b0(static_cast<int>(margin), size - 20);
  cv::line(img, b0, b0 + cv::Point(static_cast<int>(bar * s), 0), cv::Scalar(0, 0, 0), 2);
  char label[32];
  std::snprintf(label, sizeof(label), "%g m", bar);
  cv::putText(img, label, b0 + cv::Point(static_cast<int>(bar * s) + 8, 5),
              cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  cv::putText(img, title, cv::Point(15, 25), cv::FONT_HERSHEY_SIMPLEX, 0.55, cv::Scalar(0, 0, 0), 1,
              cv::LINE_AA);
  cv::putText(img, "ground truth", cv::Point(size - 190, 25), cv::FONT_HERSHEY_SIMPLEX, 0.5,
              cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  cv::putText(img, "estimate", cv::Point(size - 190, 45), cv::FONT_HERSHEY_SIMPLEX, 0.5,
              cv::Scalar(0, 0, 220), 1, cv::LINE_AA);
  return img;
}

}  // namespace mfvins
