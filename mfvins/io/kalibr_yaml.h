#pragma once
// Kalibr calibration files, the formats rigs already come with:
//   camchain-imucam.yaml: cam0..camN with camera_model, intrinsics, distortion_model,
//     distortion_coeffs, resolution, T_cam_imu, timeshift_cam_imu (optional, default 0),
//     rostopic and cam_overlaps (optional).
//   imu.yaml: accelerometer_noise_density, accelerometer_random_walk,
//     gyroscope_noise_density, gyroscope_random_walk, update_rate (top level or under imu0).
// Conventions: T_cam_imu is T_c_b (IMU point into the camera frame); t_imu = t_cam + shift.
// Every problem is reported as a ConfigError naming the file and the key.

#include <memory>
#include <string>
#include <vector>

#include "mfvins/camera/camera_model.h"
#include "mfvins/geometry/se3.h"

namespace mfvins {

struct CameraCalibration {
  std::string label;  // "cam0", ...
  std::string camera_model = "pinhole";
  std::vector<double> intrinsics;  // fx, fy, cx, cy
  std::string distortion_model;    // "equidistant" (KB4) or "radtan"
  std::vector<double> distortion_coeffs;
  int width = 0;
  int height = 0;
  SE3 T_c_b;                       // Kalibr's T_cam_imu
  double timeshift_cam_imu = 0.0;  // [s], t_imu = t_cam + timeshift_cam_imu
  std::string rostopic;
  std::vector<int> cam_overlaps;

  SE3 T_b_c() const { return T_c_b.Inverse(); }
};

struct CameraRig {
  std::vector<CameraCalibration> cameras;
};

struct ImuCalibration {
  double accelerometer_noise_density = 0.0;  // [m/s^2/sqrt(Hz)]
  double accelerometer_random_walk = 0.0;    // [m/s^3/sqrt(Hz)]
  double gyroscope_noise_density = 0.0;      // [rad/s/sqrt(Hz)]
  double gyroscope_random_walk = 0.0;        // [rad/s^2/sqrt(Hz)]
  double update_rate = 0.0;                  // [Hz]
  std::string rostopic;
};

CameraRig LoadCamchain(const std::string& path);
void SaveCamchain(const CameraRig& rig, const std::string& path);
// The rig that recorded an EuRoC/ASL folder (or its mav0/), where the folder says so: a
// dataset whose handed calibration differs from the truth keeps the true one in
// truth/camchain-imucam.yaml (mfvins sim with a scenario's calibration_error). Without it,
// `handed`: the data was recorded with the calibration it hands over.
CameraRig TrueRigOf(const std::string& dataset, const CameraRig& handed);
ImuCalibration LoadImuCalibration(const std::string& path);
void SaveImuCalibration(const ImuCalibration& imu, const std::string& path);

// The lens model a calibration describes (KB4 for equidistant, pinhole-radtan for radtan).
// `where` names the source in errors.
std::unique_ptr<CameraModel> MakeCameraModel(const CameraCalibration& calib,
                                             const std::string& where = "camera calibration");

}  // namespace mfvins
