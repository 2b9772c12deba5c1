#include "sim/simulation.h"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <random>

#include "mfvins/io/config_error.h"
#include "renderer/render_rig.h"
#include "sim/procedural_textures.h"

namespace mfvins::sim {

LidarOptions LoadLidarOptions(const std::string& path) {
  YAML::Node y;
  try {
    y = YAML::LoadFile(path);
  } catch (const YAML::Exception& e) {
    throw ConfigError(path, "", std::string("cannot read: ") + e.what());
  }
  LidarOptions o;
  auto get = [&](const char* key, auto* out) {
    if (!y[key]) throw ConfigError(path, key, "missing");
    try {
      *out = y[key].as<std::decay_t<decltype(*out)>>();
    } catch (const YAML::Exception&) {
      throw ConfigError(path, key, "wrong type");
    }
  };
  get("beams", &o.beams);
  get("vertical_fov_deg", &o.vertical_fov_deg);
  get("columns", &o.columns);
  get("rate_hz", &o.rate_hz);
  get("min_range", &o.min_range);
  get("max_range", &o.max_range);
  std::vector<std::vector<double>> T;
  get("T_b_l", &T);
  if (T.size() != 4 || T[0].size() != 4) throw ConfigError(path, "T_b_l", "expected a 4x4 matrix");
  Mat4 M;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) M(r, c) = T[r].at(c);
  o.T_b_l = SE3(NormalizeRotation(M.topLeftCorner<3, 3>()), Vec3(M.topRightCorner<3, 1>()));
  if (o.beams < 1 || o.columns < 1 || !(o.rate_hz > 0))
    throw ConfigError(path, "beams", "must be positive");
  return o;
}

render::DynamicObject MakeOccluder(std::shared_ptr<const Trajectory> trajectory,
                                   const OccluderOptions& o, int texture) {
  render::DynamicObject obj{PersonMesh(texture), nullptr};
  // The person walks ahead along the robot's heading, facing away from it, with a small
  // sideways sway of the gait.
  obj.T_w_o = [trajectory, o](double t) {
    const SE3 T_w_b = trajectory->Pose(t);
    const Mat3 R = T_w_b.R();
    const double yaw = std::atan2(R(1, 0), R(0, 0));
    const Vec3 forward(std::cos(yaw), std::sin(yaw), 0.0), left(-std::sin(yaw), std::cos(yaw), 0.0);
    const double sway = 0.04 * std::sin(2 * M_PI * 0.9 * t + o.gait_phase);
    const Vec3 p = T_w_b.translation() + o.distance * forward + (o.lateral + sway) * left;
    return SE3(ExpQuat(Vec3(0, 0, yaw)), Vec3(p.x(), p.y(), 0.0));
  };
  return obj;
}

Simulation::Simulation(Scenario scenario, SimulationOptions options)
    : scenario_(std::move(scenario)), options_(options) {
  trajectory_ = std::make_shared<Trajectory>(scenario_.trajectory);
  duration_ = trajectory_->duration();
  const double limit = options_.duration > 0 ? options_.duration : scenario_.duration;
  if (limit > 0) duration_ = std::min(duration_, limit);

  std::vector<render::DynamicObject> extra;
  if (scenario_.occluder.enabled)
    extra.push_back(MakeOccluder(trajectory_, scenario_.occluder, -1));
  scene_ = std::make_unique<render::Scene>(BuildParkingGarage(scenario_.world, std::move(extra)));
  rig_ = LoadCamchain(scenario_.camchain);
  try {
    handed_rig_ = HandedCalibration(rig_, scenario_.calibration_error);
  } catch (const std::invalid_argument& e) {
    throw ConfigError(scenario_.file, "calibration_error", e.what());
  }
  imu_calibration_ = LoadImuCalibration(scenario_.imu);
  if (!options_.lidar_config.empty()) lidar_ = LoadLidarOptions(options_.lidar_config);

  ImuSimOptions imu;
  imu.noise = imu_calibration_;
  // Every sensor noise stream from the world seed, redrawn by the noise seed (scenario.h).
  const uint64_t noise = NoiseSeedFor(scenario_.world.seed, scenario_.noise_seed);
  imu.seed = noise;
  Rng bias_rng = StreamFor(noise, "sensor.imu.bias");
  std::normal_distribution<double> n(0.0, 1.0);
  imu.initial_gyro_bias = 0.002 * Vec3(n(bias_rng), n(bias_rng), n(bias_rng));
  imu.initial_accel_bias = 0.03 * Vec3(n(bias_rng), n(bias_rng), n(bias_rng));
  if (options_.imu) imu_ = SimulateImu(*trajectory_, imu, duration_);

  if (1e-3 * scenario_.sensor.exposure_ms >= 1.0 / options_.camera_rate)
    throw ConfigError(scenario_.file, "sensor/exposure_ms",
                      "the exposure must be shorter than the frame interval at " +
                          std::to_string(options_.camera_rate) + " Hz");
  if (options_.render) {
    render::SensorOptions sensor;
    sensor.noise_std_dn = scenario_.sensor.noise_std_dn;
    sensor.vignetting = scenario_.sensor.vignetting;
    sensor.exposure = scenario_.sensor.exposure;
    sensor.noise_seed = noise;
    render::TrueLensOptions lens;
    lens.unmodelled_px_at_90deg = scenario_.sensor.lens_unmodelled_px;
    renderer_ =
        render::MakeRenderer(options_.backend, *scene_, render::MakeRenderRig(rig_, lens), sensor);
  }
}

std::vector<double> Simulation::FrameTimes() const {
  // Stamps start one frame in so every camera's IMU time (stamp + shift) is >= 0.
  std::vector<double> t;
  for (int k = 1;; ++k) {
    const double tc = k / options_.camera_rate;
    bool inside = true;
    for (const auto& c : rig_.cameras) inside &= tc + c.timeshift_cam_imu <= duration_;
    if (!inside) break;
    t.push_back(tc);
  }
  return t;
}

std::vector<double> Simulation::LidarTimes() const {
  std::vector<double> t;
  for (int k = 0; k / lidar_.rate_hz <= duration_; ++k) t.push_back(k / lidar_.rate_hz);
  return t;
}

int Simulation::ExposureSamples(double t_cam) const {
  const double e = 1e-3 * scenario_.sensor.exposure_ms;
  if (e <= 0.0) return 1;
  if (scenario_.sensor.exposure_samples > 0) return scenario_.sensor.exposure_samples;
  // The image motion over the exposure, from the body's turn and its travel seen at 1 m, in
  // pixels of the longest focal length; then enough instants that no step exceeds half a
  // pixel (the midpoint rule: N instants are e / N apart). A smear under half a pixel is not
  // modelled: one instant.
  const double t = t_cam + rig_.cameras[0].timeshift_cam_imu;
  const SE3 a = trajectory_->Pose(t - 0.5 * e), b = trajectory_->Pose(t + 0.5 * e);
  const double turn = Eigen::AngleAxisd(a.R().transpose() * b.R()).angle();
  const double travel = (b.translation() - a.translation()).norm() / 1.0;
  double focal = 0.0;
  for (const auto& c : rig_.cameras) focal = std::max(focal, c.intrinsics[0]);
  const double blur_px = focal * (turn + travel);
  return std::min(63, 2 * static_cast<int>(std::floor(blur_px + 0.5)) + 1);
}

std::vector<render::CameraFrame> Simulation::RenderFrame(double t_cam) {
  if (!renderer_) throw std::logic_error("Simulation was built without rendering");
  const int n = ExposureSamples(t_cam);
  const double e = 1e-3 * scenario_.sensor.exposure_ms;
  std::vector<render::Renderer::ExposureSample> samples(n);
  for (int k = 0; k < n; ++k) {
    // The middle instant is the stamp itself (n is odd), so one instant is today's image.
    const double offset = n == 1 ? 0.0 : ((k + 0.5) / n - 0.5) * e;
    for (size_t i = 0; i < rig_.cameras.size(); ++i) {
      const double t_imu = t_cam + rig_.cameras[i].timeshift_cam_imu + offset;
      samples[k].T_w_c.push_back(trajectory_->Pose(t_imu) * rig_.cameras[i].T_b_c());
    }
    samples[k].t = t_cam + rig_.cameras[0].timeshift_cam_imu + offset;
  }
  return renderer_->RenderExposure(samples);
}

LidarScan Simulation::ScanLidar(double t) {
  render::EmbreeRenderer* caster = dynamic_cast<render::EmbreeRenderer*>(renderer_.get());
  if (!caster) {
    if (!lidar_caster_)
      lidar_caster_ =
          std::make_unique<render::EmbreeRenderer>(*scene_, std::vector<render::RigCamera>{});
    caster = lidar_caster_.get();
  }
  const SE3 T_w_l = trajectory_->Pose(t) * lidar_.T_b_l;
  std::vector<Eigen::Vector3f> origins, dirs_w;
  std::vector<Eigen::Vector3f> dirs_l;
  const double half = 0.5 * lidar_.vertical_fov_deg * M_PI / 180.0;
  for (int b = 0; b < lidar_.beams; ++b) {
    const double el = lidar_.beams == 1 ? 0.0 : -half + 2 * half * b / (lidar_.beams - 1);
    for (int c = 0; c < lidar_.columns; ++c) {
      const double az = 2 * M_PI * c / lidar_.columns;
      const Vec3 d_l(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el));
      dirs_l.push_back(d_l.cast<float>());
      dirs_w.push_back((T_w_l.R() * d_l).cast<float>());
      origins.push_back(T_w_l.translation().cast<float>());
    }
  }
  const std::vector<float> r =
      caster->CastRays(origins, dirs_w, static_cast<float>(lidar_.min_range),
                       static_cast<float>(lidar_.max_range), t);
  LidarScan scan;
  scan.t = t;
  for (size_t i = 0; i < r.size(); ++i) {
    if (r[i] <= 0) continue;
    const Eigen::Vector3f p = dirs_l[i] * r[i];
    scan.points.emplace_back(p.x(), p.y(), p.z(), r[i]);
  }
  return scan;
}

SimulatedStream::SimulatedStream(Simulation& sim, bool with_depth)
    : sim_(sim), with_depth_(with_depth), frame_times_(sim.FrameTimes()) {}

std::optional<SensorEvent> SimulatedStream::Next() {
  const auto& imu = sim_.imu();
  const bool imu_left = imu_index_ < imu.size(), frame_left = frame_index_ < frame_times_.size();
  if (!imu_left && !frame_left) return std::nullopt;
  SensorEvent e;
  if (imu_left &&
      (!frame_left || sim_.ToNs(imu[imu_index_].t) <= sim_.ToNs(frame_times_[frame_index_]))) {
    const ImuMeasurement& m = imu[imu_index_++];
    e.type = SensorEvent::Type::kImu;
    e.imu.t_ns = sim_.ToNs(m.t);
    e.imu.gyro = m.gyro;
    e.imu.accel = m.accel;
    return e;
  }
  const double t = frame_times_[frame_index_++];
  e.type = SensorEvent::Type::kFrame;
  e.frame.t_ns = sim_.ToNs(t);
  for (auto& f : sim_.RenderFrame(t)) {
    e.frame.images.push_back(f.gray);
    if (with_depth_) e.frame.depth.push_back(f.range);
  }
  return e;
}

}  // namespace mfvins::sim
