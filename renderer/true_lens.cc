#include "renderer/true_lens.h"

#include <cmath>

namespace mfvins::render {

TrueFisheyeLens::TrueFisheyeLens(const KannalaBrandt4& calibrated, const TrueLensOptions& options)
    : calibrated_(calibrated), options_(options) {
  extra_rad_ = options_.unmodelled_px_at_90deg / calibrated_.intrinsics().fx;
}

double TrueFisheyeLens::ThetaD(double theta) const {
  const double x = theta / (0.5 * M_PI);
  const double x2 = x * x, x4 = x2 * x2, x8 = x4 * x4;
  return Kb4ThetaD(theta, calibrated_.intrinsics().k) + extra_rad_ * x8 * x2;
}

std::optional<Vec2> TrueFisheyeLens::Project(const Vec3& p_c) const {
  const double r = p_c.head<2>().norm();
  const double theta = std::atan2(r, p_c.z());
  if (!std::isfinite(theta) || theta > options_.max_incidence_angle) return std::nullopt;
  const auto& in = calibrated_.intrinsics();
  if (r < 1e-12) return Vec2(in.cx, in.cy);
  const double s = ThetaD(theta) / r;
  return Vec2(in.fx * s * p_c.x() + in.cx, in.fy * s * p_c.y() + in.cy);
}

std::optional<Vec3> TrueFisheyeLens::Unproject(const Vec2& px) const {
  const auto& in = calibrated_.intrinsics();
  const double mx = (px.x() - in.cx) / in.fx, my = (px.y() - in.cy) / in.fy;
  const double r_d = std::hypot(mx, my);
  if (r_d > ThetaD(options_.max_incidence_angle)) return std::nullopt;
  if (r_d < 1e-15) return Vec3(0, 0, 1);
  // theta_d_true is increasing on the lens's range: bracketed Newton.
  double lo = 0.0, hi = options_.max_incidence_angle, theta = r_d;
  for (int it = 0; it < 60; ++it) {
    const double f = ThetaD(theta) - r_d;
    (f > 0 ? hi : lo) = theta;
    const double h = 1e-7;
    const double df = (ThetaD(theta + h) - ThetaD(theta - h)) / (2 * h);
    double next = theta - f / df;
    if (!(next > lo && next < hi)) next = 0.5 * (lo + hi);
    if (std::abs(next - theta) < 1e-14) {
      theta = next;
      break;
    }
    theta = next;
  }
  const double st = std::sin(theta);
  return Vec3(st * mx / r_d, st * my / r_d, std::cos(theta));
}

BearingTable BearingTable::Compute(const TrueFisheyeLens& lens, double du, double dv) {
  BearingTable t;
  t.width = lens.width();
  t.height = lens.height();
  t.bearings.assign(static_cast<size_t>(t.width) * t.height, Eigen::Vector3f::Zero());
  t.valid.assign(t.bearings.size(), 0);
  for (int v = 0; v < t.height; ++v) {
    for (int u = 0; u < t.width; ++u) {
      const auto b = lens.Unproject(Vec2(u + du, v + dv));
      if (!b) continue;
      const size_t i = static_cast<size_t>(v) * t.width + u;
      t.bearings[i] = b->cast<float>();
      t.valid[i] = 1;
    }
  }
  return t;
}

}  // namespace mfvins::render
