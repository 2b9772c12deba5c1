// Kalibr camchain-imucam.yaml and imu.yaml: round trips, the real TUM VI files, the default
// rig's frames, and one-line errors that name the file and the key.
#include "mfvins/io/kalibr_yaml.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <regex>

#include "mfvins/io/config_error.h"
#include "support/test_paths.h"

namespace mfvins {
namespace {

namespace fs = std::filesystem;

class KalibrYaml : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("mfvins_kalibr_" + std::to_string(::testing::UnitTest::GetInstance()->random_seed()) +
            "_" + ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::string Write(const std::string& name, const std::string& text) {
    const std::string path = (dir_ / name).string();
    std::ofstream(path) << text;
    return path;
  }
  // Expects loading to fail with a single-line message naming the file and the key.
  template <typename F>
  void ExpectError(F&& load, const std::string& path, const std::string& key,
                   const std::string& what) {
    try {
      load(path);
      ADD_FAILURE() << "no error for " << key;
    } catch (const ConfigError& e) {
      const std::string msg = e.what();
      EXPECT_EQ(msg.find('\n'), std::string::npos) << msg;
      EXPECT_NE(msg.find(path), std::string::npos) << msg;
      EXPECT_NE(msg.find("'" + key + "'"), std::string::npos) << msg;
      EXPECT_NE(msg.find(what), std::string::npos) << msg;
      EXPECT_EQ(e.key(), key);
    }
  }

  std::string DefaultCamchainText() {
    std::ifstream in(test::SourceDir() + "/config/camchain-imucam.yaml");
    return std::string(std::istreambuf_iterator<char>(in), {});
  }

  fs::path dir_;
};

TEST_F(KalibrYaml, CamchainRoundTrip) {
  const CameraRig rig = LoadCamchain(test::SourceDir() + "/config/camchain-imucam.yaml");
  ASSERT_EQ(rig.cameras.size(), 4u);
  const std::string out = (dir_ / "out.yaml").string();
  SaveCamchain(rig, out);
  const CameraRig back = LoadCamchain(out);
  ASSERT_EQ(back.cameras.size(), rig.cameras.size());
  for (size_t i = 0; i < rig.cameras.size(); ++i) {
    const auto& a = rig.cameras[i];
    const auto& b = back.cameras[i];
    EXPECT_EQ(a.label, b.label);
    EXPECT_EQ(a.camera_model, b.camera_model);
    EXPECT_EQ(a.distortion_model, b.distortion_model);
    EXPECT_EQ(a.intrinsics, b.intrinsics);
    EXPECT_EQ(a.distortion_coeffs, b.distortion_coeffs);
    EXPECT_EQ(a.width, b.width);
    EXPECT_EQ(a.height, b.height);
    EXPECT_EQ(a.timeshift_cam_imu, b.timeshift_cam_imu);
    EXPECT_EQ(a.rostopic, b.rostopic);
    EXPECT_EQ(a.cam_overlaps, b.cam_overlaps);
    EXPECT_LT((a.T_c_b.Matrix() - b.T_c_b.Matrix()).norm(), 1e-15);
  }
}

TEST_F(KalibrYaml, DefaultRigLooksWhereItsCamerasAreNamed) {
  const CameraRig rig = LoadCamchain(test::SourceDir() + "/config/camchain-imucam.yaml");
  // Optical axis (camera z) in the body frame: front +x, rear -x, left +y, right -y; image
  // "down" (camera y) is body -z for all four.
  const Vec3 expected_axis[4] = {Vec3::UnitX(), -Vec3::UnitX(), Vec3::UnitY(), -Vec3::UnitY()};
  for (int i = 0; i < 4; ++i) {
    const SE3 T_b_c = rig.cameras[i].T_b_c();
    EXPECT_LT((T_b_c.R() * Vec3::UnitZ() - expected_axis[i]).norm(), 1e-12) << i;
    EXPECT_LT((T_b_c.R() * Vec3::UnitY() + Vec3::UnitZ()).norm(), 1e-12) << i;
    EXPECT_NEAR(T_b_c.translation().z(), 0.05, 1e-12);
    EXPECT_GT(T_b_c.translation().dot(expected_axis[i]), 0.1);  // mounted on its own side
    EXPECT_EQ(rig.cameras[i].width, 640);
    EXPECT_EQ(rig.cameras[i].height, 360);
  }
}

TEST_F(KalibrYaml, ReadsRealTumViFiles) {
  const std::string dir = test::SharedDataDir() + "/tumvi_fisheye/";
  const CameraRig rig = LoadCamchain(dir + "kalibr_imucam_chain_512.yaml");
  ASSERT_EQ(rig.cameras.size(), 2u);
  EXPECT_EQ(rig.cameras[0].distortion_model, "equidistant");
  EXPECT_NEAR(rig.cameras[0].intrinsics[0], 190.97847715128717, 1e-12);
  EXPECT_NEAR(rig.cameras[1].distortion_coeffs[3], 0.0003299517423931039, 1e-16);
  EXPECT_EQ(rig.cameras[0].timeshift_cam_imu, 0.0);  // absent in the file
  EXPECT_NEAR(rig.cameras[0].T_c_b.translation().x(), 0.04727988224914392, 1e-12);
  EXPECT_EQ(rig.cameras[0].cam_overlaps, std::vector<int>{1});
  const ImuCalibration imu = LoadImuCalibration(dir + "kalibr_imu_chain.yaml");
  EXPECT_DOUBLE_EQ(imu.accelerometer_noise_density, 0.0028);
  EXPECT_DOUBLE_EQ(imu.gyroscope_random_walk, 2.2e-05);
  EXPECT_DOUBLE_EQ(imu.update_rate, 200.0);
}

TEST_F(KalibrYaml, ImuRoundTrip) {
  const ImuCalibration imu = LoadImuCalibration(test::SourceDir() + "/config/imu.yaml");
  EXPECT_DOUBLE_EQ(imu.gyroscope_noise_density, 1.745e-4);
  const std::string out = (dir_ / "imu.yaml").string();
  SaveImuCalibration(imu, out);
  const ImuCalibration back = LoadImuCalibration(out);
  EXPECT_EQ(back.accelerometer_noise_density, imu.accelerometer_noise_density);
  EXPECT_EQ(back.accelerometer_random_walk, imu.accelerometer_random_walk);
  EXPECT_EQ(back.gyroscope_noise_density, imu.gyroscope_noise_density);
  EXPECT_EQ(back.gyroscope_random_walk, imu.gyroscope_random_walk);
  EXPECT_EQ(back.update_rate, imu.update_rate);
  EXPECT_EQ(back.rostopic, imu.rostopic);
}

TEST_F(KalibrYaml, MistypedKeyIsNamed) {
  const std::string text =
      std::regex_replace(DefaultCamchainText(), std::regex("  intrinsics:"), "  intrinsic:");
  const std::string path = Write("mistyped.yaml", text);
  ExpectError(LoadCamchain, path, "cam0/intrinsic", "did you mean 'intrinsics'");
}

TEST_F(KalibrYaml, MissingKeyIsNamed) {
  const std::string text =
      std::regex_replace(DefaultCamchainText(), std::regex("  distortion_model: equidistant\n"), "",
                         std::regex_constants::format_first_only);
  const std::string path = Write("missing.yaml", text);
  ExpectError(LoadCamchain, path, "cam0/distortion_model", "missing");
}

TEST_F(KalibrYaml, WrongMatrixSizeIsNamed) {
  const std::string text =
      std::regex_replace(DefaultCamchainText(), std::regex("    - \\[0.0, 0.0, -1.0, 0.05\\]\n"),
                         "    - [0.0, 0.0, -1.0]\n", std::regex_constants::format_first_only);
  const std::string path = Write("matrix.yaml", text);
  ExpectError(LoadCamchain, path, "cam0/T_cam_imu", "4x4");
  const std::string rows =
      std::regex_replace(DefaultCamchainText(), std::regex("    - \\[0.0, 0.0, 0.0, 1.0\\]\n"), "",
                         std::regex_constants::format_first_only);
  ExpectError(LoadCamchain, Write("rows.yaml", rows), "cam0/T_cam_imu", "4x4");
}

TEST_F(KalibrYaml, BadValuesAreNamed) {
  const std::string base = DefaultCamchainText();
  ExpectError(LoadCamchain,
              Write("rot.yaml", std::regex_replace(base, std::regex("\\[0.0, -1.0, 0.0, 0.0\\]"),
                                                   "[0.0, -2.0, 0.0, 0.0]",
                                                   std::regex_constants::format_first_only)),
              "cam0/T_cam_imu", "not a rotation");
  ExpectError(LoadCamchain,
              Write("coef.yaml",
                    std::regex_replace(base, std::regex("\\[0.015, -0.004, 0.0006, -0.00004\\]"),
                                       "[0.015, -0.004]", std::regex_constants::format_first_only)),
              "cam0/distortion_coeffs", "expected 4 numbers");
  ExpectError(
      LoadCamchain,
      Write("type.yaml", std::regex_replace(base, std::regex("\\[640, 360\\]"), "[640, abc]",
                                            std::regex_constants::format_first_only)),
      "cam0/resolution", "expected 2 numbers");
  ExpectError(
      LoadCamchain,
      Write("model.yaml",
            std::regex_replace(base, std::regex("distortion_model: equidistant"),
                               "distortion_model: fov", std::regex_constants::format_first_only)),
      "cam0/distortion_model", "unsupported");
}

TEST_F(KalibrYaml, ImuErrorsAreNamed) {
  ExpectError(LoadImuCalibration,
              Write("imu1.yaml",
                    "accelerometer_noise_density: 1e-3\naccelerometer_random_walk: 1e-4\n"
                    "gyroscope_noise_density: 1e-4\nupdate_rate: 200\n"),
              "gyroscope_random_walk", "missing");
  ExpectError(LoadImuCalibration,
              Write("imu2.yaml",
                    "accelerometer_noise_density: 1e-3\naccelerometer_random_walk: 1e-4\n"
                    "gyroscope_noise_density: 1e-4\ngyroscope_randomwalk: 1e-5\n"
                    "update_rate: 200\n"),
              "gyroscope_randomwalk", "did you mean 'gyroscope_random_walk'");
  ExpectError(LoadImuCalibration,
              Write("imu3.yaml",
                    "accelerometer_noise_density: -1\naccelerometer_random_walk: 1e-4\n"
                    "gyroscope_noise_density: 1e-4\ngyroscope_random_walk: 1e-5\n"
                    "update_rate: 200\n"),
              "accelerometer_noise_density", "positive");
}

TEST_F(KalibrYaml, UnreadableFilesGiveOneLine) {
  const std::string missing = (dir_ / "nope.yaml").string();
  EXPECT_THROW(LoadCamchain(missing), ConfigError);
  try {
    LoadCamchain(Write("broken.yaml", "cam0: [1, 2\n  x: :\n"));
    ADD_FAILURE();
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("not valid YAML"), std::string::npos) << e.what();
    EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos);
  }
  EXPECT_THROW(LoadCamchain(Write("empty.yaml", "other: 1\n")), ConfigError);
}

}  // namespace
}  // namespace mfvins
