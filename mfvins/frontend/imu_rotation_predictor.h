#pragma once
// The IMU-aided part of the tracker (paper section 4.1.2): the rotation between two frames
// from the gyro, mapped into each camera, used to predict where every feature goes.
//
//   delta = sum_i dt_i / 2 (w_i + w_{i+1}) - b_g dt       (trapezoid, bias removed)
//   R_bk_bk1 = prod_i Exp(dt_i / 2 (w_i + w_{i+1} - 2 b_g))
//   R_ck_ck1 = R_c_b R_bk_bk1 R_b_c                          (the extrinsic, eq. R-pred)
//   predicted bearing in frame k+1: f' = R_ck_ck1^T f,  predicted pixel pi_0(f')
// The interval runs between the offset-compensated times of both frames,
// t_imu = t_cam + timeshift_cam_imu, for frame k and frame k+1 alike.

#include <cstdint>
#include <vector>

#include "mfvins/camera/camera_model.h"
#include "mfvins/geometry/se3.h"
#include "mfvins/io/sensor_stream.h"

namespace mfvins {

// Body rotation R_b0_b1 from IMU time t0 to t1 [ns]; samples must bracket the interval
// (the ends are linearly interpolated). Returns identity when no sample covers it.
Mat3 IntegrateGyro(const std::vector<ImuSample>& imu, int64_t t0_ns, int64_t t1_ns,
                   const Vec3& gyro_bias);

// Rotation of camera c between the two body poses.
inline Mat3 CameraRotation(const Mat3& R_b0_b1, const SE3& T_b_c) {
  const Mat3 R_b_c = T_b_c.R();
  return R_b_c.transpose() * R_b0_b1 * R_b_c;
}

// Pixels of `points` (camera k) predicted in camera k+1 under the rotation R_ck_ck1; the
// previous pixel where the lens cannot project the rotated ray.
std::vector<Vec2> PredictPixels(const CameraModel& camera, const std::vector<Vec2>& points,
                                const Mat3& R_ck_ck1);

}  // namespace mfvins
