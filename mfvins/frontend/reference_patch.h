#pragma once
// A track's reference patch and the affine Lucas-Kanade that finds it again in a later image
// (after Shi and Tomasi's "Good features to track": translation from frame to frame, an affine
// warp against the first appearance to keep a feature from drifting).
//
// The patch is cut once, at the pixel where the track was born (or last re-referenced), with
// its gradients and the inverse-compositional Gauss-Newton matrix, so each later frame costs
// one image sample per patch pixel and iteration. The warp maps a patch offset x (pixels, on
// a (2h+1)^2 grid centred on the reference pixel) to c + A x in the new image. Each
// iteration the new image's samples are brought to the patch's mean and contrast (the light's
// flicker and the auto exposure change both), and pixels are weighted by a Gaussian of half
// the patch's radius, so the corner itself counts most and a background edge at the rim least.
#include <Eigen/Core>
#include <memory>
#include <opencv2/core.hpp>
#include <vector>

#include "mfvins/geometry/so3.h"

namespace mfvins {

using Mat2 = Eigen::Matrix2d;

struct ReferencePatch {
  Vec2 px = Vec2::Zero();  // where it was cut
  int half = 7;
  std::vector<float> value, weight;                   // (2h+1)^2, row-major
  std::vector<Eigen::Matrix<double, 6, 1>> steepest;  // weighted steepest-descent rows
  // Their sum, and their sum weighted by `value` (each fit iteration then takes one pass).
  Eigen::Matrix<double, 6, 1> steepest_sum, steepest_value;
  Eigen::Matrix<double, 6, 6> H_inv;
  double weight_sum = 0.0;
  double mean = 0.0, contrast = 0.0;  // weighted mean and standard deviation of `value`
};

// Cuts the patch around `px` of an 8-bit image. Null when it does not fit inside the image
// (with a pixel to spare for the gradients) or has too little texture for the affine fit.
// for_fit false: values and weights only, for WarpedZncc (no gradients, no FitAffine).
std::shared_ptr<const ReferencePatch> CutReferencePatch(const cv::Mat& image, const Vec2& px,
                                                        int half, bool for_fit = true);

struct AffineFit {
  bool converged = false;
  Vec2 px = Vec2::Zero();  // c: where the reference pixel lies in the new image
  Mat2 A = Mat2::Identity();
  double zncc = 0.0;  // weighted, between the patch and the warped image, at the end
  int iterations = 0;
};

// Gauss-Newton from c0, A0 (the frame-to-frame position and the last warp). Stops when a step
// moves c by less than 0.01 px, after max_iterations, or when the warp leaves the image or
// degenerates (a singular value of A outside [0.5, 2]); converged is false for the last two.
AffineFit FitAffine(const ReferencePatch& ref, const cv::Mat& image, const Vec2& c0, const Mat2& A0,
                    int max_iterations = 10);

// The weighted ZNCC between the patch and the image warped by (c, A); -1 when the warped patch
// leaves the image (or has no contrast).
double WarpedZncc(const ReferencePatch& ref, const cv::Mat& image, const Vec2& c, const Mat2& A);

}  // namespace mfvins
