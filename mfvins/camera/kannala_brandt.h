#pragma once
// Kannala-Brandt fisheye model with four radial terms (KB4, Kalibr's "pinhole" +
// "equidistant"), paper section 3.2.
//
//   theta   = atan2(sqrt(x^2 + y^2), z)                          incidence angle
//   theta_d = theta (1 + k1 theta^2 + k2 theta^4 + k3 theta^6 + k4 theta^8)   eq. (theta-d)
//   u = fx theta_d cos(phi) + cx,  v = fy theta_d sin(phi) + cy,  phi = atan2(y, x)  eq. (pi-0)
//
// Project() is the unit-sphere projection pi_0: it depends only on the ray direction and
// stays valid past 90 deg from the axis. For z > 0 it equals the paper's pi_l (eq. pi-l),
// which ProjectNormalized() evaluates from a point p_n = (x/z, y/z) on the normalized plane.
//
// Unproject() is pi_0^{-1} (eq. pi-o-inv): r' = |((u - cx)/fx, (v - cy)/fy)| is the distorted
// angle, and theta solves theta (1 + k1 theta^2 + ... + k4 theta^8) - r' = 0 (eq. theta).
// Two solvers: the paper's companion matrix with its eigenvalues read off a real Schur
// decomposition, and Newton's method. Both pick the smallest positive real root and agree
// to 1e-10 rad over 0-95 deg (tests/camera_test.cc). Newton is the default: on this machine
// it costs ~0.16 us per point against ~16 us for the 9x9 Schur decomposition
// (build/bin/camera_bench), and the frontend unprojects thousands of points per frame.

#include <array>
#include <optional>

#include "mfvins/camera/camera_model.h"

namespace mfvins {

struct Kb4Intrinsics {
  double fx = 0.0, fy = 0.0, cx = 0.0, cy = 0.0;
  std::array<double, 4> k = {0.0, 0.0, 0.0, 0.0};
};

enum class Kb4Solver { kCompanionSchur, kNewton };

// theta_d(theta) and its derivative for distortion coefficients k.
double Kb4ThetaD(double theta, const std::array<double, 4>& k);
double Kb4ThetaDDerivative(double theta, const std::array<double, 4>& k);

// Smallest positive real root of theta (1 + k1 theta^2 + ... + k4 theta^8) = r_d, from the
// eigenvalues of the polynomial's companion matrix (balanced, then real Schur form).
// The polynomial has degree 9 (lower when trailing coefficients vanish), so the matrix is
// 9x9: the 10x10 matrix printed in the paper does not match its own eq. (theta).
std::optional<double> SolveThetaCompanionSchur(double r_d, const std::array<double, 4>& k);
// Newton's method from theta = r_d, restricted to [0, theta_max].
std::optional<double> SolveThetaNewton(double r_d, const std::array<double, 4>& k,
                                       double theta_max);

class KannalaBrandt4 final : public CameraModel {
 public:
  // max_incidence_angle <= 0 means "as far as theta_d stays monotonic" (capped at pi).
  KannalaBrandt4(int width, int height, const Kb4Intrinsics& intrinsics,
                 double max_incidence_angle = 0.0, Kb4Solver solver = Kb4Solver::kNewton);

  std::optional<Vec2> Project(const Vec3& p_c, Mat23* d_px_d_p = nullptr) const override;
  std::optional<Vec3> Unproject(const Vec2& px) const override { return Unproject(px, solver_); }
  std::optional<Vec3> Unproject(const Vec2& px, Kb4Solver solver) const;
  // pi_l of the paper: projection of a point given on the normalized image plane (z = 1).
  std::optional<Vec2> ProjectNormalized(const Vec2& p_n) const;

  double MaxIncidenceAngle() const override { return theta_max_; }
  std::string ModelName() const override { return "kannala_brandt4"; }
  std::unique_ptr<CameraModel> Clone() const override {
    return std::make_unique<KannalaBrandt4>(*this);
  }

  const Kb4Intrinsics& intrinsics() const { return intr_; }
  Kb4Solver solver() const { return solver_; }
  void set_solver(Kb4Solver solver) { solver_ = solver; }

 private:
  Kb4Intrinsics intr_;
  double theta_max_;
  double theta_d_max_;
  Kb4Solver solver_;
};

}  // namespace mfvins
