#pragma once
// Learned fisheye depth (paper section 4.1.4, MFVINS(D)): a small encoder-decoder that maps
// one fisheye image to a dense inverse-depth map, trained on LiDAR points projected through
// the lens model pi_l, so the targets carry the distortion.
//
// Input (CV_32FC4 at input resolution): the gray image normalized by its own mean and spread,
// and the unit bearing (x, y, z) of every pixel from the camera model, which tells the network
// where each pixel looks (the elevation of a 183 deg lens varies across the image). Output: the
// inverse range along the ray, 1/max_range..1/min_range by a sigmoid, at half the input
// resolution. The training loss is the masked L1 of log range on the sparse targets plus a
// small edge-aware smoothness term on log inverse range.
//
// LibTorch (Debian's libtorch-dev, CPU) does the work; this header hides it, so users of the
// network compile without Torch. Built without Torch, every constructor throws one line.

#include <cstdint>
#include <memory>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "mfvins/camera/camera_model.h"

namespace mfvins::depth {

// The network's geometry; stored in the model file beside the weights.
struct DepthNetworkOptions {
  int input_width = 160, input_height = 96;  // the 640x360 image is resized to this
  int channels = 16;                         // first level; x1, x2, x4, x6 down the encoder
  double min_range = 0.3, max_range = 60.0;  // [m] the span of the output
  double smoothness = 0.02;                  // weight of the smoothness term in the loss
  // A second output: each pixel's uncertainty, the scale b of a Laplace distribution of its
  // log range, trained with that distribution's negative log-likelihood |e| / b + log b in place
  // of the plain L1 (e the log-range error). The data term's minimizer per pixel is still the
  // median, so the range stays as the L1 trains it; b learns where the network errs (edges,
  // far or textureless surfaces). A model file without it (version 1) loads with false.
  bool uncertainty = false;
};

// Photometric augmentation of the training images, drawn per image and step (the inputs are
// already normalized by their own mean and spread, so a plain gain or offset changes nothing):
// a contrast change, a clip at the top (a saturated lamp), Gaussian read noise, and a blur
// (motion or defocus).
struct DepthAugmentation {
  bool enabled = false;
  double gain_min = 0.7, gain_max = 1.3;  // of the normalized image
  double clip_min = 1.5, clip_max = 4.0;  // then clipped above, uniform in [clip_min, clip_max]
  double noise_max = 0.1;                 // sigma, uniform in [0, noise_max], of the spread
  double blur_probability = 0.3;          // a 3 x 3 box blur
};

// A training sample: the network input and a sparse range target [m] at output resolution
// (CV_32F, 0 = no target).
struct DepthSample {
  cv::Mat input;
  cv::Mat target;
};

// True when this build has LibTorch (learned depth available).
bool HaveTorch();

class DepthNetwork {
 public:
  explicit DepthNetwork(const DepthNetworkOptions& options = {}, uint64_t seed = 1);
  ~DepthNetwork();
  DepthNetwork(DepthNetwork&&) noexcept;
  DepthNetwork& operator=(DepthNetwork&&) noexcept;

  // Model file: a Torch archive with the weights and the options. Load throws
  // std::runtime_error with one line naming the file when it is missing or not a model.
  static DepthNetwork Load(const std::string& path);
  void Save(const std::string& path) const;

  const DepthNetworkOptions& options() const;
  int output_width() const { return options().input_width / 2; }
  int output_height() const { return options().input_height / 2; }
  int64_t parameter_count() const;
  // Threads Torch may use for one call (intra-op parallelism).
  static void SetThreads(int threads);

  // Range maps [m] (CV_32F, output resolution), one per input (CV_32FC4, input resolution).
  // With `sigma_rel`, also each pixel's relative standard deviation of the range (sqrt(2) b,
  // the Laplace scale of log range; CV_32F, output resolution), or empty Mats when the model
  // has no uncertainty output.
  std::vector<cv::Mat> Predict(const std::vector<cv::Mat>& inputs,
                               std::vector<cv::Mat>* sigma_rel = nullptr) const;
  // Mean loss over a batch, without a step.
  double Loss(const std::vector<const DepthSample*>& batch) const;
  // One Adam step on the batch; returns the batch's loss before the step. Random horizontal
  // flips (image and target together; the bearing channels are left-right symmetric for a
  // centred lens) when `flip` is set.
  double TrainStep(const std::vector<const DepthSample*>& batch, double learning_rate,
                   bool flip = true, const DepthAugmentation& augmentation = {});

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Builds network inputs for one camera: its bearing channels are computed once.
class DepthInputMaker {
 public:
  DepthInputMaker(const CameraModel& camera, const DepthNetworkOptions& options);
  // gray: CV_8U at the camera's resolution (or any size). Returns CV_32FC4.
  cv::Mat Make(const cv::Mat& gray) const;
  // CV_8U, 255 where the lens has a ray (at output resolution).
  const cv::Mat& output_valid() const { return output_valid_; }

 private:
  cv::Mat bearings_;      // CV_32FC3 at input resolution, 0 outside the lens
  cv::Mat input_valid_;   // CV_8U at input resolution
  cv::Mat output_valid_;  // CV_8U at output resolution
  int width_, height_;
};

// Sparse range target at output resolution from 3D points in the camera frame (LiDAR points
// moved into the camera), projected through the camera model: per cell the mean log range of
// its front surface (its points within 25 % of its nearest), then a cell is dropped when a
// horizontal neighbour's nearest point is more than 20 % nearer (a background point seen past
// a foreground edge from the LiDAR's viewpoint).
cv::Mat MakeSparseTarget(const CameraModel& camera, const std::vector<Vec3>& points_c,
                         int out_width, int out_height, double min_range, double max_range);

// Errors of a range map against the truth over pixels where both are in (0, max_range] and
// `mask` (optional, CV_8U) is set. Both CV_32F of the same size.
struct DepthErrors {
  double abs_rel = 0.0;   // mean |d - d*| / d*
  double sq_rel = 0.0;    // mean (d - d*)^2 / d*
  double rmse = 0.0;      // [m]
  double log_rmse = 0.0;  // of log range
  double log_bias = 0.0;  // mean log(d / d*): > 0 when the prediction is too far
  double delta1 = 0.0;    // share with max(d/d*, d*/d) < 1.25
  size_t pixels = 0;
};
// Over the pixels whose truth lies in (min_range, max_range] [m] (and where mask != 0).
DepthErrors CompareDepth(const cv::Mat& predicted, const cv::Mat& truth, double max_range,
                         const cv::Mat& mask = cv::Mat(), double min_range = 0.0);

}  // namespace mfvins::depth
