#pragma once
// OSMesa rasterizer (OpenGL 4.5 core on llvmpipe, no display): each camera's surroundings
// are rendered into the faces of a cube map (only the faces its lens sees), storing
// radiance and inverse depth per texel, then resampled into the fisheye image through the true
// lens's bearing of every pixel. Same scene, materials, lights and mip chains as the
// Embree backend: it is the ray tracer's independent cross-check.

#include <array>
#include <memory>

#include "renderer/renderer.h"

namespace mfvins::render {

// An ideal pinhole view (the RGB-D baseline's colour/depth camera, D455 class).
struct PinholeView {
  int width = 848, height = 480;
  double fx = 446.8, fy = 432.9, cx = 423.5, cy = 239.5;  // 87 x 58 deg
};

struct OsmesaOptions {
  int face_size = 0;  // cube face resolution; 0 = about 2 fx (one texel per fisheye pixel)
};

class OsmesaRenderer final : public Renderer {
 public:
  OsmesaRenderer(const Scene& scene, std::vector<RigCamera> rig, SensorOptions sensor = {},
                 OsmesaOptions options = {});
  ~OsmesaRenderer() override;
  OsmesaRenderer(const OsmesaRenderer&) = delete;
  OsmesaRenderer& operator=(const OsmesaRenderer&) = delete;
  std::string name() const override { return "osmesa"; }

  // Renders a pinhole camera at T_w_c directly (no cube map). The frame's `range` holds
  // z-depth along the optical axis [m], as an RGB-D sensor reports it; gray is 8-bit
  // through the sensor model's gain (no vignetting, no noise).
  CameraFrame RenderPinhole(const SE3& T_w_c, const PinholeView& view, double t);

 protected:
  void Trace(const std::vector<SE3>& T_w_c, double t, std::vector<CameraFrame>& frames) override;

 private:
  struct Gl;  // GL objects, kept out of this header
  // Draws every mesh of the scene with the given clip-from-world matrix into the bound FBO.
  void UpdateDynamic(double t);
  void DrawScene(const Eigen::Matrix4f& clip_from_world, double t, int width, int height);
  std::unique_ptr<Gl> gl_;
  int face_size_ = 0;
  // Per camera and pixel: cube face (or -1) and the texel coordinates on it.
  struct Lookup {
    std::vector<signed char> face;
    std::vector<float> col, row;
    std::vector<float> range_per_depth;
    std::array<bool, 6> face_used{};
    // Per face, the texels the resampling reads (rows top-down), with their bilinear
    // neighbours: only these are rasterized (a scissor) and read back.
    std::array<int, 6> x0{}, y0{}, x1{}, y1{};  // inclusive bounds
  };
  std::vector<Lookup> lookups_;
};

}  // namespace mfvins::render
