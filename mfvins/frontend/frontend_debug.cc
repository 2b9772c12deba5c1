#include "mfvins/frontend/frontend_debug.h"

#include <map>
#include <opencv2/imgproc.hpp>

namespace mfvins {

cv::Mat DrawFrontendMosaic(const std::vector<cv::Mat>& images, const FeatureFrame& frame,
                           const std::vector<std::string>& labels) {
  if (images.empty()) return cv::Mat();
  int w = 0, h = 0;
  for (const cv::Mat& im : images) {
    w = std::max(w, im.cols);
    h = std::max(h, im.rows);
  }
  const int cols = images.size() > 1 ? 2 : 1, rows = static_cast<int>((images.size() + 1) / 2);
  cv::Mat mosaic(rows * h, cols * w, CV_8UC3, cv::Scalar(0, 0, 0));
  const cv::Scalar blue(255, 0, 0), red(0, 0, 255), green(0, 255, 0);
  for (size_t c = 0; c < images.size(); ++c) {
    if (images[c].empty()) continue;
    cv::Mat tile = mosaic(cv::Rect(static_cast<int>(c % 2) * w, static_cast<int>(c / 2) * h,
                                   images[c].cols, images[c].rows));
    cv::Mat gray = ToGray8(images[c]);
    cv::cvtColor(gray, tile, cv::COLOR_GRAY2BGR);
    if (c < frame.cameras.size()) {
      const CameraFrontendDebug& d = frame.cameras[c];
      auto pt = [](const Vec2& p) {
        return cv::Point(static_cast<int>(std::lround(p.x())),
                         static_cast<int>(std::lround(p.y())));
      };
      for (size_t i = 0; i < d.tracked.size(); ++i) {
        if (i < d.predicted.size()) {
          cv::line(tile, pt(d.predicted[i]), pt(d.tracked[i]), green, 1, cv::LINE_AA);
          cv::circle(tile, pt(d.predicted[i]), 2, green, -1, cv::LINE_AA);
        }
        cv::circle(tile, pt(d.tracked[i]), 3, red, 1, cv::LINE_AA);
      }
      for (const Vec2& p : d.detected) cv::circle(tile, pt(p), 3, blue, 1, cv::LINE_AA);
      char text[160];
      std::snprintf(text, sizeof(text),
                    "%s  tracked %zu  new %zu  det %.2f ms  fb-%d tau-%d ransac-%d",
                    c < labels.size() ? labels[c].c_str() : ("cam" + std::to_string(c)).c_str(),
                    d.tracked.size(), d.detected.size(), d.detection_ms, d.rejected_fb,
                    d.rejected_tau, d.rejected_ransac);
      cv::putText(tile, text, cv::Point(6, 18), cv::FONT_HERSHEY_SIMPLEX, 0.45,
                  cv::Scalar(0, 255, 255), 1, cv::LINE_AA);
    }
  }
  // Cross-camera matches in magenta: a marker on the match in the other camera and a thin
  // line from the feature in its own camera, across the tiles.
  const cv::Scalar magenta(255, 0, 255);
  std::map<uint64_t, std::pair<int, Vec2>> own;  // feature id -> camera, pixel
  for (const FeatureObservation& o : frame.features) own[o.id] = {o.camera, o.px};
  auto origin = [&](int c) { return Vec2((c % 2) * w, (c / 2) * h); };
  std::vector<int> matched_in(images.size(), 0);
  for (const CrossObservation& x : frame.cross) {
    if (x.camera < 0 || x.camera >= static_cast<int>(images.size())) continue;
    const Vec2 q = origin(x.camera) + x.px;
    const cv::Point pq(static_cast<int>(std::lround(q.x())), static_cast<int>(std::lround(q.y())));
    cv::drawMarker(mosaic, pq, magenta, cv::MARKER_DIAMOND, 7, 1, cv::LINE_AA);
    ++matched_in[x.camera];
    const auto it = own.find(x.id);
    if (it == own.end() || it->second.first >= static_cast<int>(images.size())) continue;
    const Vec2 p = origin(it->second.first) + it->second.second;
    cv::line(mosaic,
             cv::Point(static_cast<int>(std::lround(p.x())), static_cast<int>(std::lround(p.y()))),
             pq, magenta, 1, cv::LINE_AA);
  }
  if (!frame.cross.empty()) {
    for (size_t c = 0; c < images.size(); ++c) {
      const Vec2 o = origin(static_cast<int>(c));
      cv::putText(mosaic, "cross-camera matches here: " + std::to_string(matched_in[c]),
                  cv::Point(static_cast<int>(o.x()) + 6, static_cast<int>(o.y()) + 36),
                  cv::FONT_HERSHEY_SIMPLEX, 0.45, magenta, 1, cv::LINE_AA);
    }
  }
  return mosaic;
}

}  // namespace mfvins
