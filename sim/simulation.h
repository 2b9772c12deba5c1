#pragma once
// One simulated sequence, in memory: the scenario's garage, trajectory, rig, IMU samples,
// camera frames and LiDAR scans, all derived from the scenario and its seeds. It is the
// producer behind `mfvins sim` (EuRoC export) and SimulatedStream (tests, benchmarks).
//
// Time: t = 0 is the start of the trajectory on the IMU clock. Camera k's frame stamped
// t_cam shows the world at IMU time t_cam + timeshift_cam_imu (Kalibr convention), so each
// camera is rendered at its own body pose. Stamps in files are base_ns + t * 1e9.

#include <memory>
#include <string>
#include <vector>

#include "mfvins/io/sensor_stream.h"
#include "renderer/embree_renderer.h"
#include "sim/imu_simulator.h"
#include "sim/scenario.h"

namespace mfvins::sim {

struct LidarOptions {
  int beams = 32;
  double vertical_fov_deg = 90.0;
  int columns = 1024;
  double rate_hz = 10.0;
  double min_range = 0.3, max_range = 50.0;
  SE3 T_b_l = SE3(Quat::Identity(), Vec3(0, 0, 0.3));
};
LidarOptions LoadLidarOptions(const std::string& path);

struct LidarScan {
  double t = 0.0;                       // IMU clock [s]
  std::vector<Eigen::Vector4f> points;  // x, y, z in the LiDAR frame [m], range; hits only
};

struct SimulationOptions {
  render::Backend backend = render::Backend::kEmbree;
  bool render = true;
  bool imu = true;            // false: no IMU samples (single renders)
  int supersample = 1;        // Embree rays per pixel (n x n)
  double camera_rate = 20.0;  // [Hz]
  double duration = 0.0;      // > 0 overrides the scenario's
  int64_t base_ns = 1700000000000000000;
  std::string lidar_config;  // empty: LidarOptions defaults
};

class Simulation {
 public:
  Simulation(Scenario scenario, SimulationOptions options = {});

  const Scenario& scenario() const { return scenario_; }
  const Trajectory& trajectory() const { return *trajectory_; }
  // The rig that renders the images (the scenario's camchain: the truth).
  const CameraRig& rig() const { return rig_; }
  // The calibration handed to MFVINS: rig() under the scenario's calibration_error (the same
  // rig when it has none). SimulatedStream and the EuRoC export give this one.
  const CameraRig& handed_rig() const { return handed_rig_; }
  const ImuCalibration& imu_calibration() const { return imu_calibration_; }
  const LidarOptions& lidar() const { return lidar_; }
  double duration() const { return duration_; }
  double camera_rate() const { return options_.camera_rate; }
  int64_t ToNs(double t) const {
    return options_.base_ns + static_cast<int64_t>(std::llround(t * 1e9));
  }

  const std::vector<ImuMeasurement>& imu() const { return imu_; }
  std::vector<double> FrameTimes() const;  // camera stamps [s]
  std::vector<double> LidarTimes() const;
  // All cameras of the frame stamped t_cam, each at its own IMU time.
  std::vector<render::CameraFrame> RenderFrame(double t_cam);
  // Sub-frame instants the frame stamped t_cam integrates over (sensor.exposure_ms): 1 for
  // an instant exposure or a body at rest.
  int ExposureSamples(double t_cam) const;
  LidarScan ScanLidar(double t);
  const render::Scene& scene() const { return *scene_; }
  render::Renderer& renderer() { return *renderer_; }

 private:
  Scenario scenario_;
  SimulationOptions options_;
  std::shared_ptr<Trajectory> trajectory_;
  std::unique_ptr<render::Scene> scene_;
  CameraRig rig_, handed_rig_;
  ImuCalibration imu_calibration_;
  LidarOptions lidar_;
  double duration_ = 0.0;
  std::vector<ImuMeasurement> imu_;
  std::unique_ptr<render::Renderer> renderer_;
  std::unique_ptr<render::EmbreeRenderer> lidar_caster_;  // for LiDAR when rendering with GL
};

// The in-memory SensorStream over a Simulation: no disk round trip.
class SimulatedStream : public SensorStream {
 public:
  explicit SimulatedStream(Simulation& sim, bool with_depth = false);
  std::optional<SensorEvent> Next() override;
  const CameraRig& rig() const override { return sim_.handed_rig(); }
  const ImuCalibration& imu_calibration() const override { return sim_.imu_calibration(); }

 private:
  Simulation& sim_;
  bool with_depth_;
  std::vector<double> frame_times_;
  size_t imu_index_ = 0, frame_index_ = 0;
};

// The occluder of the occlusion scenarios: a person walking ahead of the robot.
render::DynamicObject MakeOccluder(std::shared_ptr<const Trajectory> trajectory,
                                   const OccluderOptions& options, int texture);

}  // namespace mfvins::sim
