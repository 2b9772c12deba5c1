#include "renderer/scene.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

namespace mfvins::render {

Texture Texture::FromImage(const std::string& name, const cv::Mat& image) {
  Texture t;
  t.name = name;
  cv::Mat level;
  if (image.depth() == CV_8U) {
    image.convertTo(level, CV_32F, 1.0 / 255.0);
  } else {
    image.convertTo(level, CV_32F);
  }
  CV_Assert(level.channels() == 1 && level.rows == level.cols);
  CV_Assert((level.cols & (level.cols - 1)) == 0);  // power of two: wrapping is a mask
  t.levels.push_back(level);
  while (level.cols > 1) {
    cv::Mat next;
    cv::resize(level, next, cv::Size(level.cols / 2, level.rows / 2), 0, 0, cv::INTER_AREA);
    t.levels.push_back(next);
    level = next;
  }
  return t;
}

namespace {
constexpr float kExactInt = 16777216.0f;  // 2^24: every integer below it is a float

float SampleLevel(const cv::Mat& img, float u, float v) {
  // Repeat-wrapped bilinear sample with texel centres at (i + 0.5) / size. Sizes are powers
  // of two, so wrapping is a mask (two's complement handles negative indices).
  const int n = img.cols, mask = n - 1;
  const float x = u * n - 0.5f, y = v * n - 0.5f;
  int ix, iy;
  float fx, fy;
  if (std::abs(x) < kExactInt && std::abs(y) < kExactInt) {
    // floor by truncation (exact below 2^24), then wrap by the mask alone: the same texels
    // and weights as the general path, without its divisions.
    ix = static_cast<int>(x);
    ix -= x < static_cast<float>(ix);
    iy = static_cast<int>(y);
    iy -= y < static_cast<float>(iy);
    fx = static_cast<float>(ix);
    fy = static_cast<float>(iy);
  } else {
    // Keep the integer part small before the cast: uv can be many tiles.
    fx = std::floor(x);
    fy = std::floor(y);
    ix = static_cast<int>(fx - n * std::floor(fx / n));
    iy = static_cast<int>(fy - n * std::floor(fy / n));
  }
  const float ax = x - fx, ay = y - fy;
  const int x0 = ix & mask, x1 = (ix + 1) & mask;
  const int y0 = iy & mask, y1 = (iy + 1) & mask;
  const float* r0 = img.ptr<float>(y0);
  const float* r1 = img.ptr<float>(y1);
  return (1 - ay) * ((1 - ax) * r0[x0] + ax * r0[x1]) + ay * ((1 - ax) * r1[x0] + ax * r1[x1]);
}
}  // namespace

float Texture::Sample(float u, float v, float lod) const {
  const float max_level = static_cast<float>(levels.size() - 1);
  lod = std::clamp(lod, 0.0f, max_level);
  const int l0 = static_cast<int>(lod);
  const int l1 = std::min(l0 + 1, static_cast<int>(max_level));
  const float a = lod - l0;
  const float s0 = SampleLevel(levels[l0], u, v);
  return a == 0.0f ? s0 : (1 - a) * s0 + a * SampleLevel(levels[l1], u, v);
}

void Mesh::AddQuad(const Vec3f& origin, const Vec3f& edge_u, const Vec3f& edge_v, float tile_m,
                   float cell) {
  const float len_u = edge_u.norm(), len_v = edge_v.norm();
  const int nu = std::max(1, static_cast<int>(std::ceil(len_u / cell)));
  const int nv = std::max(1, static_cast<int>(std::ceil(len_v / cell)));
  const Vec3f n = edge_u.cross(edge_v).normalized();
  const int base = static_cast<int>(vertices.size());
  for (int j = 0; j <= nv; ++j) {
    for (int i = 0; i <= nu; ++i) {
      const float a = static_cast<float>(i) / nu, b = static_cast<float>(j) / nv;
      vertices.push_back(origin + a * edge_u + b * edge_v);
      normals.push_back(n);
      uvs.emplace_back(a * len_u / tile_m, b * len_v / tile_m);
    }
  }
  for (int j = 0; j < nv; ++j) {
    for (int i = 0; i < nu; ++i) {
      const int v00 = base + j * (nu + 1) + i, v10 = v00 + 1, v01 = v00 + nu + 1, v11 = v01 + 1;
      triangles.emplace_back(v00, v10, v11);
      triangles.emplace_back(v00, v11, v01);
    }
  }
}

void Mesh::AddBox(const Vec3f& lo, const Vec3f& hi, float tile_m, float cell, bool bottom) {
  const Vec3f d = hi - lo;
  const Vec3f ex(d.x(), 0, 0), ey(0, d.y(), 0), ez(0, 0, d.z());
  // Edge order sets the normal (edge_u x edge_v): each face points out of the box.
  AddQuad(lo, ez, ey, tile_m, cell);              // -x
  AddQuad(lo + ex, ey, ez, tile_m, cell);         // +x
  AddQuad(lo, ex, ez, tile_m, cell);              // -y
  AddQuad(lo + ey, ez, ex, tile_m, cell);         // +y
  AddQuad(lo + ez, ex, ey, tile_m, cell);         // top
  if (bottom) AddQuad(lo, ey, ex, tile_m, cell);  // bottom
}

float Scene::Irradiance(const Vec3f& p, const Vec3f& n) const {
  float e = ambient;
  for (const Lamp& lamp : lamps) {
    const Vec3f to_lamp = lamp.position - p;
    const float d2 = to_lamp.squaredNorm();
    const float d = std::sqrt(d2);
    if (d < 1e-4f) continue;
    const float cos_i = std::max(0.0f, n.dot(to_lamp) / d);
    // Direct Lambert term plus a crude one-bounce term that reaches surfaces facing away
    // from the lamp (a garage ceiling is lit by its floor), both with the lamp's falloff.
    e += lamp.intensity * (cos_i + indirect) / (1.0f + d2 / (lamp.radius * lamp.radius));
  }
  return e;
}

void Scene::BakeLighting() {
  for (Mesh& m : static_meshes) {
    m.light.resize(m.vertices.size());
    for (size_t i = 0; i < m.vertices.size(); ++i) {
      m.light[i] = m.emissive > 0.0f ? m.emissive : Irradiance(m.vertices[i], m.normals[i]);
    }
  }
}

Mesh Scene::DynamicMeshAt(size_t index, double t) const {
  const DynamicObject& obj = dynamic_objects.at(index);
  Mesh m = obj.mesh;
  const SE3 T_w_o = obj.T_w_o(t);
  const Eigen::Matrix3f R = T_w_o.R().cast<float>();
  const Vec3f tr = T_w_o.translation().cast<float>();
  m.light.resize(m.vertices.size());
  for (size_t i = 0; i < m.vertices.size(); ++i) {
    m.vertices[i] = R * m.vertices[i] + tr;
    m.normals[i] = R * m.normals[i];
    m.light[i] = m.emissive > 0.0f ? m.emissive : Irradiance(m.vertices[i], m.normals[i]);
  }
  return m;
}

size_t Scene::TriangleCount() const {
  size_t n = 0;
  for (const Mesh& m : static_meshes) n += m.TriangleCount();
  for (const DynamicObject& o : dynamic_objects) n += o.mesh.TriangleCount();
  return n;
}

}  // namespace mfvins::render
