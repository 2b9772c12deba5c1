#include "mfvins/loop/brief.h"

#include <cmath>
#include <opencv2/imgproc.hpp>
#include <random>

namespace mfvins {
namespace {

// A standard normal from two 32-bit draws (Box-Muller written out: std::normal_distribution
// differs between standard libraries, and the pattern must not).
double Normal(std::mt19937& rng) {
  const double u1 = (rng() + 1.0) / 4294967297.0, u2 = rng() / 4294967296.0;
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * M_PI * u2);
}

int8_t Clip(double v) {
  const double h = BriefExtractor::kHalfPatch;
  return static_cast<int8_t>(std::lround(std::clamp(v, -h, h)));
}

}  // namespace

BriefExtractor::BriefExtractor() {
  std::mt19937 rng(0x6b726965);  // fixed: the vocabulary file depends on this pattern
  const double sigma = (2 * kHalfPatch + 1) / 5.0;
  for (Pair& p : pattern_) {
    do {
      p = {Clip(sigma * Normal(rng)), Clip(sigma * Normal(rng)), Clip(sigma * Normal(rng)),
           Clip(sigma * Normal(rng))};
    } while (p.x0 == p.x1 && p.y0 == p.y1);
  }
}

cv::Mat BriefExtractor::Prepare(const cv::Mat& image) const {
  cv::Mat gray = image;
  if (gray.channels() == 3) cv::cvtColor(gray, gray, cv::COLOR_BGR2GRAY);
  if (gray.depth() == CV_16U) gray.convertTo(gray, CV_8U, 1.0 / 256.0);
  cv::Mat smooth;
  cv::GaussianBlur(gray, smooth, cv::Size(9, 9), 2.0, 2.0, cv::BORDER_REFLECT_101);
  return smooth;
}

std::vector<Descriptor> BriefExtractor::Describe(const cv::Mat& img, const std::vector<Vec2>& px,
                                                 std::vector<bool>* valid) const {
  std::vector<Descriptor> out(px.size(), Descriptor{0, 0, 0, 0});
  valid->assign(px.size(), false);
  if (img.empty() || img.type() != CV_8U) return out;
  for (size_t i = 0; i < px.size(); ++i) {
    if (!px[i].allFinite()) continue;
    const int x = static_cast<int>(std::lround(px[i].x())),
              y = static_cast<int>(std::lround(px[i].y()));
    if (x < kHalfPatch || y < kHalfPatch || x >= img.cols - kHalfPatch ||
        y >= img.rows - kHalfPatch)
      continue;
    Descriptor& d = out[i];
    for (int b = 0; b < 256; ++b) {
      const Pair& p = pattern_[b];
      if (img.at<uint8_t>(y + p.y0, x + p.x0) < img.at<uint8_t>(y + p.y1, x + p.x1))
        d[b >> 6] |= uint64_t{1} << (b & 63);
    }
    (*valid)[i] = true;
  }
  return out;
}

}  // namespace mfvins
