// Lens models: projection/unprojection round trips over the whole image, agreement of the
// two KB4 inverse solvers, Jacobians against numeric differentiation, and a real 195 deg
// TUM VI lens whose border rays lie beyond 90 deg.
#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>
#include <random>

#include "mfvins/camera/kannala_brandt.h"
#include "mfvins/camera/pinhole_radtan.h"
#include "mfvins/io/kalibr_yaml.h"
#include "support/numeric_diff.h"
#include "support/test_paths.h"

namespace mfvins {
namespace {

constexpr double kDeg = M_PI / 180.0;

KannalaBrandt4 DefaultRigCamera(int index = 0) {
  const CameraRig rig = LoadCamchain(test::SourceDir() + "/config/camchain-imucam.yaml");
  auto model = MakeCameraModel(rig.cameras.at(index));
  return *dynamic_cast<KannalaBrandt4*>(model.get());
}

std::string TumViCamchain() {
  return test::SharedDataDir() + "/tumvi_fisheye/kalibr_imucam_chain_512.yaml";
}

// Pixels of a dense grid over the image, every `step` pixels, plus the last row/column.
std::vector<Vec2> PixelGrid(const CameraModel& cam, double step) {
  std::vector<Vec2> px;
  for (double v = 0.0; v <= cam.height() - 1 + 1e-9; v += step) {
    for (double u = 0.0; u <= cam.width() - 1 + 1e-9; u += step) px.emplace_back(u, v);
    px.emplace_back(cam.width() - 1, v);
  }
  for (double u = 0.0; u <= cam.width() - 1; u += step) px.emplace_back(u, cam.height() - 1);
  return px;
}

struct RoundTripStats {
  int valid = 0;
  double max_err_px = 0.0;
  double max_theta = 0.0;
};

RoundTripStats RoundTrip(const KannalaBrandt4& cam, Kb4Solver solver, double step) {
  RoundTripStats s;
  for (const Vec2& px : PixelGrid(cam, step)) {
    const auto bearing = cam.Unproject(px, solver);
    if (!bearing) continue;
    EXPECT_NEAR(bearing->norm(), 1.0, 1e-12);
    const auto back = cam.Project(*bearing);
    EXPECT_TRUE(back.has_value()) << px.transpose();
    if (!back) continue;
    ++s.valid;
    s.max_err_px = std::max(s.max_err_px, (*back - px).norm());
    s.max_theta = std::max(s.max_theta, IncidenceAngle(*bearing));
  }
  return s;
}

TEST(KannalaBrandt4, RoundTripOverTheWhole183DegImageBothSolvers) {
  const KannalaBrandt4 cam = DefaultRigCamera();
  for (Kb4Solver solver : {Kb4Solver::kCompanionSchur, Kb4Solver::kNewton}) {
    const RoundTripStats s = RoundTrip(cam, solver, 2.0);
    EXPECT_GT(s.valid, 50000);
    EXPECT_LT(s.max_err_px, 1e-6);
    // The image spans 183 deg horizontally: its left and right edges see 91.5 deg rays.
    EXPECT_GT(s.max_theta, 91.4 * kDeg);
  }
  // The left and right borders at the principal row are the 183 deg field of view.
  const auto left = cam.Unproject(Vec2(0.0, cam.intrinsics().cy));
  ASSERT_TRUE(left.has_value());
  EXPECT_NEAR(IncidenceAngle(*left), 91.5 * kDeg, 0.1 * kDeg);
}

TEST(KannalaBrandt4, SolversAgreeTo1e10RadUpTo95Deg) {
  std::vector<std::array<double, 4>> lenses = {DefaultRigCamera().intrinsics().k,
                                               {0.0034823894, 0.00071503, -0.0020532, 0.00020294},
                                               {-0.01, 0.002, 0.0, 0.0},
                                               {0.0, 0.0, 0.0, 0.0}};
  for (const auto& k : lenses) {
    double worst_schur = 0.0, worst_newton = 0.0, worst_pair = 0.0;
    for (double deg = 0.0; deg <= 95.0 + 1e-9; deg += 0.05) {
      const double theta = deg * kDeg;
      const double r_d = Kb4ThetaD(theta, k);
      const auto t_schur = SolveThetaCompanionSchur(r_d, k);
      const auto t_newton = SolveThetaNewton(r_d, k, 100.0 * kDeg);
      ASSERT_TRUE(t_schur && t_newton) << deg;
      worst_schur = std::max(worst_schur, std::abs(*t_schur - theta));
      worst_newton = std::max(worst_newton, std::abs(*t_newton - theta));
      worst_pair = std::max(worst_pair, std::abs(*t_schur - *t_newton));
    }
    EXPECT_LT(worst_pair, 1e-10);
    EXPECT_LT(worst_schur, 1e-10);
    EXPECT_LT(worst_newton, 1e-12);
  }
}

TEST(KannalaBrandt4, ProjectionIsValidPast90DegAndRefusesWhatItCannotImage) {
  const KannalaBrandt4 cam = DefaultRigCamera();
  EXPECT_GE(cam.MaxIncidenceAngle(), 95.0 * kDeg);
  // 95 deg: behind the image plane (z < 0), still projected through atan2(r, z).
  const Vec3 ray(std::sin(95 * kDeg), 0.0, std::cos(95 * kDeg));
  const auto px = cam.Project(ray);
  ASSERT_TRUE(px.has_value());
  EXPECT_GT(px->x(), cam.width());
  // Straight behind the camera: beyond any lens with a monotonic theta_d range here.
  const KannalaBrandt4 narrow(640, 360, cam.intrinsics(), 95.0 * kDeg);
  EXPECT_FALSE(narrow.Project(Vec3(0.0, 0.0, -1.0)).has_value());
  EXPECT_FALSE(narrow.Project(Vec3(std::sin(96 * kDeg), 0.0, std::cos(96 * kDeg))).has_value());
  EXPECT_FALSE(cam.Project(Vec3(0.0, 0.0, 0.0)).has_value());
  // Exactly behind a lens valid to 180 deg: no image direction (not the image centre).
  EXPECT_FALSE(cam.Project(Vec3(0.0, 0.0, -4.0)).has_value());
  EXPECT_FALSE(cam.Project(Vec3(NAN, 0.0, 1.0)).has_value());
  EXPECT_FALSE(cam.Unproject(Vec2(NAN, 3.0)).has_value());
  // A lens whose theta_d turns back (k1 < 0 large) is limited to its monotonic range.
  Kb4Intrinsics bad = cam.intrinsics();
  bad.k = {-0.2, 0.0, 0.0, 0.0};
  const KannalaBrandt4 folding(640, 360, bad);
  EXPECT_NEAR(folding.MaxIncidenceAngle(), std::sqrt(1.0 / 0.6), 1e-6);
  EXPECT_FALSE(folding.Project(Vec3(std::sin(80 * kDeg), 0, std::cos(80 * kDeg))).has_value());
  EXPECT_FALSE(folding.Unproject(Vec2(cam.intrinsics().cx + 2000.0, 180.0)).has_value());
}

TEST(KannalaBrandt4, ProjectNormalizedIsThePapersPiL) {
  const KannalaBrandt4 cam = DefaultRigCamera();
  for (const Vec2& p_n : {Vec2(0.0, 0.0), Vec2(0.3, -0.2), Vec2(-4.0, 2.5), Vec2(6.0, 0.0)}) {
    const auto a = cam.ProjectNormalized(p_n);
    const auto b = cam.Project(Vec3(p_n.x(), p_n.y(), 1.0) * 3.7);
    ASSERT_TRUE(a && b);
    EXPECT_LT((*a - *b).norm(), 1e-9);
  }
}

TEST(KannalaBrandt4, ProjectionJacobianMatchesNumericDifferentiation) {
  const KannalaBrandt4 cam = DefaultRigCamera();
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> theta_dist(0.0, 95.0 * kDeg);
  std::uniform_real_distribution<double> phi_dist(-M_PI, M_PI);
  std::uniform_real_distribution<double> range(0.3, 20.0);
  int checked = 0;
  for (int i = 0; i < 2000; ++i) {
    const double th = i == 0 ? 0.0 : theta_dist(rng), ph = phi_dist(rng);
    const Vec3 p =
        range(rng) * Vec3(std::sin(th) * std::cos(ph), std::sin(th) * std::sin(ph), std::cos(th));
    Mat23 J;
    const auto px = cam.Project(p, &J);
    ASSERT_TRUE(px.has_value());
    const std::function<Vec2(const Vec3&)> f = [&](const Vec3& q) { return *cam.Project(q); };
    const Mat23 J_num = test::NumericJacobian<2, 3>(f, p, 1e-6 * p.norm());
    EXPECT_LT((J - J_num).norm(), 1e-5 * std::max(1.0, J.norm())) << p.transpose();
    ++checked;
  }
  EXPECT_EQ(checked, 2000);
}

TEST(KannalaBrandt4, RealTumViLensSeesBeyond90DegAtTheBorder) {
  const CameraRig rig = LoadCamchain(TumViCamchain());
  ASSERT_EQ(rig.cameras.size(), 2u);
  const auto model = MakeCameraModel(rig.cameras[0]);
  const auto& cam = dynamic_cast<const KannalaBrandt4&>(*model);
  const cv::Mat image =
      cv::imread(test::SharedDataDir() + "/tumvi_fisheye/room_512_cam0.png", cv::IMREAD_UNCHANGED);
  ASSERT_FALSE(image.empty());
  ASSERT_EQ(image.cols, 512);
  double max_val = 0.0;
  cv::minMaxLoc(image, nullptr, &max_val);

  // Walk the image border: where the image shows the scene (not the dark rim outside the
  // lens circle) and the ray is beyond 90 deg, the round trip must still hold.
  int seen_beyond_90 = 0;
  double max_theta_seen = 0.0;
  for (const Vec2& px : PixelGrid(cam, 1.0)) {
    const bool border = px.x() == 0 || px.y() == 0 || px.x() == 511 || px.y() == 511;
    if (!border) continue;
    const auto bearing = cam.Unproject(px);
    if (!bearing) continue;
    const auto back = cam.Project(*bearing);
    ASSERT_TRUE(back.has_value());
    EXPECT_LT((*back - px).norm(), 1e-6);
    for (Kb4Solver s : {Kb4Solver::kNewton, Kb4Solver::kCompanionSchur}) {
      EXPECT_LT((*cam.Unproject(px, s) - *bearing).norm(), 1e-9);
    }
    const double value =
        image.depth() == CV_16U
            ? image.at<uint16_t>(static_cast<int>(px.y()), static_cast<int>(px.x()))
            : image.at<uint8_t>(static_cast<int>(px.y()), static_cast<int>(px.x()));
    const double theta = IncidenceAngle(*bearing);
    if (theta > 90.0 * kDeg && value > 0.1 * max_val) {
      ++seen_beyond_90;
      max_theta_seen = std::max(max_theta_seen, theta);
    }
  }
  EXPECT_GT(seen_beyond_90, 50) << "border pixels that show the scene with rays past 90 deg";
  EXPECT_GT(max_theta_seen, 92.0 * kDeg);
}

PinholeRadtan EurocCamera() {
  PinholeRadtanIntrinsics k;
  k.fx = 458.654;
  k.fy = 457.296;
  k.cx = 367.215;
  k.cy = 248.375;
  k.d = {-0.28340811, 0.07395907, 0.00019359, 1.76187114e-05};
  return PinholeRadtan(752, 480, k);
}

TEST(PinholeRadtan, RoundTripAndJacobianOnEurocIntrinsics) {
  const PinholeRadtan cam = EurocCamera();
  double worst = 0.0;
  int valid = 0;
  for (const Vec2& px : PixelGrid(cam, 4.0)) {
    const auto bearing = cam.Unproject(px);
    ASSERT_TRUE(bearing.has_value()) << px.transpose();
    Mat23 J;
    const auto back = cam.Project(*bearing * 2.5, &J);
    ASSERT_TRUE(back.has_value());
    worst = std::max(worst, (*back - px).norm());
    ++valid;
    const std::function<Vec2(const Vec3&)> f = [&](const Vec3& q) { return *cam.Project(q); };
    const Mat23 J_num = test::NumericJacobian<2, 3>(f, Vec3(*bearing * 2.5), 1e-6);
    EXPECT_LT((J - J_num).norm(), 1e-5 * J.norm());
  }
  EXPECT_LT(worst, 1e-6);
  EXPECT_GT(valid, 20000);
  EXPECT_FALSE(cam.Project(Vec3(0.1, 0.0, -1.0)).has_value());  // behind the camera
  EXPECT_FALSE(cam.Project(Vec3(1.0, 0.0, 0.0)).has_value());   // at 90 deg
}

}  // namespace
}  // namespace mfvins
