#include "mfvins/frontend/outlier_filter.h"

#include <cmath>
#include <limits>
#include <opengv/relative_pose/CentralRelativeAdapter.hpp>
#include <opengv/sac/Ransac.hpp>
#include <opengv/sac_problems/relative_pose/CentralRelativePoseSacProblem.hpp>
#include <opengv/sac_problems/relative_pose/RotationOnlySacProblem.hpp>
#include <random>

namespace mfvins {

std::vector<uint8_t> BearingRansac(const std::vector<Vec3>& b0, const std::vector<Vec3>& b1,
                                   const RansacOptions& o, uint64_t seed) {
  const size_t n = b0.size();
  std::vector<uint8_t> keep(n, 1);
  if (n < static_cast<size_t>(o.min_correspondences) || b1.size() != n) return keep;
  opengv::bearingVectors_t f0(b0.begin(), b0.end()), f1(b1.begin(), b1.end());
  opengv::relative_pose::CentralRelativeAdapter adapter(f0, f1);
  // OpenGV's distance for both problems is 1 - cos(angle).
  const double threshold = 1.0 - std::cos(o.threshold_rad);
  (void)seed;  // OpenGV seeds its own generator with a fixed value when randomSeed is false

  using opengv::sac_problems::relative_pose::CentralRelativePoseSacProblem;
  using opengv::sac_problems::relative_pose::RotationOnlySacProblem;
  opengv::sac::Ransac<CentralRelativePoseSacProblem> pose;
  pose.sac_model_ = std::make_shared<CentralRelativePoseSacProblem>(
      adapter, CentralRelativePoseSacProblem::STEWENIUS, /*randomSeed=*/false);
  pose.threshold_ = threshold;
  pose.max_iterations_ = o.max_iterations;
  const bool pose_ok = pose.computeModel();

  opengv::sac::Ransac<RotationOnlySacProblem> rot;
  rot.sac_model_ = std::make_shared<RotationOnlySacProblem>(adapter, /*randomSeed=*/false);
  rot.threshold_ = threshold;
  rot.max_iterations_ = o.max_iterations;
  const bool rot_ok = rot.computeModel();

  const std::vector<int>* inliers = nullptr;
  if (pose_ok && (!rot_ok || pose.inliers_.size() > rot.inliers_.size()))
    inliers = &pose.inliers_;
  else if (rot_ok)
    inliers = &rot.inliers_;
  if (!inliers) return keep;
  std::fill(keep.begin(), keep.end(), 0);
  for (int i : *inliers) keep[i] = 1;
  return keep;
}

double NormalizedPlaneRadius(const Vec3& b) {
  if (b.z() <= 0.0) return std::numeric_limits<double>::infinity();
  return b.head<2>().norm() / b.z();
}

std::vector<uint8_t> NormalizedPlaneFilter(const std::vector<Vec3>& bearings, double tau) {
  std::vector<uint8_t> keep(bearings.size());
  for (size_t i = 0; i < bearings.size(); ++i) keep[i] = NormalizedPlaneRadius(bearings[i]) <= tau;
  return keep;
}

}  // namespace mfvins
