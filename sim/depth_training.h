#pragma once
// Training and evaluation data for the learned fisheye depth (paper section 4.1.4): rendered
// images of a scenario, each with the simulated LiDAR's points projected into it through the
// calibrated lens model pi_l. Scans from `accumulate_s` before to after the exposure are moved
// into the camera by the true poses (as a LiDAR mapping pipeline would with its odometry),
// which fills the near floor the 90 deg beam fan does not reach from one place. The
// renderer's range image is kept only as the truth the evaluation compares against; it is
// never a training target.

#include <vector>

#include "mfvins/depth/depth_network.h"
#include "sim/simulation.h"

namespace mfvins::sim {

struct DepthDataOptions {
  double every = 0.5;         // [s] between frames
  double start = 0.0;         // [s] first frame
  double accumulate_s = 0.5;  // [s] LiDAR scans this far either side of the frame are used
  int scan_stride = 2;        // every n-th scan of that span (1: all)
  bool keep_truth = false;    // keep the rendered range images (evaluation only)
  bool keep_images = false;   // keep the full-resolution gray images
};

struct DepthDataFrame {
  double t = 0.0;                          // camera stamp [s]
  std::vector<depth::DepthSample> camera;  // one per rig camera
  std::vector<cv::Mat> truth;              // CV_32F range [m] at camera resolution (keep_truth)
  std::vector<cv::Mat> images;             // CV_8U (keep_images)
};

// Every `every` seconds of the scenario, all cameras. `sim` must render (imu may be off).
std::vector<DepthDataFrame> MakeDepthData(Simulation& sim, const depth::DepthNetworkOptions& net,
                                          const DepthDataOptions& options);

}  // namespace mfvins::sim
