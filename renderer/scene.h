#pragma once
// A renderable world: textured triangle meshes with per-vertex light, lamps, and dynamic
// objects that move over time. Both backends (Embree, OSMesa) draw exactly this, so their
// images can be compared pixel by pixel.
//
// Shading model (the same in both backends):
//   radiance = albedo(uv) * vertex_light (barycentric) * LightScale(t)
// where albedo is a grayscale texture in [0, 1] sampled with trilinear mip filtering and
// tiled in metres, and vertex_light = ambient + sum over lamps of (Lambert + indirect) * falloff,
// baked once for static meshes (BakeLighting) and per frame for dynamic ones.

#include <Eigen/Core>
#include <functional>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "mfvins/geometry/se3.h"

namespace mfvins::render {

using Vec3f = Eigen::Vector3f;
using Vec2f = Eigen::Vector2f;

// A grayscale texture with its mip chain (level 0 full size, each level half the last).
struct Texture {
  std::string name;
  std::vector<cv::Mat> levels;  // CV_32F, values in [0, 1]
  // Builds the mip chain from an 8-bit or float image.
  static Texture FromImage(const std::string& name, const cv::Mat& image);
  int size() const { return levels.empty() ? 0 : levels[0].cols; }
  // Trilinear sample at texture coordinates (tiles repeat), `lod` in levels.
  float Sample(float u, float v, float lod) const;
};

struct Mesh {
  std::string name;
  int texture = 0;              // index into Scene::textures
  float emissive = 0.0f;        // > 0: the surface glows (lamp fixtures), light = emissive
  std::vector<Vec3f> vertices;  // object frame (world for static meshes)
  std::vector<Vec3f> normals;   // per vertex, unit
  std::vector<Vec2f> uvs;       // texture coordinates (1 = one texture tile)
  std::vector<float> light;     // per-vertex irradiance (filled by BakeLighting)
  std::vector<Eigen::Vector3i> triangles;

  // Appends a planar quad (corners counter-clockwise seen from the side it faces),
  // subdivided into cells of at most `cell` metres so vertex lighting can vary over it.
  // uv = position along the edges / tile_m.
  void AddQuad(const Vec3f& origin, const Vec3f& edge_u, const Vec3f& edge_v, float tile_m,
               float cell = 1e9f);
  // Appends an axis-aligned box (outward faces), optionally without its bottom face.
  void AddBox(const Vec3f& min, const Vec3f& max, float tile_m, float cell = 1e9f,
              bool bottom = true);
  size_t TriangleCount() const { return triangles.size(); }
};

struct Lamp {
  Vec3f position;
  float intensity = 1.0f;  // irradiance on a facing surface at distance `radius`
  float radius = 3.0f;     // falloff: intensity / (1 + (d / radius)^2)
};

// An object that moves: its mesh is given in its own frame, placed by T_w_o(t).
struct DynamicObject {
  Mesh mesh;
  std::function<SE3(double)> T_w_o;
};

struct Scene {
  std::vector<Texture> textures;
  std::vector<Mesh> static_meshes;
  std::vector<DynamicObject> dynamic_objects;
  std::vector<Lamp> lamps;
  float ambient = 0.08f;
  float indirect = 0.25f;  // share of each lamp's light that arrives by one bounce
  // Global light level over time (slow drift, flicker): multiplies every radiance.
  std::function<float(double)> light_scale = [](double) { return 1.0f; };

  // Irradiance at a point with normal n from the ambient term and every lamp.
  float Irradiance(const Vec3f& p, const Vec3f& n) const;
  // Fills Mesh::light for every static mesh.
  void BakeLighting();
  // A dynamic object's mesh moved to the world at time t, with its lighting evaluated.
  Mesh DynamicMeshAt(size_t index, double t) const;
  size_t TriangleCount() const;
};

}  // namespace mfvins::render
