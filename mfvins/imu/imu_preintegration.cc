#include "mfvins/imu/imu_preintegration.h"

namespace mfvins {

ImuPreintegration::ImuPreintegration(const ImuCalibration& noise, const Vec3& ba, const Vec3& bg)
    : noise_(noise), ba_(ba), bg_(bg) {}

void ImuPreintegration::Add(double t, const Vec3& a, const Vec3& w) {
  if (!samples_.empty()) {
    const Sample& prev = samples_.back();
    const double dt = t - prev.t;
    if (dt > 0.0) Step(dt, prev.a, prev.w, a, w);
    if (dt <= 0.0) return;  // duplicate or out-of-order sample: ignored
  }
  samples_.push_back({t, a, w});
}

void ImuPreintegration::Repropagate(const Vec3& ba, const Vec3& bg) {
  ba_ = ba;
  bg_ = bg;
  sum_dt_ = 0.0;
  alpha_.setZero();
  beta_.setZero();
  gamma_.setIdentity();
  cov_.setZero();
  jac_.setIdentity();
  gap_steps_ = 0;
  for (size_t k = 1; k < samples_.size(); ++k) {
    Step(samples_[k].t - samples_[k - 1].t, samples_[k - 1].a, samples_[k - 1].w, samples_[k].a,
         samples_[k].w);
  }
}

void ImuPreintegration::Append(const ImuPreintegration& next) {
  for (const Sample& s : next.samples_) Add(s.t, s.a, s.w);  // the shared sample is skipped
}

void ImuPreintegration::Step(double dt, const Vec3& a0, const Vec3& w0, const Vec3& a1,
                             const Vec3& w1) {
  const Vec3 w = 0.5 * (w0 + w1) - bg_;
  const Quat q0 = gamma_;
  const Quat q1 = (gamma_ * ExpQuat(w * dt)).normalized();
  const Mat3 R0 = q0.toRotationMatrix(), R1 = q1.toRotationMatrix();
  const Vec3 f0 = a0 - ba_, f1 = a1 - ba_;
  const Vec3 a = 0.5 * (R0 * f0 + R1 * f1);

  // Linearised error dynamics (VINS-Mono's midpoint Jacobians), error state
  // [d_alpha, d_theta, d_beta, d_ba, d_bg]; d_theta is a right perturbation of gamma.
  const Mat3 I = Mat3::Identity();
  const Mat3 Wx = Hat(w), F0x = Hat(f0), F1x = Hat(f1);
  const Mat3 rot_step = I - Wx * dt;
  Mat15 F = Mat15::Zero();
  F.block<3, 3>(kP, kP) = I;
  F.block<3, 3>(kP, kR) = -0.25 * R0 * F0x * dt * dt - 0.25 * R1 * F1x * rot_step * dt * dt;
  F.block<3, 3>(kP, kV) = I * dt;
  F.block<3, 3>(kP, kBa) = -0.25 * (R0 + R1) * dt * dt;
  F.block<3, 3>(kP, kBg) = 0.25 * R1 * F1x * dt * dt * dt;
  F.block<3, 3>(kR, kR) = rot_step;
  F.block<3, 3>(kR, kBg) = -I * dt;
  F.block<3, 3>(kV, kR) = -0.5 * R0 * F0x * dt - 0.5 * R1 * F1x * rot_step * dt;
  F.block<3, 3>(kV, kV) = I;
  F.block<3, 3>(kV, kBa) = -0.5 * (R0 + R1) * dt;
  F.block<3, 3>(kV, kBg) = 0.5 * R1 * F1x * dt * dt;
  F.block<3, 3>(kBa, kBa) = I;
  F.block<3, 3>(kBg, kBg) = I;

  // Noise [n_a0, n_w0, n_a1, n_w1, n_ba, n_bg] and its input matrix.
  Eigen::Matrix<double, 15, 18> V = Eigen::Matrix<double, 15, 18>::Zero();
  V.block<3, 3>(kP, 0) = 0.25 * R0 * dt * dt;
  V.block<3, 3>(kP, 3) = -0.125 * R1 * F1x * dt * dt * dt;
  V.block<3, 3>(kP, 6) = 0.25 * R1 * dt * dt;
  V.block<3, 3>(kP, 9) = -0.125 * R1 * F1x * dt * dt * dt;
  V.block<3, 3>(kR, 3) = 0.5 * I * dt;
  V.block<3, 3>(kR, 9) = 0.5 * I * dt;
  V.block<3, 3>(kV, 0) = 0.5 * R0 * dt;
  V.block<3, 3>(kV, 3) = -0.25 * R1 * F1x * dt * dt;
  V.block<3, 3>(kV, 6) = 0.5 * R1 * dt;
  V.block<3, 3>(kV, 9) = -0.25 * R1 * F1x * dt * dt;
  V.block<3, 3>(kBa, 12) = I;
  V.block<3, 3>(kBg, 15) = I;
  // A sample's white noise enters two steps (as n1 of one and n0 of the next), each time
  // with weight 1/2; the two halves add up coherently over the interval. Treating n0 and n1
  // as independent per step (as VINS-Mono does) would halve the propagated variance, so
  // each is given twice the per-sample variance sigma^2 / dt: the interval's total is then
  // sigma^2 T, as for the simulated (and real) sensor.
  Eigen::Matrix<double, 18, 1> q;
  double sa2 = 2.0 * noise_.accelerometer_noise_density * noise_.accelerometer_noise_density / dt;
  double sg2 = 2.0 * noise_.gyroscope_noise_density * noise_.gyroscope_noise_density / dt;
  if (gap_step_s_ > 0.0 && dt > gap_step_s_) {
    sa2 += 2.0 * gap_accel_sigma_ * gap_accel_sigma_;
    sg2 += 2.0 * gap_gyro_sigma_ * gap_gyro_sigma_;
    ++gap_steps_;
  }
  const double sba2 = noise_.accelerometer_random_walk * noise_.accelerometer_random_walk * dt;
  const double sbg2 = noise_.gyroscope_random_walk * noise_.gyroscope_random_walk * dt;
  q << Vec3::Constant(sa2), Vec3::Constant(sg2), Vec3::Constant(sa2), Vec3::Constant(sg2),
      Vec3::Constant(sba2), Vec3::Constant(sbg2);

  cov_ = F * cov_ * F.transpose() + V * q.asDiagonal() * V.transpose();
  jac_ = F * jac_;
  alpha_ += beta_ * dt + 0.5 * a * dt * dt;
  beta_ += a * dt;
  gamma_ = q1;
  sum_dt_ += dt;
}

Vec3 ImuPreintegration::CorrectedAlpha(const Vec3& ba, const Vec3& bg) const {
  return alpha_ + jac_.block<3, 3>(kP, kBa) * (ba - ba_) + jac_.block<3, 3>(kP, kBg) * (bg - bg_);
}

Vec3 ImuPreintegration::CorrectedBeta(const Vec3& ba, const Vec3& bg) const {
  return beta_ + jac_.block<3, 3>(kV, kBa) * (ba - ba_) + jac_.block<3, 3>(kV, kBg) * (bg - bg_);
}

Quat ImuPreintegration::CorrectedGamma(const Vec3& bg) const {
  return (gamma_ * ExpQuat(jac_.block<3, 3>(kR, kBg) * (bg - bg_))).normalized();
}

void ImuPreintegration::Predict(const Vec3& p_i, const Quat& q_i, const Vec3& v_i, Vec3* p_j,
                                Quat* q_j, Vec3* v_j, double gravity) const {
  const Vec3 g_w(0.0, 0.0, -gravity);
  const double T = sum_dt_;
  *p_j = p_i + v_i * T + 0.5 * g_w * T * T + q_i * alpha_;
  *v_j = v_i + g_w * T + q_i * beta_;
  *q_j = (q_i * gamma_).normalized();
}

}  // namespace mfvins
