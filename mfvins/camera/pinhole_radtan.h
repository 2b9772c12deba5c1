#pragma once
// Pinhole camera with radial-tangential (plumb-bob) distortion: Kalibr's "pinhole" +
// "radtan", EuRoC's "radial-tangential", OpenCV's k1 k2 p1 p2. Used for the RGB-D
// pinhole baseline and for EuRoC data.
//
//   (x', y') = (x / z, y / z),  r^2 = x'^2 + y'^2
//   x'' = x' (1 + k1 r^2 + k2 r^4) + 2 p1 x' y' + p2 (r^2 + 2 x'^2)
//   y'' = y' (1 + k1 r^2 + k2 r^4) + p1 (r^2 + 2 y'^2) + 2 p2 x' y'
//   u = fx x'' + cx,  v = fy y'' + cy

#include <array>

#include "mfvins/camera/camera_model.h"

namespace mfvins {

struct PinholeRadtanIntrinsics {
  double fx = 0.0, fy = 0.0, cx = 0.0, cy = 0.0;
  std::array<double, 4> d = {0.0, 0.0, 0.0, 0.0};  // k1, k2, p1, p2
};

class PinholeRadtan final : public CameraModel {
 public:
  PinholeRadtan(int width, int height, const PinholeRadtanIntrinsics& intrinsics);

  std::optional<Vec2> Project(const Vec3& p_c, Mat23* d_px_d_p = nullptr) const override;
  // Inverts the distortion by Gauss-Newton on the normalized plane.
  std::optional<Vec3> Unproject(const Vec2& px) const override;

  double MaxIncidenceAngle() const override;
  std::string ModelName() const override { return "pinhole_radtan"; }
  std::unique_ptr<CameraModel> Clone() const override {
    return std::make_unique<PinholeRadtan>(*this);
  }
  const PinholeRadtanIntrinsics& intrinsics() const { return intr_; }

 private:
  // Distorted normalized point and its 2x2 Jacobian w.r.t. the undistorted one.
  Vec2 Distort(const Vec2& m, Eigen::Matrix2d* d_dist_d_m) const;

  PinholeRadtanIntrinsics intr_;
  // Radius on the normalized plane beyond which the radial term stops increasing.
  double r_max_;
};

}  // namespace mfvins
