// The configuration files: every shipped one loads and names its row; mistakes are one-line
// errors that name the file and the key.
#include "mfvins/system/system_config.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "mfvins/io/config_error.h"
#include "mfvins/io/kalibr_yaml.h"
#include "support/test_paths.h"

namespace mfvins {
namespace {

std::string Write(const std::string& name, const std::string& text) {
  const std::string path = (std::filesystem::temp_directory_path() / name).string();
  std::ofstream(path) << text;
  return path;
}

TEST(SystemConfig, ShippedConfigurationsLoad) {
  for (const char* name : {"front_pinhole", "front", "front_rear", "omni", "front_rear_depth",
                           "omni_depth", "euroc_stereo", "omni_overlap", "omni_overlap_depth"}) {
    const SystemConfig c = LoadSystemConfig(test::SourceDir() + "/config/" + name + ".yaml");
    EXPECT_EQ(c.name, name);
    EXPECT_FALSE(c.cameras.empty());
    EXPECT_EQ(c.estimator.use_depth, std::string(name).find("_depth") != std::string::npos) << name;
  }
  const SystemConfig omni = LoadSystemConfig(test::SourceDir() + "/config/omni.yaml");
  EXPECT_EQ(omni.cameras.size(), 4u);
  EXPECT_TRUE(omni.frontend.normalized_plane_filter);
  EXPECT_EQ(omni.frontend.detector.type, DetectorType::kGridFast);
  EXPECT_EQ(omni.frontend.detector.fast_kernel, Fast9Kernel::kAuto);
  // The FAST-9 code can be named (cv::FAST is there on every CPU).
  const SystemConfig cv =
      LoadSystemConfig(Write("mfvins_opencv.yaml", "frontend: {fast_kernel: opencv}\n"));
  EXPECT_EQ(cv.frontend.detector.fast_kernel, Fast9Kernel::kOpenCv);
  // Only this project's row matches across cameras; the paper's rows do not.
  EXPECT_FALSE(omni.frontend.cross_camera.enabled);
  const SystemConfig overlap = LoadSystemConfig(test::SourceDir() + "/config/omni_overlap.yaml");
  EXPECT_TRUE(overlap.frontend.cross_camera.enabled);
  EXPECT_TRUE(overlap.estimator.use_cross_camera);
  EXPECT_EQ(overlap.cameras, omni.cameras);
  try {
    LoadSystemConfig(Write("mfvins_cross.yaml", "frontend: {cross_camera: {min_zcc: 0.8}}\n"));
    ADD_FAILURE() << "a mistyped cross_camera key loaded";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("frontend.cross_camera.min_zcc"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("did you mean 'min_zncc'"), std::string::npos);
  }
}

// A _depth row is its base row with a depth source, nothing else: omni_depth once kept omni's
// frontend and estimator of before three later changes, so omni_depth against omni measured
// those changes as much as the depth.
TEST(SystemConfig, DepthRowsAreTheirBaseRowsWithDepth) {
  for (const std::string base : {"front", "front_rear", "omni", "omni_overlap"}) {
    const SystemConfig a = LoadSystemConfig(test::SourceDir() + "/config/" + base + ".yaml");
    const SystemConfig d = LoadSystemConfig(test::SourceDir() + "/config/" + base + "_depth.yaml");
    EXPECT_FALSE(a.estimator.use_depth) << base;
    EXPECT_TRUE(d.estimator.use_depth) << base;
    EXPECT_EQ(a.cameras, d.cameras) << base;
    EXPECT_EQ(a.frontend.max_features, d.frontend.max_features) << base;
    EXPECT_EQ(a.frontend.detector.type, d.frontend.detector.type) << base;
    EXPECT_EQ(a.frontend.lk_window, d.frontend.lk_window) << base;
    EXPECT_EQ(a.frontend.reference_refine, d.frontend.reference_refine) << base;
    EXPECT_EQ(a.frontend.normalized_plane_filter, d.frontend.normalized_plane_filter) << base;
    EXPECT_EQ(a.frontend.tau, d.frontend.tau) << base;
    EXPECT_EQ(a.estimator.window, d.estimator.window) << base;
    EXPECT_EQ(a.estimator.sfm_cameras, d.estimator.sfm_cameras) << base;
    EXPECT_EQ(a.estimator.sigma_px, d.estimator.sigma_px) << base;
    EXPECT_EQ(a.estimator.robust_loss, d.estimator.robust_loss) << base;
    EXPECT_EQ(a.estimator.init_max_scale_sigma, d.estimator.init_max_scale_sigma) << base;
    EXPECT_EQ(a.estimator.max_iterations, d.estimator.max_iterations) << base;
    // The learned depth rows weigh each range by the network's own uncertainty.
    EXPECT_TRUE(d.estimator.depth_sigma_from_source) << base;
    EXPECT_GT(d.estimator.depth_max_sigma_rel, 0.0) << base;
  }
}

// The rows name their cameras by where they look: front_rear is the front and the rear lens
// (a copy of the rig's order once put the left camera in its place).
TEST(SystemConfig, FrontRearLooksForwardAndBack) {
  const CameraRig rig = LoadCamchain(test::SourceDir() + "/config/camchain-imucam.yaml");
  auto axis = [&](int c) -> Vec3 { return rig.cameras[c].T_b_c().R() * Vec3::UnitZ(); };
  for (const char* name : {"front_rear", "front_rear_depth"}) {
    const SystemConfig c = LoadSystemConfig(test::SourceDir() + "/config/" + name + ".yaml");
    ASSERT_EQ(c.cameras.size(), 2u) << name;
    EXPECT_GT(axis(c.cameras[0]).x(), 0.99) << name;
    EXPECT_LT(axis(c.cameras[1]).x(), -0.99) << name;
  }
}

// `mfvins run --set`: overrides meet the same checks as the file's own keys.
TEST(SystemConfig, OverridesChangeKeysAndMistakesNameThem) {
  const std::string omni = test::SourceDir() + "/config/omni.yaml";
  const SystemConfig c =
      LoadSystemConfig(omni, {"frontend.outlier_filter=false", "frontend.max_features=150",
                              "estimator.sigma_px=0.5", "loop.enabled=true", "pipeline=false"});
  EXPECT_FALSE(c.frontend.normalized_plane_filter);
  EXPECT_EQ(c.frontend.max_features, 150);
  EXPECT_DOUBLE_EQ(c.estimator.sigma_px, 0.5);
  EXPECT_TRUE(c.loop.enabled);
  EXPECT_FALSE(c.pipeline);
  EXPECT_EQ(c.name, "omni");
  const SystemConfig lk =
      LoadSystemConfig(omni, {"frontend.lk_epsilon_px=0.001", "frontend.lk_max_iterations=50",
                              "frontend.reference_lk_window=11"});
  EXPECT_DOUBLE_EQ(lk.frontend.lk_epsilon_px, 0.001);
  EXPECT_EQ(lk.frontend.lk_max_iterations, 50);
  EXPECT_EQ(lk.frontend.reference_lk_window, 11);
  // A section the file does not have is created.
  const std::string bare = Write("mfvins_bare.yaml", "name: bare\ncameras: [0]\n");
  EXPECT_EQ(LoadSystemConfig(bare, {"estimator.window=6"}).estimator.window, 6);
  auto message = [&](const std::string& o) {
    try {
      LoadSystemConfig(omni, {o});
    } catch (const ConfigError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message("frontend.max_featres=9").find("did you mean 'max_features'"),
            std::string::npos)
      << message("frontend.max_featres=9");
  EXPECT_NE(message("frontend.max_features=many").find("frontend.max_features"), std::string::npos);
  EXPECT_NE(message("frontend").find("section.key=value"), std::string::npos);
  EXPECT_NE(message("frontend..tau=3").find("section.key=value"), std::string::npos);
  EXPECT_NE(message("name.x=3").find("not a section"), std::string::npos) << message("name.x=3");
}

TEST(SystemConfig, MistakesNameTheFileAndTheKey) {
  auto message = [](const std::string& path) {
    try {
      LoadSystemConfig(path);
    } catch (const ConfigError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  const std::string typo = Write("mfvins_typo.yaml", "name: x\nestimator: {windw: 5}\n");
  EXPECT_NE(message(typo).find("estimator.windw"), std::string::npos) << message(typo);
  EXPECT_NE(message(typo).find("did you mean 'window'"), std::string::npos);
  const std::string type = Write("mfvins_type.yaml", "frontend: {max_features: many}\n");
  EXPECT_NE(message(type).find("frontend.max_features"), std::string::npos) << message(type);
  const std::string det = Write("mfvins_det.yaml", "frontend: {detector: sift}\n");
  EXPECT_NE(message(det).find("grid_fast, shi_tomasi or harris"), std::string::npos);
  const std::string sfm =
      Write("mfvins_sfm.yaml", "cameras: [0, 2]\nestimator: {sfm_cameras: [1]}\n");
  EXPECT_NE(message(sfm).find("not in 'cameras'"), std::string::npos) << message(sfm);
  const std::string fast = Write("mfvins_fast.yaml", "frontend: {fast_threshold: 300}\n");
  EXPECT_NE(message(fast).find("frontend.fast_threshold"), std::string::npos) << message(fast);
  const std::string kernel = Write("mfvins_kernel.yaml", "frontend: {fast_kernel: neon}\n");
  EXPECT_NE(message(kernel).find("frontend.fast_kernel"), std::string::npos) << message(kernel);
  EXPECT_NE(message(kernel).find("auto, avx2, avx512 or opencv"), std::string::npos);
  EXPECT_NE(message("/nonexistent/omni.yaml").find("file not found"), std::string::npos);
  const std::string frac = Write("mfvins_frac.yaml", "estimator: {slide_max_fraction: 0}\n");
  EXPECT_NE(message(frac).find("estimator.slide_max_fraction"), std::string::npos) << message(frac);
  const std::string age = Write("mfvins_age.yaml", "estimator: {sigma_px_per_frame: -0.1}\n");
  EXPECT_NE(message(age).find("estimator.sigma_px_per_frame"), std::string::npos) << message(age);
  const std::string along =
      Write("mfvins_along.yaml", "estimator: {along_flow_sigma_factor: 0.5}\n");
  EXPECT_NE(message(along).find("estimator.along_flow_sigma_factor"), std::string::npos)
      << message(along);
  const std::string scale = Write("mfvins_scale.yaml", "estimator: {max_scale_change: 0.7}\n");
  EXPECT_NE(message(scale).find("estimator.max_scale_change"), std::string::npos) << message(scale);
  const std::string ref = Write("mfvins_ref.yaml", "estimator: {slide_reference: landmark}\n");
  EXPECT_NE(message(ref).find("anchor or best_point"), std::string::npos) << message(ref);
  const std::string upd = Write("mfvins_upd.yaml", "estimator: {extrinsic_update: some}\n");
  EXPECT_NE(message(upd).find("estimator.extrinsic_update"), std::string::npos) << message(upd);
  const std::string sup = Write("mfvins_sup.yaml", "estimator: {extrinsic_support_mm: 0}\n");
  EXPECT_NE(message(sup).find("must be positive"), std::string::npos) << message(sup);
  const std::string eps = Write("mfvins_eps.yaml", "frontend: {lk_epsilon_px: 0}\n");
  EXPECT_NE(message(eps).find("frontend.lk_epsilon_px"), std::string::npos) << message(eps);
  const std::string its = Write("mfvins_its.yaml", "frontend: {lk_max_iterations: 0}\n");
  EXPECT_NE(message(its).find("frontend.lk_max_iterations"), std::string::npos) << message(its);
  const std::string rwin = Write("mfvins_rwin.yaml", "frontend: {reference_lk_window: 10}\n");
  EXPECT_NE(message(rwin).find("odd and at least 5"), std::string::npos) << message(rwin);
  const std::string broken = Write("mfvins_broken.yaml", "name: [unclosed\n");
  EXPECT_NE(message(broken).find("not valid YAML"), std::string::npos) << message(broken);
  for (const std::string& p :
       {typo, type, det, sfm, fast, kernel, frac, age, ref, upd, sup, eps, its, rwin, broken}) {
    EXPECT_EQ(message(p).find('\n'), std::string::npos) << "one line: " << message(p);
  }
}

}  // namespace
}  // namespace mfvins

namespace mfvins {
namespace {

// depth.source rendered: the simulated dataset's exact range images through an optional error
// model, whose keys belong to that source alone.
TEST(SystemConfig, RenderedDepthTakesAnErrorModelAndNoOtherSourceDoes) {
  const std::string omni = test::SourceDir() + "/config/omni.yaml";
  const SystemConfig c =
      LoadSystemConfig(omni, {"estimator.use_depth=true", "depth.source=rendered",
                              "depth.bias_rel=-0.03", "depth.sigma_rel=0.05", "depth.dropout=0.1"});
  EXPECT_EQ(c.depth.source, DepthSourceOptions::Source::kRendered);
  EXPECT_TRUE(c.NeedsSensorDepth());
  EXPECT_DOUBLE_EQ(c.depth.bias_rel, -0.03);
  EXPECT_DOUBLE_EQ(c.depth.sigma_rel, 0.05);
  EXPECT_DOUBLE_EQ(c.depth.dropout, 0.1);
  auto message = [&](const std::vector<std::string>& o) {
    try {
      LoadSystemConfig(omni, o);
    } catch (const ConfigError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message({"depth.source=sensor", "depth.bias_rel=0.1"}).find("source: rendered only"),
            std::string::npos);
  EXPECT_NE(message({"depth.source=rendered", "depth.dropout=1.5"}).find("depth.dropout"),
            std::string::npos);
  EXPECT_NE(message({"depth.source=lidar"}).find("sensor, learned or rendered"), std::string::npos);
}

}  // namespace
}  // namespace mfvins
