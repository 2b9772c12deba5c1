#include "apps/calib_command.h"

#include <cmath>
#include <cstdio>
#include <memory>

#include "mfvins/camera/kannala_brandt.h"
#include "mfvins/io/kalibr_yaml.h"

namespace mfvins::app {
namespace {

struct CalibOptions {
  std::string camchain = "config/camchain-imucam.yaml";
  std::string imu;
};

constexpr double kRadToDeg = 180.0 / M_PI;

void PrintCamera(const CameraCalibration& c) {
  const auto model = MakeCameraModel(c);
  // Largest incidence angle seen on the sensor, and the worst project(unproject(px)) error,
  // over every 4th pixel.
  double max_theta = 0.0, worst_px = 0.0;
  int valid = 0, total = 0;
  for (int v = 0; v < c.height; v += 4) {
    for (int u = 0; u < c.width; u += 4) {
      ++total;
      const auto bearing = model->Unproject(Vec2(u, v));
      if (!bearing) continue;
      const auto px = model->Project(*bearing);
      if (!px) continue;
      ++valid;
      max_theta = std::max(max_theta, IncidenceAngle(*bearing));
      worst_px = std::max(worst_px, (*px - Vec2(u, v)).norm());
    }
  }
  const Vec3 axis_b = c.T_b_c().R() * Vec3::UnitZ();
  const Vec3 t_b_c = c.T_b_c().translation();
  std::printf("%s  %s/%s %dx%d  model=%s  lens limit %.1f deg  widest ray on sensor %.2f deg\n",
              c.label.c_str(), c.camera_model.c_str(), c.distortion_model.c_str(), c.width,
              c.height, model->ModelName().c_str(), model->MaxIncidenceAngle() * kRadToDeg,
              max_theta * kRadToDeg);
  std::printf(
      "      axis in body (%+.3f %+.3f %+.3f)  position (%+.3f %+.3f %+.3f) m  "
      "timeshift %+.4f s  round trip %.1e px on %d/%d pixels\n",
      axis_b.x(), axis_b.y(), axis_b.z(), t_b_c.x(), t_b_c.y(), t_b_c.z(), c.timeshift_cam_imu,
      worst_px, valid, total);
}

}  // namespace

void AddCalibCommand(CLI::App& app) {
  auto opts = std::make_shared<CalibOptions>();
  CLI::App* cmd = app.add_subcommand("calib", "Validate and summarize Kalibr calibration files");
  cmd->add_option("--camchain", opts->camchain, "Kalibr camchain-imucam.yaml")
      ->capture_default_str();
  cmd->add_option("--imu", opts->imu, "Kalibr imu.yaml (optional)");
  cmd->callback([opts]() {
    const CameraRig rig = LoadCamchain(opts->camchain);
    std::printf("%s: %zu camera(s)\n", opts->camchain.c_str(), rig.cameras.size());
    for (const CameraCalibration& c : rig.cameras) PrintCamera(c);
    if (!opts->imu.empty()) {
      const ImuCalibration imu = LoadImuCalibration(opts->imu);
      std::printf(
          "%s: %.0f Hz  gyro %.3e rad/s/sqrt(Hz) (rw %.3e)  accel %.3e m/s^2/sqrt(Hz) "
          "(rw %.3e)\n",
          opts->imu.c_str(), imu.update_rate, imu.gyroscope_noise_density,
          imu.gyroscope_random_walk, imu.accelerometer_noise_density,
          imu.accelerometer_random_walk);
    }
  });
}

}  // namespace mfvins::app
