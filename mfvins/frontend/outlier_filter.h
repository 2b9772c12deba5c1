#pragma once
// Outlier rejection on tracked features (paper section 4.1.3).
//
// BearingRansac: RANSAC on unit bearing vectors (OpenGV), valid for rays past 90 deg where a
// fundamental matrix on the normalized plane is not. Two models compete: the 5-point
// central relative pose (Stewenius) and rotation only (what a robot turning in place
// produces, where the essential matrix degenerates); the one with more inliers wins.
// The threshold is an angle between a bearing and its model-predicted direction.
//
// NormalizedPlaneFilter: the paper's distortion-aware filter, removing features whose
// normalized-plane coordinates p_n = (x/z, y/z) have ||p_n|| > tau (tau = 6: rays beyond
// atan(6) = 80.5 deg, and every ray at or behind 90 deg).

#include <cstdint>
#include <vector>

#include "mfvins/geometry/so3.h"

namespace mfvins {

struct RansacOptions {
  double threshold_rad = 0.01;  // ~2 px on the default lens
  int max_iterations = 200;
  int min_correspondences = 8;
};

// keep[i] = 1 for inliers. With fewer than min_correspondences, everything is kept.
std::vector<uint8_t> BearingRansac(const std::vector<Vec3>& bearings0,
                                   const std::vector<Vec3>& bearings1, const RansacOptions& options,
                                   uint64_t seed = 1);

// ||p_n|| of a bearing: +inf at or behind 90 deg.
double NormalizedPlaneRadius(const Vec3& bearing);
// keep[i] = 1 where ||p_n|| <= tau.
std::vector<uint8_t> NormalizedPlaneFilter(const std::vector<Vec3>& bearings, double tau);

}  // namespace mfvins
