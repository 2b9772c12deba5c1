#include "renderer/osmesa_renderer.h"

// Prototypes of the GL >= 1.2 entry points: libOSMesa exports them all. The order of these
// includes matters (osmesa.h pulls in gl.h, which must come before glext.h).
// clang-format off
#define GL_GLEXT_PROTOTYPES 1
#include <GL/osmesa.h>
#include <GL/glext.h>
// clang-format on
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <iterator>
#include <stdexcept>
#include <string>

namespace mfvins::render {
namespace {

const char* kVertexShader = R"(#version 450 core
layout(location = 0) in vec3 position_w;
layout(location = 1) in vec2 uv;
layout(location = 2) in float light;
uniform mat4 view_proj;
out vec2 v_uv;
out float v_light;
out vec3 v_position_w;
void main() {
  v_uv = uv;
  v_light = light;
  v_position_w = position_w;
  gl_Position = view_proj * vec4(position_w, 1.0);
})";

const char* kFragmentShader = R"(#version 450 core
in vec2 v_uv;
in float v_light;
in vec3 v_position_w;
uniform sampler2D albedo_tex;
uniform float emissive;
uniform float light_scale;
layout(location = 0) out vec2 radiance_inverse_depth;
void main() {
  float albedo = emissive > 0.0 ? 1.0 : texture(albedo_tex, v_uv).r;
  // gl_FragCoord.w = 1 / w_clip = 1 / depth along the face axis: affine in screen space on
  // every plane, so the resampling can interpolate it exactly.
  radiance_inverse_depth = vec2(albedo * v_light * light_scale, gl_FragCoord.w);
})";

constexpr float kNear = 0.01f;
constexpr float kFar = 500.0f;

// Cube face f looks along its z axis (camera frame): +z, +x, -x, +y, -y, -z.
Mat3 FaceRotation(int f) {
  Vec3 z, x;
  switch (f) {
    case 0:
      z = Vec3(0, 0, 1);
      x = Vec3(1, 0, 0);
      break;
    case 1:
      z = Vec3(1, 0, 0);
      x = Vec3(0, 0, -1);
      break;
    case 2:
      z = Vec3(-1, 0, 0);
      x = Vec3(0, 0, 1);
      break;
    case 3:
      z = Vec3(0, 1, 0);
      x = Vec3(1, 0, 0);
      break;
    case 4:
      z = Vec3(0, -1, 0);
      x = Vec3(1, 0, 0);
      break;
    default:
      z = Vec3(0, 0, -1);
      x = Vec3(-1, 0, 0);
      break;
  }
  Mat3 R_c_f;
  R_c_f.col(0) = x;
  R_c_f.col(1) = z.cross(x);
  R_c_f.col(2) = z;
  return R_c_f;
}

GLuint Compile(GLenum type, const char* src) {
  const GLuint s = glCreateShader(type);
  glShaderSource(s, 1, &src, nullptr);
  glCompileShader(s);
  GLint ok = 0;
  glGetShaderiv(s, GL_COMPILE_STATUS, &ok);
  if (!ok) {
    char log[2048];
    glGetShaderInfoLog(s, sizeof(log), nullptr, log);
    throw std::runtime_error(std::string("osmesa: shader does not compile: ") + log);
  }
  return s;
}

}  // namespace

struct OsmesaRenderer::Gl {
  OSMesaContext context = nullptr;
  std::vector<unsigned char> dummy_buffer = std::vector<unsigned char>(4 * 16 * 16);
  GLuint program = 0, fbo = 0, color = 0, depth = 0;
  GLint loc_view_proj = -1, loc_emissive = -1, loc_scale = -1, loc_tex = -1;
  struct GpuMesh {
    GLuint vao = 0, vbo = 0, ebo = 0;
    GLsizei index_count = 0;
    int texture = 0;
    float emissive = 0.0f;
  };
  std::vector<GpuMesh> static_meshes, dynamic_meshes;
  std::vector<GLuint> textures;
  std::vector<float> readback;
};

namespace {

std::vector<float> Interleave(const Mesh& m) {
  std::vector<float> data;
  data.reserve(m.vertices.size() * 6);
  for (size_t i = 0; i < m.vertices.size(); ++i) {
    data.insert(data.end(), {m.vertices[i].x(), m.vertices[i].y(), m.vertices[i].z(), m.uvs[i].x(),
                             m.uvs[i].y(), m.light[i]});
  }
  return data;
}

// Concatenates the meshes that share a texture and an emission into one mesh each.
std::vector<Mesh> BatchByMaterial(const std::vector<Mesh>& meshes) {
  std::vector<Mesh> batches;
  for (const Mesh& m : meshes) {
    auto it = std::find_if(batches.begin(), batches.end(), [&](const Mesh& b) {
      return b.texture == m.texture && b.emissive == m.emissive;
    });
    if (it == batches.end()) {
      Mesh b;
      b.name = "batch";
      b.texture = m.texture;
      b.emissive = m.emissive;
      batches.push_back(std::move(b));
      it = std::prev(batches.end());
    }
    const int base = static_cast<int>(it->vertices.size());
    it->vertices.insert(it->vertices.end(), m.vertices.begin(), m.vertices.end());
    it->uvs.insert(it->uvs.end(), m.uvs.begin(), m.uvs.end());
    it->light.insert(it->light.end(), m.light.begin(), m.light.end());
    for (const Eigen::Vector3i& tri : m.triangles)
      it->triangles.push_back(tri + Eigen::Vector3i::Constant(base));
  }
  return batches;
}

}  // namespace

OsmesaRenderer::OsmesaRenderer(const Scene& scene, std::vector<RigCamera> rig, SensorOptions sensor,
                               OsmesaOptions options)
    : Renderer(scene, std::move(rig), std::move(sensor)), gl_(std::make_unique<Gl>()) {
  const int attribs[] = {OSMESA_FORMAT,
                         OSMESA_RGBA,
                         OSMESA_DEPTH_BITS,
                         0,
                         OSMESA_PROFILE,
                         OSMESA_CORE_PROFILE,
                         OSMESA_CONTEXT_MAJOR_VERSION,
                         4,
                         OSMESA_CONTEXT_MINOR_VERSION,
                         5,
                         0};
  gl_->context = OSMesaCreateContextAttribs(attribs, nullptr);
  if (!gl_->context) throw std::runtime_error("osmesa: cannot create an OpenGL 4.5 core context");
  if (!OSMesaMakeCurrent(gl_->context, gl_->dummy_buffer.data(), GL_UNSIGNED_BYTE, 16, 16)) {
    throw std::runtime_error("osmesa: cannot make the context current");
  }

  face_size_ = options.face_size > 0
                   ? options.face_size
                   : static_cast<int>(2.0 * rig_.at(0).lens.calibrated().intrinsics().fx);
  // The faces are rendered slightly wider than 90 deg so bilinear lookups never leave them.
  const float half_extent = static_cast<float>(face_size_) / (face_size_ - 4);

  // Per-pixel lookup into the cube faces.
  for (size_t c = 0; c < rig_.size(); ++c) {
    const BearingTable& table = bearings_[c];
    Lookup lk;
    const size_t n = table.bearings.size();
    lk.face.assign(n, -1);
    lk.col.assign(n, 0.0f);
    lk.row.assign(n, 0.0f);
    lk.range_per_depth.assign(n, 0.0f);
    lk.x0.fill(face_size_);
    lk.y0.fill(face_size_);
    lk.x1.fill(-1);
    lk.y1.fill(-1);
    for (size_t i = 0; i < n; ++i) {
      if (!table.valid[i]) continue;
      const Eigen::Vector3f& b = table.bearings[i];
      int f;
      const Eigen::Vector3f a = b.cwiseAbs();
      if (a.z() >= a.x() && a.z() >= a.y())
        f = b.z() > 0 ? 0 : 5;
      else if (a.x() >= a.y())
        f = b.x() > 0 ? 1 : 2;
      else
        f = b.y() > 0 ? 3 : 4;
      const Vec3 p_f = FaceRotation(f).transpose() * b.cast<double>();
      const double s = p_f.x() / p_f.z() / half_extent, tt = p_f.y() / p_f.z() / half_extent;
      lk.face[i] = static_cast<signed char>(f);
      lk.col[i] = static_cast<float>((s + 1.0) * 0.5 * face_size_ - 0.5);
      lk.row[i] = static_cast<float>((tt + 1.0) * 0.5 * face_size_ - 0.5);
      // range = depth along the face axis * |(x/z, y/z, 1)|
      lk.range_per_depth[i] = static_cast<float>(p_f.norm() / p_f.z());
      lk.face_used[f] = true;
      // The texels Trace's bilinear lookup can touch (its clamped x0, x0 + 1, y0, y0 + 1).
      const int tx = std::clamp(static_cast<int>(std::floor(lk.col[i])), 0, face_size_ - 2);
      const int ty = std::clamp(static_cast<int>(std::floor(lk.row[i])), 0, face_size_ - 2);
      lk.x0[f] = std::min(lk.x0[f], tx);
      lk.y0[f] = std::min(lk.y0[f], ty);
      lk.x1[f] = std::max(lk.x1[f], tx + 1);
      lk.y1[f] = std::max(lk.y1[f], ty + 1);
    }
    lookups_.push_back(std::move(lk));
  }

  // Program.
  const GLuint vs = Compile(GL_VERTEX_SHADER, kVertexShader);
  const GLuint fs = Compile(GL_FRAGMENT_SHADER, kFragmentShader);
  gl_->program = glCreateProgram();
  glAttachShader(gl_->program, vs);
  glAttachShader(gl_->program, fs);
  glLinkProgram(gl_->program);
  GLint linked = 0;
  glGetProgramiv(gl_->program, GL_LINK_STATUS, &linked);
  if (!linked) throw std::runtime_error("osmesa: shader program does not link");
  glDeleteShader(vs);
  glDeleteShader(fs);
  gl_->loc_view_proj = glGetUniformLocation(gl_->program, "view_proj");
  gl_->loc_emissive = glGetUniformLocation(gl_->program, "emissive");
  gl_->loc_scale = glGetUniformLocation(gl_->program, "light_scale");
  gl_->loc_tex = glGetUniformLocation(gl_->program, "albedo_tex");

  // Render target: radiance and range in a two-channel float texture, plus depth.
  glGenFramebuffers(1, &gl_->fbo);
  glBindFramebuffer(GL_FRAMEBUFFER, gl_->fbo);
  glGenTextures(1, &gl_->color);
  glBindTexture(GL_TEXTURE_2D, gl_->color);
  glTexImage2D(GL_TEXTURE_2D, 0, GL_RG32F, face_size_, face_size_, 0, GL_RG, GL_FLOAT, nullptr);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
  glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, gl_->color, 0);
  glGenRenderbuffers(1, &gl_->depth);
  glBindRenderbuffer(GL_RENDERBUFFER, gl_->depth);
  glRenderbufferStorage(GL_RENDERBUFFER, GL_DEPTH_COMPONENT32F, face_size_, face_size_);
  glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, gl_->depth);
  if (glCheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE) {
    throw std::runtime_error("osmesa: framebuffer incomplete");
  }

  // Textures with the scene's own mip chains, so both backends filter the same data.
  for (const Texture& tex : scene_.textures) {
    GLuint id;
    glGenTextures(1, &id);
    glBindTexture(GL_TEXTURE_2D, id);
    for (size_t l = 0; l < tex.levels.size(); ++l) {
      const cv::Mat& img = tex.levels[l];
      glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
      glTexImage2D(GL_TEXTURE_2D, static_cast<GLint>(l), GL_R32F, img.cols, img.rows, 0, GL_RED,
                   GL_FLOAT, img.ptr<float>());
    }
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAX_LEVEL, static_cast<GLint>(tex.levels.size() - 1));
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR_MIPMAP_LINEAR);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_REPEAT);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_REPEAT);
    gl_->textures.push_back(id);
  }

  auto upload = [](const Mesh& m, bool dynamic) {
    Gl::GpuMesh g;
    g.texture = m.texture;
    g.emissive = m.emissive;
    g.index_count = static_cast<GLsizei>(m.triangles.size() * 3);
    glGenVertexArrays(1, &g.vao);
    glBindVertexArray(g.vao);
    glGenBuffers(1, &g.vbo);
    glBindBuffer(GL_ARRAY_BUFFER, g.vbo);
    const std::vector<float> data = Interleave(m);
    glBufferData(GL_ARRAY_BUFFER, data.size() * sizeof(float), data.data(),
                 dynamic ? GL_DYNAMIC_DRAW : GL_STATIC_DRAW);
    glGenBuffers(1, &g.ebo);
    glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, g.ebo);
    glBufferData(GL_ELEMENT_ARRAY_BUFFER, m.triangles.size() * 3 * sizeof(int), m.triangles.data(),
                 GL_STATIC_DRAW);
    glVertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, 6 * sizeof(float), nullptr);
    glVertexAttribPointer(1, 2, GL_FLOAT, GL_FALSE, 6 * sizeof(float),
                          reinterpret_cast<void*>(3 * sizeof(float)));
    glVertexAttribPointer(2, 1, GL_FLOAT, GL_FALSE, 6 * sizeof(float),
                          reinterpret_cast<void*>(5 * sizeof(float)));
    glEnableVertexAttribArray(0);
    glEnableVertexAttribArray(1);
    glEnableVertexAttribArray(2);
    glBindVertexArray(0);
    return g;
  };
  // The static meshes drawn in batches, one per (texture, emissive) in the order each pair
  // first appears: a few dozen draws per face instead of one per mesh (a driver's per-draw
  // cost, not its rasterization, was most of a face's time). Each batch keeps its meshes'
  // triangles in scene order.
  for (const Mesh& m : BatchByMaterial(scene_.static_meshes))
    gl_->static_meshes.push_back(upload(m, false));
  for (size_t i = 0; i < scene_.dynamic_objects.size(); ++i) {
    gl_->dynamic_meshes.push_back(upload(scene_.DynamicMeshAt(i, 0.0), true));
  }
  gl_->readback.resize(static_cast<size_t>(face_size_) * face_size_ * 2);
  if (glGetError() != GL_NO_ERROR) throw std::runtime_error("osmesa: OpenGL error during setup");
}

void OsmesaRenderer::UpdateDynamic(double t) {
  if (!OSMesaMakeCurrent(gl_->context, gl_->dummy_buffer.data(), GL_UNSIGNED_BYTE, 16, 16)) {
    throw std::runtime_error("osmesa: cannot make the context current");
  }
  for (size_t i = 0; i < scene_.dynamic_objects.size(); ++i) {
    const std::vector<float> data = Interleave(scene_.DynamicMeshAt(i, t));
    glBindBuffer(GL_ARRAY_BUFFER, gl_->dynamic_meshes[i].vbo);
    glBufferSubData(GL_ARRAY_BUFFER, 0, data.size() * sizeof(float), data.data());
  }
}

void OsmesaRenderer::DrawScene(const Eigen::Matrix4f& clip_from_world, double t, int width,
                               int height) {
  glViewport(0, 0, width, height);
  glEnable(GL_DEPTH_TEST);
  glDisable(GL_CULL_FACE);
  glUseProgram(gl_->program);
  glUniform1i(gl_->loc_tex, 0);
  glUniform1f(gl_->loc_scale, scene_.light_scale(t));
  glActiveTexture(GL_TEXTURE0);
  glUniformMatrix4fv(gl_->loc_view_proj, 1, GL_FALSE, clip_from_world.data());
  glClearColor(0, 0, 0, 0);
  glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
  auto draw = [&](const Gl::GpuMesh& g) {
    glBindTexture(GL_TEXTURE_2D, gl_->textures[g.texture]);
    glUniform1f(gl_->loc_emissive, g.emissive);
    glBindVertexArray(g.vao);
    glDrawElements(GL_TRIANGLES, g.index_count, GL_UNSIGNED_INT, nullptr);
  };
  for (const auto& g : gl_->static_meshes) draw(g);
  for (const auto& g : gl_->dynamic_meshes) draw(g);
}

CameraFrame OsmesaRenderer::RenderPinhole(const SE3& T_w_c, const PinholeView& view, double t) {
  UpdateDynamic(t);
  const int W = view.width, H = view.height;
  // A framebuffer of the view's size.
  GLuint fbo, color, depth;
  glGenFramebuffers(1, &fbo);
  glBindFramebuffer(GL_FRAMEBUFFER, fbo);
  glGenTextures(1, &color);
  glBindTexture(GL_TEXTURE_2D, color);
  glTexImage2D(GL_TEXTURE_2D, 0, GL_RG32F, W, H, 0, GL_RG, GL_FLOAT, nullptr);
  glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, color, 0);
  glGenRenderbuffers(1, &depth);
  glBindRenderbuffer(GL_RENDERBUFFER, depth);
  glRenderbufferStorage(GL_RENDERBUFFER, GL_DEPTH_COMPONENT32F, W, H);
  glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, depth);

  // Projection that puts the pixel centre (u, v) at u = fx x/z + cx, v = fy y/z + cy
  // (camera y down; GL rows bottom-up, flipped on readback).
  Eigen::Matrix4f P = Eigen::Matrix4f::Zero();
  P(0, 0) = static_cast<float>(2.0 * view.fx / W);
  P(0, 2) = static_cast<float>(1.0 - 2.0 * (view.cx + 0.5) / W);
  P(1, 1) = static_cast<float>(2.0 * view.fy / H);
  P(1, 2) = static_cast<float>(2.0 * (view.cy + 0.5) / H - 1.0);
  P(2, 2) = -(kFar + kNear) / (kFar - kNear);
  P(2, 3) = -2.0f * kFar * kNear / (kFar - kNear);
  P(3, 2) = -1.0f;
  Eigen::Matrix4f gl_from_cam = Eigen::Matrix4f::Identity();
  gl_from_cam(1, 1) = -1.0f;
  gl_from_cam(2, 2) = -1.0f;
  DrawScene(P * gl_from_cam * T_w_c.Inverse().Matrix().cast<float>(), t, W, H);
  std::vector<float> buf(static_cast<size_t>(W) * H * 2);
  glReadPixels(0, 0, W, H, GL_RG, GL_FLOAT, buf.data());
  glBindFramebuffer(GL_FRAMEBUFFER, 0);
  glDeleteFramebuffers(1, &fbo);
  glDeleteTextures(1, &color);
  glDeleteRenderbuffers(1, &depth);

  CameraFrame frame;
  frame.radiance = cv::Mat::zeros(H, W, CV_32F);
  frame.range = cv::Mat::zeros(H, W, CV_32F);
  frame.valid = cv::Mat::zeros(H, W, CV_8U);
  frame.gray = cv::Mat::zeros(H, W, CV_8U);
  const float scale = 255.0f * sensor_.gain;
  for (int r = 0; r < H; ++r) {
    const int v = H - 1 - r;
    for (int u = 0; u < W; ++u) {
      const float* px = &buf[2 * (static_cast<size_t>(r) * W + u)];
      if (px[1] <= 0.0f) continue;
      frame.radiance.at<float>(v, u) = px[0];
      frame.range.at<float>(v, u) = 1.0f / px[1];
      frame.valid.at<uchar>(v, u) = 255;
      frame.gray.at<uchar>(v, u) =
          static_cast<uchar>(std::clamp(px[0] * scale + 0.5f, 0.0f, 255.0f));
    }
  }
  return frame;
}

OsmesaRenderer::~OsmesaRenderer() {
  if (gl_ && gl_->context) OSMesaDestroyContext(gl_->context);
}

void OsmesaRenderer::Trace(const std::vector<SE3>& T_w_c_all, double t,
                           std::vector<CameraFrame>& frames) {
  UpdateDynamic(t);
  const float half_extent = static_cast<float>(face_size_) / (face_size_ - 4);
  const int N = face_size_;
  glBindFramebuffer(GL_FRAMEBUFFER, gl_->fbo);

  // Perspective projection of a face: eye looks down -z, frustum half-width half_extent * near.
  Eigen::Matrix4f P = Eigen::Matrix4f::Zero();
  P(0, 0) = 1.0f / half_extent;
  P(1, 1) = 1.0f / half_extent;
  P(2, 2) = -(kFar + kNear) / (kFar - kNear);
  P(2, 3) = -2.0f * kFar * kNear / (kFar - kNear);
  P(3, 2) = -1.0f;
  Eigen::Matrix4f gl_from_face = Eigen::Matrix4f::Identity();  // x right, y up, z backward
  gl_from_face(1, 1) = -1.0f;
  gl_from_face(2, 2) = -1.0f;

  std::vector<cv::Mat> faces(6);
  for (size_t c = 0; c < rig_.size(); ++c) {
    const SE3 T_c_w = T_w_c_all[c].Inverse();
    const Lookup& lk = lookups_[c];
    for (int f = 0; f < 6; ++f) {
      if (!lk.face_used[f]) continue;
      Eigen::Matrix4d T_f_w = Eigen::Matrix4d::Identity();
      const Mat3 R_f_c = FaceRotation(f).transpose();
      T_f_w.topLeftCorner<3, 3>() = R_f_c * T_c_w.R();
      T_f_w.topRightCorner<3, 1>() = R_f_c * T_c_w.translation();
      const Eigen::Matrix4f view_proj = P * gl_from_face * T_f_w.cast<float>();
      // Only the face's part that the lens sees is rasterized and read back (a side face
      // of a 183 deg lens: the half towards the optical axis). GL rows count bottom-up.
      const int w = lk.x1[f] - lk.x0[f] + 1, h = lk.y1[f] - lk.y0[f] + 1;
      const int gl_y = N - 1 - lk.y1[f];
      glEnable(GL_SCISSOR_TEST);
      glScissor(lk.x0[f], gl_y, w, h);
      DrawScene(view_proj, t, N, N);
      glReadPixels(lk.x0[f], gl_y, w, h, GL_RG, GL_FLOAT, gl_->readback.data());
      glDisable(GL_SCISSOR_TEST);
      // Flip so row 0 is the top (camera y down); texels outside the part stay unread.
      faces[f].create(N, N, CV_32FC2);
      for (int r = 0; r < h; ++r) {
        std::memcpy(faces[f].ptr<float>(lk.y1[f] - r) + 2 * lk.x0[f],
                    gl_->readback.data() + 2 * static_cast<size_t>(r) * w, 2 * w * sizeof(float));
      }
    }

    // Resample the faces into the fisheye image.
    CameraFrame& frame = frames[c];
    const int W = frame.radiance.cols;
    tbb::parallel_for(
        tbb::blocked_range<size_t>(0, lk.face.size(), 4096),
        [&](const tbb::blocked_range<size_t>& range) {
          for (size_t i = range.begin(); i < range.end(); ++i) {
            if (lk.face[i] < 0) continue;
            const cv::Mat& face = faces[lk.face[i]];
            const float x = lk.col[i], y = lk.row[i];
            const int x0 = std::clamp(static_cast<int>(std::floor(x)), 0, N - 2);
            const int y0 = std::clamp(static_cast<int>(std::floor(y)), 0, N - 2);
            const float ax = std::clamp(x - x0, 0.0f, 1.0f), ay = std::clamp(y - y0, 0.0f, 1.0f);
            const cv::Vec2f s00 = face.at<cv::Vec2f>(y0, x0), s10 = face.at<cv::Vec2f>(y0, x0 + 1);
            const cv::Vec2f s01 = face.at<cv::Vec2f>(y0 + 1, x0),
                            s11 = face.at<cv::Vec2f>(y0 + 1, x0 + 1);
            const int v = static_cast<int>(i) / W, u = static_cast<int>(i) % W;
            // Inverse depth is affine over a plane: when the four texels lie on one plane
            // (s00 + s11 = s10 + s01) bilinear interpolation is exact; across a depth edge or
            // background take the nearest texel rather than blend two surfaces.
            const float dmin = std::min({s00[1], s10[1], s01[1], s11[1]});
            const float dmax = std::max({s00[1], s10[1], s01[1], s11[1]});
            const bool planar =
                dmin > 0.0f && std::abs(s00[1] + s11[1] - s10[1] - s01[1]) < 1e-3f * dmax;
            cv::Vec2f value;
            if (planar) {
              value = (1 - ay) * ((1 - ax) * s00 + ax * s10) + ay * ((1 - ax) * s01 + ax * s11);
            } else {
              const int nx = ax < 0.5f ? x0 : x0 + 1, ny = ay < 0.5f ? y0 : y0 + 1;
              value = face.at<cv::Vec2f>(ny, nx);
            }
            if (value[1] <= 0.0f) continue;
            frame.radiance.at<float>(v, u) = value[0];
            frame.range.at<float>(v, u) = lk.range_per_depth[i] / value[1];
            frame.valid.at<unsigned char>(v, u) = 255;
          }
        });
  }
  glBindFramebuffer(GL_FRAMEBUFFER, 0);
}

}  // namespace mfvins::render
