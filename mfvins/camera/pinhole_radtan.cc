#include "mfvins/camera/pinhole_radtan.h"

#include <Eigen/LU>
#include <cmath>

namespace mfvins {

PinholeRadtan::PinholeRadtan(int width, int height, const PinholeRadtanIntrinsics& intrinsics)
    : CameraModel(width, height), intr_(intrinsics) {
  // d/dr [r (1 + k1 r^2 + k2 r^4)] = 1 + 3 k1 r^2 + 5 k2 r^4 must stay positive.
  const double k1 = intr_.d[0], k2 = intr_.d[1];
  r_max_ = 20.0;  // about 87 deg: beyond it a pinhole is no longer a useful model
  for (double r = 1e-3; r <= 20.0; r += 1e-3) {
    if (1.0 + 3.0 * k1 * r * r + 5.0 * k2 * r * r * r * r <= 0.0) {
      r_max_ = r - 1e-3;
      break;
    }
  }
}

double PinholeRadtan::MaxIncidenceAngle() const { return std::atan(r_max_); }

Vec2 PinholeRadtan::Distort(const Vec2& m, Eigen::Matrix2d* J) const {
  const double k1 = intr_.d[0], k2 = intr_.d[1], p1 = intr_.d[2], p2 = intr_.d[3];
  const double x = m.x(), y = m.y();
  const double r2 = x * x + y * y;
  const double radial = 1.0 + k1 * r2 + k2 * r2 * r2;
  const Vec2 out(x * radial + 2.0 * p1 * x * y + p2 * (r2 + 2.0 * x * x),
                 y * radial + p1 * (r2 + 2.0 * y * y) + 2.0 * p2 * x * y);
  if (J) {
    const double d_radial_dr2 = k1 + 2.0 * k2 * r2;
    (*J)(0, 0) = radial + 2.0 * x * x * d_radial_dr2 + 2.0 * p1 * y + 6.0 * p2 * x;
    (*J)(0, 1) = 2.0 * x * y * d_radial_dr2 + 2.0 * p1 * x + 2.0 * p2 * y;
    (*J)(1, 0) = 2.0 * x * y * d_radial_dr2 + 2.0 * p1 * x + 2.0 * p2 * y;
    (*J)(1, 1) = radial + 2.0 * y * y * d_radial_dr2 + 6.0 * p1 * y + 2.0 * p2 * x;
  }
  return out;
}

std::optional<Vec2> PinholeRadtan::Project(const Vec3& p_c, Mat23* d_px_d_p) const {
  if (!p_c.allFinite() || p_c.z() <= 1e-9 * p_c.norm()) return std::nullopt;
  const double inv_z = 1.0 / p_c.z();
  const Vec2 m(p_c.x() * inv_z, p_c.y() * inv_z);
  if (m.norm() > r_max_) return std::nullopt;
  Eigen::Matrix2d J_dist;
  const Vec2 md = Distort(m, d_px_d_p ? &J_dist : nullptr);
  if (d_px_d_p) {
    Mat23 J_m;                          // d m / d p
    J_m << inv_z, 0.0, -m.x() * inv_z,  //
        0.0, inv_z, -m.y() * inv_z;
    const Eigen::Matrix2d F = Eigen::Vector2d(intr_.fx, intr_.fy).asDiagonal();
    *d_px_d_p = F * J_dist * J_m;
  }
  return Vec2(intr_.fx * md.x() + intr_.cx, intr_.fy * md.y() + intr_.cy);
}

std::optional<Vec3> PinholeRadtan::Unproject(const Vec2& px) const {
  if (!px.allFinite()) return std::nullopt;
  const Vec2 md((px.x() - intr_.cx) / intr_.fx, (px.y() - intr_.cy) / intr_.fy);
  Vec2 m = md;
  bool converged = false;
  for (int it = 0; it < 30; ++it) {
    Eigen::Matrix2d J;
    const Vec2 err = Distort(m, &J) - md;
    if (err.norm() < 1e-13) {
      converged = true;
      break;
    }
    m -= J.partialPivLu().solve(err);
    if (!m.allFinite() || m.norm() > r_max_) return std::nullopt;
  }
  if (!converged && (Distort(m, nullptr) - md).norm() > 1e-10) return std::nullopt;
  return Vec3(m.x(), m.y(), 1.0).normalized();
}

}  // namespace mfvins
