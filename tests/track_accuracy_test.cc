// TrackAccuracy on cases whose answer is known (a synthetic camera moving past a wall at a
// known range: exact pixels give zero, pixels shifted by a known amount give that amount,
// a first pixel on a depth edge is not lifted), then the frontend's own tracks on the rendered
// smoke dataset against its truth.
#include "mfvins/eval/track_accuracy.h"

#include <gtest/gtest.h>

#include <cstdlib>
#include <functional>
#include <map>
#include <random>

#include "mfvins/eval/track_oracle.h"
#include "mfvins/io/euroc_dataset.h"

namespace mfvins {
namespace {

// One pinhole camera looking along the body's x axis (camera x = body -y, y = body -z).
CameraRig OneCamera() {
  CameraCalibration c;
  c.label = "cam0";
  c.camera_model = "pinhole";
  c.distortion_model = "radtan";
  c.intrinsics = {200, 200, 160, 120};
  c.distortion_coeffs = {0, 0, 0, 0};
  c.width = 320;
  c.height = 240;
  c.timeshift_cam_imu = 0.004;
  Mat3 R_b_c;
  R_b_c << 0, 0, 1, -1, 0, 0, 0, -1, 0;
  c.T_c_b = SE3(Quat(R_b_c), Vec3::Zero()).Inverse();
  CameraRig rig;
  rig.cameras.push_back(c);
  return rig;
}

// The body drives along y at 1 m/s past a wall at x = 5, which the camera looks at.
SE3 BodyAt(double t) { return SE3(Quat::Identity(), Vec3(0, t, 0)); }

// The truth of BodyAt at 200 Hz from 0 to `last` / 200 s.
std::vector<StampedPose> TruthTo(int last) {
  std::vector<StampedPose> gt;
  for (int i = 0; i <= last; ++i) gt.push_back({0.005 * i, BodyAt(0.005 * i)});
  return gt;
}

// Range along each pixel's ray to the wall, seen from T_w_b; right of `edge_column` a surface
// at half that range.
cv::Mat WallRange(const CameraRig& rig, const SE3& T_w_b, int edge_column) {
  const auto model = MakeCameraModel(rig.cameras[0], "test");
  const SE3 T_w_c = T_w_b * rig.cameras[0].T_c_b.Inverse();
  cv::Mat r(240, 320, CV_32F, cv::Scalar(0));
  for (int v = 0; v < r.rows; ++v)
    for (int u = 0; u < r.cols; ++u) {
      const Vec3 d = T_w_c.rotation() * *model->Unproject(Vec2(u, v));
      r.at<float>(v, u) = static_cast<float>((5.0 - T_w_c.translation().x()) / d.x());
      if (u > edge_column) r.at<float>(v, u) *= 0.5f;
    }
  return r;
}

// Feature i (id i + 1) of camera 0 at frame k, its pixel still to be set.
FeatureObservation FeatureAt(size_t i, int k) {
  FeatureObservation o;
  o.id = i + 1;
  o.camera = 0;
  o.track_length = k + 1;
  return o;
}

struct Outcome {
  std::vector<TrackErrorBin> bins;
  std::vector<TrackAccuracy::FlowBias> flow;               // camera 0: ages 1-19, 20+
  std::vector<TrackErrorBin> static_lifted, static_edges;  // StaticPointBins: lifted, outline
  int64_t lifted = 0, skipped = 0;
};

// Where feature i is observed at frame k >= 1: from its true pixel, the camera pose and its
// wall point.
using Observe =
    std::function<Vec2(size_t i, int k, const Vec2& true_px, const SE3& T_w_c, const Vec3& P_w)>;

// Three features first seen on whole pixels (as FAST gives them) at wall points, then
// observed every 50 ms for 19 more frames where `observe` puts them.
Outcome Track(const Observe& observe, int edge_column = 1000) {
  const CameraRig rig = OneCamera();
  const CameraCalibration& cal = rig.cameras[0];
  TrackAccuracy acc(rig, TruthTo(400));
  const auto model = MakeCameraModel(cal, "test");
  const std::vector<Vec2> first = {{144, 108}, {128, 128}, {120, 116}};
  std::vector<Vec3> points;
  {
    const SE3 T_w_c = BodyAt(cal.timeshift_cam_imu) * cal.T_c_b.Inverse();
    const cv::Mat range = WallRange(rig, BodyAt(cal.timeshift_cam_imu), 1000);
    for (const Vec2& px : first)
      points.push_back(T_w_c * (*model->Unproject(px) * range.at<float>(static_cast<int>(px.y()),
                                                                        static_cast<int>(px.x()))));
  }
  for (int k = 0; k < 20; ++k) {
    const double t_cam = 0.05 * k;
    const SE3 T_w_b = BodyAt(t_cam + cal.timeshift_cam_imu);
    FeatureFrame ff;
    ff.t_ns = static_cast<int64_t>(std::llround(t_cam * 1e9));
    for (size_t i = 0; i < points.size(); ++i) {
      FeatureObservation o = FeatureAt(i, k);
      const auto px = model->Project(cal.T_c_b * T_w_b.Inverse() * points[i]);
      EXPECT_TRUE(px);
      const SE3 T_w_c = T_w_b * cal.T_c_b.Inverse();
      o.px = k == 0 ? first[i] : observe(i, k, *px, T_w_c, points[i]);
      ff.features.push_back(o);
    }
    acc.Add(ff, {WallRange(rig, T_w_b, edge_column)});
  }
  return {acc.Bins(0),
          acc.FlowBiasBins(0),
          acc.StaticPointBins(TrackAccuracy::FirstPixel::kLifted),
          acc.StaticPointBins(TrackAccuracy::FirstPixel::kOutline),
          acc.lifted(),
          acc.skipped()};
}

// Each true pixel with `shift` added.
Outcome Track(const Vec2& shift, int edge_column = 1000) {
  return Track(
      [&](size_t, int, const Vec2& px, const SE3&, const Vec3&) -> Vec2 { return px + shift; },
      edge_column);
}

TEST(TrackAccuracy, ExactPixelsHaveNoErrorAndShiftedOnesTheirShift) {
  const Outcome exact = Track(Vec2::Zero());
  EXPECT_EQ(exact.lifted, 3);
  EXPECT_EQ(exact.skipped, 0);
  ASSERT_EQ(exact.bins.size(), 5u);
  EXPECT_EQ(exact.bins[0].observations, 12);  // ages 1-4, three features
  EXPECT_EQ(exact.bins[2].observations, 30);  // ages 10-19
  EXPECT_EQ(exact.bins[3].observations, 0);   // ages 20-39: the run ends at 19
  for (const auto& b : exact.bins) EXPECT_LT(b.p90_px, 1e-3) << "ages from " << b.min_age;
  const Outcome shifted = Track(Vec2(0.6, -0.8));
  for (int b = 0; b < 3; ++b) {
    EXPECT_NEAR(shifted.bins[b].median_px, 1.0, 1e-3);
    EXPECT_NEAR(shifted.bins[b].rms_px, 1.0, 1e-3);
  }
}

TEST(TrackAccuracy, AFirstPixelOnADepthEdgeIsNotLifted) {
  // A nearer surface right of column 143: the first feature's 3x3 neighbourhood (143-145)
  // straddles it; the other two lie left of it.
  const Outcome o = Track(Vec2::Zero(), 143);
  EXPECT_EQ(o.lifted, 2);
  EXPECT_EQ(o.skipped, 1);
  EXPECT_EQ(o.bins[0].observations, 8);
  EXPECT_THROW(TrackAccuracy(OneCamera(), {}), std::invalid_argument);
}

// Against the best static point, a track that follows another static point on its first ray
// (a corner on a near outline, lifted on the wall behind it) has no error, where against its
// first pixel's point it has plenty; a track that slides off every point has the error of its
// slide; a feature on a depth edge is judged all the same, in its own bins.
TEST(TrackAccuracy, TheBestStaticPointTellsASliderFromAnotherPoint) {
  const CameraRig rig = OneCamera();
  const auto model = MakeCameraModel(rig.cameras[0], "test");
  const Observe nearer = [&](size_t, int, const Vec2&, const SE3& T_w_c, const Vec3& P_w) -> Vec2 {
    // The point halfway along the first ray: the first pose is the body at the time shift.
    const SE3 T_w_c0 = BodyAt(rig.cameras[0].timeshift_cam_imu) * rig.cameras[0].T_c_b.Inverse();
    const Vec3 near = T_w_c0.translation() + 0.5 * (P_w - T_w_c0.translation());
    return *model->Project(T_w_c.Inverse() * near);
  };
  const Outcome o = Track(nearer);
  EXPECT_GT(o.bins[2].median_px, 5.0);  // ages 10-19 against the wall point
  for (const auto& b : o.static_lifted) EXPECT_LT(b.p90_px, 0.01) << "ages from " << b.min_age;
  EXPECT_EQ(o.static_lifted[0].observations, 15);  // the first frame counts at age 1
  EXPECT_EQ(o.static_edges[0].observations, 0);

  // 0.1 px per frame down the image, on top of the true pixel: no static point stays with it.
  const Outcome slide = Track([](size_t, int k, const Vec2& px, const SE3&, const Vec3&) -> Vec2 {
    return px + Vec2(0, 0.1 * k);
  });
  EXPECT_GT(slide.static_lifted[2].median_px, 0.2);
  EXPECT_LT(slide.static_lifted[2].median_px, 1.9);

  // The same exact tracks with the first feature on a depth edge: it is judged in its own bins.
  const Outcome edge = Track(Vec2::Zero(), 143);
  EXPECT_EQ(edge.static_edges[0].observations, 5);
  EXPECT_EQ(edge.static_lifted[0].observations, 10);
  for (const auto& b : edge.static_edges) EXPECT_LT(b.p90_px, 0.01);
}

// The error split along and across the true flow: the wall's points flow along +u at 2 px
// per frame; a track 0.3 px behind them lags along the flow, one 0.2 px below them is off
// across it, and exact pixels are off neither way.
// Thirty wall points watched for 2 s while the body drives at 1 m/s (the truth), their pixels
// taken from a body whose speed grows by `alpha` per second: the probe reads alpha back, and
// 0 from the truth's own pixels.
double ReadSpeedDrift(double alpha, TrackAccuracy::DriftPixels pixels, double noise_px = 0.0,
                      uint64_t seed = 1) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> noise(0.0, noise_px > 0 ? noise_px : 1.0);
  const CameraRig rig = OneCamera();
  const CameraCalibration& cal = rig.cameras[0];
  TrackAccuracy acc(rig, TruthTo(600));
  const auto model = MakeCameraModel(cal, "test");
  std::vector<Vec3> points;
  for (int i = 0; i < 30; ++i) points.emplace_back(5.0, 0.6 + 0.03 * i, -0.8 + 0.055 * i);
  for (int k = 0; k <= 41; ++k) {
    const double t_cam = 0.05 * k, t = t_cam + cal.timeshift_cam_imu;
    const SE3 seen_from(Quat::Identity(), Vec3(0, t + 0.5 * alpha * t * t, 0));
    FeatureFrame ff;
    ff.t_ns = static_cast<int64_t>(std::llround(t_cam * 1e9));
    for (size_t i = 0; i < points.size(); ++i) {
      FeatureObservation o = FeatureAt(i, k);
      const auto px = model->Project(cal.T_c_b * seen_from.Inverse() * points[i]);
      EXPECT_TRUE(px);
      o.px = *px;
      if (noise_px > 0 && k > 0) o.px += Vec2(noise(rng), noise(rng));
      ff.features.push_back(o);
    }
    acc.Add(ff, {WallRange(rig, BodyAt(t), 1000)});
  }
  const auto windows = acc.SpeedDriftWindows(0, pixels, 2.0, 1.0);
  EXPECT_EQ(windows.size(), 1u);
  if (windows.empty()) return 1e9;
  EXPECT_EQ(windows[0].tracks, 30);
  // One window pooled is that window.
  EXPECT_DOUBLE_EQ(TrackAccuracy::PooledSpeedDrift(windows), windows[0].alpha_per_s);
  return windows[0].alpha_per_s;
}

TEST(TrackAccuracy, TheSpeedDriftProbeReadsAFalseAccelerationAndNoneOnTheTruth) {
  using DP = TrackAccuracy::DriftPixels;
  EXPECT_NEAR(ReadSpeedDrift(0.0, DP::kAll), 0.0, 5e-4);
  EXPECT_NEAR(ReadSpeedDrift(0.02, DP::kAll), 0.02, 2e-3);
  EXPECT_NEAR(ReadSpeedDrift(-0.03, DP::kAll), -0.03, 2e-3);
  // The true pixels of the same lifted features carry no drift, whatever the tracker's do.
  EXPECT_NEAR(ReadSpeedDrift(0.02, DP::kLiftedTruth), 0.0, 5e-4);
  EXPECT_NEAR(ReadSpeedDrift(0.02, DP::kLiftedTracker), 0.02, 2e-3);
  // White noise of 0.5 px reads no drift on average (measured: within 0.21 % per second on
  // each of 8 draws, 0.02 % per second on their mean).
  double sum = 0.0;
  for (uint64_t seed = 1; seed <= 8; ++seed) {
    const double a = ReadSpeedDrift(0.0, DP::kAll, 0.5, seed);
    EXPECT_LT(std::abs(a), 0.004) << "noise draw " << seed;
    sum += a;
  }
  EXPECT_LT(std::abs(sum / 8), 0.001);
}

// A camera looking along the travel (1 m/s towards points 4-16 m ahead), tracks of 40 frames
// born at random frames, their pixels the true ones changed by `err` (the true pixel, the
// birth pixel, the true pixel a frame before and the age): the pooled speed-drift reading.
double ForwardSpeedDrift(
    const std::function<Vec2(const Vec2& px, const Vec2& px0, const Vec2& prev, int age)>& err) {
  const CameraRig rig = OneCamera();
  const CameraCalibration& cal = rig.cameras[0];
  auto body = [](double t) { return SE3(Quat::Identity(), Vec3(t, 0, 0)); };
  std::vector<StampedPose> gt;
  for (int i = 0; i <= 2400; ++i) gt.push_back({0.005 * i, body(0.005 * i)});
  const auto model = MakeCameraModel(cal, "test");
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(0, 1);
  std::vector<std::pair<Vec3, int>> points;  // the point and the frame its track is born in
  for (int i = 0; i < 3000; ++i)
    points.emplace_back(Vec3(4 + 12 * u(rng), -3 + 6 * u(rng), -1.5 + 3 * u(rng)),
                        static_cast<int>(u(rng) * 200));
  TrackAccuracy acc(rig, gt);
  const cv::Mat no_range;
  const auto seen = [&](const Vec3& X, double t) {
    return model->Project(cal.T_c_b * body(t + cal.timeshift_cam_imu).Inverse() * X);
  };
  for (int k = 0; k < 200; ++k) {
    FeatureFrame ff;
    ff.t_ns = static_cast<int64_t>(std::llround(0.05 * k * 1e9));
    for (size_t i = 0; i < points.size(); ++i) {
      const auto& [X, born] = points[i];
      const int age = k - born;
      if (age < 0 || age >= 40) continue;
      const auto px = seen(X, 0.05 * k), px0 = seen(X, 0.05 * born),
                 prev = seen(X, 0.05 * k - 0.05);
      if (!px || !px0 || !prev || px->x() < 5 || px->y() < 5 || px->x() > 315 || px->y() > 235)
        continue;
      FeatureObservation o = FeatureAt(i, age);
      o.px = age == 0 ? *px0 : err(*px, *px0, *prev, age);
      ff.features.push_back(o);
    }
    acc.Add(ff, {no_range});
  }
  return TrackAccuracy::PooledSpeedDrift(
      acc.SpeedDriftWindows(0, TrackAccuracy::DriftPixels::kAll, 2.0, 1.0));
}

// What the docs found on the front camera: its tracks fall short of their displacement by a
// share that grows with age. Seen along the travel, that reads as the speed growing (it is no
// depth error: the flow of a nearing point grows unlike a farther point's). (A lag of a fixed
// number of pixels per frame of age reads +3.8 % per second here, -2.6 % with the points
// spread to 26 m: its sign hangs on the depths.)
TEST(TrackAccuracy, ALagShareOfTheDisplacementReadsAsASpeedGrowingAlongTheTravel) {
  const double exact =
      ForwardSpeedDrift([](const Vec2& px, const Vec2&, const Vec2&, int) { return px; });
  EXPECT_LT(std::abs(exact), 0.0005);
  // 2 % short of the displacement since birth: measured +0.94 % per second (+0.90 with the
  // points spread to 26 m).
  const double share = ForwardSpeedDrift(
      [](const Vec2& px, const Vec2& px0, const Vec2&, int) { return px0 + 0.98 * (px - px0); });
  EXPECT_GT(share, 0.005);
}

TEST(TrackAccuracy, AnErrorSplitsAlongAndAcrossTheTrueFlow) {
  const Outcome lag = Track(Vec2(-0.3, 0.0));
  ASSERT_EQ(lag.flow.size(), 2u);
  EXPECT_EQ(lag.flow[0].observations, 3 * 18);  // from the second judged frame on
  EXPECT_EQ(lag.flow[1].observations, 0);       // no track is 20 frames old
  EXPECT_NEAR(lag.flow[0].along_median_px, -0.3, 0.01);
  EXPECT_NEAR(lag.flow[0].along_mean_px, -0.3, 0.01);
  EXPECT_NEAR(lag.flow[0].across_mean_px, 0.0, 0.01);
  const Outcome below = Track(Vec2(0.0, 0.2));
  EXPECT_NEAR(below.flow[0].along_mean_px, 0.0, 0.01);
  EXPECT_NEAR(std::abs(below.flow[0].across_median_px), 0.2, 0.01);
  const Outcome exact = Track(Vec2::Zero());
  EXPECT_NEAR(exact.flow[0].along_mean_px, 0.0, 1e-6);
  EXPECT_NEAR(exact.flow[0].across_mean_px, 0.0, 1e-6);
}

// What TrackOracle hands the estimator in its error-transplant modes: 40 features on the wall,
// each tracked with the same error `shift` (a lag behind the horizontal flow plus a vertical
// offset); returns each feature's handed pixel minus its true one, frame by frame.
std::map<uint64_t, std::vector<Vec2>> Transplanted(TrackOracleMode mode, const Vec2& shift,
                                                   TrackErrorOn error_on = TrackErrorOn::kAll,
                                                   int edge_column = 1000, double noise_px = 0.0,
                                                   std::vector<int> error_cameras = {}) {
  const CameraRig rig = OneCamera();
  const CameraCalibration& cal = rig.cameras[0];
  const std::vector<StampedPose> gt = TruthTo(400);
  TrackOracleOptions oo;
  oo.mode = mode;
  oo.seed = 7;
  oo.error_on = error_on;
  oo.noise_px = noise_px;
  oo.error_cameras = std::move(error_cameras);
  TrackOracle oracle(rig, gt, oo);
  const auto model = MakeCameraModel(cal, "test");
  std::vector<Vec2> first;
  for (int i = 0; i < 40; ++i) first.emplace_back(100 + 10 * (i % 8), 90 + 12 * (i / 8));
  std::vector<Vec3> points;
  {
    const SE3 T_w_c = BodyAt(cal.timeshift_cam_imu) * cal.T_c_b.Inverse();
    const cv::Mat range = WallRange(rig, BodyAt(cal.timeshift_cam_imu), edge_column);
    for (const Vec2& px : first)
      points.push_back(T_w_c * (*model->Unproject(px) * range.at<float>(static_cast<int>(px.y()),
                                                                        static_cast<int>(px.x()))));
  }
  std::map<uint64_t, std::vector<Vec2>> errors;
  for (int k = 0; k < 10; ++k) {
    const double t_cam = 0.05 * k;
    const SE3 T_w_b = BodyAt(t_cam + cal.timeshift_cam_imu);
    FeatureFrame ff;
    ff.t_ns = static_cast<int64_t>(std::llround(t_cam * 1e9));
    std::map<uint64_t, Vec2> truth;
    for (size_t i = 0; i < points.size(); ++i) {
      FeatureObservation o = FeatureAt(i, k);
      const auto px = model->Project(cal.T_c_b * T_w_b.Inverse() * points[i]);
      EXPECT_TRUE(px);
      truth[o.id] = *px;
      o.px = k == 0 ? first[i] : Vec2(*px + shift);
      ff.features.push_back(o);
    }
    oracle.Apply(&ff, {WallRange(rig, T_w_b, edge_column)});
    for (const FeatureObservation& o : ff.features) {
      if (k > 0) errors[o.id].push_back(o.px - truth.at(o.id));
      // The bearing is the handed pixel's own (subset hands the tracker's, unset here).
      if (mode != TrackOracleMode::kSubset) {
        EXPECT_LT((*model->Project(o.bearing) - o.px).norm(), 1e-6);
      }
    }
  }
  return errors;
}

TEST(TrackOracle, TransplantsTheTrackersErrorFlippedOrSplitByTheFlow) {
  const Vec2 shift(-0.3, 0.2);  // the flow here is along +u: -0.3 px lags, 0.2 px is across
  const auto subset = Transplanted(TrackOracleMode::kSubset, shift);
  ASSERT_EQ(subset.size(), 40u);
  for (const auto& [id, e] : subset)
    for (const Vec2& x : e) EXPECT_NEAR((x - shift).norm(), 0.0, 1e-9) << id;
  // flipped: every track keeps +shift or -shift over its whole life; both signs occur.
  int negated = 0;
  for (const auto& [id, e] : Transplanted(TrackOracleMode::kFlipped, shift)) {
    ASSERT_EQ(e.size(), 9u);
    const double sign = e[0].dot(shift) > 0 ? 1.0 : -1.0;
    negated += sign < 0;
    for (const Vec2& x : e) EXPECT_NEAR((x - sign * shift).norm(), 0.0, 1e-9) << id;
  }
  EXPECT_GT(negated, 8);
  EXPECT_LT(negated, 32);
  // along keeps the lag, across the offset (the flow is horizontal up to the lens's tilt of it).
  for (const auto& [id, e] : Transplanted(TrackOracleMode::kAlong, shift))
    for (const Vec2& x : e) EXPECT_NEAR((x - Vec2(-0.3, 0.0)).norm(), 0.0, 0.02) << id;
  for (const auto& [id, e] : Transplanted(TrackOracleMode::kAcross, shift))
    for (const Vec2& x : e) EXPECT_NEAR((x - Vec2(0.0, 0.2)).norm(), 0.0, 0.02) << id;
  // A nearer surface right of column 129: the features born at column 130 (on the jump, ids
  // 4, 12, ...) keep the error with error_on outline; those born elsewhere are made exact.
  // (The points right of the edge were lifted at their own range, so their truth holds.)
  for (TrackErrorOn on : {TrackErrorOn::kOutline, TrackErrorOn::kSurface}) {
    int kept = 0;
    for (const auto& [id, e] : Transplanted(TrackOracleMode::kSubset, shift, on, 129)) {
      const bool outline = (id - 1) % 8 == 3;  // column 130
      const bool keeps = (on == TrackErrorOn::kOutline) == outline;
      kept += keeps;
      for (const Vec2& x : e) EXPECT_NEAR(x.norm(), keeps ? shift.norm() : 0.0, 1e-9) << id;
    }
    EXPECT_EQ(kept, on == TrackErrorOn::kOutline ? 5 : 35);
  }
}

// error_cameras: the tracker's error stays on the listed cameras' tracks; the others' pixels
// are the truth's (the rig here has one camera, 0).
TEST(TrackOracle, KeepsTheTrackersErrorOnTheListedCamerasOnly) {
  const Vec2 shift(-0.3, 0.2);
  const auto listed =
      Transplanted(TrackOracleMode::kSubset, shift, TrackErrorOn::kAll, 1000, 0.0, {0});
  const auto other =
      Transplanted(TrackOracleMode::kSubset, shift, TrackErrorOn::kAll, 1000, 0.0, {1, 2});
  ASSERT_EQ(listed.size(), 40u);
  ASSERT_EQ(other.size(), 40u);
  for (const auto& [id, e] : listed)
    for (const Vec2& x : e) EXPECT_NEAR((x - shift).norm(), 0.0, 1e-9) << id;
  for (const auto& [id, e] : other)
    for (const Vec2& x : e) EXPECT_NEAR(x.norm(), 0.0, 1e-9) << id;
}

TEST(TrackOracle, AWalkStartsAtTheBirthAndGrowsAsTheRootOfTheAge) {
  const double step = 0.1;
  const auto walks =
      Transplanted(TrackOracleMode::kWalk, Vec2(5, 5), TrackErrorOn::kAll, 1000, step);
  ASSERT_EQ(walks.size(), 40u);
  double second = 0, last = 0;  // mean squared error at age 2 and at age 10, over the tracks
  for (const auto& [id, e] : walks) {
    ASSERT_EQ(e.size(), 9u);
    second += e.front().squaredNorm() / 40;
    last += e.back().squaredNorm() / 40;
    for (size_t k = 1; k < e.size(); ++k) EXPECT_LT((e[k] - e[k - 1]).norm(), 6 * step) << id;
  }
  // A step per observation after the first: 1 step at age 2, 9 at age 10 (2 axes each).
  EXPECT_NEAR(second, 2 * step * step, step * step);
  EXPECT_NEAR(last, 18 * step * step, 8 * step * step);
}

// A floor seen at a grazing angle has a steep but smooth range: the 3x3 spread calls it a
// depth edge, the inverse range's second difference does not; a step of the range is a jump.
TEST(TrackTruth, AGrazingFloorIsNoJumpButAnOutlineIs) {
  const CameraRig rig = OneCamera();
  const auto model = MakeCameraModel(rig.cameras[0], "test");
  const SE3 T_w_c = rig.cameras[0].T_c_b.Inverse();  // the body at the origin, looking along x
  cv::Mat floor(240, 320, CV_32F, cv::Scalar(0));
  for (int v = 0; v < floor.rows; ++v)
    for (int u = 0; u < floor.cols; ++u) {
      const Vec3 d = T_w_c.rotation() * model->Unproject(Vec2(u, v))->normalized();
      if (d.z() < -1e-3) floor.at<float>(v, u) = static_cast<float>(-0.45 / d.z());
    }
  TrackTruth truth(rig, {{0.0, SE3()}, {1.0, SE3()}});
  for (const Vec2& px : {Vec2(160, 135), Vec2(100, 150), Vec2(250, 200)}) {
    EXPECT_FALSE(TrackTruth::OnRangeJump(px, floor)) << px.transpose();
  }
  // 15 rows below the horizon (about 6 m ahead) the spread test refuses the floor.
  EXPECT_FALSE(truth.Lift(0, 0, Vec2(160, 135), floor).has_value());
  cv::Mat step = floor.clone();
  step.colRange(161, 320) *= 0.5f;  // a nearer surface right of column 160
  EXPECT_TRUE(TrackTruth::OnRangeJump(Vec2(160, 200), step));
  EXPECT_TRUE(TrackTruth::OnRangeJump(Vec2(161, 200), step));
  EXPECT_FALSE(TrackTruth::OnRangeJump(Vec2(150, 200), step));
  EXPECT_TRUE(TrackTruth::OnRangeJump(Vec2(160, 100), floor));  // no range: above the horizon
}

}  // namespace
}  // namespace mfvins
