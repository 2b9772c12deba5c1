// Structure from motion on the front camera over an initialization window of simulated
// motion (bearings with pixel noise, rays to 85 deg), then the visual-inertial alignment on
// its up-to-scale poses: the metric initialization of the estimator, end to end.
#include <gtest/gtest.h>

#include <random>

#include "mfvins/estimator/structure_from_motion.h"
#include "mfvins/estimator/visual_inertial_alignment.h"
#include "sim/imu_simulator.h"
#include "sim/scenario.h"
#include "support/test_paths.h"

namespace mfvins {
namespace {

TEST(Triangulation, BearingsPast90DegAndBehindChecks) {
  const std::vector<SE3> T = {SE3(), SE3(Quat::Identity(), Vec3(1, 0, 0))};
  const Vec3 p(0.5, 0.3, -2.0);  // behind both image planes (z < 0): a fisheye still sees it
  std::vector<Vec3> f;
  for (const SE3& t : T) f.push_back((t.Inverse() * p).normalized());
  const auto q = TriangulateBearings(T, f);
  ASSERT_TRUE(q.has_value());
  EXPECT_LT((*q - p).norm(), 1e-9);
  std::vector<Vec3> flipped = {-f[0], -f[1]};  // the same lines, opposite rays
  EXPECT_FALSE(TriangulateBearings(T, flipped).has_value());
  // A baseline of a micrometre: the rays are parallel to 5e-7 rad.
  const std::vector<SE3> tiny = {SE3(), SE3(Quat::Identity(), Vec3(1e-6, 0, 0))};
  std::vector<Vec3> f_tiny;
  for (const SE3& t : tiny) f_tiny.push_back((t.Inverse() * p).normalized());
  EXPECT_FALSE(TriangulateBearings(tiny, f_tiny).has_value());
}

TEST(StructureFromMotion, FrontCameraWindowThenVisualInertialAlignment) {
  const auto sc =
      sim::LoadScenario(test::SourceDir() + "/scenarios/driving_case1.yaml", test::SourceDir());
  const sim::Trajectory traj(sc.trajectory);
  const CameraRig rig = LoadCamchain(test::SourceDir() + "/config/camchain-imucam.yaml");
  const SE3 T_b_c = rig.cameras[0].T_b_c();
  std::mt19937 rng(5);
  // A lane: cars and pillars 2-6 m to the sides, floor and ceiling, things ahead.
  std::uniform_real_distribution<double> ux(0, 30), uy(14, 26), uz(0, 2.8);
  std::vector<Vec3> points;
  for (int i = 0; i < 600; ++i) points.push_back(Vec3(ux(rng), uy(rng), uz(rng)));
  const double sigma = 0.5 / 196.05;
  std::normal_distribution<double> noise(0.0, sigma);
  std::vector<double> times;
  for (double t = 0.3; t <= 2.5 + 1e-9; t += 0.2) times.push_back(t);
  std::vector<std::map<uint64_t, Vec3>> obs(times.size());
  std::vector<SE3> T_w_c;
  for (size_t k = 0; k < times.size(); ++k) {
    T_w_c.push_back(traj.Pose(times[k]) * T_b_c);
    for (size_t i = 0; i < points.size(); ++i) {
      const Vec3 f = (T_w_c[k].Inverse() * points[i]).normalized();
      if (std::acos(f.z()) > 85.0 * M_PI / 180.0) continue;
      const Vec3 e1 = f.cross(Vec3::UnitZ()).normalized(), e2 = f.cross(e1);
      obs[k][i] = (f + noise(rng) * e1 + noise(rng) * e2).normalized();
    }
  }
  const SfmResult sfm = SolveStructureFromMotion(obs);
  ASSERT_TRUE(sfm.ok) << sfm.why;
  // Compare with the truth up to the one free scale.
  const SE3 T_c0_w = T_w_c[0].Inverse();
  const double true_span = (T_w_c.back().translation() - T_w_c[0].translation()).norm();
  const double s =
      true_span / (sfm.T_c0_c.back().translation() - sfm.T_c0_c[0].translation()).norm();
  double worst_rot = 0, worst_pos = 0;
  for (size_t k = 0; k < times.size(); ++k) {
    const SE3 truth = T_c0_w * T_w_c[k];
    worst_rot = std::max(worst_rot,
                         LogQuat(truth.rotation().conjugate() * sfm.T_c0_c[k].rotation()).norm());
    worst_pos = std::max(worst_pos, (s * sfm.T_c0_c[k].translation() - truth.translation()).norm());
  }
  std::printf(
      "SfM over %zu frames (%.2f m): rotation within %.3f deg, position within %.1f mm; %zu "
      "points\n",
      times.size(), true_span, worst_rot * 180 / M_PI, worst_pos * 1e3, sfm.points.size());
  EXPECT_LT(worst_rot * 180 / M_PI, 0.2);
  EXPECT_LT(worst_pos, 0.02 * true_span);

  // Metric scale and gravity from the IMU.
  sim::ImuSimOptions o;
  o.noise = LoadImuCalibration(test::SourceDir() + "/config/imu.yaml");
  o.initial_gyro_bias = Vec3(0.003, 0.002, -0.002);
  o.seed = 3;
  const auto imu = sim::SimulateImu(traj, o, 3.5);
  std::vector<std::unique_ptr<ImuPreintegration>> store;
  AlignmentInput in;
  in.T_b_c = T_b_c;
  in.T_c0_c = sfm.T_c0_c;
  for (size_t k = 0; k + 1 < times.size(); ++k) {
    store.push_back(std::make_unique<ImuPreintegration>(o.noise, Vec3::Zero(), Vec3::Zero()));
    for (size_t j = std::llround(times[k] * 200);
         j <= static_cast<size_t>(std::llround(times[k + 1] * 200)); ++j) {
      store.back()->Add(imu[j].t, imu[j].accel, imu[j].gyro);
    }
    in.pre.push_back(store.back().get());
  }
  const Vec3 g_true = T_c0_w.R() * Vec3(0, 0, -9.81);
  const AlignmentResult al = AlignVisualInertial(in);
  ASSERT_TRUE(al.ok) << al.why;
  EXPECT_LT(std::acos(al.gravity_c0.normalized().dot(g_true.normalized())) * 180 / M_PI, 1.0);
  // Control: the same IMU with the true poses (scaled as SfM would) gives the scale to
  // 0.3 %. The few millimetres of SfM error, differentiated twice over 0.2 s intervals, are
  // not small against a ground robot's accelerations (0.3-0.7 m/s^2 while it speeds up), so
  // the metric scale of the initialization is only good to ~20 % here; the sliding window
  // refines it (VINS-Mono behaves alike on ground vehicles).
  AlignmentInput control = in;
  for (size_t k = 0; k < times.size(); ++k) {
    const SE3 truth = T_c0_w * T_w_c[k];
    control.T_c0_c[k] = SE3(truth.rotation(), truth.translation() / s);
  }
  const AlignmentResult al_true = AlignVisualInertial(control);
  ASSERT_TRUE(al_true.ok);
  EXPECT_NEAR(al_true.scale / s, 1.0, 0.01);
  EXPECT_NEAR(al.scale / s, 1.0, 0.25);
  std::printf("alignment: scale %.4f from SfM poses, %.4f from true poses (true %.4f)\n", al.scale,
              al_true.scale, s);
}

}  // namespace
}  // namespace mfvins
