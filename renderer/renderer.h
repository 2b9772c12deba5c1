#pragma once
// The renderer interface shared by the Embree ray tracer and the OSMesa rasterizer: given
// the rig, the body pose and the time, every camera gets an 8-bit grayscale image, a range
// image (metres along the ray, 0 = nothing) and a validity mask.

#include <memory>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "mfvins/geometry/se3.h"
#include "renderer/scene.h"
#include "renderer/true_lens.h"

namespace mfvins::render {

struct RigCamera {
  std::string name;
  TrueFisheyeLens lens;
  SE3 T_b_c;  // camera in body
};

// Per-camera sensor: exposure and gain, vignetting, read noise. Applied identically after
// either backend, so the backends differ only in what they trace or rasterize.
struct SensorOptions {
  std::vector<float> exposure;  // per camera, multiplies radiance (default 1)
  float gain = 1.0f;            // global gain
  float vignetting = 0.0f;      // brightness falls by this fraction at 90 deg (cos^4-like)
  float noise_std_dn = 0.0f;    // Gaussian read noise [digital numbers]
  uint64_t noise_seed = 1;      // noise is a function of (seed, camera, time): reproducible
};

struct CameraFrame {
  cv::Mat radiance;  // CV_32F, linear, before the sensor
  cv::Mat gray;      // CV_8U
  cv::Mat range;     // CV_32F metres along the ray, 0 where nothing was hit
  cv::Mat valid;     // CV_8U, 255 where the lens sees a surface
};

class Renderer {
 public:
  virtual ~Renderer() = default;
  // Every camera of the rig at body pose T_w_b and time t [s].
  std::vector<CameraFrame> Render(const SE3& T_w_b, double t);
  // Every camera at its own pose T_w_c (cameras with time offsets see the body at different
  // times); moving objects are placed at time t.
  std::vector<CameraFrame> RenderCameras(const std::vector<SE3>& T_w_c, double t);
  // One exposure integrated over time: the cameras' poses and the scene's time at sub-frame
  // instants spread evenly over the exposure (an odd count, the middle one the frame's stamp).
  // The radiance is their mean, so whatever moves across the image is smeared along its
  // path; range and validity are the middle instant's, and so is the read noise. One sample
  // is RenderCameras itself.
  struct ExposureSample {
    std::vector<SE3> T_w_c;
    double t = 0.0;
  };
  std::vector<CameraFrame> RenderExposure(const std::vector<ExposureSample>& samples);
  virtual std::string name() const = 0;
  const std::vector<RigCamera>& rig() const { return rig_; }
  SensorOptions& sensor() { return sensor_; }

 protected:
  Renderer(const Scene& scene, std::vector<RigCamera> rig, SensorOptions sensor);
  // Fills radiance, range and valid for every camera.
  virtual void Trace(const std::vector<SE3>& T_w_c, double t, std::vector<CameraFrame>& frames) = 0;
  // Zeroed radiance, range and validity for every camera.
  std::vector<CameraFrame> BlankFrames() const;

  const Scene& scene_;
  std::vector<RigCamera> rig_;
  std::vector<BearingTable> bearings_;
  SensorOptions sensor_;
};

// Radiance to 8-bit through exposure, gain, vignetting and noise.
void ApplySensorModel(const SensorOptions& sensor, int camera_index, double t,
                      const BearingTable& bearings, CameraFrame& frame);

enum class Backend { kEmbree, kOsmesa };
Backend ParseBackend(const std::string& name);  // "embree" | "osmesa", throws otherwise
// `supersample` (Embree only): n x n rays per pixel.
std::unique_ptr<Renderer> MakeRenderer(Backend backend, const Scene& scene,
                                       std::vector<RigCamera> rig, SensorOptions sensor = {},
                                       int supersample = 1);

}  // namespace mfvins::render
