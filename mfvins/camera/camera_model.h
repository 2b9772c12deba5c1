#pragma once
// The interface every lens model implements. Models are small value types chosen once per
// camera; hot loops call them through this base (one virtual call per point).
//
// Project maps a point in the camera frame (z along the optical axis, x right, y down) to a
// pixel (u right, v down). It returns nothing for rays the lens cannot image (beyond its
// maximum incidence angle, or behind a pinhole). Pixels outside the sensor are still
// returned: IsInImage tells whether the sensor saw them.
// Unproject maps a pixel to the unit bearing of its ray, or nothing when no ray in the
// model's valid range projects there.

#include <Eigen/Core>
#include <memory>
#include <optional>
#include <string>

#include "mfvins/geometry/so3.h"

namespace mfvins {

using Mat23 = Eigen::Matrix<double, 2, 3>;

class CameraModel {
 public:
  CameraModel(int width, int height) : width_(width), height_(height) {}
  virtual ~CameraModel() = default;

  // d_px_d_p, when given, receives the 2x3 Jacobian of the pixel w.r.t. p_c.
  virtual std::optional<Vec2> Project(const Vec3& p_c, Mat23* d_px_d_p = nullptr) const = 0;
  virtual std::optional<Vec3> Unproject(const Vec2& px) const = 0;

  // Largest angle between a ray and the optical axis that the model images [rad].
  virtual double MaxIncidenceAngle() const = 0;
  virtual std::string ModelName() const = 0;
  virtual std::unique_ptr<CameraModel> Clone() const = 0;

  int width() const { return width_; }
  int height() const { return height_; }
  // True when px lies on the sensor, at least `border` pixels inside its edge.
  bool IsInImage(const Vec2& px, double border = 0.0) const {
    return px.x() >= border && px.y() >= border && px.x() <= width_ - 1 - border &&
           px.y() <= height_ - 1 - border;
  }

 private:
  int width_;
  int height_;
};

// Angle between a ray and the optical axis, valid for every direction (atan2, never x/z).
double IncidenceAngle(const Vec3& p_c);

}  // namespace mfvins
