#include "renderer/embree_renderer.h"

#include <tbb/blocked_range.h>
#include <tbb/blocked_range2d.h>
#include <tbb/parallel_for.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <stdexcept>

namespace mfvins::render {
namespace {
constexpr int kTileW = 64;
constexpr int kTileH = 24;
constexpr float kNear = 0.01f;

// log2 for mip selection, piecewise linear between powers of two (error < 0.09 levels):
// cheaper than std::log2 and invisible after trilinear filtering.
// x >= 1 (a footprint of at least one texel): the exponent and mantissa straight from the
// bits, as std::frexp gives them (x = m 2^e, m in [0.5, 1)), without its library call.
inline float MipLog2(float x) {
  uint32_t bits;
  std::memcpy(&bits, &x, sizeof bits);
  const int e = static_cast<int>((bits >> 23) & 0xFFu) - 126;
  bits = (bits & 0x807FFFFFu) | (126u << 23);
  float m;
  std::memcpy(&m, &bits, sizeof m);
  return static_cast<float>(e - 1) + 2.0f * (m - 0.5f);
}
}  // namespace

EmbreeRenderer::EmbreeRenderer(const Scene& scene, std::vector<RigCamera> rig, SensorOptions sensor,
                               EmbreeOptions options)
    : Renderer(scene, std::move(rig), std::move(sensor)), options_(options) {
  const int n = std::max(1, options_.supersample);
  if (n > 1) {
    for (const RigCamera& cam : rig_) {
      std::vector<BearingTable> tables;
      for (int j = 0; j < n; ++j)
        for (int i = 0; i < n; ++i)
          tables.push_back(
              BearingTable::Compute(cam.lens, (i + 0.5) / n - 0.5, (j + 0.5) / n - 0.5));
      subpixel_bearings_.push_back(std::move(tables));
    }
  }
  device_ = rtcNewDevice(nullptr);
  if (!device_) throw std::runtime_error("embree: cannot create device");
  rtc_scene_ = rtcNewScene(device_);
  rtcSetSceneFlags(rtc_scene_, RTC_SCENE_FLAG_DYNAMIC);
  rtcSetSceneBuildQuality(rtc_scene_, RTC_BUILD_QUALITY_MEDIUM);
  for (const Mesh& m : scene_.static_meshes) AddMesh(m, false);
  dynamic_meshes_.resize(scene_.dynamic_objects.size());
  for (size_t i = 0; i < scene_.dynamic_objects.size(); ++i) {
    dynamic_meshes_[i] = scene_.DynamicMeshAt(i, 0.0);
    dynamic_geometry_ids_.push_back(AddMesh(dynamic_meshes_[i], true));
  }
  dynamic_time_ = 0.0;
  rtcCommitScene(rtc_scene_);
}

EmbreeRenderer::~EmbreeRenderer() {
  if (rtc_scene_) rtcReleaseScene(rtc_scene_);
  if (device_) rtcReleaseDevice(device_);
}

unsigned EmbreeRenderer::AddMesh(const Mesh& mesh, bool dynamic) {
  RTCGeometry geom = rtcNewGeometry(device_, RTC_GEOMETRY_TYPE_TRIANGLE);
  auto* v = static_cast<float*>(rtcSetNewGeometryBuffer(
      geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float), mesh.vertices.size()));
  for (size_t i = 0; i < mesh.vertices.size(); ++i) {
    v[3 * i] = mesh.vertices[i].x();
    v[3 * i + 1] = mesh.vertices[i].y();
    v[3 * i + 2] = mesh.vertices[i].z();
  }
  auto* idx = static_cast<unsigned*>(rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_INDEX, 0,
                                                             RTC_FORMAT_UINT3, 3 * sizeof(unsigned),
                                                             mesh.triangles.size()));
  for (size_t i = 0; i < mesh.triangles.size(); ++i) {
    for (int k = 0; k < 3; ++k) idx[3 * i + k] = static_cast<unsigned>(mesh.triangles[i][k]);
  }
  if (dynamic) rtcSetGeometryBuildQuality(geom, RTC_BUILD_QUALITY_LOW);
  rtcCommitGeometry(geom);
  const unsigned id = rtcAttachGeometry(rtc_scene_, geom);
  rtcReleaseGeometry(geom);
  if (meshes_by_geometry_.size() <= id) meshes_by_geometry_.resize(id + 1, nullptr);
  meshes_by_geometry_[id] = &mesh;
  return id;
}

void EmbreeRenderer::UpdateDynamic(double t) {
  if (t == dynamic_time_ || dynamic_meshes_.empty()) return;
  for (size_t i = 0; i < dynamic_meshes_.size(); ++i) {
    dynamic_meshes_[i] = scene_.DynamicMeshAt(i, t);
    const unsigned id = dynamic_geometry_ids_[i];
    meshes_by_geometry_[id] = &dynamic_meshes_[i];
    RTCGeometry geom = rtcGetGeometry(rtc_scene_, id);
    auto* v = static_cast<float*>(rtcGetGeometryBufferData(geom, RTC_BUFFER_TYPE_VERTEX, 0));
    for (size_t k = 0; k < dynamic_meshes_[i].vertices.size(); ++k) {
      v[3 * k] = dynamic_meshes_[i].vertices[k].x();
      v[3 * k + 1] = dynamic_meshes_[i].vertices[k].y();
      v[3 * k + 2] = dynamic_meshes_[i].vertices[k].z();
    }
    rtcUpdateGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX, 0);
    rtcCommitGeometry(geom);
  }
  rtcCommitScene(rtc_scene_);
  dynamic_time_ = t;
}

void EmbreeRenderer::Trace(const std::vector<SE3>& T_w_c, double t,
                           std::vector<CameraFrame>& frames) {
  UpdateDynamic(t);
  light_scale_ = scene_.light_scale(t);
  for (size_t c = 0; c < rig_.size(); ++c) {
    if (subpixel_bearings_.empty()) {
      TraceCamera(c, bearings_[c], T_w_c[c], true, 1.0f, frames[c]);
      continue;
    }
    // The centre ray gives range and validity; the sub-pixel rays the averaged radiance.
    TraceCamera(c, bearings_[c], T_w_c[c], true, 0.0f, frames[c]);
    const auto& tables = subpixel_bearings_[c];
    for (const BearingTable& table : tables) {
      TraceCamera(c, table, T_w_c[c], false, 1.0f / tables.size(), frames[c]);
    }
  }
}

std::vector<float> EmbreeRenderer::CastRays(const std::vector<Eigen::Vector3f>& origins_w,
                                            const std::vector<Eigen::Vector3f>& directions_w,
                                            float min_range, float max_range, double t) {
  UpdateDynamic(t);
  std::vector<float> ranges(directions_w.size(), 0.0f);
  tbb::parallel_for(tbb::blocked_range<size_t>(0, directions_w.size(), 256),
                    [&](const tbb::blocked_range<size_t>& r) {
                      RTCIntersectContext context;
                      rtcInitIntersectContext(&context);
                      for (size_t i = r.begin(); i < r.end(); ++i) {
                        RTCRayHit rh;
                        const Eigen::Vector3f& o = origins_w[i];
                        const Eigen::Vector3f d = directions_w[i].normalized();
                        rh.ray.org_x = o.x();
                        rh.ray.org_y = o.y();
                        rh.ray.org_z = o.z();
                        rh.ray.dir_x = d.x();
                        rh.ray.dir_y = d.y();
                        rh.ray.dir_z = d.z();
                        rh.ray.tnear = min_range;
                        rh.ray.tfar = max_range;
                        rh.ray.time = 0.0f;
                        rh.ray.mask = 0xFFFFFFFFu;
                        rh.ray.id = 0;
                        rh.ray.flags = 0;
                        rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
                        rtcIntersect1(rtc_scene_, &context, &rh);
                        if (rh.hit.geomID != RTC_INVALID_GEOMETRY_ID) ranges[i] = rh.ray.tfar;
                      }
                    });
  return ranges;
}

void EmbreeRenderer::TraceCamera(size_t cam, const BearingTable& table, const SE3& T_w_c,
                                 bool primary, float weight, CameraFrame& frame) const {
  const Eigen::Matrix3f R_w_c = T_w_c.R().cast<float>();
  const Eigen::Vector3f origin = T_w_c.translation().cast<float>();
  // Angle subtended by one pixel, for the texture footprint of a hit.
  const float pixel_angle = 1.0f / static_cast<float>(rig_[cam].lens.calibrated().intrinsics().fx);
  const int W = table.width, H = table.height;

  tbb::parallel_for(
      tbb::blocked_range2d<int>(0, (H + kTileH - 1) / kTileH, 0, (W + kTileW - 1) / kTileW),
      [&](const tbb::blocked_range2d<int>& tiles) {
        RTCIntersectContext context;
        rtcInitIntersectContext(&context);
        context.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
        for (int ty = tiles.rows().begin(); ty < tiles.rows().end(); ++ty) {
          for (int tx = tiles.cols().begin(); tx < tiles.cols().end(); ++tx) {
            for (int by = ty * kTileH; by < std::min(H, (ty + 1) * kTileH); by += 4) {
              for (int bx = tx * kTileW; bx < std::min(W, (tx + 1) * kTileW); bx += 4) {
                // One 16-ray packet: a 4x4 pixel block.
                alignas(64) int valid[16];
                alignas(64) RTCRayHit16 rh;
                int pixel[16];
                int any = 0;
                for (int k = 0; k < 16; ++k) {
                  const int u = bx + (k & 3), v = by + (k >> 2);
                  // Inactive lanes are initialised too: Embree reads them in coherent mode.
                  valid[k] = 0;
                  pixel[k] = -1;
                  rh.hit.geomID[k] = RTC_INVALID_GEOMETRY_ID;
                  rh.ray.org_x[k] = rh.ray.org_y[k] = rh.ray.org_z[k] = 0.0f;
                  rh.ray.dir_x[k] = rh.ray.dir_y[k] = 0.0f;
                  rh.ray.dir_z[k] = 1.0f;
                  rh.ray.tnear[k] = 0.0f;
                  rh.ray.tfar[k] = -1.0f;
                  rh.ray.time[k] = 0.0f;
                  rh.ray.mask[k] = 0u;
                  rh.ray.id[k] = k;
                  rh.ray.flags[k] = 0;
                  if (u >= W || v >= H) continue;
                  const int i = v * W + u;
                  if (!table.valid[i]) continue;
                  const Eigen::Vector3f d = R_w_c * table.bearings[i];
                  rh.ray.org_x[k] = origin.x();
                  rh.ray.org_y[k] = origin.y();
                  rh.ray.org_z[k] = origin.z();
                  rh.ray.dir_x[k] = d.x();
                  rh.ray.dir_y[k] = d.y();
                  rh.ray.dir_z[k] = d.z();
                  rh.ray.tnear[k] = kNear;
                  rh.ray.tfar[k] = std::numeric_limits<float>::infinity();
                  rh.ray.time[k] = 0.0f;
                  rh.ray.mask[k] = 0xFFFFFFFFu;
                  rh.ray.id[k] = k;
                  rh.ray.flags[k] = 0;
                  valid[k] = -1;
                  pixel[k] = i;
                  any = 1;
                }
                if (!any) continue;
                rtcIntersect16(valid, rtc_scene_, &context, &rh);
                for (int k = 0; k < 16; ++k) {
                  if (!valid[k] || rh.hit.geomID[k] == RTC_INVALID_GEOMETRY_ID) continue;
                  const Mesh& mesh = *meshes_by_geometry_[rh.hit.geomID[k]];
                  const Eigen::Vector3i& tri = mesh.triangles[rh.hit.primID[k]];
                  const float b1 = rh.hit.u[k], b2 = rh.hit.v[k], b0 = 1.0f - b1 - b2;
                  const float range = rh.ray.tfar[k];
                  const float light =
                      b0 * mesh.light[tri[0]] + b1 * mesh.light[tri[1]] + b2 * mesh.light[tri[2]];
                  const Vec2f uv =
                      b0 * mesh.uvs[tri[0]] + b1 * mesh.uvs[tri[1]] + b2 * mesh.uvs[tri[2]];
                  // Texture footprint: pixel cone width at the hit, stretched by the
                  // grazing angle, in texels of this mesh's tiling.
                  const Eigen::Vector3f ng(rh.hit.Ng_x[k], rh.hit.Ng_y[k], rh.hit.Ng_z[k]);
                  const Eigen::Vector3f dir(rh.ray.dir_x[k], rh.ray.dir_y[k], rh.ray.dir_z[k]);
                  const float cos_i = std::abs(ng.normalized().dot(dir));
                  const float edge_m = (mesh.vertices[tri[1]] - mesh.vertices[tri[0]]).norm();
                  const float edge_uv = (mesh.uvs[tri[1]] - mesh.uvs[tri[0]]).norm();
                  const Texture& tex = scene_.textures[mesh.texture];
                  const float footprint_texels = range * pixel_angle / std::max(cos_i, 0.2f) *
                                                 (edge_uv / std::max(edge_m, 1e-6f)) * tex.size();
                  const float lod = MipLog2(std::max(footprint_texels, 1.0f));
                  const float albedo =
                      mesh.emissive > 0.0f ? 1.0f : tex.Sample(uv.x(), uv.y(), lod);
                  const int v = pixel[k] / W, u = pixel[k] % W;
                  frame.radiance.at<float>(v, u) += weight * albedo * light * light_scale_;
                  if (primary) {
                    frame.range.at<float>(v, u) = range;
                    frame.valid.at<unsigned char>(v, u) = 255;
                  }
                }
              }
            }
          }
        }
      });
}

}  // namespace mfvins::render
