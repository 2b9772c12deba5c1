// Cross-camera matching (mfvins/frontend/cross_camera.h): which camera pairs overlap, from the
// calibration alone (the default rig, a rig with one camera turned by 30 deg, a front-rear rig);
// the epipolar test and two-ray triangulation on synthetic points, exact and with 0.5 px
// noise; and the whole search on two fisheye images of a textured wall, rendered here through
// the calibrated lens models, whose true matches are known.
#include "mfvins/frontend/cross_camera.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <opencv2/imgproc.hpp>
#include <random>
#include <set>

#include "mfvins/camera/camera_model.h"
#include "mfvins/frontend/feature_tracker.h"
#include "support/test_paths.h"

namespace mfvins {
namespace {

CameraRig DefaultRig() { return LoadCamchain(test::SourceDir() + "/config/camchain-imucam.yaml"); }

std::set<std::pair<int, int>> Ordered(const std::vector<CameraPair>& pairs) {
  std::set<std::pair<int, int>> s;
  for (const CameraPair& p : pairs) s.insert({p.a, p.b});
  return s;
}

TEST(CameraPairs, DefaultRigPairsEachCameraWithItsTwoNeighbours) {
  const auto pairs = FindCameraPairs(DefaultRig(), 183.0, 10.0);
  // front 0, rear 1, left 2, right 3: every front/rear with every left/right, both ways.
  const std::set<std::pair<int, int>> expected = {{0, 2}, {2, 0}, {0, 3}, {3, 0},
                                                  {1, 2}, {2, 1}, {1, 3}, {3, 1}};
  EXPECT_EQ(Ordered(pairs), expected);
  for (const CameraPair& p : pairs) {
    EXPECT_NEAR(p.axis_angle_deg, 90.0, 1e-6);
    // The baseline: front/rear lenses 0.15 m ahead/behind, left/right 0.12 m aside.
    EXPECT_NEAR(p.t_b_a.norm(), std::hypot(0.15, 0.12), 1e-9);
  }
  EXPECT_EQ(DescribeCameraPairs(pairs), "0-2 0-3 1-2 1-3");
}

TEST(CameraPairs, ACameraTurnedBy30DegreesOverlapsTheOppositeOneToo) {
  CameraRig rig = DefaultRig();
  // Turn the left camera (2) by 30 deg about the body's z axis toward the rear: its axis is
  // then 120 deg from the front and 150 deg from the right camera, 60 deg from the rear.
  const SE3 turn(Quat(Eigen::AngleAxisd(M_PI / 6, Vec3::UnitZ())), Vec3::Zero());
  const SE3 T_b_c = rig.cameras[2].T_b_c();
  rig.cameras[2].T_c_b = (turn * T_b_c).Inverse();
  const auto pairs = FindCameraPairs(rig, 183.0, 10.0);
  const auto s = Ordered(pairs);
  EXPECT_TRUE(s.count({2, 3}) && s.count({3, 2}));  // 150 < 183 - 20
  EXPECT_TRUE(s.count({0, 2}) && s.count({1, 2}));
  EXPECT_FALSE(s.count({0, 1}));  // still back to back
  for (const CameraPair& p : pairs) {
    const std::pair<int, int> key(std::min(p.a, p.b), std::max(p.a, p.b));
    if (key == std::make_pair(2, 3)) {
      EXPECT_NEAR(p.axis_angle_deg, 150.0, 1e-6);
    } else if (key == std::make_pair(0, 2)) {
      EXPECT_NEAR(p.axis_angle_deg, 120.0, 1e-6);
    } else if (key == std::make_pair(1, 2)) {
      EXPECT_NEAR(p.axis_angle_deg, 60.0, 1e-6);
    }
  }
  // With a wide margin (usable only 60 deg around each axis) the 150 deg pair goes.
  EXPECT_FALSE(Ordered(FindCameraPairs(rig, 183.0, 30.0)).count({2, 3}));
}

TEST(CameraPairs, FrontRearRigHasNone) {
  const CameraRig full = DefaultRig();
  CameraRig rig;
  rig.cameras = {full.cameras[0], full.cameras[1]};
  EXPECT_TRUE(FindCameraPairs(rig, 183.0, 10.0).empty());
  EXPECT_EQ(DescribeCameraPairs({}), "none");
}

// Points in the overlap of front (0) and left (2), at 1-15 m.
std::vector<Vec3> PointsInOverlap(int n, uint64_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> az(20.0, 70.0), el(-30.0, 30.0), r(1.0, 15.0);
  std::vector<Vec3> P_b;
  for (int i = 0; i < n; ++i) {
    const double a = az(rng) * M_PI / 180, e = el(rng) * M_PI / 180, d = r(rng);
    // Body frame: x forward, y left, z up; azimuth from x toward y.
    P_b.push_back(d * Vec3(std::cos(e) * std::cos(a), std::cos(e) * std::sin(a), std::sin(e)));
  }
  return P_b;
}

TEST(CrossGeometry, TrueMatchesLieOnTheEpipolarCurveAndTriangulateExactly) {
  const CameraRig rig = DefaultRig();
  const auto pairs = FindCameraPairs(rig, 183.0, 10.0);
  const auto it = std::find_if(pairs.begin(), pairs.end(),
                               [](const CameraPair& p) { return p.a == 0 && p.b == 2; });
  ASSERT_NE(it, pairs.end());
  const CameraPair& pair = *it;
  for (const Vec3& P_b : PointsInOverlap(200, 7)) {
    const Vec3 P_a = rig.cameras[0].T_c_b * P_b, P_c2 = rig.cameras[2].T_c_b * P_b;
    const Vec3 f_a = P_a.normalized(), f_b = P_c2.normalized();
    EXPECT_LT(EpipolarAngle(pair, f_a, f_b), 1e-12);
    const auto r = TriangulatePairRange(pair, f_a, f_b);
    ASSERT_TRUE(r);
    EXPECT_NEAR(*r, P_a.norm(), 1e-9 * P_a.norm());
    // A ray turned out of the epipolar plane by 1 mrad is 1 mrad off it.
    const Vec3 n = (pair.R_b_a * f_a).cross(pair.t_b_a).normalized();
    const Vec3 off = (f_b + 1e-3 * n).normalized();
    EXPECT_NEAR(EpipolarAngle(pair, f_a, off), std::atan(1e-3), 1e-9);
  }
  // b's ray toward a point 5 m behind camera a on a's ray: the rays meet behind a, no range.
  const Vec3 f_a = Vec3(-0.7, 0, 0.7).normalized();
  EXPECT_FALSE(TriangulatePairRange(pair, f_a, (pair.t_b_a - 5.0 * pair.R_b_a * f_a).normalized()));
}

TEST(CrossGeometry, TriangulationWithHalfAPixelOfNoiseIsUnbiased) {
  const CameraRig rig = DefaultRig();
  const auto pairs = FindCameraPairs(rig, 183.0, 10.0);
  const CameraPair& pair = *std::find_if(pairs.begin(), pairs.end(),
                                         [](const CameraPair& p) { return p.a == 0 && p.b == 2; });
  const auto cam_a = MakeCameraModel(rig.cameras[0]), cam_b = MakeCameraModel(rig.cameras[2]);
  std::mt19937 rng(11);
  std::normal_distribution<double> px_noise(0.0, 0.5);
  std::vector<double> rel_3m, signed_3m;
  for (const Vec3& P_b : PointsInOverlap(4000, 3)) {
    const Vec3 P_a = rig.cameras[0].T_c_b * P_b, P_c2 = rig.cameras[2].T_c_b * P_b;
    const auto u_a = cam_a->Project(P_a), u_b = cam_b->Project(P_c2);
    ASSERT_TRUE(u_a && u_b);
    const auto f_a = cam_a->Unproject(*u_a + Vec2(px_noise(rng), px_noise(rng)));
    const auto f_b = cam_b->Unproject(*u_b + Vec2(px_noise(rng), px_noise(rng)));
    ASSERT_TRUE(f_a && f_b);
    const double truth = P_a.norm();
    if (truth > 3.0) continue;
    const auto r = TriangulatePairRange(pair, *f_a, *f_b);
    if (!r) continue;  // noise may push a far pair behind: refused, never a wrong sign
    rel_3m.push_back(std::abs(*r - truth) / truth);
    signed_3m.push_back((*r - truth) / truth);
  }
  ASSERT_GT(rel_3m.size(), 200u);
  std::sort(rel_3m.begin(), rel_3m.end());
  std::sort(signed_3m.begin(), signed_3m.end());
  // 0.5 px on each ray (2.6 mrad per ray at f = 196 px) against a parallax of 0.19 m / r:
  // within 3 m about 2-4 % per point, median of the signed errors near zero.
  const double median = rel_3m[rel_3m.size() / 2];
  std::printf("within 3 m: %zu points, median |error| %.2f %%, median signed %.2f %%\n",
              rel_3m.size(), 100 * median, 100 * signed_3m[signed_3m.size() / 2]);
  EXPECT_LT(median, 0.05);
  EXPECT_GT(median, 0.002);  // the noise does show
  EXPECT_LT(std::abs(signed_3m[signed_3m.size() / 2]), 0.01);
}

// Smooth random texture on a wall: value at wall coordinates (x, y) [m].
class Wall {
 public:
  explicit Wall(uint64_t seed) {
    cv::Mat noise(512, 512, CV_32F);
    cv::RNG rng(seed);
    rng.fill(noise, cv::RNG::UNIFORM, 0.0, 255.0);
    cv::GaussianBlur(noise, noise, cv::Size(0, 0), 2.5);
    cv::normalize(noise, tex_, 20, 235, cv::NORM_MINMAX);
  }
  double At(double x, double y) const {
    // 100 texels per metre, wrapped.
    const double u = x * 100.0, v = y * 100.0;
    const int u0 = static_cast<int>(std::floor(u)), v0 = static_cast<int>(std::floor(v));
    const double au = u - u0, av = v - v0;
    auto T = [&](int i, int j) {
      return tex_.at<float>(((j % 512) + 512) % 512, ((i % 512) + 512) % 512);
    };
    return (1 - av) * ((1 - au) * T(u0, v0) + au * T(u0 + 1, v0)) +
           av * ((1 - au) * T(u0, v0 + 1) + au * T(u0 + 1, v0 + 1));
  }

 private:
  cv::Mat tex_;
};

// A wall in the body frame: the plane through `point` with normal `n`, spanned by e1, e2.
struct Plane {
  Vec3 point, n, e1, e2;
};

// Image of camera `c` of the rig: each pixel's ray intersected with the plane; 0 elsewhere.
cv::Mat RenderWall(const CameraRig& rig, int c, const Plane& plane, const Wall& wall,
                   cv::Mat* range = nullptr) {
  const auto cam = MakeCameraModel(rig.cameras[c]);
  const SE3 T_b_c = rig.cameras[c].T_b_c();
  cv::Mat img(cam->height(), cam->width(), CV_8U, cv::Scalar(0));
  if (range) *range = cv::Mat(cam->height(), cam->width(), CV_32F, cv::Scalar(0));
  for (int v = 0; v < img.rows; ++v)
    for (int u = 0; u < img.cols; ++u) {
      const auto f = cam->Unproject(Vec2(u, v));
      if (!f) continue;
      const Vec3 o = T_b_c.translation(), d = T_b_c.rotation() * *f;
      const double den = d.dot(plane.n);
      if (std::abs(den) < 1e-9) continue;
      const double s = (plane.point - o).dot(plane.n) / den;
      if (s <= 0) continue;
      const Vec3 P = o + s * d - plane.point;
      img.at<uchar>(v, u) = cv::saturate_cast<uchar>(wall.At(P.dot(plane.e1), P.dot(plane.e2)));
      if (range) range->at<float>(v, u) = static_cast<float>(s);
    }
  return img;
}

Plane FrontLeftWall(double distance) {
  // Facing the body from 45 deg to the front-left, `distance` from the body origin.
  Plane p;
  p.n = Vec3(1, 1, 0).normalized();
  p.point = distance * p.n;
  p.e1 = Vec3(-1, 1, 0).normalized();
  p.e2 = Vec3::UnitZ();
  return p;
}

struct WallMatches {
  int tried = 0, matched = 0;
  std::vector<double> px_error, range_rel;
};

// prior_factor > 0: each search is given a prior range of the true range times this factor.
WallMatches MatchOnWall(const CameraRig& rig, const Plane& plane, const Wall& wall_a,
                        const Wall& wall_b, const CrossCameraOptions& options,
                        double prior_factor = 0.0) {
  const auto pairs = FindCameraPairs(rig, 183.0, 10.0);
  const CameraPair& pair = *std::find_if(pairs.begin(), pairs.end(),
                                         [](const CameraPair& p) { return p.a == 0 && p.b == 2; });
  const auto cam_a = MakeCameraModel(rig.cameras[0]), cam_b = MakeCameraModel(rig.cameras[2]);
  const cv::Mat img_a = RenderWall(rig, 0, plane, wall_a);
  const cv::Mat img_b = RenderWall(rig, 2, plane, wall_b);
  cv::Mat half_a, half_b;
  cv::pyrDown(img_a, half_a);
  cv::pyrDown(img_b, half_b);
  std::vector<cv::Point2f> corners;
  cv::goodFeaturesToTrack(img_a, corners, 1500, 0.01, 6);
  const SE3 T_b_ca = rig.cameras[0].T_b_c(), T_cb_b = rig.cameras[2].T_c_b;
  WallMatches out;
  for (const cv::Point2f& c : corners) {
    const Vec2 px_a(c.x, c.y);
    // Truth: a's ray on the wall, projected into b.
    const Vec3 f = T_b_ca.rotation() * *cam_a->Unproject(px_a), o = T_b_ca.translation();
    const double s = (plane.point - o).dot(plane.n) / f.dot(plane.n);
    const CrossMatch m = MatchAcross(pair, *cam_a, *cam_b, img_a, img_b, px_a, Vec2::Zero(), 0.0,
                                     0.0, options, half_a, half_b, prior_factor * s);
    if (m.why == "outside") continue;
    ++out.tried;
    if (!m.ok) continue;
    ++out.matched;
    const auto u_b = cam_b->Project(T_cb_b * (o + s * f));
    if (!u_b) continue;
    out.px_error.push_back((m.px_b - *u_b).norm());
    out.range_rel.push_back(std::abs(m.range_a - s) / s);
  }
  return out;
}

double Median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

// A prior range near the truth (10 % off) finds the same matches as the whole curve; one 3x
// off keeps the search away from the true pixel, so nothing is matched there.
TEST(CrossMatch, PriorRangeWindowFindsTheSameMatchesAndNoneWhenFarOff) {
  const CameraRig rig = DefaultRig();
  const Wall wall(5);
  CrossCameraOptions o;
  o.enabled = true;
  const WallMatches full = MatchOnWall(rig, FrontLeftWall(3.0), wall, wall, o);
  o.prior_window = 1.25;
  const WallMatches near = MatchOnWall(rig, FrontLeftWall(3.0), wall, wall, o, 1.1);
  const WallMatches far = MatchOnWall(rig, FrontLeftWall(3.0), wall, wall, o, 3.0);
  std::printf("wall at 3 m: matched %d (whole curve), %d (prior 10 %% off), %d (prior 3x off)\n",
              full.matched, near.matched, far.matched);
  ASSERT_GT(full.matched, 50);
  EXPECT_GE(near.matched, full.matched);
  EXPECT_LT(Median(near.px_error), 0.2);
  EXPECT_LT(far.matched, 0.05 * full.matched);
}

TEST(CrossMatch, FindsCornersOfAWallInTheNeighbouringFisheye) {
  const CameraRig rig = DefaultRig();
  const Wall wall(5);
  CrossCameraOptions o;
  o.enabled = true;
  for (double distance : {2.0, 4.0}) {
    const WallMatches m = MatchOnWall(rig, FrontLeftWall(distance), wall, wall, o);
    ASSERT_GT(m.tried, 100) << distance;
    ASSERT_FALSE(m.px_error.empty());
    const double worst = *std::max_element(m.px_error.begin(), m.px_error.end());
    std::printf(
        "wall at %.0f m: %d tried, %d matched, pixel error median %.3f px, max %.3f px, "
        "range error median %.2f %%\n",
        distance, m.tried, m.matched, Median(m.px_error), worst, 100 * Median(m.range_rel));
    EXPECT_GT(m.matched, 0.6 * m.tried) << distance;
    EXPECT_LT(Median(m.px_error), 0.2) << distance;
    EXPECT_LT(worst, 1.5) << distance;
    EXPECT_LT(Median(m.range_rel), distance < 3 ? 0.01 : 0.02) << distance;
  }
}

TEST(CrossMatch, ADifferentTextureInTheOtherCameraFindsAlmostNothing) {
  const CameraRig rig = DefaultRig();
  CrossCameraOptions o;
  o.enabled = true;
  const WallMatches m = MatchOnWall(rig, FrontLeftWall(3.0), Wall(5), Wall(6), o);
  ASSERT_GT(m.tried, 100);
  EXPECT_LT(m.matched, 0.05 * m.tried) << m.matched << " of " << m.tried;
}

// The four cameras inside a textured box room (walls 2.5-3.5 m away, floor and ceiling).
// The body at `p_w` (no rotation).
std::vector<cv::Mat> RenderRoom(const CameraRig& rig, const Wall& wall,
                                const Vec3& p_w = Vec3::Zero()) {
  std::vector<cv::Mat> images;
  const Vec3 lo(-3.0, -2.5, -1.2), hi(3.5, 3.0, 2.0);
  for (size_t c = 0; c < rig.cameras.size(); ++c) {
    const auto cam = MakeCameraModel(rig.cameras[c]);
    const SE3 T_b_c = rig.cameras[c].T_b_c();
    cv::Mat img(cam->height(), cam->width(), CV_8U, cv::Scalar(0));
    for (int v = 0; v < img.rows; ++v)
      for (int u = 0; u < img.cols; ++u) {
        const auto f = cam->Unproject(Vec2(u, v));
        if (!f) continue;
        const Vec3 o = p_w + T_b_c.translation(), d = T_b_c.rotation() * *f;
        double best = 1e9;
        Vec3 hit = Vec3::Zero();
        int axis = -1;
        for (int k = 0; k < 3; ++k)
          for (double bound : {lo[k], hi[k]}) {
            if (std::abs(d[k]) < 1e-9) continue;
            const double s = (bound - o[k]) / d[k];
            if (s > 0 && s < best) {
              best = s;
              hit = o + s * d;
              axis = k;
            }
          }
        if (axis < 0) continue;
        // Wall coordinates: the two other axes, offset per face so faces differ.
        const int i = (axis + 1) % 3, j = (axis + 2) % 3;
        // Fine texture plus large light and dark patches (the frontend's health check wants
        // large-scale contrast, as any real scene has).
        const double shade = 50.0 * std::sin(2.0 * hit[i]) * std::cos(1.7 * hit[j] + axis);
        img.at<uchar>(v, u) =
            cv::saturate_cast<uchar>(0.7 * wall.At(hit[i] + 7.0 * axis, hit[j]) + 40 + shade);
      }
    images.push_back(img);
  }
  return images;
}

FeatureFrame TwoFrames(Frontend& fe, const std::vector<cv::Mat>& first,
                       const std::vector<cv::Mat>& second) {
  FrameBundle a, b;
  a.t_ns = 1'000'000'000;
  a.images = first;
  b.t_ns = 1'050'000'000;
  b.images = second;
  std::vector<ImuSample> imu;
  for (int k = 0; k <= 12; ++k) {
    ImuSample s;
    s.t_ns = 990'000'000 + k * 5'000'000;
    s.accel = Vec3(0, 0, 9.81);
    imu.push_back(s);
  }
  fe.Process(a, imu);
  return fe.Process(b, imu);
}

TEST(CrossMatchInFrontend, EveryOverlappingPairMatchesAndADarkCameraStopsOnlyItsOwnPairs) {
  const CameraRig rig = DefaultRig();
  const auto room = RenderRoom(rig, Wall(8));
  const auto moved = RenderRoom(rig, Wall(8), Vec3(0.03, 0.01, 0.0));  // 3 cm in 50 ms
  FrontendOptions o;
  o.cross_camera.enabled = true;
  o.parallel = false;
  {
    Frontend fe(rig, o);
    ASSERT_EQ(fe.camera_pairs().size(), 8u);
    const FeatureFrame f = TwoFrames(fe, room, moved);
    for (const CameraFrontendDebug& d : f.cameras) ASSERT_EQ(d.health, CameraHealth::kOk);
    ASSERT_EQ(f.pairs.size(), 8u);
    for (const CrossPairDebug& p : f.pairs) {
      std::printf("pair %d -> %d: %d tried, %d matched\n", p.a, p.b, p.tried, p.matched);
      EXPECT_GT(p.matched, 5) << p.a << " -> " << p.b;
    }
    EXPECT_FALSE(f.cross.empty());
    for (const CrossObservation& x : f.cross) {
      EXPECT_GE(x.range, 2.0);  // every wall is at least 2.5 m from the lenses, 0.2 m apart
      EXPECT_LE(x.range, 7.0);
    }
  }
  {
    Frontend fe(rig, o);
    std::vector<cv::Mat> dark = moved;
    dark[2] = cv::Mat::zeros(room[2].size(), CV_8U);  // the left camera goes dark
    const FeatureFrame f = TwoFrames(fe, room, dark);
    EXPECT_EQ(f.cameras[2].health, CameraHealth::kDark);
    for (const CrossPairDebug& p : f.pairs) {
      if (p.a == 2 || p.b == 2) {
        EXPECT_EQ(p.tried, 0) << p.a << " -> " << p.b;
      } else {
        EXPECT_GT(p.matched, 5) << p.a << " -> " << p.b;
      }
    }
  }
}

TEST(CrossMatchInFrontend, ARigWithoutOverlapsRunsAsWithoutTheStage) {
  const CameraRig full = DefaultRig();
  CameraRig rig;
  rig.cameras = {full.cameras[0], full.cameras[1]};  // front_rear
  const auto room = RenderRoom(rig, Wall(8));
  const auto moved = RenderRoom(rig, Wall(8), Vec3(0.03, 0.01, 0.0));
  FrontendOptions off, on;
  off.parallel = on.parallel = false;
  on.cross_camera.enabled = true;
  Frontend fe_off(rig, off), fe_on(rig, on);
  EXPECT_TRUE(fe_on.camera_pairs().empty());
  const FeatureFrame a = TwoFrames(fe_off, room, moved), b = TwoFrames(fe_on, room, moved);
  EXPECT_TRUE(b.cross.empty());
  ASSERT_EQ(a.features.size(), b.features.size());
  for (size_t i = 0; i < a.features.size(); ++i) {
    EXPECT_EQ(a.features[i].id, b.features[i].id);
    EXPECT_EQ(a.features[i].px, b.features[i].px);
  }
}

}  // namespace
}  // namespace mfvins
