#include "sim/euroc_writer.h"

#include <tbb/task_group.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <opencv2/imgcodecs.hpp>
#include <stdexcept>

namespace mfvins::sim {
namespace fs = std::filesystem;
namespace {

FILE* OpenCsv(const fs::path& path, const char* header) {
  fs::create_directories(path.parent_path());
  FILE* f = std::fopen(path.c_str(), "w");
  if (!f) throw std::runtime_error(path.string() + ": cannot write");
  std::fprintf(f, "%s\n", header);
  return f;
}

void WriteText(const fs::path& path, const std::string& text) {
  fs::create_directories(path.parent_path());
  std::ofstream out(path);
  out << text;
  if (!out) throw std::runtime_error(path.string() + ": cannot write");
}

std::string MatrixRows(const Mat4& T) {
  char buf[512];
  std::string s;
  for (int r = 0; r < 4; ++r) {
    std::snprintf(buf, sizeof(buf), "%s%.17g, %.17g, %.17g, %.17g", r ? ",\n         " : "",
                  T(r, 0), T(r, 1), T(r, 2), T(r, 3));
    s += buf;
  }
  return s;
}

// The part every EuRoC sensor.yaml starts with: type, comment and T_BS (sensor in body).
std::string SensorYamlHeader(const std::string& type, const std::string& comment,
                             const Mat4& T_b_s) {
  return "sensor_type: " + type + "\ncomment: " + comment +
         "\nT_BS:\n  cols: 4\n  rows: 4\n  data: [" + MatrixRows(T_b_s) + "]\n";
}

class Progress {
 public:
  Progress(int total, bool enabled)
      : total_(total), enabled_(enabled), start_(std::chrono::steady_clock::now()) {}
  // Redraws at most twice a second (and at the end), so logs stay short.
  void Update(int done) {
    if (!enabled_ || total_ <= 0) return;
    const double el =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
    if (!tty_) {
      // Logs: a line every 10 %.
      const int decile = 10 * done / total_;
      if (decile == last_decile_ && done < total_) return;
      last_decile_ = decile;
      std::fprintf(stderr, "[sim] %d/%d frames (%d %%)  %.0f s elapsed  ETA %.0f s\n", done, total_,
                   100 * done / total_, el, done > 0 ? el / done * (total_ - done) : 0.0);
      return;
    }
    if (done < total_ && el - last_ < 0.5) return;
    last_ = el;
    const double eta = done > 0 ? el / done * (total_ - done) : 0.0;
    const int width = 30, filled = width * done / total_;
    std::fprintf(stderr, "\r[sim] [%s%s] %d/%d frames  %.0f s elapsed  ETA %.0f s ",
                 std::string(filled, '#').c_str(), std::string(width - filled, '.').c_str(), done,
                 total_, el, eta);
    if (done == total_) std::fprintf(stderr, "\n");
  }

 private:
  int total_;
  bool enabled_;
  double last_ = -1.0;
  int last_decile_ = -1;
  bool tty_ = isatty(fileno(stderr)) != 0;
  std::chrono::steady_clock::time_point start_;
};

}  // namespace

ExportSummary ExportEuroc(Simulation& sim, const ExportOptions& o) {
  const auto t_start = std::chrono::steady_clock::now();
  const fs::path root(o.out), mav0 = root / "mav0";
  fs::create_directories(mav0);
  ExportSummary summary;

  // Calibration as the estimator will read it.
  // Under a scenario's calibration_error this is the perturbed calibration a user would have;
  // the rig that rendered the images is then under truth/.
  const bool miscalibrated = !sim.scenario().calibration_error.empty();
  SaveCamchain(sim.handed_rig(), (root / "camchain-imucam.yaml").string());
  if (miscalibrated) {
    fs::create_directories(root / "truth");
    SaveCamchain(sim.rig(), (root / "truth" / "camchain-imucam.yaml").string());
  }
  SaveImuCalibration(sim.imu_calibration(), (root / "imu.yaml").string());
  {
    // Written only for a finite exposure, so instant datasets keep their files as they were.
    const double exposure_ms = sim.scenario().sensor.exposure_ms;
    const std::string exposure =
        exposure_ms > 0.0 ? "exposure_ms: " + cv::format("%g", exposure_ms) +
                                "  # images integrated over it, centred on their stamps\n"
                          : "";
    char buf[1024];
    std::snprintf(
        buf, sizeof(buf),
        "scenario: %s\nscenario_file: %s\nworld_seed: %llu\nnoise_seed: %llu\nduration: %.6f\n"
        "path_length: %.4f\ntime_base_ns: %lld\ndepth: range_along_ray_mm\n%s%s",
        sim.scenario().name.c_str(), sim.scenario().file.c_str(),
        static_cast<unsigned long long>(sim.scenario().world.seed),
        static_cast<unsigned long long>(sim.scenario().noise_seed), sim.duration(),
        sim.trajectory().DistanceAt(sim.duration()), static_cast<long long>(sim.ToNs(0.0)),
        miscalibrated ? "calibration: perturbed  # by the scenario's calibration_error\n"
                        "true_camchain: truth/camchain-imucam.yaml  # the rig that rendered it\n"
                      : "",
        exposure.c_str());
    WriteText(root / "sim_info.yaml", buf);
  }

  // IMU and ground truth at the IMU rate.
  FILE* imu = OpenCsv(mav0 / "imu0" / "data.csv",
                      "#timestamp [ns],w_RS_S_x [rad s^-1],w_RS_S_y [rad s^-1],w_RS_S_z [rad s^-1],"
                      "a_RS_S_x [m s^-2],a_RS_S_y [m s^-2],a_RS_S_z [m s^-2]");
  FILE* gt = OpenCsv(
      mav0 / "state_groundtruth_estimate0" / "data.csv",
      "#timestamp, p_RS_R_x [m], p_RS_R_y [m], p_RS_R_z [m], q_RS_w [], q_RS_x [], q_RS_y [], "
      "q_RS_z [], v_RS_R_x [m s^-1], v_RS_R_y [m s^-1], v_RS_R_z [m s^-1], b_w_RS_S_x [rad s^-1], "
      "b_w_RS_S_y [rad s^-1], b_w_RS_S_z [rad s^-1], b_a_RS_S_x [m s^-2], b_a_RS_S_y [m s^-2], "
      "b_a_RS_S_z [m s^-2]");
  std::ofstream tum(root / "groundtruth.tum");
  tum.precision(9);
  // The scenario's faults go into the files (the ground truth stays true).
  FaultInjector faults(sim.scenario().faults);
  auto write_imu = [&](const ImuSample& s) {
    std::fprintf(imu, "%lld,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g\n", static_cast<long long>(s.t_ns),
                 s.gyro.x(), s.gyro.y(), s.gyro.z(), s.accel.x(), s.accel.y(), s.accel.z());
  };
  for (const ImuMeasurement& m : sim.imu()) {
    const long long ns = static_cast<long long>(sim.ToNs(m.t));
    ImuSample sample;
    sample.t_ns = ns;
    sample.gyro = m.gyro;
    sample.accel = m.accel;
    for (const ImuSample& s : faults.Imu(sample)) write_imu(s);
    const BodyState s = sim.trajectory().StateAt(m.t);
    const Quat& q = s.T_w_b.rotation();
    const Vec3& p = s.T_w_b.translation();
    std::fprintf(gt,
                 "%lld,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%."
                 "17g,%.17g,%.17g,%.17g\n",
                 ns, p.x(), p.y(), p.z(), q.w(), q.x(), q.y(), q.z(), s.v_w.x(), s.v_w.y(),
                 s.v_w.z(), m.gyro_bias.x(), m.gyro_bias.y(), m.gyro_bias.z(), m.accel_bias.x(),
                 m.accel_bias.y(), m.accel_bias.z());
    // TUM: t x y z qx qy qz qw, seconds.
    tum << std::fixed << ns * 1e-9 << ' ' << p.x() << ' ' << p.y() << ' ' << p.z() << ' ' << q.x()
        << ' ' << q.y() << ' ' << q.z() << ' ' << q.w() << '\n';
    ++summary.imu_samples;
  }
  for (const ImuSample& s : faults.Flush()) write_imu(s);
  std::fclose(imu);
  std::fclose(gt);
  {
    const ImuCalibration& c = sim.imu_calibration();
    char buf[1024];
    std::snprintf(buf, sizeof(buf),
                  "rate_hz: %.17g\ngyroscope_noise_density: %.17g\ngyroscope_random_walk: %.17g\n"
                  "accelerometer_noise_density: %.17g\naccelerometer_random_walk: %.17g\n",
                  c.update_rate, c.gyroscope_noise_density, c.gyroscope_random_walk,
                  c.accelerometer_noise_density, c.accelerometer_random_walk);
    WriteText(mav0 / "imu0" / "sensor.yaml",
              SensorYamlHeader("imu", "simulated IMU (Kalibr densities in ../../imu.yaml)",
                               Mat4::Identity()) +
                  buf);
  }

  if (!o.images) {
    summary.seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
    return summary;
  }

  // Cameras (and their range images).
  const size_t ncam = sim.handed_rig().cameras.size();
  std::vector<FILE*> cam_csv, depth_csv;
  for (size_t i = 0; i < ncam; ++i) {
    const CameraCalibration& c = sim.handed_rig().cameras[i];
    const fs::path cam = mav0 / ("cam" + std::to_string(i));
    fs::create_directories(cam / "data");
    cam_csv.push_back(OpenCsv(cam / "data.csv", "#timestamp [ns],filename"));
    char buf[2048];
    std::snprintf(
        buf, sizeof(buf),
        "rate_hz: %.17g\nresolution: [%d, %d]\ncamera_model: pinhole\n"
        "intrinsics: [%.17g, %.17g, %.17g, %.17g]\ndistortion_model: equidistant\n"
        "distortion_coefficients: [%.17g, %.17g, %.17g, %.17g]\ntimeshift_cam_imu: %.17g\n",
        sim.camera_rate(), c.width, c.height, c.intrinsics[0], c.intrinsics[1], c.intrinsics[2],
        c.intrinsics[3], c.distortion_coeffs[0], c.distortion_coeffs[1], c.distortion_coeffs[2],
        c.distortion_coeffs[3], c.timeshift_cam_imu);
    WriteText(cam / "sensor.yaml",
              SensorYamlHeader("camera",
                               "simulated " + c.rostopic +
                                   " fisheye (Kalibr calibration in ../../camchain-imucam.yaml)",
                               c.T_b_c().Matrix()) +
                  buf);
    if (o.depth) {
      const fs::path d = mav0 / ("depth" + std::to_string(i));
      fs::create_directories(d / "data");
      depth_csv.push_back(OpenCsv(d / "data.csv", "#timestamp [ns],filename"));
      WriteText(d / "sensor.yaml",
                "sensor_type: depth\ncomment: range along each pixel's ray of cam" +
                    std::to_string(i) +
                    " (not z-depth), 16-bit PNG, millimetres, 0 = no surface\ndepth_type: "
                    "range_along_ray\n"
                    "depth_scale: 0.001\n");
    }
  }
  const std::vector<double> frames = sim.FrameTimes();
  Progress progress(static_cast<int>(frames.size()), o.progress);
  // One frame's files are encoded while the next frame renders (the two share the task
  // arena); its csv rows are written once its files are, so a row never names a missing file.
  struct Pending {
    long long ns = 0;
    bool keep = false;
    FrameBundle bundle;
    std::vector<cv::Mat> range_mm;
  };
  tbb::task_group writers;
  std::unique_ptr<Pending> in_flight;
  auto finish = [&]() {
    if (!in_flight) return;
    writers.wait();  // rethrows a write's failure here
    const Pending& p = *in_flight;
    const std::string name = std::to_string(p.ns) + ".png";
    for (size_t i = 0; i < ncam; ++i) {
      if (!p.keep || p.bundle.images[i].empty()) continue;
      std::fprintf(cam_csv[i], "%lld,%s\n", p.ns, name.c_str());
      if (o.depth) std::fprintf(depth_csv[i], "%lld,%s\n", p.ns, name.c_str());
    }
    ++summary.frames;
    progress.Update(summary.frames);
    in_flight.reset();
  };
  try {
    for (size_t k = 0; k < frames.size(); ++k) {
      auto next = std::make_unique<Pending>();
      next->ns = static_cast<long long>(sim.ToNs(frames[k]));
      const std::vector<render::CameraFrame> f = sim.RenderFrame(frames[k]);
      next->bundle.t_ns = next->ns;
      for (const auto& c : f) next->bundle.images.push_back(c.gray);
      next->keep = faults.Frame(next->bundle);
      if (o.depth) {
        for (const auto& c : f) next->range_mm.push_back(c.range);
      }
      finish();
      in_flight = std::move(next);
      const Pending* p = in_flight.get();
      for (size_t job = 0; job < 2 * ncam; ++job) {
        const size_t i = job / 2;
        if (!p->keep || p->bundle.images[i].empty()) continue;  // a dropped frame: no file
        if (job % 2 == 1 && !o.depth) continue;
        writers.run([&mav0, p, i, job]() {
          const std::string name = std::to_string(p->ns) + ".png";
          if (job % 2 == 0) {
            const fs::path path = mav0 / ("cam" + std::to_string(i)) / "data" / name;
            if (!cv::imwrite(path.string(), p->bundle.images[i]))
              throw std::runtime_error(path.string() + ": cannot write");
          } else {
            cv::Mat mm;
            // Saturates beyond 65.5 m; rounds to nearest.
            p->range_mm[i].convertTo(mm, CV_16U, 1000.0);
            const fs::path path = mav0 / ("depth" + std::to_string(i)) / "data" / name;
            if (!cv::imwrite(path.string(), mm))
              throw std::runtime_error(path.string() + ": cannot write");
          }
        });
      }
    }
    finish();
  } catch (...) {
    writers.wait();  // no task may outlive the frame it reads
    throw;
  }
  for (FILE* f : cam_csv) std::fclose(f);
  for (FILE* f : depth_csv) std::fclose(f);

  if (o.lidar) {
    const fs::path l = mav0 / "lidar0";
    fs::create_directories(l / "data");
    FILE* csv = OpenCsv(l / "data.csv", "#timestamp [ns],filename");
    for (double t : sim.LidarTimes()) {
      const LidarScan scan = sim.ScanLidar(t);
      const std::string name = std::to_string(static_cast<long long>(sim.ToNs(t))) + ".bin";
      std::ofstream bin(l / "data" / name, std::ios::binary);
      bin.write(reinterpret_cast<const char*>(scan.points.data()),
                static_cast<std::streamsize>(scan.points.size() * sizeof(Eigen::Vector4f)));
      std::fprintf(csv, "%lld,%s\n", static_cast<long long>(sim.ToNs(t)), name.c_str());
      ++summary.lidar_scans;
    }
    std::fclose(csv);
    const LidarOptions& lo = sim.lidar();
    char buf[1024];
    std::snprintf(buf, sizeof(buf), "rate_hz: %.17g\nmin_range: %.17g\nmax_range: %.17g\n",
                  lo.rate_hz, lo.min_range, lo.max_range);
    char comment[256];
    std::snprintf(
        comment, sizeof(comment),
        "%d beams over %.1f deg, %d columns, ray cast at the scan stamp (no motion distortion); "
        "points float32 x y z range in the LiDAR frame",
        lo.beams, lo.vertical_fov_deg, lo.columns);
    WriteText(l / "sensor.yaml", SensorYamlHeader("lidar", comment, lo.T_b_l.Matrix()) + buf);
  }
  summary.seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
  return summary;
}

}  // namespace mfvins::sim
