#include "mfvins/frontend/reference_patch.h"

#include <Eigen/Dense>
#include <Eigen/SVD>
#include <cmath>

namespace mfvins {
namespace {

// Bilinear sample of an 8-bit image; the caller keeps (x, y) within [0, cols-1) x [0, rows-1).
inline double Sample(const cv::Mat& img, double x, double y) {
  const int x0 = static_cast<int>(x), y0 = static_cast<int>(y);
  const double ax = x - x0, ay = y - y0;
  const uchar* r0 = img.ptr<uchar>(y0) + x0;
  const uchar* r1 = img.ptr<uchar>(y0 + 1) + x0;
  return (1 - ay) * ((1 - ax) * r0[0] + ax * r0[1]) + ay * ((1 - ax) * r1[0] + ax * r1[1]);
}

inline bool Inside(const cv::Mat& img, double x, double y, double margin) {
  return x >= margin && y >= margin && x < img.cols - 1 - margin && y < img.rows - 1 - margin;
}

}  // namespace

std::shared_ptr<const ReferencePatch> CutReferencePatch(const cv::Mat& image, const Vec2& px,
                                                        int half, bool for_fit) {
  if (image.type() != CV_8U || half < 1) return nullptr;
  const double reach = half + 1.0;
  if (!Inside(image, px.x() - reach, px.y() - reach, 0) ||
      !Inside(image, px.x() + reach, px.y() + reach, 0))
    return nullptr;
  auto p = std::make_shared<ReferencePatch>();
  p->px = px;
  p->half = half;
  const int n = 2 * half + 1;
  p->value.resize(n * n);
  p->weight.resize(n * n);
  p->steepest.resize(n * n);
  const double s = 0.5 * half;
  std::vector<double> g(n);  // the Gaussian is separable: (2h+1) exponentials, not (2h+1)^2
  for (int i = -half; i <= half; ++i) g[i + half] = std::exp(-(i * i) / (2 * s * s));
  double wsum = 0, m = 0;
  for (int j = -half, k = 0; j <= half; ++j)
    for (int i = -half; i <= half; ++i, ++k) {
      p->value[k] = static_cast<float>(Sample(image, px.x() + i, px.y() + j));
      p->weight[k] = static_cast<float>(g[i + half] * g[j + half]);
      wsum += p->weight[k];
      m += p->weight[k] * p->value[k];
    }
  p->weight_sum = wsum;
  p->mean = m / wsum;
  double var = 0;
  for (int k = 0; k < n * n; ++k)
    var += p->weight[k] * (p->value[k] - p->mean) * (p->value[k] - p->mean);
  p->contrast = std::sqrt(var / wsum);
  if (!for_fit) return p->contrast > 1.0 ? p : nullptr;
  Eigen::Matrix<double, 6, 6> H = Eigen::Matrix<double, 6, 6>::Zero();
  for (int j = -half, k = 0; j <= half; ++j)
    for (int i = -half; i <= half; ++i, ++k) {
      const double gx = 0.5 * (Sample(image, px.x() + i + 1, px.y() + j) -
                               Sample(image, px.x() + i - 1, px.y() + j));
      const double gy = 0.5 * (Sample(image, px.x() + i, px.y() + j + 1) -
                               Sample(image, px.x() + i, px.y() + j - 1));
      Eigen::Matrix<double, 6, 1> sd;
      sd << gx, gy, gx * i, gx * j, gy * i, gy * j;
      H += p->weight[k] * sd * sd.transpose();
      p->steepest[k] = p->weight[k] * sd;
    }
  // Too little texture for six parameters: the fit would wander along an edge.
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 6, 6>> eig(H);
  if (!(eig.eigenvalues()(0) > 1e-6 * eig.eigenvalues()(5)) || !(p->contrast > 1.0)) return nullptr;
  p->H_inv = H.inverse();
  return p;
}

// The image under the patch warped by (c, A), with its weighted mean and variance (the sum of
// weight times squared deviation). False when the warped patch leaves the image.
bool SampleWarped(const ReferencePatch& ref, const cv::Mat& image, const Vec2& c, const Mat2& A,
                  std::vector<double>* warped, double* mean, double* var) {
  const int h = ref.half;
  double m = 0;
  for (int j = -h, k = 0; j <= h; ++j)
    for (int i = -h; i <= h; ++i, ++k) {
      const Vec2 q = c + A * Vec2(i, j);
      if (!Inside(image, q.x(), q.y(), 0)) return false;
      (*warped)[k] = Sample(image, q.x(), q.y());
      m += ref.weight[k] * (*warped)[k];
    }
  m /= ref.weight_sum;
  double v = 0;
  for (size_t k = 0; k < warped->size(); ++k)
    v += ref.weight[k] * ((*warped)[k] - m) * ((*warped)[k] - m);
  *mean = m;
  *var = v;
  return true;
}

AffineFit FitAffine(const ReferencePatch& ref, const cv::Mat& image, const Vec2& c0, const Mat2& A0,
                    int max_iterations) {
  AffineFit fit;
  fit.px = c0;
  fit.A = A0;
  const int n = 2 * ref.half + 1;
  std::vector<double> warped(n * n);
  double m = 0, var = 0;
  for (int it = 0; it < max_iterations; ++it) {
    fit.iterations = it + 1;
    // The patch's corners must stay inside the image, with a pixel to spare.
    const double reach = (fit.A.cwiseAbs() * Vec2(ref.half, ref.half)).maxCoeff() + 1.0;
    if (!Inside(image, fit.px.x() - reach, fit.px.y() - reach, 0) ||
        !Inside(image, fit.px.x() + reach, fit.px.y() + reach, 0) ||
        !SampleWarped(ref, image, fit.px, fit.A, &warped, &m, &var))
      return fit;
    const double contrast = std::sqrt(var / ref.weight_sum);
    if (!(contrast > 1e-6)) return fit;
    // Photometrically normalized residual against the patch, then the inverse-compositional
    // step (on the patch's side) and its inverse composed into the warp.
    const double gain = ref.contrast / contrast;
    Eigen::Matrix<double, 6, 1> b = Eigen::Matrix<double, 6, 1>::Zero();
    for (int k = 0; k < n * n; ++k)
      b += ref.steepest[k] * ((warped[k] - m) * gain + ref.mean - ref.value[k]);
    const Eigen::Matrix<double, 6, 1> d = ref.H_inv * b;
    Mat2 dA;
    dA << 1.0 + d(2), d(3), d(4), 1.0 + d(5);
    if (std::abs(dA.determinant()) < 1e-6) return fit;
    const Mat2 dA_inv = dA.inverse();
    const Vec2 step = fit.A * dA_inv * Vec2(d(0), d(1));
    fit.A = fit.A * dA_inv;
    fit.px -= step;
    const Eigen::JacobiSVD<Mat2> svd(fit.A);
    if (!(svd.singularValues()(0) <= 2.0) || !(svd.singularValues()(1) >= 0.5)) return fit;
    if (step.norm() < 0.01) {
      fit.converged = true;
      break;
    }
  }
  if (!fit.converged) return fit;
  // The ZNCC at the final warp.
  fit.zncc = WarpedZncc(ref, image, fit.px, fit.A);
  if (fit.zncc < -0.999) fit.converged = false;
  return fit;
}

double WarpedZncc(const ReferencePatch& ref, const cv::Mat& image, const Vec2& c, const Mat2& A) {
  const int n = 2 * ref.half + 1;
  std::vector<double> warped(n * n);
  double m = 0, var = 0;
  if (!SampleWarped(ref, image, c, A, &warped, &m, &var) || !(var > 0)) return -1.0;
  double cov = 0;
  for (int k = 0; k < n * n; ++k)
    cov += ref.weight[k] * (warped[k] - m) * (ref.value[k] - ref.mean);
  return cov / std::sqrt(var * ref.weight_sum) / ref.contrast;
}

}  // namespace mfvins
