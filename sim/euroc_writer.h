#pragma once
// Writes a Simulation as an EuRoC/ASL dataset folder that other VIO systems read:
//   OUT/mav0/cam{i}/data/<t_ns>.png, data.csv, sensor.yaml
//   OUT/mav0/depth{i}/data/<t_ns>.png (16-bit, mm of range along the ray, 0 = none)
//   OUT/mav0/imu0/data.csv, sensor.yaml
//   OUT/mav0/lidar0/data/<t_ns>.bin (float32 x, y, z, range per point, LiDAR frame), data.csv
//   OUT/mav0/state_groundtruth_estimate0/data.csv (IMU rate: p, q w-first, v, b_w, b_a)
//   OUT/camchain-imucam.yaml, OUT/imu.yaml (Kalibr), OUT/groundtruth.tum, OUT/sim_info.yaml

#include <string>

#include "sim/simulation.h"

namespace mfvins::sim {

struct ExportOptions {
  std::string out;
  bool images = true;  // false: IMU and ground truth only (fast)
  bool depth = true;
  bool lidar = true;
  bool progress = true;  // progress bar with ETA on stderr
};

struct ExportSummary {
  int frames = 0, imu_samples = 0, lidar_scans = 0;
  double seconds = 0.0;
};

ExportSummary ExportEuroc(Simulation& sim, const ExportOptions& options);

}  // namespace mfvins::sim
