// The renderers against each other and against geometry whose answer is known: backends
// agree on the same pose, range to an analytic floor, corners on textured views and their
// absence on plain walls, frame hashes, and the size of the true lens's unmodelled term.
#include <gtest/gtest.h>

#include <opencv2/features2d.hpp>
#include <opencv2/imgproc.hpp>

#include "renderer/embree_renderer.h"
#include "renderer/osmesa_renderer.h"
#include "renderer/render_rig.h"
#include "sim/scenario.h"
#include "support/test_paths.h"

namespace mfvins {
namespace {

constexpr double kDeg = M_PI / 180.0;

CameraRig DefaultRig() { return LoadCamchain(test::SourceDir() + "/config/camchain-imucam.yaml"); }

sim::Scenario Driving1() {
  return sim::LoadScenario(test::SourceDir() + "/scenarios/driving_case1.yaml", test::SourceDir());
}

double Ncc(const cv::Mat& a, const cv::Mat& b, const cv::Mat& mask) {
  cv::Mat fa, fb;
  a.convertTo(fa, CV_64F);
  b.convertTo(fb, CV_64F);
  const cv::Scalar ma = cv::mean(fa, mask), mb = cv::mean(fb, mask);
  double sab = 0, saa = 0, sbb = 0;
  for (int v = 0; v < a.rows; ++v)
    for (int u = 0; u < a.cols; ++u) {
      if (!mask.at<uchar>(v, u)) continue;
      const double x = fa.at<double>(v, u) - ma[0], y = fb.at<double>(v, u) - mb[0];
      sab += x * y;
      saa += x * x;
      sbb += y * y;
    }
  return sab / std::sqrt(saa * sbb);
}

int FastCorners(const cv::Mat& gray, const cv::Mat& mask) {
  std::vector<cv::KeyPoint> kps;
  cv::FAST(gray, kps, 20, true);
  int n = 0;
  for (const auto& k : kps)
    if (mask.empty() || mask.at<uchar>(cvRound(k.pt.y), cvRound(k.pt.x))) ++n;
  return n;
}

// A plain floor at z = 0, 400 m across, lit uniformly enough; `cell` sets its tessellation.
render::Scene FloorOnlyScene(float cell) {
  render::Scene scene;
  scene.textures.push_back(
      render::Texture::FromImage("flat", cv::Mat(64, 64, CV_8U, cv::Scalar(128))));
  render::Mesh floor;
  floor.AddQuad(render::Vec3f(-200, -200, 0), render::Vec3f(400, 0, 0), render::Vec3f(0, 400, 0),
                1.0f, cell);
  scene.static_meshes.push_back(floor);
  scene.BakeLighting();
  return scene;
}

TEST(TrueLens, CalibrationIsAccurateNearTheCentreAndOffTowardTheRim) {
  const auto model = MakeCameraModel(DefaultRig().cameras[0]);
  const auto& kb4 = dynamic_cast<const KannalaBrandt4&>(*model);
  const render::TrueFisheyeLens lens(kb4);
  auto error_px = [&](double deg) {
    const Vec3 ray(std::sin(deg * kDeg), 0.0, std::cos(deg * kDeg));
    return (*lens.Project(ray) - *kb4.Project(ray)).norm();
  };
  for (double deg = 0; deg <= 60.0; deg += 5.0) EXPECT_LT(error_px(deg), 0.1) << deg;
  EXPECT_GT(error_px(90.0), 1.0);
  EXPECT_LT(error_px(90.0), 3.0);
  // Past the 183 deg lens nothing is imaged.
  EXPECT_FALSE(lens.Project(Vec3(std::sin(92 * kDeg), 0, std::cos(92 * kDeg))).has_value());
  // The true lens inverts itself.
  for (double u = 0; u < 640; u += 37)
    for (double v = 0; v < 360; v += 23) {
      const auto b = lens.Unproject(Vec2(u, v));
      if (b) {
        EXPECT_LT((*lens.Project(*b) - Vec2(u, v)).norm(), 1e-6);
      }
    }
}

class GarageRender : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    scenario_ = new sim::Scenario(Driving1());
    scene_ = new render::Scene(sim::BuildParkingGarage(scenario_->world));
    trajectory_ = new sim::Trajectory(scenario_->trajectory);
  }
  static void TearDownTestSuite() {
    delete scenario_;
    delete scene_;
    delete trajectory_;
  }
  static sim::Scenario* scenario_;
  static render::Scene* scene_;
  static sim::Trajectory* trajectory_;
};
sim::Scenario* GarageRender::scenario_ = nullptr;
render::Scene* GarageRender::scene_ = nullptr;
sim::Trajectory* GarageRender::trajectory_ = nullptr;

TEST_F(GarageRender, BackendsAgreeOnTheSamePose) {
  auto rig = render::MakeRenderRig(DefaultRig());
  auto embree = render::MakeRenderer(render::Backend::kEmbree, *scene_, rig);
  auto osmesa = render::MakeRenderer(render::Backend::kOsmesa, *scene_, rig);
  for (double t : {6.0, 33.0}) {
    const SE3 T_w_b = trajectory_->Pose(t);
    const auto a = embree->Render(T_w_b, t);
    const auto b = osmesa->Render(T_w_b, t);
    for (size_t c = 0; c < a.size(); ++c) {
      cv::Mat both = a[c].valid & b[c].valid;
      const int n = cv::countNonZero(both);
      ASSERT_GT(n, 100000) << "camera " << c;
      // Validity itself agrees (only silhouette pixels may differ).
      EXPECT_LT(cv::countNonZero(a[c].valid ^ b[c].valid), 0.01 * n);
      const double ncc = Ncc(a[c].gray, b[c].gray, both);
      EXPECT_GE(ncc, 0.9) << "camera " << c << " t " << t;
      int close = 0;
      for (int v = 0; v < both.rows; ++v)
        for (int u = 0; u < both.cols; ++u) {
          if (!both.at<uchar>(v, u)) continue;
          const float ra = a[c].range.at<float>(v, u), rb = b[c].range.at<float>(v, u);
          if (std::abs(ra - rb) <= 0.02f * ra) ++close;
        }
      EXPECT_GE(close, 0.95 * n) << "camera " << c << " t " << t;
      std::printf("t=%.0f cam%zu: NCC %.3f, range within 2%% on %.1f%% of %d pixels\n", t, c, ncc,
                  100.0 * close / n, n);
    }
  }
}

TEST_F(GarageRender, SupersamplingSmoothsButKeepsGeometry) {
  auto rig = render::MakeRenderRig(DefaultRig());
  render::EmbreeRenderer plain(*scene_, rig), smooth(*scene_, rig, {}, render::EmbreeOptions{2});
  const double t = 15.0;
  const auto a = plain.Render(trajectory_->Pose(t), t), b = smooth.Render(trajectory_->Pose(t), t);
  for (size_t c = 0; c < a.size(); ++c) {
    EXPECT_EQ(cv::norm(a[c].range, b[c].range, cv::NORM_INF), 0.0);
    EXPECT_EQ(cv::norm(a[c].valid, b[c].valid, cv::NORM_INF), 0.0);
    EXPECT_GT(Ncc(a[c].gray, b[c].gray, a[c].valid), 0.95);
    // Antialiasing removes high frequencies: the Laplacian's energy drops.
    cv::Mat la, lb;
    cv::Laplacian(a[c].gray, la, CV_32F);
    cv::Laplacian(b[c].gray, lb, CV_32F);
    EXPECT_LT(cv::norm(lb), cv::norm(la));
  }
}

TEST(AnalyticScene, RangeToTheFloorIsExact) {
  // Only a floor: every ray that points down hits z = 0 at range h / (-d_z).
  const render::Scene scene = FloorOnlyScene(50.0f);
  auto rig = render::MakeRenderRig(DefaultRig());
  const SE3 T_w_b(ExpQuat(Vec3(0.05, -0.1, 0.7)), Vec3(1.0, 2.0, 0.45));
  for (auto backend : {render::Backend::kEmbree, render::Backend::kOsmesa}) {
    auto renderer = render::MakeRenderer(backend, scene, rig);
    const auto frames = renderer->Render(T_w_b, 0.0);
    double worst = 0;
    int checked = 0;
    for (size_t c = 0; c < frames.size(); ++c) {
      const SE3 T_w_c = T_w_b * rig[c].T_b_c;
      for (int v = 0; v < 360; v += 3)
        for (int u = 0; u < 640; u += 3) {
          const auto b = rig[c].lens.Unproject(Vec2(u, v));
          if (!b) continue;
          const Vec3 d_w = T_w_c.R() * *b;
          const double expected = d_w.z() < -1e-3 ? T_w_c.translation().z() / -d_w.z() : 0.0;
          if (expected <= 0 || expected > 10.0) continue;  // far grazing rays: precision of floats
          const float r = frames[c].range.at<float>(v, u);
          ASSERT_GT(r, 0.0f) << renderer->name();
          worst = std::max(worst, std::abs(r - expected));
          ++checked;
        }
    }
    EXPECT_GT(checked, 20000);
    EXPECT_LT(worst, 1e-3) << renderer->name();
    std::printf("%s: floor range worst error %.2e m over %d pixels\n", renderer->name().c_str(),
                worst, checked);
  }
}

TEST_F(GarageRender, TexturedViewsHaveCornersAndPlainWallsDoNot) {
  auto rig = render::MakeRenderRig(DefaultRig());
  render::SensorOptions sensor;
  sensor.noise_std_dn = scenario_->sensor.noise_std_dn;
  auto renderer = render::MakeRenderer(render::Backend::kEmbree, *scene_, rig, sensor);
  const double t = 20.0;
  const auto frames = renderer->Render(trajectory_->Pose(t), t);
  int min_corners = 1 << 30;
  for (const auto& f : frames) min_corners = std::min(min_corners, FastCorners(f.gray, f.valid));
  EXPECT_GE(min_corners, 300);

  // Facing the plain north wall from 0.65 m: within 40 deg of the axis only wall is seen.
  const SE3 T_w_b(ExpQuat(Vec3(0, 0, M_PI / 2)), Vec3(30.0, scenario_->world.width - 0.8, 0.45));
  const auto plain = renderer->Render(T_w_b, t);
  cv::Mat central(360, 640, CV_8U, cv::Scalar(0));
  for (int v = 0; v < 360; ++v)
    for (int u = 0; u < 640; ++u) {
      const auto b = rig[0].lens.Unproject(Vec2(u, v));
      if (b && std::acos(b->z()) < 40 * kDeg) central.at<uchar>(v, u) = 255;
    }
  const int plain_corners = FastCorners(plain[0].gray, central);
  const int textured_corners = FastCorners(frames[0].gray, central);
  EXPECT_LT(plain_corners, 10) << "plain wall";
  EXPECT_GT(textured_corners, 10 * std::max(plain_corners, 1));
  std::printf(
      "FAST corners: textured views >= %d per camera; within 40 deg: plain wall %d, "
      "textured %d\n",
      min_corners, plain_corners, textured_corners);
}

uint64_t HashFrames(const std::vector<render::CameraFrame>& frames) {
  uint64_t h = 1469598103934665603ull;
  for (const auto& f : frames) {
    for (const cv::Mat& m : {f.gray, f.range}) {
      const cv::Mat c = m.isContinuous() ? m : m.clone();
      const auto* p = c.ptr<unsigned char>();
      for (size_t i = 0; i < c.total() * c.elemSize(); ++i) h = (h ^ p[i]) * 1099511628211ull;
    }
  }
  return h;
}

TEST(Determinism, SameSeedSameFramesBitForBit) {
  const sim::Scenario sc = Driving1();
  const sim::Trajectory trajectory(sc.trajectory);
  auto render_once = [&](const sim::GarageOptions& world) {
    const render::Scene scene = sim::BuildParkingGarage(world);
    render::SensorOptions sensor;
    sensor.noise_std_dn = 1.5f;
    sensor.noise_seed = world.seed;
    auto r = render::MakeRenderer(render::Backend::kEmbree, scene,
                                  render::MakeRenderRig(DefaultRig()), sensor);
    return HashFrames(r->Render(trajectory.Pose(12.0), 12.0));
  };
  const uint64_t a = render_once(sc.world), b = render_once(sc.world);
  EXPECT_EQ(a, b);
  sim::GarageOptions other = sc.world;
  other.seed += 1;
  EXPECT_NE(render_once(other), a);
}

TEST(Determinism, ObjectsDrawFromTheirOwnStreams) {
  // Adding a pedestrian must not change the textures or the parked cars.
  sim::GarageOptions a = Driving1().world, b = a;
  b.pedestrians = a.pedestrians + 1;
  const render::Scene sa = sim::BuildParkingGarage(a), sb = sim::BuildParkingGarage(b);
  ASSERT_EQ(sa.textures.size(), sb.textures.size());
  for (size_t i = 0; i < sa.textures.size(); ++i) {
    EXPECT_EQ(cv::norm(sa.textures[i].levels[0], sb.textures[i].levels[0], cv::NORM_INF), 0.0);
  }
  ASSERT_EQ(sa.static_meshes.size(), sb.static_meshes.size());
  for (size_t i = 0; i < sa.static_meshes.size(); ++i) {
    ASSERT_EQ(sa.static_meshes[i].vertices.size(), sb.static_meshes[i].vertices.size());
    for (size_t k = 0; k < sa.static_meshes[i].vertices.size(); ++k) {
      ASSERT_EQ(sa.static_meshes[i].vertices[k], sb.static_meshes[i].vertices[k]);
    }
  }
  EXPECT_EQ(sb.dynamic_objects.size(), sa.dynamic_objects.size() + 1);
}

TEST(Determinism, SurfaceDetailOnlyAddsToTheWorld) {
  // surface_detail draws from streams of its own: the world without it keeps every texture
  // it had, and every mesh that is not a car window or the floor (which take the detailed
  // glass and the marked floor) keeps its place, texture and vertices among the detailed
  // world's meshes; the detail adds meshes and corner texture.
  sim::GarageOptions a = Driving1().world, b = a;
  a.surface_detail = false;
  b.surface_detail = true;
  const render::Scene sa = sim::BuildParkingGarage(a), sb = sim::BuildParkingGarage(b);
  ASSERT_GT(sb.textures.size(), sa.textures.size());
  for (size_t i = 0; i < sa.textures.size(); ++i) {
    EXPECT_EQ(cv::norm(sa.textures[i].levels[0], sb.textures[i].levels[0], cv::NORM_INF), 0.0);
  }
  EXPECT_GT(sb.TriangleCount(), sa.TriangleCount() + 1000);
  size_t j = 0, windows = 0;
  for (const render::Mesh& m : sa.static_meshes) {
    while (j < sb.static_meshes.size() && sb.static_meshes[j].name != m.name) ++j;
    ASSERT_LT(j, sb.static_meshes.size()) << m.name;
    const render::Mesh& n = sb.static_meshes[j++];
    ASSERT_EQ(m.vertices, n.vertices) << m.name;
    if (m.name.find(".cabin") != std::string::npos) {
      ++windows;
      EXPECT_NE(m.texture, n.texture);
    } else if (m.name != "floor") {
      EXPECT_EQ(m.texture, n.texture) << m.name;
    }
  }
  EXPECT_GT(windows, 10u);
  // The parked cars' plates, lights and rims and the floor's marks give FAST more to find.
  const sim::Trajectory trajectory(Driving1().trajectory);
  auto corners = [&](const render::Scene& scene) {
    auto r =
        render::MakeRenderer(render::Backend::kEmbree, scene, render::MakeRenderRig(DefaultRig()));
    const auto frames = r->Render(trajectory.Pose(10.0), 10.0);
    size_t n = 0;
    for (const auto& f : frames) {
      std::vector<cv::KeyPoint> kp;
      cv::FAST(f.gray, kp, 20, true);
      for (const auto& k : kp) n += f.valid.at<uchar>(cvRound(k.pt.y), cvRound(k.pt.x)) != 0;
    }
    return static_cast<double>(n);
  };
  EXPECT_GT(corners(sb), 1.1 * corners(sa));
}

}  // namespace
}  // namespace mfvins

namespace mfvins {
namespace {

TEST(OsmesaPinhole, RgbdDepthOfTheFloorIsExact) {
  const render::Scene scene = FloorOnlyScene(2.0f);
  render::OsmesaRenderer renderer(scene, render::MakeRenderRig(DefaultRig()));
  // A pinhole 0.5 m above the floor looking forward and 20 deg down (camera z forward).
  const Mat3 R_w_c = (Eigen::AngleAxisd(-M_PI / 2, Vec3::UnitZ()) *
                      Eigen::AngleAxisd(-M_PI / 2 - 20 * kDeg, Vec3::UnitX()))
                         .toRotationMatrix();
  const SE3 T_w_c(R_w_c, Vec3(0, 0, 0.5));
  const render::PinholeView view;
  const render::CameraFrame f = renderer.RenderPinhole(T_w_c, view, 0.0);
  double worst = 0;
  int checked = 0;
  for (int v = 0; v < view.height; v += 2)
    for (int u = 0; u < view.width; u += 2) {
      const Vec3 ray_c((u - view.cx) / view.fx, (v - view.cy) / view.fy, 1.0);  // z = 1
      const Vec3 d_w = R_w_c * ray_c;
      if (d_w.z() > -1e-3) continue;
      const double z_expected = 0.5 / -d_w.z();  // depth along the optical axis
      if (z_expected > 6.0) continue;            // the D455's range
      ASSERT_GT(f.valid.at<uchar>(v, u), 0);
      worst = std::max(worst, std::abs(f.range.at<float>(v, u) - z_expected));
      ++checked;
    }
  EXPECT_GT(checked, 10000);
  EXPECT_LT(worst, 1e-3);
  std::printf("pinhole z-depth worst error %.2e m over %d pixels\n", worst, checked);
}

}  // namespace
}  // namespace mfvins
