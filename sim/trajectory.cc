#include "sim/trajectory.h"

#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>

namespace mfvins::sim {
namespace {

constexpr double kSpeedStep = 0.1;           // [m] sampling of the speed profile
constexpr double kKnotStep = 0.02;           // [s] spacing of the s(t) interpolant
constexpr double kOdeStep = 0.002;           // [s] RK4 step
const double kVibFreq[3] = {1.7, 3.1, 5.3};  // [Hz]

// Quintic smoothstep ramp from 0 to 1 over [0, T], with its first two derivatives.
void Ramp(double t, double T, double* r, double* dr, double* ddr) {
  if (t >= T) {
    *r = 1;
    *dr = 0;
    *ddr = 0;
    return;
  }
  if (t <= 0) {
    *r = 0;
    *dr = 0;
    *ddr = 0;
    return;
  }
  const double x = t / T;
  *r = x * x * x * (10 - 15 * x + 6 * x * x);
  *dr = 30 * x * x * (1 - x) * (1 - x) / T;
  *ddr = 60 * x * (1 - x) * (1 - 2 * x) / (T * T);
}

// 5-point Gauss-Legendre on [a, b].
template <typename F>
double Integrate(F&& f, double a, double b) {
  static const double x[5] = {0.0, -0.5384693101056831, 0.5384693101056831, -0.9061798459386640,
                              0.9061798459386640};
  static const double w[5] = {0.5688888888888889, 0.4786286704993665, 0.4786286704993665,
                              0.2369268850561891, 0.2369268850561891};
  const double h = 0.5 * (b - a), m = 0.5 * (a + b);
  double sum = 0;
  for (int i = 0; i < 5; ++i) sum += w[i] * f(m + h * x[i]);
  return sum * h;
}

}  // namespace

Trajectory::Trajectory(const TrajectoryOptions& options) : options_(options) {
  const auto& wp = options_.waypoints;
  if (wp.size() < 2) throw std::invalid_argument("trajectory needs at least two waypoints");
  if (!(options_.speed > 0)) throw std::invalid_argument("trajectory speed must be positive");

  // Control points: the polyline resampled every control_spacing metres.
  std::vector<Eigen::Vector2d> pts{wp[0]};
  for (size_t i = 1; i < wp.size(); ++i) {
    const double len = (wp[i] - wp[i - 1]).norm();
    if (len < 1e-6) continue;
    const int n = std::max(1, static_cast<int>(std::round(len / options_.control_spacing)));
    for (int k = 1; k <= n; ++k) pts.push_back(wp[i - 1] + (wp[i] - wp[i - 1]) * (double(k) / n));
  }
  if (pts.size() < 2) throw std::invalid_argument("trajectory waypoints coincide");
  ctrl_.push_back(2 * pts[0] - pts[1]);
  ctrl_.insert(ctrl_.end(), pts.begin(), pts.end());
  ctrl_.push_back(2 * pts.back() - pts[pts.size() - 2]);

  // Arc length at every integer u.
  const int segments = static_cast<int>(ctrl_.size()) - 3;
  arc_.assign(segments + 1, 0.0);
  for (int i = 0; i < segments; ++i) {
    double len = 0;
    for (int k = 0; k < 8; ++k) {
      len += Integrate([&](double u) { return EvalPath(u).dp.norm(); }, i + k / 8.0,
                       i + (k + 1) / 8.0);
    }
    arc_[i + 1] = arc_[i] + len;
  }

  // Speed limit from curvature, spread ahead of and after turns, then smoothed.
  const int ns = static_cast<int>(std::ceil(length() / kSpeedStep)) + 1;
  std::vector<double> limit(ns);
  for (int i = 0; i < ns; ++i) {
    const PathPoint pp = EvalPath(ParamAtArcLength(std::min(i * kSpeedStep, length())));
    const double kappa =
        std::abs(pp.dp.x() * pp.ddp.y() - pp.dp.y() * pp.ddp.x()) / std::pow(pp.dp.norm(), 3);
    limit[i] = std::min(options_.speed, std::sqrt(options_.lateral_accel / std::max(kappa, 1e-9)));
  }
  const int spread = static_cast<int>(2.0 / kSpeedStep), sigma = static_cast<int>(1.0 / kSpeedStep);
  std::vector<double> widened(ns);
  for (int i = 0; i < ns; ++i) {
    double m = limit[i];
    for (int k = std::max(0, i - spread); k <= std::min(ns - 1, i + spread); ++k)
      m = std::min(m, limit[k]);
    widened[i] = m;
  }
  speed_s_.assign(ns, 0.0);
  for (int i = 0; i < ns; ++i) {
    double sum = 0, wsum = 0;
    for (int k = -3 * sigma; k <= 3 * sigma; ++k) {
      const int j = std::clamp(i + k, 0, ns - 1);
      const double w = std::exp(-0.5 * k * k / double(sigma * sigma));
      sum += w * widened[j];
      wsum += w;
    }
    speed_s_[i] = sum / wsum;
  }

  // s(t): integrate ds/dt = v(s) r(t) until the path ends; keep knots for the interpolant.
  auto rate = [&](double t, double s) {
    double r, dr, ddr;
    Ramp(t, options_.start_ramp, &r, &dr, &ddr);
    return SpeedLimit(std::min(s, length()), nullptr) * r;
  };
  double t = 0, s = 0;
  const int per_knot = static_cast<int>(std::round(kKnotStep / kOdeStep));
  auto push_knot = [&]() {
    double r, dr, ddr, dv;
    Ramp(t, options_.start_ramp, &r, &dr, &ddr);
    const double v = SpeedLimit(std::min(s, length()), &dv);
    const double ds = v * r;
    knot_t_.push_back(t);
    knot_s_.push_back(s);
    knot_ds_.push_back(ds);
    knot_dds_.push_back(dv * ds * r + v * dr);
  };
  push_knot();
  while (s < length()) {
    for (int k = 0; k < per_knot; ++k) {
      const double h = kOdeStep;
      const double k1 = rate(t, s), k2 = rate(t + h / 2, s + h / 2 * k1);
      const double k3 = rate(t + h / 2, s + h / 2 * k2), k4 = rate(t + h, s + h * k3);
      s += h / 6 * (k1 + 2 * k2 + 2 * k3 + k4);
      t += h;
    }
    push_knot();
    if (t > 1e5) throw std::runtime_error("trajectory: path cannot be driven (speed ~ 0)");
  }

  std::mt19937_64 rng(options_.seed);
  std::uniform_real_distribution<double> phase(0, 2 * M_PI);
  for (double& p : phase_) p = phase(rng);
}

Trajectory::PathPoint Trajectory::EvalPath(double u) const {
  const int segments = static_cast<int>(ctrl_.size()) - 3;
  u = std::clamp(u, 0.0, static_cast<double>(segments));
  const int i = std::min(static_cast<int>(u), segments - 1);
  const double x = u - i;
  const Eigen::Vector2d &c0 = ctrl_[i], &c1 = ctrl_[i + 1], &c2 = ctrl_[i + 2], &c3 = ctrl_[i + 3];
  // Uniform cubic B-spline basis and its derivatives.
  const double x2 = x * x, x3 = x2 * x;
  PathPoint pp;
  pp.p = ((1 - x) * (1 - x) * (1 - x) * c0 + (3 * x3 - 6 * x2 + 4) * c1 +
          (-3 * x3 + 3 * x2 + 3 * x + 1) * c2 + x3 * c3) /
         6.0;
  pp.dp = (-(1 - x) * (1 - x) * c0 + (3 * x2 - 4 * x) * c1 + (-3 * x2 + 2 * x + 1) * c2 + x2 * c3) /
          2.0;
  pp.ddp = (1 - x) * c0 + (3 * x - 2) * c1 + (-3 * x + 1) * c2 + x * c3;
  return pp;
}

double Trajectory::ArcLengthAt(double u) const {
  const int segments = static_cast<int>(arc_.size()) - 1;
  u = std::clamp(u, 0.0, static_cast<double>(segments));
  const int i = std::min(static_cast<int>(u), segments - 1);
  // Split the partial segment like the table (eighths) so both agree to rounding.
  double s = arc_[i];
  double a = i;
  while (a + 0.125 <= u) {
    s += Integrate([&](double w) { return EvalPath(w).dp.norm(); }, a, a + 0.125);
    a += 0.125;
  }
  if (u > a) s += Integrate([&](double w) { return EvalPath(w).dp.norm(); }, a, u);
  return s;
}

double Trajectory::ParamAtArcLength(double s) const {
  s = std::clamp(s, 0.0, length());
  const auto it = std::upper_bound(arc_.begin(), arc_.end(), s);
  const int i =
      std::clamp(static_cast<int>(it - arc_.begin()) - 1, 0, static_cast<int>(arc_.size()) - 2);
  double u = i + (s - arc_[i]) / std::max(arc_[i + 1] - arc_[i], 1e-12);
  for (int it2 = 0; it2 < 30; ++it2) {
    const double f = ArcLengthAt(u) - s;
    const double du = f / EvalPath(u).dp.norm();
    u = std::clamp(u - du, static_cast<double>(i), static_cast<double>(i + 1));
    if (std::abs(du) < 1e-13) break;
  }
  return u;
}

double Trajectory::SpeedLimit(double s, double* dv_ds) const {
  // Catmull-Rom over the samples: C1 in s.
  const int n = static_cast<int>(speed_s_.size());
  const double x = std::clamp(s / kSpeedStep, 0.0, n - 1.0);
  const int i = std::min(static_cast<int>(x), n - 2);
  const double a = x - i;
  auto at = [&](int k) { return speed_s_[std::clamp(k, 0, n - 1)]; };
  const double p0 = at(i - 1), p1 = at(i), p2 = at(i + 1), p3 = at(i + 2);
  const double m1 = 0.5 * (p2 - p0), m2 = 0.5 * (p3 - p1);
  const double a2 = a * a, a3 = a2 * a;
  const double v = (2 * a3 - 3 * a2 + 1) * p1 + (a3 - 2 * a2 + a) * m1 + (-2 * a3 + 3 * a2) * p2 +
                   (a3 - a2) * m2;
  if (dv_ds) {
    *dv_ds = ((6 * a2 - 6 * a) * p1 + (3 * a2 - 4 * a + 1) * m1 + (-6 * a2 + 6 * a) * p2 +
              (3 * a2 - 2 * a) * m2) /
             kSpeedStep;
  }
  return v;
}

void Trajectory::ArcLengthAtTime(double t, double* s, double* ds, double* dds) const {
  t = std::clamp(t, 0.0, duration());
  const int n = static_cast<int>(knot_t_.size());
  const int i = std::clamp(static_cast<int>(t / kKnotStep), 0, n - 2);
  const double h = knot_t_[i + 1] - knot_t_[i];
  const double x = (t - knot_t_[i]) / h;
  // Quintic Hermite with values, first and second derivatives at both ends.
  const double x2 = x * x, x3 = x2 * x, x4 = x3 * x, x5 = x4 * x;
  const double H[6] = {1 - 10 * x3 + 15 * x4 - 6 * x5,
                       x - 6 * x3 + 8 * x4 - 3 * x5,
                       0.5 * x2 - 1.5 * x3 + 1.5 * x4 - 0.5 * x5,
                       10 * x3 - 15 * x4 + 6 * x5,
                       -4 * x3 + 7 * x4 - 3 * x5,
                       0.5 * x3 - x4 + 0.5 * x5};
  const double dH[6] = {-30 * x2 + 60 * x3 - 30 * x4,     1 - 18 * x2 + 32 * x3 - 15 * x4,
                        x - 4.5 * x2 + 6 * x3 - 2.5 * x4, 30 * x2 - 60 * x3 + 30 * x4,
                        -12 * x2 + 28 * x3 - 15 * x4,     1.5 * x2 - 4 * x3 + 2.5 * x4};
  const double ddH[6] = {-60 * x + 180 * x2 - 120 * x3, -36 * x + 96 * x2 - 60 * x3,
                         1 - 9 * x + 18 * x2 - 10 * x3, 60 * x - 180 * x2 + 120 * x3,
                         -24 * x + 84 * x2 - 60 * x3,   3 * x - 12 * x2 + 10 * x3};
  const double c[6] = {knot_s_[i],     knot_ds_[i] * h,     knot_dds_[i] * h * h,
                       knot_s_[i + 1], knot_ds_[i + 1] * h, knot_dds_[i + 1] * h * h};
  double v0 = 0, v1 = 0, v2 = 0;
  for (int k = 0; k < 6; ++k) {
    v0 += H[k] * c[k];
    v1 += dH[k] * c[k];
    v2 += ddH[k] * c[k];
  }
  *s = v0;
  *ds = v1 / h;
  *dds = v2 / (h * h);
}

double Trajectory::DistanceAt(double t) const {
  double s, ds, dds;
  ArcLengthAtTime(t, &s, &ds, &dds);
  return s;
}

BodyState Trajectory::StateAt(double t) const {
  double s, ds, dds;
  ArcLengthAtTime(t, &s, &ds, &dds);
  const double u = ParamAtArcLength(std::min(s, length()));
  const PathPoint pp = EvalPath(u);
  const double g = pp.dp.norm();                // ds/du
  const double dg = pp.dp.dot(pp.ddp) / g;      // d2s/du2
  const double du = ds / g;                     // du/dt
  const double ddu = (dds - dg * du * du) / g;  // d2u/dt2
  const Eigen::Vector2d vel = pp.dp * du;
  const Eigen::Vector2d acc = pp.ddp * du * du + pp.dp * ddu;
  const double yaw = std::atan2(pp.dp.y(), pp.dp.x());
  const double dyaw = (pp.dp.x() * pp.ddp.y() - pp.dp.y() * pp.ddp.x()) / (g * g) * du;

  // Vibration grows with the start ramp (a robot at rest does not shake).
  double r, dr, ddr;
  Ramp(t, options_.start_ramp, &r, &dr, &ddr);
  const double A = options_.vibration_deg * M_PI / 180.0;
  double roll = 0, droll = 0, pitch = 0, dpitch = 0, z = 0, dz = 0, ddz = 0;
  for (int k = 0; k < 3; ++k) {
    const double w = 2 * M_PI * kVibFreq[k], wr = w * 0.83;
    roll += A / (k + 1) * std::sin(w * t + phase_[k]);
    droll += A / (k + 1) * w * std::cos(w * t + phase_[k]);
    pitch += A / (k + 1) * std::sin(wr * t + phase_[k + 3]);
    dpitch += A / (k + 1) * wr * std::cos(wr * t + phase_[k + 3]);
    const double b = options_.bounce / (k + 1);
    z += b * std::sin(w * t + phase_[(k + 1) % 6]);
    dz += b * w * std::cos(w * t + phase_[(k + 1) % 6]);
    ddz += -b * w * w * std::sin(w * t + phase_[(k + 1) % 6]);
  }
  // Scale by the ramp, with the product rule.
  const double roll_s = r * roll, droll_s = dr * roll + r * droll;
  const double pitch_s = r * pitch, dpitch_s = dr * pitch + r * dpitch;
  const double z_s = r * z, dz_s = dr * z + r * dz, ddz_s = ddr * z + 2 * dr * dz + r * ddz;

  BodyState st;
  st.t = t;
  const Mat3 R =
      (Eigen::AngleAxisd(yaw, Vec3::UnitZ()) * Eigen::AngleAxisd(pitch_s, Vec3::UnitY()) *
       Eigen::AngleAxisd(roll_s, Vec3::UnitX()))
          .toRotationMatrix();
  st.T_w_b = SE3(R, Vec3(pp.p.x(), pp.p.y(), options_.body_height + z_s));
  st.v_w = Vec3(vel.x(), vel.y(), dz_s);
  st.a_w = Vec3(acc.x(), acc.y(), ddz_s);
  // Z-Y-X Euler rates to body angular velocity.
  const double sr = std::sin(roll_s), cr = std::cos(roll_s), sp = std::sin(pitch_s),
               cp = std::cos(pitch_s);
  st.omega_b =
      Vec3(droll_s - dyaw * sp, dpitch_s * cr + dyaw * sr * cp, -dpitch_s * sr + dyaw * cr * cp);
  return st;
}

}  // namespace mfvins::sim
