// Learned fisheye depth on cases whose answer is known: LiDAR points projected into the cells
// they belong to (nearest wins, background past an edge dropped), the error figures by hand,
// the model file round trip and broken files, a real training loop lowering its loss on a
// tiny generated batch, and the configuration's depth section.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <random>

#include "mfvins/camera/kannala_brandt.h"
#include "mfvins/depth/depth_network.h"
#include "mfvins/depth/learned_depth.h"
#include "mfvins/io/config_error.h"
#include "mfvins/io/kalibr_yaml.h"
#include "mfvins/system/system_config.h"
#include "tests/support/test_paths.h"

namespace mfvins::depth {
namespace {

std::unique_ptr<CameraModel> FrontCamera() {
  const CameraRig rig = LoadCamchain(test::SourceDir() + "/config/camchain-imucam.yaml");
  return MakeCameraModel(rig.cameras[0]);
}

TEST(SparseTarget, PointsLandInTheirCellNearestWinsBackgroundPastAnEdgeIsDropped) {
  const auto cam = FrontCamera();
  const int W = 80, H = 48;
  // A point on the optical axis lands in the centre cell, with its range.
  const Vec2 centre = *cam->Project(Vec3(0, 0, 5));
  const int u0 = static_cast<int>((centre.x() + 0.5) * W / cam->width());
  const int v0 = static_cast<int>((centre.y() + 0.5) * H / cam->height());
  cv::Mat t = MakeSparseTarget(*cam, {Vec3(0, 0, 5), Vec3(0, 0, 7)}, W, H, 0.3, 50);
  EXPECT_FLOAT_EQ(t.at<float>(v0, u0), 5.0f);  // 7 m is another surface behind: left out
  EXPECT_EQ(cv::countNonZero(t), 1);
  // Two points of one surface in a cell (within 25 % of the nearest): their mean log range,
  // not the nearest, which is short wherever the range changes across the cell.
  t = MakeSparseTarget(*cam, {Vec3(0, 0, 5), Vec3(0, 0, 5.5)}, W, H, 0.3, 50);
  EXPECT_NEAR(t.at<float>(v0, u0), std::sqrt(5.0 * 5.5), 1e-4);
  // Out of range and behind the lens: nothing.
  t = MakeSparseTarget(*cam, {Vec3(0, 0, 80), Vec3(0, 0, 0.1), Vec3(0, 0, -4)}, W, H, 0.3, 50);
  EXPECT_EQ(cv::countNonZero(t), 0);
  // A far point beside a near one (one cell apart horizontally) is dropped; the near one kept.
  const double step = 1.0 * cam->width() / W;  // one cell in pixels
  const Vec3 f_near = *cam->Unproject(centre), f_far = *cam->Unproject(centre + Vec2(step, 0));
  t = MakeSparseTarget(*cam, {2.0 * f_near, 10.0 * f_far}, W, H, 0.3, 50);
  EXPECT_FLOAT_EQ(t.at<float>(v0, u0), 2.0f);
  EXPECT_EQ(cv::countNonZero(t), 1);
}

TEST(CompareDepth, HandComputedFigures) {
  cv::Mat truth(1, 4, CV_32F), pred(1, 4, CV_32F);
  truth.at<float>(0) = 2, truth.at<float>(1) = 4, truth.at<float>(2) = 10, truth.at<float>(3) = 0;
  pred.at<float>(0) = 2, pred.at<float>(1) = 5, pred.at<float>(2) = 5, pred.at<float>(3) = 3;
  const DepthErrors e = CompareDepth(pred, truth, 50.0);
  ASSERT_EQ(e.pixels, 3u);  // the pixel without truth is left out
  EXPECT_NEAR(e.abs_rel, (0 + 0.25 + 0.5) / 3, 1e-9);
  EXPECT_NEAR(e.sq_rel, (0 + 1.0 / 4 + 25.0 / 10) / 3, 1e-9);
  EXPECT_NEAR(e.rmse, std::sqrt((0 + 1 + 25) / 3.0), 1e-9);
  EXPECT_NEAR(e.delta1, 1.0 / 3, 1e-9);  // 5/4 = 1.25 is not below 1.25; 10/5 = 2 neither
  const DepthErrors near = CompareDepth(pred, truth, 5.0);
  EXPECT_EQ(near.pixels, 2u);
}

// Inputs from the real lens with a smooth synthetic image, and a target that is a function of
// the bearing (a floor 1 m below the lens, a ceiling 2 m above, capped at 30 m), sampled
// sparsely as LiDAR rows would be.
std::vector<DepthSample> TinyBatch(const CameraModel& cam, const DepthNetworkOptions& o) {
  const DepthInputMaker maker(cam, o);
  std::vector<DepthSample> batch;
  for (int k = 0; k < 4; ++k) {
    cv::Mat img(cam.height(), cam.width(), CV_8U);
    for (int v = 0; v < img.rows; ++v)
      for (int u = 0; u < img.cols; ++u)
        img.at<uint8_t>(v, u) = static_cast<uint8_t>(60 + 100 * (v > img.rows / 2) + 20 * k +
                                                     15 * std::sin(0.05 * u + k));
    DepthSample s;
    s.input = maker.Make(img);
    s.target = cv::Mat(o.input_height / 2, o.input_width / 2, CV_32F, cv::Scalar(0));
    for (int v = 1 + k; v < s.target.rows; v += 4) {
      for (int u = 0; u < s.target.cols; ++u) {
        const Vec2 px((u + 0.5) * cam.width() / s.target.cols - 0.5,
                      (v + 0.5) * cam.height() / s.target.rows - 0.5);
        const auto f = cam.Unproject(px);
        if (!f) continue;
        const double y = f->y();  // camera y points down
        const double r = y > 0.02 ? 1.0 / y : (y < -0.02 ? 2.0 / -y : 30.0);
        s.target.at<float>(v, u) = static_cast<float>(std::min(r, 30.0));
      }
    }
    batch.push_back(s);
  }
  return batch;
}

TEST(DepthNetwork, TrainingStepsLowerTheLossOnATinyBatch) {
  if (!HaveTorch()) GTEST_SKIP() << "built without LibTorch";
  DepthNetwork::SetThreads(1);
  DepthNetworkOptions o;
  o.input_width = 64, o.input_height = 48, o.channels = 8;
  const auto cam = FrontCamera();
  const std::vector<DepthSample> batch = TinyBatch(*cam, o);
  std::vector<const DepthSample*> b;
  for (const auto& s : batch) b.push_back(&s);
  DepthNetwork net(o, 3);
  const double before = net.Loss(b);
  for (int i = 0; i < 60; ++i) net.TrainStep(b, 3e-3, false);
  const double after = net.Loss(b);
  EXPECT_LT(after, 0.5 * before) << "loss " << before << " -> " << after;
  // Its predictions follow the geometry: the floor below the horizon is nearer than the
  // middle of the image at the horizon.
  const cv::Mat r = net.Predict({batch[0].input})[0];
  EXPECT_LT(r.at<float>(r.rows - 2, r.cols / 2), r.at<float>(r.rows / 2, r.cols / 2));
}

TEST(DepthNetwork, ModelFileRoundTripAndBrokenFiles) {
  if (!HaveTorch()) GTEST_SKIP() << "built without LibTorch";
  DepthNetwork::SetThreads(1);
  DepthNetworkOptions o;
  o.input_width = 64, o.input_height = 32, o.channels = 4, o.max_range = 40.0;
  const DepthNetwork net(o, 5);
  const std::string path = (std::filesystem::temp_directory_path() / "mfvins_depth_rt.pt").string();
  net.Save(path);
  const DepthNetwork back = DepthNetwork::Load(path);
  EXPECT_EQ(back.options().input_width, 64);
  EXPECT_EQ(back.options().channels, 4);
  EXPECT_DOUBLE_EQ(back.options().max_range, 40.0);
  EXPECT_EQ(back.parameter_count(), net.parameter_count());
  cv::Mat x(32, 64, CV_32FC4);
  cv::randu(x, -1, 1);
  const cv::Mat a = net.Predict({x})[0], b2 = back.Predict({x})[0];
  EXPECT_EQ(cv::norm(a, b2, cv::NORM_INF), 0.0);
  double lo, hi;
  cv::minMaxLoc(a, &lo, &hi);
  EXPECT_GE(lo, 0.3 - 1e-4);
  EXPECT_LE(hi, 40.0 + 1e-3);

  EXPECT_THROW(
      {
        try {
          DepthNetwork::Load("/nonexistent/model.pt");
        } catch (const std::runtime_error& e) {
          EXPECT_NE(std::string(e.what()).find("not found"), std::string::npos);
          throw;
        }
      },
      std::runtime_error);
  const std::string junk = path + ".junk";
  std::ofstream(junk) << "not a model";
  EXPECT_THROW(DepthNetwork::Load(junk), std::runtime_error);
  std::filesystem::remove(junk);
  std::filesystem::remove(path);
}

TEST(DepthNetwork, ItsUncertaintyGrowsWhereTheTargetsDisagree) {
  if (!HaveTorch()) GTEST_SKIP() << "built without LibTorch";
  DepthNetwork::SetThreads(1);
  DepthNetworkOptions o;
  o.input_width = 64, o.input_height = 48, o.channels = 8;
  o.uncertainty = true;
  const auto cam = FrontCamera();
  std::vector<DepthSample> batch = TinyBatch(*cam, o);
  // The right half of every target is off by a random 30 % (log-normal), the left half exact:
  // a network with an uncertainty output should say the right half is less certain.
  std::mt19937_64 rng(11);
  std::normal_distribution<double> n(0.0, 0.3);
  for (DepthSample& s : batch)
    for (int v = 0; v < s.target.rows; ++v)
      for (int u = s.target.cols / 2; u < s.target.cols; ++u)
        if (s.target.at<float>(v, u) > 0)
          s.target.at<float>(v, u) *= static_cast<float>(std::exp(n(rng)));
  std::vector<const DepthSample*> b;
  for (const auto& s : batch) b.push_back(&s);
  DepthNetwork net(o, 3);
  for (int i = 0; i < 150; ++i) net.TrainStep(b, 3e-3, false);
  std::vector<cv::Mat> sigma;
  net.Predict({batch[0].input}, &sigma);
  ASSERT_EQ(sigma.size(), 1u);
  ASSERT_FALSE(sigma[0].empty());
  double left = 0, right = 0;
  int nl = 0, nr = 0;
  for (const DepthSample& s : batch)
    for (int v = 0; v < s.target.rows; ++v)
      for (int u = 0; u < s.target.cols; ++u) {
        if (!(s.target.at<float>(v, u) > 0)) continue;
        (u < s.target.cols / 2 ? left : right) += sigma[0].at<float>(v, u);
        ++(u < s.target.cols / 2 ? nl : nr);
      }
  ASSERT_GT(nl, 20);
  ASSERT_GT(nr, 20);
  left /= nl, right /= nr;
  std::printf("predicted relative sigma: %.3f on the exact half, %.3f on the noisy half\n", left,
              right);
  EXPECT_GT(right, 1.5 * left);
  // A network without the output gives no sigma.
  DepthNetworkOptions plain = o;
  plain.uncertainty = false;
  const DepthNetwork p(plain, 3);
  p.Predict({batch[0].input}, &sigma);
  ASSERT_EQ(sigma.size(), 1u);
  EXPECT_TRUE(sigma[0].empty());
}

TEST(DepthNetwork, TheUncertaintyOutputSurvivesTheModelFile) {
  if (!HaveTorch()) GTEST_SKIP() << "built without LibTorch";
  DepthNetwork::SetThreads(1);
  DepthNetworkOptions o;
  o.input_width = 64, o.input_height = 32, o.channels = 4;
  o.uncertainty = true;
  const DepthNetwork net(o, 5);
  const std::string path =
      (std::filesystem::temp_directory_path() / "mfvins_depth_unc.pt").string();
  net.Save(path);
  const DepthNetwork back = DepthNetwork::Load(path);
  std::filesystem::remove(path);
  EXPECT_TRUE(back.options().uncertainty);
  cv::Mat x(32, 64, CV_32FC4);
  cv::randu(x, -1, 1);
  std::vector<cv::Mat> sa, sb;
  const cv::Mat a = net.Predict({x}, &sa)[0], b2 = back.Predict({x}, &sb)[0];
  EXPECT_EQ(cv::norm(a, b2, cv::NORM_INF), 0.0);
  ASSERT_FALSE(sa[0].empty());
  EXPECT_EQ(cv::norm(sa[0], sb[0], cv::NORM_INF), 0.0);
  double lo, hi;
  cv::minMaxLoc(sa[0], &lo, &hi);
  EXPECT_GT(lo, 0.0);
}

TEST(LearnedDepth, FullResolutionRangesZeroOutsideTheLens) {
  if (!HaveTorch()) GTEST_SKIP() << "built without LibTorch";
  DepthNetwork::SetThreads(1);
  DepthNetworkOptions o;
  o.input_width = 64, o.input_height = 32, o.channels = 4;
  // The rig's lens limited to 80 deg, so the image corners have no ray.
  const auto front = FrontCamera();
  const KannalaBrandt4 lens(front->width(), front->height(),
                            dynamic_cast<const KannalaBrandt4&>(*front).intrinsics(),
                            80.0 * M_PI / 180.0);
  const CameraModel* cam = &lens;
  ASSERT_FALSE(cam->Unproject(Vec2(0, 0)).has_value());
  LearnedDepth ld(DepthNetwork(o, 2), {cam, cam});
  const cv::Mat img(cam->height(), cam->width(), CV_8U, cv::Scalar(90));
  const std::vector<cv::Mat> r = ld.Infer({img, cv::Mat()});
  ASSERT_EQ(r.size(), 2u);
  EXPECT_TRUE(r[1].empty());  // no image, no range
  ASSERT_EQ(r[0].size(), img.size());
  ASSERT_EQ(r[0].type(), CV_32F);
  EXPECT_GT(r[0].at<float>(cam->height() / 2, cam->width() / 2), 0.0f);
  EXPECT_EQ(r[0].at<float>(0, 0), 0.0f);  // no ray, no range
  EXPECT_EQ(ld.images(), 1u);
}

TEST(DepthConfig, SourceAndModelPathAndBadValues) {
  const SystemConfig c = LoadSystemConfig(test::SourceDir() + "/config/omni_depth.yaml");
  EXPECT_TRUE(c.estimator.use_depth);
  EXPECT_EQ(c.depth.source, DepthSourceOptions::Source::kLearned);
  EXPECT_FALSE(c.NeedsSensorDepth());
  EXPECT_TRUE(std::filesystem::path(c.depth.model).is_absolute() ||
              c.depth.model.find("models/fisheye_depth.pt") != std::string::npos);
  EXPECT_TRUE(std::filesystem::exists(c.depth.model)) << c.depth.model;
  const SystemConfig p = LoadSystemConfig(test::SourceDir() + "/config/front_pinhole_depth.yaml");
  EXPECT_TRUE(p.NeedsSensorDepth());

  const std::string bad =
      (std::filesystem::temp_directory_path() / "mfvins_bad_depth.yaml").string();
  std::ofstream(bad) << "estimator: {use_depth: true}\ndepth: {source: lidar}\n";
  EXPECT_THROW(LoadSystemConfig(bad), ConfigError);
  std::ofstream(bad) << "depth: {sorce: learned}\n";
  EXPECT_THROW(LoadSystemConfig(bad), ConfigError);
  std::filesystem::remove(bad);
}

}  // namespace
}  // namespace mfvins::depth
