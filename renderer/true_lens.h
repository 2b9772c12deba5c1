#pragma once
// The lens the renderer images through: the calibrated KB4 of config/ plus a small radial
// term that the calibration does not model,
//   theta_d_true(theta) = theta_d_kb4(theta) + e (theta / (pi/2))^10,
// so the calibrated model is accurate near the centre and drifts toward the rim, as every
// real calibration does. With the default e = 2 px / fx the calibrated model is off by
// 0.04 px at 60 deg, 0.33 px at 75 deg and 2.0 px at 90 deg (tests/true_lens_test.cc
// measures these). Rays beyond max_incidence_angle are outside the lens: no image there.

#include <vector>

#include "mfvins/camera/kannala_brandt.h"

namespace mfvins::render {

struct TrueLensOptions {
  double unmodelled_px_at_90deg = 2.0;  // size of the unmodelled term at 90 deg [px]
  double max_incidence_angle = 91.5 * 3.14159265358979323846 / 180.0;  // 183 deg lens
};

class TrueFisheyeLens {
 public:
  TrueFisheyeLens(const KannalaBrandt4& calibrated, const TrueLensOptions& options = {});

  double ThetaD(double theta) const;
  // Pixel of a ray in the camera frame, or nothing outside the lens.
  std::optional<Vec2> Project(const Vec3& p_c) const;
  // Unit bearing of a pixel, or nothing if no ray of the lens lands there.
  std::optional<Vec3> Unproject(const Vec2& px) const;

  const KannalaBrandt4& calibrated() const { return calibrated_; }
  int width() const { return calibrated_.width(); }
  int height() const { return calibrated_.height(); }
  double max_incidence_angle() const { return options_.max_incidence_angle; }

 private:
  KannalaBrandt4 calibrated_;
  TrueLensOptions options_;
  double extra_rad_;  // e above, in radians of theta_d
};

// Bearings of every pixel centre (row-major), zero vectors where the lens sees nothing.
// Computed once per camera: tracing and resampling then need no lens maths per frame.
struct BearingTable {
  int width = 0, height = 0;
  std::vector<Eigen::Vector3f> bearings;
  std::vector<unsigned char> valid;
  // (du, dv): offset from the pixel centre, for supersampling.
  static BearingTable Compute(const TrueFisheyeLens& lens, double du = 0.0, double dv = 0.0);
};

}  // namespace mfvins::render
