#pragma once
// IMU preintegration between two keyframes (VINS-Mono, T. Qin et al., midpoint rule), in
// the conventions of this project: world z up, g_w = (0, 0, -9.81), the accelerometer
// measuring f_b = R_w_b^T (a_w - g_w).
//
// With the biases held at their linearisation point (b_a, b_g), samples k -> k+1 (dt):
//   w   = (w_k + w_k+1) / 2 - b_g
//   q   <- q Exp(w dt)
//   a   = (q_k (f_k - b_a) + q_k+1 (f_k+1 - b_a)) / 2
//   alpha <- alpha + beta dt + a dt^2 / 2,   beta <- beta + a dt
// so that, between body poses i and j (T = t_j - t_i):
//   R_i^T (p_j - p_i - v_i T - g_w T^2 / 2) = alpha,  R_i^T (v_j - v_i - g_w T) = beta,
//   q_i^-1 q_j = gamma.
// The 15x15 covariance of [d_alpha, d_theta, d_beta, d_ba, d_bg] is propagated with the
// continuous-time densities of imu.yaml discretised at each step (white noise
// sigma^2 / dt, bias walk sigma^2 dt), and the Jacobian of the deltas w.r.t. the biases
// gives the first-order correction when the biases move; past `repropagate_threshold` the
// samples are integrated again.

#include <Eigen/Core>
#include <vector>

#include "mfvins/geometry/so3.h"
#include "mfvins/io/kalibr_yaml.h"
#include "mfvins/io/sensor_stream.h"

namespace mfvins {

using Mat15 = Eigen::Matrix<double, 15, 15>;

class ImuPreintegration {
 public:
  // Error-state indices.
  static constexpr int kP = 0, kR = 3, kV = 6, kBa = 9, kBg = 12;

  ImuPreintegration(const ImuCalibration& noise, const Vec3& accel_bias, const Vec3& gyro_bias);

  // Adds one sample (the first sample only sets the start of the interval).
  void Add(double t, const Vec3& accel, const Vec3& gyro);
  // Integrates again from the stored samples at new linearisation biases.
  void Repropagate(const Vec3& accel_bias, const Vec3& gyro_bias);
  // Continues this interval with the samples of the next one (whose first sample is this
  // interval's last), at this interval's biases: two intervals become one.
  void Append(const ImuPreintegration& next);
  int samples() const { return static_cast<int>(samples_.size()); }
  // IMU gaps: a step longer than `max_step_s` crosses samples that never arrived; the motion
  // in it is unseen, so its held accelerometer and gyro inputs get these extra sigmas (the
  // interval is marked uncertain instead of trusted).
  void SetGapModel(double max_step_s, double accel_sigma, double gyro_sigma) {
    gap_step_s_ = max_step_s;
    gap_accel_sigma_ = accel_sigma;
    gap_gyro_sigma_ = gyro_sigma;
  }
  int gap_steps() const { return gap_steps_; }

  double dt() const { return sum_dt_; }
  const Vec3& alpha() const { return alpha_; }
  const Vec3& beta() const { return beta_; }
  const Quat& gamma() const { return gamma_; }
  const Mat15& covariance() const { return cov_; }
  const Mat15& jacobian() const { return jac_; }
  const Vec3& accel_bias() const { return ba_; }
  const Vec3& gyro_bias() const { return bg_; }

  // Deltas corrected to first order for other biases.
  Vec3 CorrectedAlpha(const Vec3& ba, const Vec3& bg) const;
  Vec3 CorrectedBeta(const Vec3& ba, const Vec3& bg) const;
  Quat CorrectedGamma(const Vec3& bg) const;

  // Body state at j predicted from state i and the deltas (for initialising new frames).
  void Predict(const Vec3& p_i, const Quat& q_i, const Vec3& v_i, Vec3* p_j, Quat* q_j, Vec3* v_j,
               double gravity = 9.81) const;

 private:
  void Step(double dt, const Vec3& a0, const Vec3& w0, const Vec3& a1, const Vec3& w1);

  ImuCalibration noise_;
  Vec3 ba_, bg_;
  struct Sample {
    double t;
    Vec3 a, w;
  };
  std::vector<Sample> samples_;
  double sum_dt_ = 0.0;
  Vec3 alpha_ = Vec3::Zero(), beta_ = Vec3::Zero();
  Quat gamma_ = Quat::Identity();
  Mat15 cov_ = Mat15::Zero(), jac_ = Mat15::Identity();
  double gap_step_s_ = 0.0, gap_accel_sigma_ = 0.0, gap_gyro_sigma_ = 0.0;  // 0: no gap model
  int gap_steps_ = 0;
};

}  // namespace mfvins
