// Scenarios, the occluder, the LiDAR, and the dataset round trip: simulator -> EuRoC folder
// -> mfvins reader, plus the reader on the real EuRoC excerpt.
#include <gtest/gtest.h>
#include <unistd.h>
#include <yaml-cpp/yaml.h>

#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <regex>

#include "mfvins/io/config_error.h"
#include "mfvins/io/euroc_dataset.h"
#include "renderer/render_rig.h"
#include "sim/euroc_writer.h"
#include "support/test_paths.h"

namespace mfvins {
namespace {
namespace fs = std::filesystem;

sim::Scenario Load(const std::string& name) {
  return sim::LoadScenario(test::SourceDir() + "/scenarios/" + name + ".yaml", test::SourceDir());
}

TEST(Scenarios, LengthsMatchThePaperAndSmokeVariantsAreShort) {
  const std::vector<std::pair<std::string, double>> paper = {
      {"driving_case1", 136.391},    {"driving_case2", 295.630},
      {"driving_case3", 232.400},    {"driving_case4", 196.798},
      {"driving_case5", 345.779},    {"occlusion_case1", 192.586},
      {"occlusion_case2", 132.192},  {"rotational_triangle", 119.51},
      {"rotational_square", 139.77}, {"rotational_infinite", 157.56}};
  for (const auto& [name, length] : paper) {
    const sim::Scenario sc = Load(name);
    const sim::Trajectory traj(sc.trajectory);
    // The path as driven (not just the configured cut) must reach the paper's length.
    EXPECT_NEAR(traj.length(), length, 0.01 * length) << name;
    EXPECT_NEAR(traj.DistanceAt(traj.duration()), length, 0.01 * length) << name;
    const sim::Scenario smoke = Load(name + "_smoke");
    EXPECT_EQ(smoke.name, name + "_smoke");
    EXPECT_GT(smoke.duration, 0.0);
    EXPECT_LE(smoke.duration, 40.0);
    EXPECT_EQ(smoke.world.seed, sc.world.seed);
  }
}

TEST(Scenarios, RotationalScenariosTurnInPlace) {
  for (const char* name : {"rotational_triangle", "rotational_square"}) {
    const sim::Trajectory traj(Load(name).trajectory);
    double max_rate_at_rest = 0;
    for (double t = 0; t < traj.duration(); t += 0.05) {
      const sim::BodyState s = traj.StateAt(t);
      if (s.v_w.norm() < 0.02)
        max_rate_at_rest = std::max(max_rate_at_rest, std::abs(s.omega_b.z()));
    }
    EXPECT_GT(max_rate_at_rest, 0.8) << name;
  }
}

TEST(Scenarios, BadFilesGiveOneLineErrors) {
  const fs::path dir =
      fs::temp_directory_path() / ("mfvins_bad_scenario_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  auto expect_error = [&](const std::string& text, const std::string& key) {
    std::ofstream(dir / "s.yaml") << text;
    try {
      sim::LoadScenario((dir / "s.yaml").string());
      ADD_FAILURE() << "no error for " << key;
    } catch (const ConfigError& e) {
      EXPECT_EQ(e.key(), key) << e.what();
      EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos);
    }
  };
  expect_error("name: x\ntrajectory: {waypoint: [[1, 1], [5, 5]]}\n", "trajectory/waypoint");
  expect_error("name: x\ntrajectory: {waypoints: [[1, 1]]}\n", "trajectory/waypoints");
  expect_error("name: x\ntrajectory: {waypoints: [[1, 1], [500, 5]]}\n", "trajectory/waypoints");
  expect_error("name: x\ntrajectory: {waypoints: [[1, 1], [5, 5]], speed: -1}\n",
               "trajectory/speed");
  expect_error("name: x\nwrold: {seed: 1}\ntrajectory: {waypoints: [[1, 1], [5, 5]]}\n", "wrold");
  fs::remove_all(dir);
}

TEST(Occluder, CoversAFifthOfTheFrontCamerasCentralView) {
  // Render the occluder alone: every valid front-camera pixel within 60 deg is covered.
  for (const char* name : {"occlusion_case1", "occlusion_case2"}) {
    const sim::Scenario sc = Load(name);
    ASSERT_TRUE(sc.occluder.enabled);
    auto traj = std::make_shared<sim::Trajectory>(sc.trajectory);
    render::Scene scene;
    scene.textures.push_back(
        render::Texture::FromImage("flat", cv::Mat(64, 64, CV_8U, cv::Scalar(128))));
    scene.dynamic_objects.push_back(sim::MakeOccluder(traj, sc.occluder, 0));
    const CameraRig rig = LoadCamchain(sc.camchain);
    render::EmbreeRenderer renderer(scene, render::MakeRenderRig(rig));
    cv::Mat central(360, 640, CV_8U, cv::Scalar(0));
    const auto lens = render::MakeRenderRig(rig)[0].lens;
    for (int v = 0; v < 360; ++v)
      for (int u = 0; u < 640; ++u) {
        const auto b = lens.Unproject(Vec2(u, v));
        if (b && std::acos(b->z()) < 60.0 * M_PI / 180.0) central.at<uchar>(v, u) = 255;
      }
    const int n_central = cv::countNonZero(central);
    double sum = 0;
    int samples = 0;
    for (double t = 2.0; t < traj->duration() - 2.0; t += traj->duration() / 25.0) {
      const auto frames = renderer.Render(traj->Pose(t), t);
      sum += cv::countNonZero(frames[0].valid & central) / double(n_central);
      ++samples;
    }
    const double coverage = sum / samples;
    EXPECT_GE(coverage, 0.20) << name;
    std::printf(
        "%s: occluder covers %.1f %% of the front camera within 60 deg (mean of %d frames)\n", name,
        100 * coverage, samples);
  }
}

// The angle between two rotations [deg].
double AngleDeg(const Quat& a, const Quat& b) {
  return 2.0 * std::asin(std::min(1.0, (a.conjugate() * b).vec().norm())) * 180.0 / M_PI;
}

TEST(CalibrationError, TheHandedRigDiffersFromTheTruthByWhatTheScenarioSays) {
  const sim::Scenario sc = sim::LoadScenario(
      test::SourceDir() + "/scenarios/calibration/driving_case1_smoke_miscalibrated.yaml",
      test::SourceDir());
  const CameraRig truth = LoadCamchain(sc.camchain);
  const CameraRig handed = sim::HandedCalibration(truth, sc.calibration_error);
  ASSERT_EQ(handed.cameras.size(), 4u);
  const std::vector<double> shift_ms = {5, -10, 15, 20};
  for (size_t i = 0; i < 4; ++i) {
    const CameraCalibration &t = truth.cameras[i], &h = handed.cameras[i];
    EXPECT_NEAR((h.timeshift_cam_imu - t.timeshift_cam_imu) * 1e3, shift_ms[i], 1e-9);
    EXPECT_NEAR(AngleDeg(h.T_b_c().rotation(), t.T_b_c().rotation()), 1.0, 1e-9) << i;
    EXPECT_NEAR((h.T_b_c().translation() - t.T_b_c().translation()).norm(), 0.010, 1e-12) << i;
    EXPECT_EQ(h.intrinsics, t.intrinsics);
  }
  // Each camera gets its own direction, drawn from the seed: the same seed, the same rig.
  const Vec3 d0 = handed.cameras[0].T_b_c().translation() - truth.cameras[0].T_b_c().translation();
  const Vec3 d1 = handed.cameras[1].T_b_c().translation() - truth.cameras[1].T_b_c().translation();
  EXPECT_LT(d0.normalized().dot(d1.normalized()), 0.99);
  EXPECT_EQ(sim::HandedCalibration(truth, sc.calibration_error).cameras[2].T_c_b.translation(),
            handed.cameras[2].T_c_b.translation());
  sim::CalibrationError other = sc.calibration_error;
  other.seed = 2;
  EXPECT_NE(sim::HandedCalibration(truth, other).cameras[2].T_c_b.translation(),
            handed.cameras[2].T_c_b.translation());
  // One value is a sigma per axis: every camera off by a different amount.
  sim::CalibrationError sigma;
  sigma.rotation_deg = {1.0};
  const CameraRig drawn = sim::HandedCalibration(truth, sigma);
  const double a0 =
      AngleDeg(drawn.cameras[0].T_b_c().rotation(), truth.cameras[0].T_b_c().rotation());
  const double a1 =
      AngleDeg(drawn.cameras[1].T_b_c().rotation(), truth.cameras[1].T_b_c().rotation());
  EXPECT_GT(a0, 0.0);
  EXPECT_NE(a0, a1);
  EXPECT_EQ(drawn.cameras[0].timeshift_cam_imu, truth.cameras[0].timeshift_cam_imu);
  // No error: the rig itself.
  EXPECT_EQ(sim::HandedCalibration(truth, {}).cameras[3].T_c_b.translation(),
            truth.cameras[3].T_c_b.translation());
  // A list of the wrong length is refused.
  sim::CalibrationError wrong;
  wrong.timeshift_ms = {5, 10};
  EXPECT_THROW(sim::HandedCalibration(truth, wrong), std::invalid_argument);
}

TEST(CalibrationError, TheExportHandsThePerturbedRigAndKeepsTheTruth) {
  const fs::path dir =
      fs::temp_directory_path() / ("mfvins_miscalibrated_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  sim::SimulationOptions so;
  so.duration = 0.5;
  so.render = false;
  sim::Simulation sim(
      sim::LoadScenario(
          test::SourceDir() + "/scenarios/calibration/driving_case1_smoke_time_offsets.yaml",
          test::SourceDir()),
      so);
  sim::ExportOptions eo;
  eo.out = dir.string();
  eo.images = false;
  eo.progress = false;
  sim::ExportEuroc(sim, eo);
  const CameraRig handed = LoadCamchain((dir / "camchain-imucam.yaml").string());
  const CameraRig truth = LoadCamchain((dir / "truth" / "camchain-imucam.yaml").string());
  EXPECT_NEAR((handed.cameras[1].timeshift_cam_imu - truth.cameras[1].timeshift_cam_imu) * 1e3,
              -10.0, 1e-9);
  EXPECT_NEAR(truth.cameras[1].timeshift_cam_imu, sim.rig().cameras[1].timeshift_cam_imu, 1e-15);
  std::ifstream info(dir / "sim_info.yaml");
  const std::string text((std::istreambuf_iterator<char>(info)), {});
  EXPECT_NE(text.find("calibration: perturbed"), std::string::npos) << text;
  EXPECT_NO_THROW(YAML::LoadFile((dir / "sim_info.yaml").string())) << text;
  // The in-memory stream hands the same perturbed calibration.
  sim::SimulatedStream stream(sim);
  EXPECT_EQ(stream.rig().cameras[1].timeshift_cam_imu, handed.cameras[1].timeshift_cam_imu);
  fs::remove_all(dir);
}

TEST(CalibrationError, BadKeysAndValuesAreOneLine) {
  const fs::path dir =
      fs::temp_directory_path() / ("mfvins_bad_calib_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const std::string base = test::SourceDir() + "/scenarios/driving_case1_smoke.yaml";
  auto error_of = [&](const std::string& body) {
    std::ofstream(dir / "s.yaml") << "name: s\nextends: " << base << "\n" << body;
    try {
      sim::Simulation sim(sim::LoadScenario((dir / "s.yaml").string(), test::SourceDir()), [] {
        sim::SimulationOptions so;
        so.duration = 0.2;
        so.render = false;
        return so;
      }());
    } catch (const ConfigError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  std::string e = error_of("calibration_error: {rotation_degs: 1}\n");
  EXPECT_NE(e.find("calibration_error/rotation_degs"), std::string::npos) << e;
  EXPECT_NE(e.find("did you mean 'rotation_deg'"), std::string::npos) << e;
  e = error_of("calibration_error: {timeshift_ms: 5}\n");
  EXPECT_NE(e.find("one value per camera"), std::string::npos) << e;
  e = error_of("calibration_error: {translation_mm: [1, 2, 3]}\n");
  EXPECT_NE(e.find("3 values for 4 cameras"), std::string::npos) << e;
  e = error_of("calibration_error: {rotation_deg: [a]}\n");
  EXPECT_NE(e.find("expected a number"), std::string::npos) << e;
  EXPECT_EQ(e.find('\n'), std::string::npos) << e;
  fs::remove_all(dir);
}

class Exported : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new fs::path(fs::temp_directory_path() /
                        ("mfvins_export_test_" + std::to_string(::getpid())));
    fs::remove_all(*dir_);
    sim::SimulationOptions so;
    so.duration = 1.0;
    so.lidar_config = test::SourceDir() + "/config/lidar.yaml";
    sim_ = new sim::Simulation(Load("occlusion_case1_smoke"), so);
    sim::ExportOptions eo;
    eo.out = dir_->string();
    eo.progress = false;
    summary_ = sim::ExportEuroc(*sim_, eo);
  }
  static void TearDownTestSuite() {
    fs::remove_all(*dir_);
    delete sim_;
    delete dir_;
  }
  static fs::path* dir_;
  static sim::Simulation* sim_;
  static sim::ExportSummary summary_;
};
fs::path* Exported::dir_ = nullptr;
sim::Simulation* Exported::sim_ = nullptr;
sim::ExportSummary Exported::summary_;

TEST_F(Exported, ReaderRoundTripIsExact) {
  const EurocDataset ds = LoadEurocDataset(dir_->string());
  ASSERT_EQ(ds.cameras.size(), 4u);
  ASSERT_EQ(ds.depth.size(), 4u);
  ASSERT_TRUE(ds.has_imu_calibration);
  EXPECT_EQ(ds.imu_calibration.gyroscope_noise_density,
            sim_->imu_calibration().gyroscope_noise_density);
  // IMU: every value as simulated, to the bit.
  ASSERT_EQ(ds.imu.size(), sim_->imu().size());
  for (size_t k = 0; k < ds.imu.size(); ++k) {
    ASSERT_EQ(ds.imu[k].t_ns, sim_->ToNs(sim_->imu()[k].t));
    ASSERT_EQ(ds.imu[k].gyro, sim_->imu()[k].gyro);
    ASSERT_EQ(ds.imu[k].accel, sim_->imu()[k].accel);
  }
  // Ground truth: poses and biases as the simulator has them.
  ASSERT_EQ(ds.ground_truth.size(), sim_->imu().size());
  for (size_t k = 0; k < ds.ground_truth.size(); k += 7) {
    const sim::BodyState s = sim_->trajectory().StateAt(sim_->imu()[k].t);
    EXPECT_LT((ds.ground_truth[k].T_w_b.Matrix() - s.T_w_b.Matrix()).norm(), 1e-14);
    EXPECT_EQ(ds.ground_truth[k].v_w, s.v_w);
    EXPECT_EQ(ds.ground_truth[k].gyro_bias, sim_->imu()[k].gyro_bias);
  }
  // Calibration.
  for (size_t i = 0; i < 4; ++i) {
    EXPECT_EQ(ds.rig.cameras[i].intrinsics, sim_->rig().cameras[i].intrinsics);
    EXPECT_EQ(ds.rig.cameras[i].timeshift_cam_imu, sim_->rig().cameras[i].timeshift_cam_imu);
    EXPECT_LT((ds.rig.cameras[i].T_c_b.Matrix() - sim_->rig().cameras[i].T_c_b.Matrix()).norm(),
              1e-15);
  }
  // Images identical to the in-memory stream's, depth to the millimetre.
  const std::vector<double> frames = sim_->FrameTimes();
  ASSERT_EQ(ds.cameras[0].frames.size(), frames.size());
  ASSERT_EQ(summary_.frames, static_cast<int>(frames.size()));
  for (size_t k : {size_t(0), frames.size() - 1}) {
    const auto rendered = sim_->RenderFrame(frames[k]);
    for (size_t c = 0; c < 4; ++c) {
      EXPECT_EQ(ds.cameras[c].frames[k].first, sim_->ToNs(frames[k]));
      EXPECT_EQ(cv::norm(ds.LoadImage(c, k), rendered[c].gray, cv::NORM_INF), 0.0);
      cv::Mat diff;
      cv::absdiff(ds.LoadDepth(c, k), rendered[c].range, diff);
      double worst;
      cv::minMaxLoc(diff, nullptr, &worst, nullptr, nullptr, rendered[c].range < 65.0f);
      EXPECT_LE(worst, 0.0005 + 5e-6);  // millimetre rounding plus float precision
    }
  }
}

TEST_F(Exported, InMemoryStreamMatchesTheFolder) {
  EurocStream disk(LoadEurocDataset(dir_->string()));
  sim::SimulatedStream memory(*sim_);
  int imu = 0, frames = 0;
  while (true) {
    const auto a = disk.Next();
    const auto b = memory.Next();
    ASSERT_EQ(a.has_value(), b.has_value());
    if (!a) break;
    ASSERT_EQ(a->type, b->type);
    if (a->type == SensorEvent::Type::kImu) {
      ASSERT_EQ(a->imu.t_ns, b->imu.t_ns);
      ASSERT_EQ(a->imu.gyro, b->imu.gyro);
      ++imu;
    } else {
      ASSERT_EQ(a->frame.t_ns, b->frame.t_ns);
      ASSERT_EQ(a->frame.images.size(), 4u);
      for (size_t c = 0; c < 4; ++c)
        ASSERT_EQ(cv::norm(a->frame.images[c], b->frame.images[c], cv::NORM_INF), 0.0);
      ++frames;
    }
  }
  EXPECT_EQ(imu, 201);
  EXPECT_GT(frames, 15);
}

TEST_F(Exported, LidarSeesTheFloorWhereItIs) {
  EXPECT_EQ(summary_.lidar_scans, 11);
  const sim::LidarScan scan = sim_->ScanLidar(0.5);
  ASSERT_GT(scan.points.size(), 20000u);
  const SE3 T_w_l = sim_->trajectory().Pose(0.5) * sim_->lidar().T_b_l;
  int floor_points = 0;
  for (const auto& p : scan.points) {
    const Vec3 p_w = T_w_l * p.head<3>().cast<double>();
    EXPECT_NEAR(p.head<3>().norm(), p.w(), 1e-4);
    EXPECT_GT(p_w.z(), -1e-4) << "a point below the floor";
    // Downward beams land on the floor at z = 0 or on a painted marking 2 mm above it.
    if (p.z() < -0.5 && std::min(std::abs(p_w.z()), std::abs(p_w.z() - 0.002)) < 1e-4)
      ++floor_points;
  }
  EXPECT_GT(floor_points, 3000);
}

TEST(EurocReader, ReadsTheRealEurocExcerpt) {
  const EurocDataset ds = LoadEurocDataset(test::SharedDataDir() + "/euroc_V1_01_micro");
  ASSERT_EQ(ds.cameras.size(), 2u);
  EXPECT_EQ(ds.cameras[0].frames.size(), 95u);
  EXPECT_EQ(ds.cameras[0].frames.front().first, 1403715273262142976);
  EXPECT_EQ(ds.rig.cameras[0].distortion_model, "radtan");
  EXPECT_NEAR(ds.rig.cameras[0].intrinsics[0], 458.654, 1e-9);
  // T_BS of cam0 is the camera in the body: T_b_c.
  EXPECT_NEAR(ds.rig.cameras[0].T_b_c().translation().x(), -0.0216401454975, 1e-12);
  // cam1's data.csv lists 99 frames, 4 of whose images are not in the excerpt.
  EXPECT_EQ(ds.cameras[1].frames.size(), 99u);
  EXPECT_EQ(ds.imu.size(), 1048u);
  EXPECT_EQ(ds.ground_truth.size(), 105u);
  EXPECT_NEAR(ds.ground_truth[0].T_w_b.rotation().norm(), 1.0, 1e-9);
  const cv::Mat img = ds.LoadImage(0, 0);
  EXPECT_EQ(img.cols, 752);
  EXPECT_EQ(img.type(), CV_8U);
  // Stream order: IMU samples and frames interleaved by time.
  EurocStream stream(ds);
  int64_t last = 0;
  int frames = 0, with_cam0 = 0;
  while (auto e = stream.Next()) {
    const int64_t t = e->type == SensorEvent::Type::kImu ? e->imu.t_ns : e->frame.t_ns;
    EXPECT_GE(t, last);
    last = t;
    if (e->type == SensorEvent::Type::kFrame) {
      ++frames;
      if (!e->frame.images[0].empty()) ++with_cam0;
    }
  }
  EXPECT_EQ(frames, 99);  // union of both cameras' stamps
  EXPECT_EQ(with_cam0, 95);
  ASSERT_EQ(stream.warnings().size(), 4u);
  EXPECT_NE(stream.warnings()[0].find("cam1/data/"), std::string::npos) << stream.warnings()[0];
}

// An empty EuRoC folder with cam0/ and imu0/ and the default calibration beside mav0/:
// the tests write the csv files they need into it.
fs::path MinimalEurocFolder(const std::string& prefix) {
  const fs::path dir = fs::temp_directory_path() / (prefix + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir / "mav0" / "cam0" / "data");
  fs::create_directories(dir / "mav0" / "imu0");
  fs::copy_file(test::SourceDir() + "/config/camchain-imucam.yaml", dir / "camchain-imucam.yaml");
  return dir;
}

TEST(EurocReader, DropsDuplicateOutOfOrderAndNonFiniteSamplesWithCounts) {
  const fs::path dir = MinimalEurocFolder("mfvins_faulty_euroc_");
  std::ofstream(dir / "mav0" / "cam0" / "data.csv")
      << "#t,f\n100,a.png\n150,b.png\n150,b.png\n120,c.png\n200,d.png\n";
  std::ofstream(dir / "mav0" / "imu0" / "data.csv") << "#t\n"
                                                       "100,0,0,0,0,0,9.8\n"
                                                       "105,0,0,0,0,0,9.8\n"
                                                       "105,0,0,0,0,0,9.8\n"    // duplicate
                                                       "103,0,0,0,0,0,9.8\n"    // backwards
                                                       "110,nan,0,0,0,0,9.8\n"  // NaN
                                                       "115,0,0,0,0,inf,9.8\n"  // saturated to inf
                                                       "120,0.1,0,0,0,0,9.8\n";
  const EurocDataset ds = LoadEurocDataset(dir.string());
  ASSERT_EQ(ds.imu.size(), 3u);
  EXPECT_EQ(ds.imu[2].t_ns, 120);
  EXPECT_EQ(ds.dropped_imu_out_of_order, 2);
  EXPECT_EQ(ds.dropped_imu_non_finite, 2);
  ASSERT_EQ(ds.cameras[0].frames.size(), 3u);
  EXPECT_EQ(ds.cameras[0].frames[2].first, 200);
  EXPECT_EQ(ds.dropped_frames_out_of_order, 2);
  ASSERT_EQ(ds.warnings.size(), 6u);
  for (const std::string& w : ds.warnings) {
    EXPECT_EQ(w.find('\n'), std::string::npos);
    EXPECT_NE(w.find("line "), std::string::npos) << w;
  }
  fs::remove_all(dir);
}

TEST(EurocReader, BrokenFilesAreNamedWithTheirLine) {
  const fs::path dir = MinimalEurocFolder("mfvins_bad_euroc_");
  std::ofstream(dir / "mav0" / "cam0" / "data.csv") << "#timestamp [ns],filename\n100,100.png\n";
  std::ofstream(dir / "mav0" / "imu0" / "data.csv") << "#t\n100,0,0,0,0,0,9.8\n105,0,0,x,0,0,9.8\n";
  try {
    LoadEurocDataset(dir.string());
    ADD_FAILURE();
  } catch (const ConfigError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("imu0/data.csv"), std::string::npos) << msg;
    EXPECT_NE(msg.find("line 3"), std::string::npos) << msg;
  }
  std::ofstream(dir / "mav0" / "imu0" / "data.csv") << "#t\n100,0,0,0,0,0,9.8\n";
  const EurocDataset ds = LoadEurocDataset(dir.string());
  EXPECT_THROW(ds.LoadImage(0, 0), ConfigError);  // listed but missing
  fs::remove_all(dir);
}

// An export cut off before its first frame leaves a header-only image list: an error that
// names the file, not a run over no images.
TEST(EurocReader, AnImageListWithoutImagesIsAnError) {
  const fs::path dir = MinimalEurocFolder("mfvins_empty_euroc_");
  std::ofstream(dir / "mav0" / "cam0" / "data.csv") << "#timestamp [ns],filename\n";
  std::ofstream(dir / "mav0" / "imu0" / "data.csv") << "#t\n100,0,0,0,0,0,9.8\n";
  try {
    LoadEurocDataset(dir.string());
    ADD_FAILURE() << "no error";
  } catch (const ConfigError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("cam0/data.csv"), std::string::npos) << msg;
    EXPECT_NE(msg.find("lists no images"), std::string::npos) << msg;
    EXPECT_EQ(msg.find('\n'), std::string::npos) << msg;
  }
  fs::remove_all(dir);
}

TEST(EurocReader, CorruptAndMissingImagesAreSkippedWithOneLineEach) {
  const fs::path dir = MinimalEurocFolder("mfvins_corrupt_png_");
  const fs::path data = dir / "mav0" / "cam0" / "data";
  cv::Mat img(360, 640, CV_8U);
  cv::randu(img, 0, 255);
  ASSERT_TRUE(cv::imwrite((data / "100.png").string(), img));
  {  // the same PNG cut off after 200 bytes
    std::ifstream in(data / "100.png", std::ios::binary);
    std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    std::ofstream(data / "150.png", std::ios::binary) << bytes.substr(0, 200);
    // ... and whole, with one byte of its image data flipped
    std::string flipped = bytes;
    flipped[bytes.size() / 2] = static_cast<char>(flipped[bytes.size() / 2] ^ 0x10);
    std::ofstream(data / "250.png", std::ios::binary) << flipped;
  }
  std::ofstream(dir / "mav0" / "cam0" / "data.csv")
      << "#t,f\n100,100.png\n150,150.png\n200,200.png\n250,250.png\n";
  std::ofstream(dir / "mav0" / "imu0" / "data.csv") << "#t\n90,0,0,0,0,0,9.8\n260,0,0,0,0,0,9.8\n";
  EurocStream stream(LoadEurocDataset(dir.string()));
  std::vector<bool> has_image;
  // The lines are the reader's own: neither libpng nor OpenCV prints anything.
  testing::internal::CaptureStderr();
  while (auto e = stream.Next())
    if (e->type == SensorEvent::Type::kFrame) has_image.push_back(!e->frame.images[0].empty());
  EXPECT_EQ(testing::internal::GetCapturedStderr(), "");
  EXPECT_EQ(has_image, (std::vector<bool>{true, false, false, false}));  // the run goes on
  ASSERT_EQ(stream.warnings().size(), 3u);
  EXPECT_NE(stream.warnings()[0].find("150.png"), std::string::npos) << stream.warnings()[0];
  EXPECT_NE(stream.warnings()[0].find("truncated PNG"), std::string::npos) << stream.warnings()[0];
  EXPECT_NE(stream.warnings()[1].find("200.png"), std::string::npos) << stream.warnings()[1];
  EXPECT_NE(stream.warnings()[1].find("missing"), std::string::npos) << stream.warnings()[1];
  EXPECT_NE(stream.warnings()[2].find("250.png"), std::string::npos) << stream.warnings()[2];
  EXPECT_NE(stream.warnings()[2].find("corrupt PNG"), std::string::npos) << stream.warnings()[2];
  for (const std::string& w : stream.warnings()) EXPECT_EQ(w.find('\n'), std::string::npos) << w;
  fs::remove_all(dir);
}

}  // namespace
}  // namespace mfvins
