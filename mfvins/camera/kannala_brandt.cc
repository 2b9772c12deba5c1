#include "mfvins/camera/kannala_brandt.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <limits>

namespace mfvins {
namespace {

constexpr double kPi = 3.14159265358979323846;

// Fixed-capacity storage: no heap allocation per unprojection.
using CompanionMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, 9, 9>;

// Parlett-Reinsch balancing with powers of two (exact in floating point). A companion
// matrix whose coefficients span many decades (k4 ~ 1e-4 against 1) has eigenvalues that
// the QR iteration resolves poorly; balancing makes row and column norms comparable.
void Balance(CompanionMatrix& A) {
  const int n = static_cast<int>(A.rows());
  bool converged = false;
  while (!converged) {
    converged = true;
    for (int i = 0; i < n; ++i) {
      double c = 0.0, r = 0.0;
      for (int j = 0; j < n; ++j) {
        if (j == i) continue;
        c += std::abs(A(j, i));
        r += std::abs(A(i, j));
      }
      if (c == 0.0 || r == 0.0) continue;
      double f = 1.0;
      const double s = c + r;
      while (c < r / 2.0) {
        c *= 2.0;
        r /= 2.0;
        f *= 2.0;
      }
      while (c >= r * 2.0) {
        c /= 2.0;
        r *= 2.0;
        f /= 2.0;
      }
      if ((c + r) < 0.95 * s) {
        converged = false;
        A.row(i) /= f;
        A.col(i) *= f;
      }
    }
  }
}

}  // namespace

double Kb4ThetaD(double theta, const std::array<double, 4>& k) {
  const double t2 = theta * theta;
  return theta * (1.0 + t2 * (k[0] + t2 * (k[1] + t2 * (k[2] + t2 * k[3]))));
}

double Kb4ThetaDDerivative(double theta, const std::array<double, 4>& k) {
  const double t2 = theta * theta;
  return 1.0 + t2 * (3.0 * k[0] + t2 * (5.0 * k[1] + t2 * (7.0 * k[2] + t2 * 9.0 * k[3])));
}

std::optional<double> SolveThetaCompanionSchur(double r_d, const std::array<double, 4>& k) {
  if (!(r_d >= 0.0) || !std::isfinite(r_d)) return std::nullopt;
  if (r_d == 0.0) return 0.0;
  // p(theta) = sum_i c[i] theta^i with c = (-r_d, 1, 0, k1, 0, k2, 0, k3, 0, k4).
  std::array<double, 10> c = {-r_d, 1.0, 0.0, k[0], 0.0, k[1], 0.0, k[2], 0.0, k[3]};
  int degree = 9;
  // Coefficients this small against the linear term change no root below pi.
  while (degree > 1 && std::abs(c[degree]) < 1e-15) --degree;
  if (degree == 1) return r_d;

  // Companion matrix of the monic polynomial theta^n + a_{n-1} theta^{n-1} + ... + a_0,
  // a_i = c[i] / c[n]: ones on the sub-diagonal, -a_i in the last column.
  CompanionMatrix C = CompanionMatrix::Zero(degree, degree);
  for (int i = 1; i < degree; ++i) C(i, i - 1) = 1.0;
  for (int i = 0; i < degree; ++i) C(i, degree - 1) = -c[i] / c[degree];
  Balance(C);

  // C = T U T^-1 with U quasi-triangular: 1x1 blocks are real eigenvalues, 2x2 blocks
  // complex pairs.
  Eigen::RealSchur<CompanionMatrix> schur(C, /*computeU=*/false);
  if (schur.info() != Eigen::Success) return std::nullopt;
  const CompanionMatrix& U = schur.matrixT();

  double best = std::numeric_limits<double>::infinity();
  auto consider = [&best](double re, double im) {
    const double tol = 1e-8 * std::max(1.0, std::abs(re));
    if (std::abs(im) <= tol && re > 0.0) best = std::min(best, re);
  };
  for (int i = 0; i < degree;) {
    if (i + 1 < degree && U(i + 1, i) != 0.0) {
      const double a = U(i, i), b = U(i, i + 1), cc = U(i + 1, i), d = U(i + 1, i + 1);
      const double half_trace = 0.5 * (a + d);
      const double disc = 0.25 * (a - d) * (a - d) + b * cc;
      if (disc >= 0.0) {
        consider(half_trace + std::sqrt(disc), 0.0);
        consider(half_trace - std::sqrt(disc), 0.0);
      } else {
        consider(half_trace, std::sqrt(-disc));
      }
      i += 2;
    } else {
      consider(U(i, i), 0.0);
      i += 1;
    }
  }
  if (!std::isfinite(best)) return std::nullopt;
  return best;
}

std::optional<double> SolveThetaNewton(double r_d, const std::array<double, 4>& k,
                                       double theta_max) {
  if (!(r_d >= 0.0) || !std::isfinite(r_d)) return std::nullopt;
  if (r_d == 0.0) return 0.0;
  if (r_d > Kb4ThetaD(theta_max, k)) return std::nullopt;
  // theta_d is increasing on [0, theta_max], so Newton safeguarded by bisection converges
  // to the unique root there.
  double lo = 0.0, hi = theta_max;
  double theta = std::min(r_d, theta_max);
  for (int it = 0; it < 50; ++it) {
    const double f = Kb4ThetaD(theta, k) - r_d;
    if (f > 0.0)
      hi = theta;
    else
      lo = theta;
    const double df = Kb4ThetaDDerivative(theta, k);
    double next = theta - f / df;
    if (!(next > lo && next < hi)) next = 0.5 * (lo + hi);
    const double step = std::abs(next - theta);
    theta = next;
    if (step < 1e-15 * std::max(1.0, theta)) break;
  }
  return theta;
}

KannalaBrandt4::KannalaBrandt4(int width, int height, const Kb4Intrinsics& intrinsics,
                               double max_incidence_angle, Kb4Solver solver)
    : CameraModel(width, height), intr_(intrinsics), solver_(solver) {
  // theta_d must increase for the model to be invertible: find where it stops.
  double monotonic_limit = kPi;
  const double step = 1e-3;
  for (double t = step; t <= kPi; t += step) {
    if (Kb4ThetaDDerivative(t, intr_.k) <= 0.0) {
      double lo = t - step, hi = t;
      for (int i = 0; i < 60; ++i) {
        const double mid = 0.5 * (lo + hi);
        (Kb4ThetaDDerivative(mid, intr_.k) > 0.0 ? lo : hi) = mid;
      }
      monotonic_limit = lo;
      break;
    }
  }
  theta_max_ =
      max_incidence_angle > 0.0 ? std::min(max_incidence_angle, monotonic_limit) : monotonic_limit;
  theta_d_max_ = Kb4ThetaD(theta_max_, intr_.k);
}

std::optional<Vec2> KannalaBrandt4::Project(const Vec3& p_c, Mat23* d_px_d_p) const {
  const double x = p_c.x(), y = p_c.y(), z = p_c.z();
  const double r2 = x * x + y * y;
  const double r = std::sqrt(r2);
  const double norm2 = r2 + z * z;
  if (!(norm2 > 0.0) || !std::isfinite(norm2)) return std::nullopt;
  const double theta = std::atan2(r, z);
  if (theta > theta_max_) return std::nullopt;
  const auto& k = intr_.k;

  if (r < 1e-9 * std::sqrt(norm2)) {
    // Straight behind the lens (theta = pi) the image direction is undefined.
    if (z < 0.0) return std::nullopt;
    // On the optical axis theta_d / r -> 1 / z (z > 0 here since theta is ~0).
    if (d_px_d_p) {
      *d_px_d_p << intr_.fx / z, 0.0, -intr_.fx * x / (z * z),  //
          0.0, intr_.fy / z, -intr_.fy * y / (z * z);
    }
    return Vec2(intr_.fx * x / z + intr_.cx, intr_.fy * y / z + intr_.cy);
  }

  const double theta_d = Kb4ThetaD(theta, k);
  const double s = theta_d / r;  // pixel radius per unit of lateral distance
  const Vec2 px(intr_.fx * s * x + intr_.cx, intr_.fy * s * y + intr_.cy);
  if (d_px_d_p) {
    const double dtd = Kb4ThetaDDerivative(theta, k);
    const double dtheta_dr = z / norm2;
    const double dtheta_dz = -r / norm2;
    const double ds_dr = (dtd * dtheta_dr * r - theta_d) / r2;
    const double ds_dz = dtd * dtheta_dz / r;
    // s depends on x, y through r: ds/dx = ds_dr x / r.
    const double ds_dx = ds_dr * x / r;
    const double ds_dy = ds_dr * y / r;
    *d_px_d_p << intr_.fx * (s + x * ds_dx), intr_.fx * x * ds_dy, intr_.fx * x * ds_dz,  //
        intr_.fy * y * ds_dx, intr_.fy * (s + y * ds_dy), intr_.fy * y * ds_dz;
  }
  return px;
}

std::optional<Vec2> KannalaBrandt4::ProjectNormalized(const Vec2& p_n) const {
  return Project(Vec3(p_n.x(), p_n.y(), 1.0));
}

std::optional<Vec3> KannalaBrandt4::Unproject(const Vec2& px, Kb4Solver solver) const {
  const double mx = (px.x() - intr_.cx) / intr_.fx;
  const double my = (px.y() - intr_.cy) / intr_.fy;
  const double r_d = std::sqrt(mx * mx + my * my);
  if (!std::isfinite(r_d) || r_d > theta_d_max_) return std::nullopt;
  if (r_d < 1e-15) return Vec3(0.0, 0.0, 1.0);
  const std::optional<double> theta = solver == Kb4Solver::kCompanionSchur
                                          ? SolveThetaCompanionSchur(r_d, intr_.k)
                                          : SolveThetaNewton(r_d, intr_.k, theta_max_);
  if (!theta || *theta > theta_max_ + 1e-9) return std::nullopt;
  const double sin_t = std::sin(*theta);
  // (cos phi, sin phi) = (mx, my) / r_d
  return Vec3(sin_t * mx / r_d, sin_t * my / r_d, std::cos(*theta));
}

}  // namespace mfvins
