#include "sim/trajectory.h"

#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>

namespace mfvins::sim {
namespace {

constexpr double kSpeedStep = 0.05;          // [m] sampling of the speed profile
constexpr double kKnotStep = 0.02;           // [s] spacing of the s(t) interpolant
const double kVibFreq[3] = {1.7, 3.1, 5.3};  // [Hz]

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

// Start/stop ramp g(x) = (x (2 - x))^(2/3) below 1: C1, with v ~ s^(2/3) at rest so the
// acceleration starts from zero.
double RampG(double x, double* dg) {
  if (x >= 1.0) {
    *dg = 0.0;
    return 1.0;
  }
  x = std::max(x, 1e-12);
  const double q = x * (2.0 - x);
  const double g = std::cbrt(q * q);
  *dg = (2.0 / 3.0) * g / q * (2.0 - 2.0 * x);
  return g;
}

// Quintic smoothstep on [0, 1] and derivatives w.r.t. x.
void Smoothstep(double x, double* f, double* df, double* ddf, double* dddf) {
  x = std::clamp(x, 0.0, 1.0);
  *f = x * x * x * (10 - 15 * x + 6 * x * x);
  *df = 30 * x * x * (1 - x) * (1 - x);
  *ddf = 60 * x * (1 - x) * (1 - 2 * x);
  *dddf = 60 - 360 * x + 360 * x * x;
}

}  // namespace

// One drive between two stops: spline path, speed profile and the s(t) interpolant.
class DrivePiece {
 public:
  DrivePiece(const std::vector<Eigen::Vector2d>& wp, const TrajectoryOptions& o, double max_length)
      : o_(o) {
    std::vector<Eigen::Vector2d> pts{wp[0]};
    for (size_t i = 1; i < wp.size(); ++i) {
      const double len = (wp[i] - wp[i - 1]).norm();
      if (len < 1e-6) continue;
      const int n = std::max(1, static_cast<int>(std::round(len / o.control_spacing)));
      for (int k = 1; k <= n; ++k) pts.push_back(wp[i - 1] + (wp[i] - wp[i - 1]) * (double(k) / n));
    }
    if (pts.size() < 2) throw std::invalid_argument("trajectory: a drive has coinciding waypoints");
    ctrl_.push_back(2 * pts[0] - pts[1]);
    ctrl_.insert(ctrl_.end(), pts.begin(), pts.end());
    ctrl_.push_back(2 * pts.back() - pts[pts.size() - 2]);
    const int segments = static_cast<int>(ctrl_.size()) - 3;
    arc_.assign(segments + 1, 0.0);
    for (int i = 0; i < segments; ++i) arc_[i + 1] = arc_[i] + SegmentLength(i, i + 1.0);
    length_ = max_length > 0 ? std::min(max_length, arc_.back()) : arc_.back();

    // Curvature speed limit, widened 2 m ahead and behind, Gaussian-smoothed (sigma 1 m).
    const int ns = static_cast<int>(std::ceil(length_ / kSpeedStep)) + 1;
    std::vector<double> limit(ns), widened(ns);
    for (int i = 0; i < ns; ++i) {
      const auto [p, dp, ddp] = Eval(ParamAt(std::min(i * kSpeedStep, length_)));
      const double kappa = std::abs(dp.x() * ddp.y() - dp.y() * ddp.x()) / std::pow(dp.norm(), 3);
      limit[i] = std::min(o.speed, std::sqrt(o.lateral_accel / std::max(kappa, 1e-9)));
    }
    const int spread = static_cast<int>(2.0 / kSpeedStep),
              sigma = static_cast<int>(1.0 / kSpeedStep);
    for (int i = 0; i < ns; ++i) {
      double m = limit[i];
      for (int k = std::max(0, i - spread); k <= std::min(ns - 1, i + spread); ++k)
        m = std::min(m, limit[k]);
      widened[i] = m;
    }
    curve_speed_.assign(ns, 0.0);
    for (int i = 0; i < ns; ++i) {
      double sum = 0, wsum = 0;
      for (int k = -3 * sigma; k <= 3 * sigma; ++k) {
        const double w = std::exp(-0.5 * k * k / double(sigma * sigma));
        sum += w * widened[std::clamp(i + k, 0, ns - 1)];
        wsum += w;
      }
      curve_speed_[i] = sum / wsum;
    }

    // s(t) solves ds/dt = v(s). v ~ k s^(2/3) near rest, so the start is the exact cubic
    // s = (k/3)^3 t^3 for one short interval, then RK4; the stop is reached in finite time
    // (v ~ (L - s)^(2/3)). A first pass finds the duration, the second stores knots at a
    // spacing that divides it, with s' = v(s) and s'' = v dv/ds from the profile.
    auto rate = [&](double x) {
      double dv;
      return Speed(std::clamp(x, 0.0, length_), &dv);
    };
    double dv0;
    const double s_small = 1e-6 * length_;
    const double k_start = Speed(s_small, &dv0) / std::cbrt(s_small * s_small);
    const double c_start = k_start * k_start * k_start / 27.0;
    auto integrate = [&](double step, double t_seed, std::vector<double>* samples, int stride) {
      double t = t_seed, x = c_start * t_seed * t_seed * t_seed;
      int count = 0;
      while (x < length_ * (1.0 - 1e-12)) {
        const double k1 = rate(x), k2 = rate(x + step / 2 * k1), k3 = rate(x + step / 2 * k2),
                     k4 = rate(x + step * k3);
        const double next = x + step / 6 * (k1 + 2 * k2 + 2 * k3 + k4);
        if (next - x < 1e-13 && x > 0.5 * length_) break;  // converged onto the stop
        x = std::min(next, length_);
        t += step;
        if (samples && ++count % stride == 0) samples->push_back(x);
        if (t > 1e5) throw std::runtime_error("trajectory: path cannot be driven (speed ~ 0)");
      }
      return t;
    };
    const double t_end = integrate(1e-3, 1e-3, nullptr, 1);
    const int nk = std::max(3, static_cast<int>(std::ceil(t_end / kKnotStep)) + 1);
    knot_dt_ = t_end / (nk - 1);
    constexpr int kSubsteps = 20;
    std::vector<double> samples{0.0, c_start * knot_dt_ * knot_dt_ * knot_dt_};
    integrate(knot_dt_ / kSubsteps, knot_dt_, &samples, kSubsteps);
    samples.resize(nk - 1, length_);
    samples.push_back(length_);
    duration_ = t_end;
    for (int k = 0; k < nk; ++k) {
      const double x = samples[k];
      double dv = 0.0;
      const bool at_rest = k == 0 || k == nk - 1;
      const double v = at_rest ? 0.0 : Speed(x, &dv);
      knot_s_.push_back(x);
      knot_ds_.push_back(v);
      knot_dds_.push_back(at_rest ? 0.0 : v * dv);
    }
  }

  double length() const { return length_; }
  double duration() const { return duration_; }
  Eigen::Vector2d StartHeading() const { return std::get<1>(Eval(0.0)).normalized(); }
  Eigen::Vector2d EndHeading() const { return std::get<1>(Eval(ParamAt(length_))).normalized(); }
  Eigen::Vector2d EndPoint() const { return std::get<0>(Eval(ParamAt(length_))); }

  // s(t), s'(t), s''(t) from the quintic Hermite interpolant.
  void ArcLength(double t, double* s, double* ds, double* dds, double* ddds = nullptr) const {
    t = std::clamp(t, 0.0, duration_);
    const int n = static_cast<int>(knot_s_.size());
    const int i = std::clamp(static_cast<int>(t / knot_dt_), 0, n - 2);
    const double h = knot_dt_, x = (t - i * h) / h;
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
    const double dddH[6] = {-60 + 360 * x - 360 * x2, -36 + 192 * x - 180 * x2,
                            -9 + 36 * x - 30 * x2,    60 - 360 * x + 360 * x2,
                            -24 + 168 * x - 180 * x2, 3 - 24 * x + 30 * x2};
    const double c[6] = {knot_s_[i],     knot_ds_[i] * h,     knot_dds_[i] * h * h,
                         knot_s_[i + 1], knot_ds_[i + 1] * h, knot_dds_[i + 1] * h * h};
    double v0 = 0, v1 = 0, v2 = 0, v3 = 0;
    for (int k = 0; k < 6; ++k) {
      v0 += H[k] * c[k];
      v1 += dH[k] * c[k];
      v2 += ddH[k] * c[k];
      v3 += dddH[k] * c[k];
    }
    *s = v0;
    *ds = v1 / h;
    *dds = v2 / (h * h);
    if (ddds) *ddds = v3 / (h * h * h);
  }

  // Planar position, velocity, acceleration, yaw and yaw rate at time t (piece-local).
  // speed[0..2]: |v| and its first two time derivatives.
  void State(double t, Eigen::Vector2d* p, Eigen::Vector2d* v, Eigen::Vector2d* a, double* yaw,
             double* dyaw, double speed[3]) const {
    double s, ds, dds, ddds;
    ArcLength(t, &s, &ds, &dds, &ddds);
    const auto [pp, dp, ddp] = Eval(ParamAt(std::clamp(s, 0.0, length_)));
    const double g = dp.norm(), dg = dp.dot(ddp) / g;
    const double du = ds / g, ddu = (dds - dg * du * du) / g;
    *p = pp;
    *v = dp * du;
    *a = ddp * du * du + dp * ddu;
    *yaw = std::atan2(dp.y(), dp.x());
    *dyaw = (dp.x() * ddp.y() - dp.y() * ddp.x()) / (g * g) * du;
    speed[0] = ds;
    speed[1] = dds;
    speed[2] = ddds;
  }

 private:
  using PathPoint = std::tuple<Eigen::Vector2d, Eigen::Vector2d, Eigen::Vector2d>;

  PathPoint Eval(double u) const {
    const int segments = static_cast<int>(ctrl_.size()) - 3;
    u = std::clamp(u, 0.0, static_cast<double>(segments));
    const int i = std::min(static_cast<int>(u), segments - 1);
    const double x = u - i, x2 = x * x, x3 = x2 * x;
    const auto &c0 = ctrl_[i], &c1 = ctrl_[i + 1], &c2 = ctrl_[i + 2], &c3 = ctrl_[i + 3];
    // Uniform cubic B-spline basis and its derivatives.
    const Eigen::Vector2d p = ((1 - x) * (1 - x) * (1 - x) * c0 + (3 * x3 - 6 * x2 + 4) * c1 +
                               (-3 * x3 + 3 * x2 + 3 * x + 1) * c2 + x3 * c3) /
                              6.0;
    const Eigen::Vector2d dp =
        (-(1 - x) * (1 - x) * c0 + (3 * x2 - 4 * x) * c1 + (-3 * x2 + 2 * x + 1) * c2 + x2 * c3) /
        2.0;
    const Eigen::Vector2d ddp = (1 - x) * c0 + (3 * x - 2) * c1 + (-3 * x + 1) * c2 + x * c3;
    return {p, dp, ddp};
  }
  double SegmentLength(double a, double b) const {
    double len = 0;
    const int n = std::max(1, static_cast<int>(std::ceil((b - a) * 8)));
    for (int k = 0; k < n; ++k) {
      len += Integrate([&](double u) { return std::get<1>(Eval(u)).norm(); }, a + (b - a) * k / n,
                       a + (b - a) * (k + 1) / n);
    }
    return len;
  }
  double ParamAt(double s) const {
    s = std::clamp(s, 0.0, arc_.back());
    const auto it = std::upper_bound(arc_.begin(), arc_.end(), s);
    const int i =
        std::clamp(static_cast<int>(it - arc_.begin()) - 1, 0, static_cast<int>(arc_.size()) - 2);
    double u = i + (s - arc_[i]) / std::max(arc_[i + 1] - arc_[i], 1e-12);
    for (int k = 0; k < 30; ++k) {
      const double f = arc_[i] + SegmentLength(i, u) - s;
      const double du = f / std::get<1>(Eval(u)).norm();
      u = std::clamp(u - du, static_cast<double>(i), static_cast<double>(i + 1));
      if (std::abs(du) < 1e-13) break;
    }
    return u;
  }
  // v(s) and dv/ds: C1 curvature limit (Catmull-Rom) times the start/stop ramps.
  double Speed(double s, double* dv_ds) const {
    const int n = static_cast<int>(curve_speed_.size());
    const double x = std::clamp(s / kSpeedStep, 0.0, n - 1.0);
    const int i = std::min(static_cast<int>(x), n - 2);
    const double a = x - i, a2 = a * a, a3 = a2 * a;
    auto at = [&](int k) { return curve_speed_[std::clamp(k, 0, n - 1)]; };
    const double p0 = at(i - 1), p1 = at(i), p2 = at(i + 1), p3 = at(i + 2);
    const double m1 = 0.5 * (p2 - p0), m2 = 0.5 * (p3 - p1);
    const double vc = (2 * a3 - 3 * a2 + 1) * p1 + (a3 - 2 * a2 + a) * m1 +
                      (-2 * a3 + 3 * a2) * p2 + (a3 - a2) * m2;
    const double dvc = ((6 * a2 - 6 * a) * p1 + (3 * a2 - 4 * a + 1) * m1 + (-6 * a2 + 6 * a) * p2 +
                        (3 * a2 - 2 * a) * m2) /
                       kSpeedStep;
    const double D = std::min(o_.ramp_distance, 0.5 * length_);
    double dg0, dg1;
    const double g0 = RampG(s / D, &dg0), g1 = RampG((length_ - s) / D, &dg1);
    *dv_ds = dvc * g0 * g1 + vc * (dg0 / D) * g1 - vc * g0 * (dg1 / D);
    return vc * g0 * g1;
  }

  TrajectoryOptions o_;
  std::vector<Eigen::Vector2d> ctrl_;
  std::vector<double> arc_;
  double length_ = 0, duration_ = 0, knot_dt_ = kKnotStep;
  std::vector<double> curve_speed_;
  std::vector<double> knot_s_, knot_ds_, knot_dds_;
};

Trajectory::Trajectory(const TrajectoryOptions& options) : options_(options) {
  const auto& wp = options_.waypoints;
  if (wp.size() < 2) throw std::invalid_argument("trajectory needs at least two waypoints");
  if (!(options_.speed > 0)) throw std::invalid_argument("trajectory speed must be positive");
  std::vector<int> stops = options_.stops;
  std::sort(stops.begin(), stops.end());
  stops.erase(std::remove_if(stops.begin(), stops.end(),
                             [&](int i) { return i <= 0 || i >= static_cast<int>(wp.size()) - 1; }),
              stops.end());
  stops.push_back(static_cast<int>(wp.size()) - 1);

  double t = 0, s = 0;
  int start = 0;
  for (size_t k = 0; k < stops.size(); ++k) {
    const double remaining = options_.length > 0 ? options_.length - s : 0.0;
    if (options_.length > 0 && remaining < 0.5) break;
    std::vector<Eigen::Vector2d> leg(wp.begin() + start, wp.begin() + stops[k] + 1);
    Piece drive;
    drive.drive = std::make_unique<DrivePiece>(leg, options_, remaining);
    drive.t0 = t;
    drive.t1 = t + drive.drive->duration();
    drive.s0 = s;
    t = drive.t1;
    s += drive.drive->length();
    const Eigen::Vector2d end_heading = drive.drive->EndHeading(),
                          end_point = drive.drive->EndPoint();
    const bool cut_short = options_.length > 0 && s >= options_.length - 1e-6;
    pieces_.push_back(std::move(drive));
    if (cut_short || k + 1 == stops.size()) break;
    // Turn in place toward the next leg.
    const Eigen::Vector2d next_dir = (wp[stops[k] + 1] - wp[stops[k]]).normalized();
    Piece turn;
    turn.position = end_point;
    turn.yaw0 = std::atan2(end_heading.y(), end_heading.x());
    turn.dyaw = std::remainder(std::atan2(next_dir.y(), next_dir.x()) - turn.yaw0, 2 * M_PI);
    turn.t0 = t;
    turn.t1 = t + std::max(0.5, 1.875 * std::abs(turn.dyaw) / options_.turn_rate);
    turn.s0 = s;
    t = turn.t1;
    pieces_.push_back(std::move(turn));
    start = stops[k];
  }
  std::mt19937_64 rng(options_.seed);
  std::uniform_real_distribution<double> phase(0, 2 * M_PI);
  for (double& p : phase_) p = phase(rng);
}

Trajectory::~Trajectory() = default;
Trajectory::Trajectory(Trajectory&&) noexcept = default;

double Trajectory::duration() const { return pieces_.back().t1; }
double Trajectory::length() const {
  const Piece& last = pieces_.back();
  return last.s0 + (last.drive ? last.drive->length() : 0.0);
}

double Trajectory::DistanceAt(double t) const {
  for (const Piece& p : pieces_) {
    if (t > p.t1 && &p != &pieces_.back()) continue;
    if (!p.drive) return p.s0;
    double s, ds, dds;
    p.drive->ArcLength(t - p.t0, &s, &ds, &dds);
    return p.s0 + s;
  }
  return length();
}

BodyState Trajectory::StateAt(double t) const {
  t = std::clamp(t, 0.0, duration());
  const Piece* piece = &pieces_.back();
  for (const Piece& p : pieces_) {
    if (t <= p.t1) {
      piece = &p;
      break;
    }
  }
  Eigen::Vector2d p2, v2 = Eigen::Vector2d::Zero(), a2 = Eigen::Vector2d::Zero();
  double yaw, dyaw;
  // Vibration envelope e(t) and its derivatives: speed / v_max while driving, yaw rate /
  // turn_rate while turning in place; zero at rest, C1 across pieces.
  double e[3] = {0, 0, 0};
  if (piece->drive) {
    double speed[3];
    piece->drive->State(t - piece->t0, &p2, &v2, &a2, &yaw, &dyaw, speed);
    for (int k = 0; k < 3; ++k) e[k] = speed[k] / options_.speed;
  } else {
    const double T = piece->t1 - piece->t0;
    double f, df, ddf, dddf;
    Smoothstep((t - piece->t0) / T, &f, &df, &ddf, &dddf);
    p2 = piece->position;
    yaw = piece->yaw0 + piece->dyaw * f;
    dyaw = piece->dyaw * df / T;
    const double k = std::abs(piece->dyaw) / options_.turn_rate;
    e[0] = k * df / T;
    e[1] = k * ddf / (T * T);
    e[2] = k * dddf / (T * T * T);
  }

  const double A = options_.vibration_deg * M_PI / 180.0;
  double roll = 0, droll = 0, pitch = 0, dpitch = 0, z = 0, dz = 0, ddz = 0;
  for (int k = 0; k < 3; ++k) {
    const double om = 2 * M_PI * kVibFreq[k], om_p = om * 0.83, om_z = om * 1.13;
    const double ar = A / (k + 1), b = options_.bounce / (k + 1);
    const double sr = std::sin(om * t + phase_[k]), cr = std::cos(om * t + phase_[k]);
    const double sp = std::sin(om_p * t + phase_[k + 3]), cp = std::cos(om_p * t + phase_[k + 3]);
    const double sz = std::sin(om_z * t + phase_[k + 6]), cz = std::cos(om_z * t + phase_[k + 6]);
    // x(t) = e(t) * a sin(om t + phi), with the product rule.
    roll += e[0] * ar * sr;
    droll += e[1] * ar * sr + e[0] * ar * om * cr;
    pitch += e[0] * ar * sp;
    dpitch += e[1] * ar * sp + e[0] * ar * om_p * cp;
    z += e[0] * b * sz;
    dz += e[1] * b * sz + e[0] * b * om_z * cz;
    ddz += e[2] * b * sz + 2 * e[1] * b * om_z * cz - e[0] * b * om_z * om_z * sz;
  }

  BodyState st;
  st.t = t;
  const Mat3 R = (Eigen::AngleAxisd(yaw, Vec3::UnitZ()) * Eigen::AngleAxisd(pitch, Vec3::UnitY()) *
                  Eigen::AngleAxisd(roll, Vec3::UnitX()))
                     .toRotationMatrix();
  st.T_w_b = SE3(R, Vec3(p2.x(), p2.y(), options_.body_height + z));
  st.v_w = Vec3(v2.x(), v2.y(), dz);
  st.a_w = Vec3(a2.x(), a2.y(), ddz);
  // Z-Y-X Euler rates to body angular velocity.
  const double sr = std::sin(roll), cr = std::cos(roll), sp = std::sin(pitch), cp = std::cos(pitch);
  st.omega_b = Vec3(droll - dyaw * sp, dpitch * cr + dyaw * sr * cp, -dpitch * sr + dyaw * cr * cp);
  return st;
}

}  // namespace mfvins::sim
