// The affine reference fit on images whose warp is known: a smooth random texture, seen again
// through a known affine warp with a gain and an offset, is found to a few hundredths of a
// pixel, where translation-only LK from the same start is off by tenths; a different texture
// does not fit; a flat patch cannot be cut.
#include "mfvins/frontend/reference_patch.h"

#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>
#include <opencv2/video/tracking.hpp>
#include <random>

namespace mfvins {
namespace {

cv::Mat Texture(uint64_t seed) {
  cv::Mat noise(240, 320, CV_32F);
  cv::RNG rng(seed);
  rng.fill(noise, cv::RNG::UNIFORM, 0.0, 255.0);
  cv::GaussianBlur(noise, noise, cv::Size(0, 0), 2.0);
  cv::normalize(noise, noise, 20, 235, cv::NORM_MINMAX);
  return noise;
}

// `tex` seen through u' = c + A (u - c0), with gain and offset, rounded to 8 bits.
cv::Mat Warped(const cv::Mat& tex, const Vec2& c0, const Vec2& c, const Mat2& A, double gain,
               double offset) {
  const Mat2 Ai = A.inverse();
  cv::Mat map_x(tex.size(), CV_32F), map_y(tex.size(), CV_32F);
  for (int v = 0; v < tex.rows; ++v)
    for (int u = 0; u < tex.cols; ++u) {
      const Vec2 src = c0 + Ai * (Vec2(u, v) - c);
      map_x.at<float>(v, u) = static_cast<float>(src.x());
      map_y.at<float>(v, u) = static_cast<float>(src.y());
    }
  cv::Mat out;
  cv::remap(tex, out, map_x, map_y, cv::INTER_CUBIC, cv::BORDER_REFLECT);
  out.convertTo(out, CV_8U, gain, offset);
  return out;
}

TEST(ReferencePatch, AffineFitFindsAWarpedPatchWhereTranslationLkDoesNot) {
  const cv::Mat tex = Texture(7);
  cv::Mat ref8;
  tex.convertTo(ref8, CV_8U);
  const Vec2 c0(160, 120), c(171.3, 114.6);
  Mat2 A;
  A << 1.18, 0.12, -0.08, 0.92;  // 18 % wider, sheared: a view change over a track's life
  const cv::Mat img = Warped(tex, c0, c, A, 0.8, 20.0);
  const auto patch = CutReferencePatch(ref8, c0, 7);
  ASSERT_NE(patch, nullptr);
  const Vec2 start = c + Vec2(0.8, -0.6);  // where frame-to-frame LK might have drifted to
  const AffineFit fit = FitAffine(*patch, img, start, Mat2::Identity(), 30);
  ASSERT_TRUE(fit.converged);
  EXPECT_LT((fit.px - c).norm(), 0.05);
  EXPECT_LT((fit.A - A).norm(), 0.03);
  EXPECT_GT(fit.zncc, 0.98);

  // OpenCV's translation-only LK with the same window, from the same start.
  std::vector<cv::Point2f> from = {cv::Point2f(160, 120)},
                           to = {cv::Point2f(static_cast<float>(start.x()),
                                             static_cast<float>(start.y()))};
  std::vector<uchar> status;
  std::vector<float> err;
  cv::calcOpticalFlowPyrLK(
      ref8, img, from, to, status, err, cv::Size(15, 15), 0,
      cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 30, 0.01),
      cv::OPTFLOW_USE_INITIAL_FLOW);
  const double lk_error = (Vec2(to[0].x, to[0].y) - c).norm();
  EXPECT_GT(lk_error, 3 * (fit.px - c).norm()) << "LK " << lk_error;
}

TEST(ReferencePatch, ConvergesInAFewIterationsUnderImageNoise) {
  const cv::Mat tex = Texture(11);
  cv::Mat ref8;
  tex.convertTo(ref8, CV_8U);
  std::mt19937 rng(3);
  std::normal_distribution<float> noise(0.f, 1.5f);
  cv::Mat img = Warped(tex, Vec2(100, 100), Vec2(102.4, 99.1), Mat2::Identity() * 1.05, 1.0, 0.0);
  for (int v = 0; v < img.rows; ++v)
    for (int u = 0; u < img.cols; ++u)
      img.at<uchar>(v, u) = cv::saturate_cast<uchar>(img.at<uchar>(v, u) + noise(rng));
  int converged = 0;
  for (int y = 60; y <= 180; y += 20)
    for (int x = 60; x <= 260; x += 20) {
      const Vec2 c0(x, y);
      const auto patch = CutReferencePatch(ref8, c0, 7);
      if (!patch) continue;
      const Vec2 truth = Vec2(102.4, 99.1) + 1.05 * (c0 - Vec2(100, 100));
      const AffineFit fit = FitAffine(*patch, img, truth + Vec2(0.3, 0.3), Mat2::Identity());
      if (fit.converged && (fit.px - truth).norm() < 0.1) ++converged;
    }
  EXPECT_GE(converged, 60);  // of 77 patches
}

TEST(ReferencePatch, ADifferentTextureDoesNotFitAndAFlatPatchIsNotCut) {
  cv::Mat a8, b8;
  Texture(1).convertTo(a8, CV_8U);
  Texture(2).convertTo(b8, CV_8U);
  const auto patch = CutReferencePatch(a8, Vec2(160, 120), 7);
  ASSERT_NE(patch, nullptr);
  const AffineFit fit = FitAffine(*patch, b8, Vec2(160, 120), Mat2::Identity());
  EXPECT_FALSE(fit.converged && fit.zncc > 0.8);
  const cv::Mat flat(240, 320, CV_8U, cv::Scalar(128));
  EXPECT_EQ(CutReferencePatch(flat, Vec2(160, 120), 7), nullptr);
  EXPECT_EQ(CutReferencePatch(a8, Vec2(3, 3), 7), nullptr);  // does not fit the image
}

}  // namespace
}  // namespace mfvins
