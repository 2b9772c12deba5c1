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
  const double s = 0.5 * half;
  std::vector<double> g(n);  // the Gaussian is separable: (2h+1) exponentials, not (2h+1)^2
  for (int i = -half; i <= half; ++i) g[i + half] = std::exp(-(i * i) / (2 * s * s));
  // The image at px + integer offsets, one pixel wider than the patch on each side: the
  // patch's values and, for the fit, its central differences, with one sample per pixel.
  const int h1 = for_fit ? half + 1 : half, n1 = 2 * h1 + 1;
  std::vector<double> grid(n1 * n1);
  for (int j = -h1, k = 0; j <= h1; ++j)
    for (int i = -h1; i <= h1; ++i, ++k) grid[k] = Sample(image, px.x() + i, px.y() + j);
  auto at = [&](int i, int j) { return grid[(j + h1) * n1 + (i + h1)]; };
  double wsum = 0, m = 0;
  for (int j = -half, k = 0; j <= half; ++j)
    for (int i = -half; i <= half; ++i, ++k) {
      p->value[k] = static_cast<float>(at(i, j));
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
  p->steepest.resize(n * n);
  Eigen::Matrix<double, 6, 6> H = Eigen::Matrix<double, 6, 6>::Zero();
  for (int j = -half, k = 0; j <= half; ++j)
    for (int i = -half; i <= half; ++i, ++k) {
      const double gx = 0.5 * (at(i + 1, j) - at(i - 1, j));
      const double gy = 0.5 * (at(i, j + 1) - at(i, j - 1));
      Eigen::Matrix<double, 6, 1> sd;
      sd << gx, gy, gx * i, gx * j, gy * i, gy * j;
      H += p->weight[k] * sd * sd.transpose();
      p->steepest[k] = p->weight[k] * sd;
    }
  p->steepest_sum.setZero();
  p->steepest_value.setZero();
  for (int k = 0; k < n * n; ++k) {
    p->steepest_sum += p->steepest[k];
    p->steepest_value += p->steepest[k] * p->value[k];
  }
  // Too little texture for six parameters: the fit would wander along an edge.
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 6, 6>> eig(H);
  if (!(eig.eigenvalues()(0) > 1e-6 * eig.eigenvalues()(5)) || !(p->contrast > 1.0)) return nullptr;
  p->H_inv = H.inverse();
  return p;
}

namespace {

// Whether the patch warped by (c, A) lies inside the image. The warped square is a
// parallelogram and the image's sampling domain is convex, so its four corners decide.
bool WarpInside(const cv::Mat& image, int h, const Vec2& c, const Mat2& A) {
  const Vec2 u = A.col(0) * h, v = A.col(1) * h;
  return Inside(image, c.x() - u.x() - v.x(), c.y() - u.y() - v.y(), 0) &&
         Inside(image, c.x() + u.x() - v.x(), c.y() + u.y() - v.y(), 0) &&
         Inside(image, c.x() - u.x() + v.x(), c.y() - u.y() + v.y(), 0) &&
         Inside(image, c.x() + u.x() + v.x(), c.y() + u.y() + v.y(), 0);
}

}  // namespace

AffineFit FitAffine(const ReferencePatch& ref, const cv::Mat& image, const Vec2& c0, const Mat2& A0,
                    int max_iterations) {
  AffineFit fit;
  fit.px = c0;
  fit.A = A0;
  const int h = ref.half;
  for (int it = 0; it < max_iterations; ++it) {
    fit.iterations = it + 1;
    // The patch's corners must stay inside the image, with a pixel to spare (so WarpInside
    // holds too).
    const double reach = (fit.A.cwiseAbs() * Vec2(h, h)).maxCoeff() + 1.0;
    if (!Inside(image, fit.px.x() - reach, fit.px.y() - reach, 0) ||
        !Inside(image, fit.px.x() + reach, fit.px.y() + reach, 0))
      return fit;
    // One pass over the warped image: its weighted sums, and the steepest-descent rows
    // weighted by it.
    double sx = 0, sxx = 0;
    Eigen::Matrix<double, 6, 1> sdx = Eigen::Matrix<double, 6, 1>::Zero();
    for (int j = -h, k = 0; j <= h; ++j)
      for (int i = -h; i <= h; ++i, ++k) {
        const Vec2 q = fit.px + fit.A * Vec2(i, j);
        const double x = Sample(image, q.x(), q.y());
        const double wx = ref.weight[k] * x;
        sx += wx;
        sxx += wx * x;
        sdx += ref.steepest[k] * x;
      }
    const double m = sx / ref.weight_sum;
    const double var = std::max(0.0, sxx - sx * m);
    const double contrast = std::sqrt(var / ref.weight_sum);
    if (!(contrast > 1e-6)) return fit;
    // Photometrically normalized residual against the patch, sum_k s_k ((x_k - m) gain +
    // mean - value_k), then the inverse-compositional step (on the patch's side) and its
    // inverse composed into the warp.
    const double gain = ref.contrast / contrast;
    const Eigen::Matrix<double, 6, 1> b =
        gain * (sdx - m * ref.steepest_sum) + ref.mean * ref.steepest_sum - ref.steepest_value;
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
  // One pass, nothing stored: the patch's deviations sum to zero under its weights, so the
  // covariance needs no mean of the image's side, and its variance is sum(w x^2) - (sum w x)^2/W.
  const int h = ref.half;
  if (!WarpInside(image, h, c, A)) return -1.0;
  double sx = 0, sxx = 0, sxr = 0;
  for (int j = -h, k = 0; j <= h; ++j)
    for (int i = -h; i <= h; ++i, ++k) {
      const Vec2 q = c + A * Vec2(i, j);
      const double x = Sample(image, q.x(), q.y());
      const double wx = ref.weight[k] * x;
      sx += wx;
      sxx += wx * x;
      sxr += wx * (ref.value[k] - ref.mean);
    }
  const double var = sxx - sx * sx / ref.weight_sum;
  if (!(var > 1e-9 * sxx)) return -1.0;
  return sxr / std::sqrt(var * ref.weight_sum) / ref.contrast;
}

}  // namespace mfvins
