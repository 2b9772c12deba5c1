#pragma once
// A configuration file names one row of the paper's tables (front_pinhole, front,
// front_rear, omni, and their _depth variants) and the switches of its ablations:
//
//   name: omni
//   cameras: [0, 1, 2, 3]          # the rig's cameras this configuration uses
//   frontend: {detector: grid_fast, max_features: 120, imu_prediction: true, ransac: true,
//              outlier_filter: true, tau: 6.0, lens_fov_deg: 183}
//   estimator: {window: 10, sfm_cameras: [0, 1], sigma_px: 1.0, use_depth: false, ...}
//   loop: {enabled: true, camera: 0, vocabulary: vocab/garage_k10_l5.mfvoc, threaded: true, ...}
//   depth: {source: learned, model: ../models/fisheye_depth.pt, threads: 1}
//   pipeline: true                 # frontend of frame k+1 beside the estimator of frame k
//
// `depth` says where the ranges of the depth hook (estimator.use_depth) come from: `sensor`,
// the dataset's depth{i} images (an RGB-D camera, or the simulator's range images), or
// `learned`, the fisheye depth network run on every image (MFVINS(D)).
//
// Every key is optional (the defaults are the paper's system); an unknown key is an error
// that names the file and the key, with a hint when it is close to a known one.

#include <string>
#include <vector>

#include "mfvins/estimator/estimator.h"
#include "mfvins/frontend/feature_tracker.h"
#include "mfvins/loop/loop_closure.h"

namespace mfvins {

struct DepthSourceOptions {
  // kSensor: the dataset's depth images as they are; kLearned: the fisheye depth network;
  // kRendered: a simulated dataset's own exact range images, through the error model below
  // (an oracle that judges the depth hook apart from any network; never a shipped default).
  enum class Source { kSensor, kLearned, kRendered };
  Source source = Source::kSensor;
  // kRendered's error model: range * (1 + bias_rel) + range * sigma_rel * N(0, 1), and this
  // share of pixels without a range. All 0: the exact range.
  double bias_rel = 0.0, sigma_rel = 0.0, dropout = 0.0;
  std::string model;  // the network file (learned); relative paths from the config's folder
  int threads = 1;    // Torch threads for inference (more only on an idle machine)
  // The simulator harness only: the sensor model it passes the stream's exact range images
  // through ("none" or "d455"); a real dataset's depth is used as it is.
  std::string sensor_noise = "none";
};

struct SystemConfig {
  std::string name = "omni";
  std::vector<int> cameras = {0, 1, 2, 3};
  FrontendOptions frontend;
  EstimatorOptions estimator;  // sfm_cameras as rig indices (mapped by VioSystem)
  LoopOptions loop;            // camera as a rig index
  DepthSourceOptions depth;
  // The frontend (and learned depth) of each frame runs beside the estimator's step on the
  // frame before, as VINS-Mono's tracker and estimator nodes do; the frontend then predicts
  // with the gyro bias of two frames back. Results stay deterministic. false: one after the
  // other.
  bool pipeline = true;
  // True when the stream must carry depth images (depth hook on, source sensor or rendered).
  bool NeedsSensorDepth() const {
    return estimator.use_depth && (depth.source == DepthSourceOptions::Source::kSensor ||
                                   depth.source == DepthSourceOptions::Source::kRendered);
  }
};

// `overrides`: "section.key=value" lines (value in YAML), applied over the file's content
// before it is checked, e.g. {"frontend.outlier_filter=false"} (`mfvins run --set`).
SystemConfig LoadSystemConfig(const std::string& path,
                              const std::vector<std::string>& overrides = {});

}  // namespace mfvins
