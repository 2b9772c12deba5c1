#include "renderer/renderer.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>

#include "renderer/embree_renderer.h"
#include "renderer/osmesa_renderer.h"

namespace mfvins::render {
namespace {
// std::clamp(std::lround(value), 0, 255) without the library call: rounds halves away from
// zero, as lround does (the fraction is exact below 2^23).
inline unsigned char RoundToDn(float value) {
  if (!(value > 0.0f)) return 0;  // negative, zero and NaN
  if (value >= 255.0f) return 255;
  const int i = static_cast<int>(value);
  return static_cast<unsigned char>(i + (value - static_cast<float>(i) >= 0.5f));
}
}  // namespace

Renderer::Renderer(const Scene& scene, std::vector<RigCamera> rig, SensorOptions sensor)
    : scene_(scene), rig_(std::move(rig)), sensor_(std::move(sensor)) {
  for (const RigCamera& cam : rig_) bearings_.push_back(BearingTable::Compute(cam.lens));
  sensor_.exposure.resize(rig_.size(), 1.0f);
}

std::vector<CameraFrame> Renderer::Render(const SE3& T_w_b, double t) {
  std::vector<SE3> T_w_c;
  for (const RigCamera& cam : rig_) T_w_c.push_back(T_w_b * cam.T_b_c);
  return RenderCameras(T_w_c, t);
}

std::vector<CameraFrame> Renderer::BlankFrames() const {
  std::vector<CameraFrame> frames(rig_.size());
  for (size_t i = 0; i < rig_.size(); ++i) {
    const int w = rig_[i].lens.width(), h = rig_[i].lens.height();
    frames[i].radiance = cv::Mat::zeros(h, w, CV_32F);
    frames[i].range = cv::Mat::zeros(h, w, CV_32F);
    frames[i].valid = cv::Mat::zeros(h, w, CV_8U);
  }
  return frames;
}

std::vector<CameraFrame> Renderer::RenderCameras(const std::vector<SE3>& T_w_c, double t) {
  return RenderExposure({ExposureSample{T_w_c, t}});
}

std::vector<CameraFrame> Renderer::RenderExposure(const std::vector<ExposureSample>& samples) {
  if (samples.empty() || samples.size() % 2 == 0)
    throw std::invalid_argument("RenderExposure: an odd number of instants");
  for (const ExposureSample& s : samples) {
    if (s.T_w_c.size() != rig_.size())
      throw std::invalid_argument("RenderExposure: one pose per camera");
  }
  const size_t mid = samples.size() / 2;
  std::vector<CameraFrame> frames = BlankFrames();
  Trace(samples[mid].T_w_c, samples[mid].t, frames);
  if (samples.size() > 1) {
    const double w = 1.0 / static_cast<double>(samples.size());
    for (CameraFrame& f : frames) f.radiance *= w;
    for (size_t k = 0; k < samples.size(); ++k) {
      if (k == mid) continue;
      std::vector<CameraFrame> sub = BlankFrames();
      Trace(samples[k].T_w_c, samples[k].t, sub);
      for (size_t i = 0; i < frames.size(); ++i)
        cv::scaleAdd(sub[i].radiance, w, frames[i].radiance, frames[i].radiance);
    }
  }
  const double t = samples[mid].t;
  // Each camera draws its own noise stream, so the cameras may go in parallel: the images are
  // the same as one after the other.
  tbb::parallel_for(size_t(0), rig_.size(), [&](size_t i) {
    ApplySensorModel(sensor_, static_cast<int>(i), t, bearings_[i], frames[i]);
  });
  return frames;
}

void ApplySensorModel(const SensorOptions& sensor, int camera_index, double t,
                      const BearingTable& bearings, CameraFrame& frame) {
  const float exposure =
      camera_index < static_cast<int>(sensor.exposure.size()) ? sensor.exposure[camera_index] : 1.f;
  const float scale = 255.0f * exposure * sensor.gain;
  // The noise stream depends only on (seed, camera, time in ns).
  const uint64_t t_ns = static_cast<uint64_t>(std::llround(t * 1e9));
  std::mt19937_64 rng(sensor.noise_seed * 0x9E3779B97F4A7C15ull ^ (t_ns + 0x632BE59BD9B4E019ull) ^
                      (static_cast<uint64_t>(camera_index) << 56));
  std::normal_distribution<float> noise(0.0f, 1.0f);
  frame.gray.create(frame.radiance.size(), CV_8U);
  for (int v = 0; v < frame.radiance.rows; ++v) {
    const float* rad = frame.radiance.ptr<float>(v);
    const unsigned char* ok = frame.valid.ptr<unsigned char>(v);
    unsigned char* out = frame.gray.ptr<unsigned char>(v);
    for (int u = 0; u < frame.radiance.cols; ++u) {
      const size_t i = static_cast<size_t>(v) * bearings.width + u;
      if (!bearings.valid[i]) {
        out[u] = 0;  // outside the lens circle: the sensor is dark there
        continue;
      }
      float value = ok[u] ? rad[u] * scale : 0.0f;
      if (sensor.vignetting > 0.0f) {
        const float cos_t = std::max(0.0f, bearings.bearings[i].z());
        value *= 1.0f - sensor.vignetting * (1.0f - cos_t * cos_t * cos_t * cos_t);
      }
      if (sensor.noise_std_dn > 0.0f) value += sensor.noise_std_dn * noise(rng);
      out[u] = RoundToDn(value);
    }
  }
}

Backend ParseBackend(const std::string& name) {
  if (name == "embree") return Backend::kEmbree;
  if (name == "osmesa") return Backend::kOsmesa;
  throw std::invalid_argument("unknown renderer '" + name + "' (expected embree or osmesa)");
}

std::unique_ptr<Renderer> MakeRenderer(Backend backend, const Scene& scene,
                                       std::vector<RigCamera> rig, SensorOptions sensor,
                                       int supersample) {
  if (backend == Backend::kEmbree) {
    return std::make_unique<EmbreeRenderer>(scene, std::move(rig), std::move(sensor),
                                            EmbreeOptions{supersample});
  }
  return std::make_unique<OsmesaRenderer>(scene, std::move(rig), std::move(sensor));
}

}  // namespace mfvins::render
