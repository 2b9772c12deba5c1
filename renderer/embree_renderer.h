#pragma once
// Embree 3 ray tracer: one primary ray per pixel along the precomputed bearing of the true
// lens, traced in 16-wide coherent packets over 4x4 pixel blocks, tiles in parallel (TBB).
// Hits are shaded with the scene's model (trilinear texture, mip level from the ray's
// footprint, barycentric vertex light); the range is the hit distance along the ray.

#include <embree3/rtcore.h>

#include "renderer/renderer.h"

namespace mfvins::render {

struct EmbreeOptions {
  // n > 1: n x n rays per pixel on a regular sub-pixel grid, radiance averaged (antialiasing);
  // the range and validity stay those of the pixel centre's ray.
  int supersample = 1;
};

class EmbreeRenderer final : public Renderer {
 public:
  EmbreeRenderer(const Scene& scene, std::vector<RigCamera> rig, SensorOptions sensor = {},
                 EmbreeOptions options = {});
  ~EmbreeRenderer() override;
  EmbreeRenderer(const EmbreeRenderer&) = delete;
  EmbreeRenderer& operator=(const EmbreeRenderer&) = delete;
  std::string name() const override { return "embree"; }

  // Ranges along world rays (0 where nothing lies within [min_range, max_range]), with the
  // moving objects at time t: the LiDAR's ray caster.
  std::vector<float> CastRays(const std::vector<Eigen::Vector3f>& origins_w,
                              const std::vector<Eigen::Vector3f>& directions_w, float min_range,
                              float max_range, double t);

 protected:
  void Trace(const std::vector<SE3>& T_w_c, double t, std::vector<CameraFrame>& frames) override;

 private:
  unsigned AddMesh(const Mesh& mesh, bool dynamic);
  void UpdateDynamic(double t);
  // Traces one bearing table; writes range and validity only when `primary`, and adds
  // weight * radiance.
  void TraceCamera(size_t cam, const BearingTable& table, const SE3& T_w_c, bool primary,
                   float weight, CameraFrame& frame) const;

  EmbreeOptions options_;
  std::vector<std::vector<BearingTable>> subpixel_bearings_;  // per camera, when supersampling

  RTCDevice device_ = nullptr;
  RTCScene rtc_scene_ = nullptr;
  std::vector<const Mesh*> meshes_by_geometry_;  // shading data, indexed by geomID
  std::vector<unsigned> dynamic_geometry_ids_;
  std::vector<Mesh> dynamic_meshes_;  // current frame's dynamic meshes (world)
  double dynamic_time_ = -1e300;
  float light_scale_ = 1.0f;
};

}  // namespace mfvins::render
