// The estimator alone, on synthetic feature tracks over a simulated drive (no images): it
// must initialize from the moving start and follow the true trajectory closely, so that the
// errors of full runs can be attributed to the frontend and the lens rather than the backend.
#include "mfvins/estimator/estimator.h"

#include <gtest/gtest.h>

#include "mfvins/eval/trajectory_eval.h"
#include "mfvins/io/euroc_dataset.h"
#include "mfvins/system/vio_system.h"
#include "support/synthetic_tracks.h"
#include "support/test_paths.h"

namespace mfvins {
namespace {

struct BackendRun {
  EvalResult eval;
  double init_after_s = -1.0;
  int resets = 0;
  std::vector<EstimatorEvent> events;
  ImuConsistency imu;
  TrackRejections rejected;
  double max_climb_m = 0;  // largest |z - z_0| of the estimate
  // Per camera: the true time shift, and the window's at 15 s and at the end [s].
  std::vector<double> true_shift_s, shift_at_15s, final_shift_s;
  // Per camera: T_b_c as rendered, as handed, as estimated at the end.
  std::vector<SE3> true_T_b_c, handed_T_b_c, final_T_b_c;
};

// A rig handed 1 degree and 10 mm off on every camera, in directions that differ by camera.
std::vector<SE3> ExtrinsicErrors(size_t cameras) {
  std::vector<SE3> out;
  for (size_t c = 0; c < cameras; ++c) {
    const double k = static_cast<double>(c);
    const Vec3 axis = Vec3(1.0, k - 1.5, 0.7 - 0.4 * k).normalized();
    const Vec3 lever = Vec3(0.5 - 0.3 * k, 1.0, k - 1.0).normalized();
    out.push_back(SE3(Quat(Eigen::AngleAxisd(M_PI / 180.0, axis)), 0.010 * lever));
  }
  return out;
}

// An IMU gap: the samples of [from, to) seconds never arrive.
struct ImuGap {
  double from = -1, to = -1;
};

// `shift_error_s` (one per camera, or empty): added to each camera's time shift in the
// calibration the estimator is handed (the tracks follow the true one).
BackendRun RunBackend(const std::string& scenario, double duration,
                      const test::SyntheticTrackOptions& to, EstimatorOptions eo = {},
                      const std::vector<double>& shift_error_s = {}, const ImuGap& gap = {},
                      const std::vector<SE3>& extrinsic_error = {}) {
  sim::SimulationOptions so;
  so.render = false;
  so.duration = duration;
  sim::Simulation sim(
      sim::LoadScenario(test::SourceDir() + "/scenarios/" + scenario, test::SourceDir()), so);
  test::SyntheticTracks tracks(sim, to);
  CameraRig handed = tracks.rig();
  BackendRun run;
  for (size_t c = 0; c < handed.cameras.size(); ++c) {
    run.true_shift_s.push_back(handed.cameras[c].timeshift_cam_imu);
    if (c < shift_error_s.size()) handed.cameras[c].timeshift_cam_imu += shift_error_s[c];
    const SE3 T_b_c = handed.cameras[c].T_c_b.Inverse();
    run.true_T_b_c.push_back(T_b_c);
    if (c < extrinsic_error.size()) {
      // Rotated about the body's axes and moved in the body frame.
      const SE3& e = extrinsic_error[c];
      const SE3 handed_T_b_c(e.rotation() * T_b_c.rotation(),
                             T_b_c.translation() + e.translation());
      handed.cameras[c].T_c_b = handed_T_b_c.Inverse();
    }
    run.handed_T_b_c.push_back(handed.cameras[c].T_c_b.Inverse());
  }
  Estimator est(handed, sim.imu_calibration(), eo);
  std::vector<StampedPose> traj, gt;
  size_t imu_i = 0;
  const auto& imu = sim.imu();
  for (double t_cam : sim.FrameTimes()) {
    // The IMU up to the latest exposure of this frame (the largest shift is below 5 ms).
    // The IMU up to the latest exposure: the handed shifts may be later than the true ones.
    // Across a gap, up to its first sample after it, as VioSystem's queue holds a frame.
    double until = t_cam + 0.03;
    if (until >= gap.from && until < gap.to) until = gap.to + 0.003;
    while (imu_i < imu.size() && imu[imu_i].t <= until) {
      const auto& m = imu[imu_i++];
      if (m.t >= gap.from && m.t < gap.to) continue;
      est.AddImu({sim.ToNs(m.t), m.gyro, m.accel});
    }
    est.AddFrame(tracks.Frame(t_cam));
    if (run.shift_at_15s.empty() && t_cam >= 15.0) run.shift_at_15s = est.TimeShifts();
    const EstimatorState s = est.State();
    if (s.initialized) {
      if (run.init_after_s < 0) {
        run.init_after_s = t_cam - sim.FrameTimes().front();
      }
      traj.push_back({t_cam, s.T_w_b});
      run.max_climb_m = std::max(run.max_climb_m, std::abs(s.T_w_b.translation().z() -
                                                           traj.front().T_w_b.translation().z()));
    }
  }
  for (double t = 0; t <= sim.duration(); t += 0.01) gt.push_back({t, sim.trajectory().Pose(t)});
  run.resets = est.resets();
  run.final_shift_s = est.TimeShifts();
  run.final_T_b_c = est.Extrinsics();
  run.events = est.events();
  run.imu = est.imu_consistency();
  run.rejected = est.track_rejections();
  if (traj.size() > 10) run.eval = EvaluateTrajectory(traj, gt, AlignMode::kPosYaw);
  return run;
}

TEST(EstimatorBackend, FollowsASmokeDriveFromSyntheticTracks) {
  test::SyntheticTrackOptions to;
  to.per_camera = 60;
  const BackendRun r = RunBackend("driving_case1_smoke.yaml", 30.0, to);
  std::printf("backend, 4 x 60 tracks, 0.5 px: %s, initialized after %.2f s\n",
              EvalSummaryLine(r.eval).c_str(), r.init_after_s);
  ASSERT_GE(r.init_after_s, 0.0);
  EXPECT_LT(r.init_after_s, 3.0);
  EXPECT_EQ(r.resets, 0);
  // Measured 0.37 m: most of it is the tilt the noisy initialization leaves (about 2 deg),
  // which driving straight cannot correct; the drift itself is 0.34 % over 10 m.
  EXPECT_LT(r.eval.ate_rmse_m, 0.6);
  ASSERT_FALSE(r.eval.rpe.empty());
  EXPECT_LT(r.eval.rpe[0].trans_mean_pct, 0.8);
  // The solved windows fit the IMU at least as well as its noise predicts (about 1 at the
  // truth); measured 0.072 on average, 0.146 at most: against 1 px of pixel sigma the IMU is
  // the stiffer constraint over a window, and the states bend to it.
  EXPECT_GT(r.imu.solves, 400);
  EXPECT_LT(r.imu.Mean(), 1.0);
  EXPECT_LT(r.imu.max, 3.0);
}

// The level-ground option holds a ground vehicle's estimate to the floor: on the same drive
// with 0.5 px of noise the estimate climbs or sinks less, and tracks as well.
TEST(EstimatorBackend, LevelGroundOptionHoldsTheDriveToTheFloor) {
  test::SyntheticTrackOptions to;
  to.per_camera = 60;
  EstimatorOptions eo;
  const BackendRun free = RunBackend("driving_case1_smoke.yaml", 30.0, to, eo);
  eo.level_ground_sigma_vz = 0.005;
  const BackendRun level = RunBackend("driving_case1_smoke.yaml", 30.0, to, eo);
  std::printf("climb %.3f m free, %.3f m level; ATE %.3f / %.3f m\n", free.max_climb_m,
              level.max_climb_m, free.eval.ate_rmse_m, level.eval.ate_rmse_m);
  ASSERT_GE(level.init_after_s, 0.0);
  EXPECT_LT(level.max_climb_m, 0.5 * free.max_climb_m);
  EXPECT_LT(level.eval.ate_rmse_m, 0.6);
}

// Without pixel noise the window follows the truth to what the IMU noise and the
// unobservable accelerometer bias along the drive leave (a few centimetres).
TEST(EstimatorBackend, NoiselessTracksGiveCentimetres) {
  test::SyntheticTrackOptions to;
  to.per_camera = 60;
  to.pixel_sigma = 0.0;
  const BackendRun r = RunBackend("driving_case1_smoke.yaml", 30.0, to);
  std::printf("backend, noiseless tracks: %s\n", EvalSummaryLine(r.eval).c_str());
  ASSERT_GE(r.init_after_s, 0.0);
  EXPECT_LT(r.eval.ate_rmse_m, 0.15);  // measured 0.066 m
  ASSERT_FALSE(r.eval.rpe.empty());
  EXPECT_LT(r.eval.rpe[0].trans_mean_pct, 0.2);  // measured 0.06 %
}

// Online time offsets (the calibration issue): one camera of four handed a shift 10 ms off
// the true one, on the rotational square (turns in place at up to 1.5 rad/s: a camera's
// offset shows as a rotation of its view against the gyroscope's). With estimate_time_offsets
// the window finds every camera's shift within 1 ms by 15 s and its ATE comes back to that of
// the exact calibration. Measured (0.5 px): the shifts 0.67 ms off at most at 15 s, 0.23 ms at
// the end. On driving_case1_smoke the same test leaves 2.3 ms at 15 s and 2.0 ms at the end:
// driving straight, a camera's offset looks like its own map moved along the drive, which its
// own tracks cannot see; only the turns tell it (docs/results.md, "Online calibration").
TEST(EstimatorBackend, RecoversATenMillisecondOffsetOnOneCameraOfFour) {
  test::SyntheticTrackOptions to;
  to.per_camera = 60;
  EstimatorOptions eo;
  const std::vector<double> error = {0.0, 0.010, 0.0, 0.0};
  const BackendRun exact = RunBackend("rotational_square_smoke.yaml", 30.0, to, eo);
  const BackendRun off = RunBackend("rotational_square_smoke.yaml", 30.0, to, eo, error);
  eo.estimate_time_offsets = true;
  const BackendRun est = RunBackend("rotational_square_smoke.yaml", 30.0, to, eo, error);
  std::printf("ATE: exact calibration %.3f m, one camera 10 ms off %.3f m, estimated %.3f m\n",
              exact.eval.ate_rmse_m, off.eval.ate_rmse_m, est.eval.ate_rmse_m);
  ASSERT_EQ(est.shift_at_15s.size(), 4u);
  for (size_t c = 0; c < 4; ++c) {
    std::printf(
        "camera %zu: true %.2f ms, handed %.2f ms, estimated %.2f ms at 15 s, %.2f ms at "
        "the end\n",
        c, 1e3 * est.true_shift_s[c], 1e3 * (est.true_shift_s[c] + error[c]),
        1e3 * est.shift_at_15s[c], 1e3 * est.final_shift_s[c]);
    // The goal is 1 ms; the margin is for changes elsewhere in the window (measured 0.67).
    EXPECT_NEAR(est.shift_at_15s[c], est.true_shift_s[c], 1.5e-3) << c;
    EXPECT_NEAR(est.final_shift_s[c], est.true_shift_s[c], 1.5e-3) << c;
  }
  EXPECT_EQ(est.resets, 0);
  // Measured 0.076 m against 0.072 m with the exact calibration (0.086 m not estimated).
  EXPECT_LT(est.eval.ate_rmse_m, 1.1 * exact.eval.ate_rmse_m);
}

// extrinsic_update "supported": on a planar path (turns in place about the vertical) a
// camera's lever arm along the vertical is not observable. Updating every direction lets it
// wander; updating only what the window's information pins holds it exactly where it was
// handed, while the rotations converge (handed 1 degree off, measured within 0.15 degrees).
TEST(EstimatorBackend, ExtrinsicsMoveOnlyWhereTheWindowsInformationPinsThem) {
  test::SyntheticTrackOptions to;
  to.per_camera = 60;
  EstimatorOptions eo;
  eo.estimate_extrinsics = true;
  const auto errors = ExtrinsicErrors(4);
  const BackendRun all = RunBackend("rotational_square_smoke.yaml", 30.0, to, eo, {}, {}, errors);
  eo.extrinsic_update = "supported";
  const BackendRun sup = RunBackend("rotational_square_smoke.yaml", 30.0, to, eo, {}, {}, errors);
  ASSERT_EQ(sup.final_T_b_c.size(), 4u);
  double worst_vertical_all = 0.0;
  for (size_t c = 0; c < 4; ++c) {
    auto rot_deg = [&](const BackendRun& r) {
      return 180.0 / M_PI * r.final_T_b_c[c].rotation().angularDistance(r.true_T_b_c[c].rotation());
    };
    const Vec3 d_sup = sup.final_T_b_c[c].translation() - sup.true_T_b_c[c].translation();
    const Vec3 d_all = all.final_T_b_c[c].translation() - all.true_T_b_c[c].translation();
    const Vec3 d_handed = sup.handed_T_b_c[c].translation() - sup.true_T_b_c[c].translation();
    std::printf(
        "camera %zu: rotation off %.3f deg (all) %.3f deg (supported); lever arm off [mm] "
        "handed %+.1f %+.1f %+.1f, all %+.1f %+.1f %+.1f, supported %+.1f %+.1f %+.1f\n",
        c, rot_deg(all), rot_deg(sup), 1e3 * d_handed.x(), 1e3 * d_handed.y(), 1e3 * d_handed.z(),
        1e3 * d_all.x(), 1e3 * d_all.y(), 1e3 * d_all.z(), 1e3 * d_sup.x(), 1e3 * d_sup.y(),
        1e3 * d_sup.z());
    EXPECT_LT(rot_deg(sup), 0.2) << c;  // handed 1 degree off
    // Measured: 11.5 mm at most (the left camera, along the body's x), about what
    // updating every direction gives (9.1 mm there): the 1 cm is not met here.
    EXPECT_LT(d_sup.head<2>().norm(), 0.015) << c;
    // The vertical stays within half a millimetre of where it was handed (measured 0.10 mm:
    // a supported direction is not exactly horizontal).
    EXPECT_NEAR(d_sup.z(), d_handed.z(), 5e-4) << c;
    worst_vertical_all = std::max(worst_vertical_all, std::abs(d_all.z() - d_handed.z()));
  }
  // Updating everything moves the unobservable vertical (measured: 17 and 41 mm on two cameras).
  EXPECT_GT(worst_vertical_all, 0.002);
  EXPECT_EQ(sup.resets, 0);
  std::printf("ATE: all %.3f m, supported %.3f m\n", all.eval.ate_rmse_m, sup.eval.ate_rmse_m);
}

// time_offset_settle_s: before it has passed since initialization the offsets are no states
// (they stay exactly as handed, and no factor of the prior carries them); after it they move.
TEST(EstimatorBackend, TimeOffsetsWaitForTheirSettlingTime) {
  test::SyntheticTrackOptions to;
  to.per_camera = 40;
  EstimatorOptions eo;
  eo.estimate_time_offsets = true;
  eo.time_offset_settle_s = 1000.0;
  const std::vector<double> error = {0.0, 0.010, 0.0, 0.0};
  const BackendRun held = RunBackend("rotational_square_smoke.yaml", 8.0, to, eo, error);
  eo.time_offset_settle_s = 0.0;
  const BackendRun moved = RunBackend("rotational_square_smoke.yaml", 8.0, to, eo, error);
  ASSERT_EQ(held.final_shift_s.size(), 4u);
  for (size_t c = 0; c < 4; ++c)
    EXPECT_EQ(held.final_shift_s[c], held.true_shift_s[c] + error[c]) << c;
  EXPECT_GT(std::abs(moved.final_shift_s[1] - (moved.true_shift_s[1] + error[1])), 1e-3);
}

// Tracks that slide off their landmark (a fifth of them lag 10 % behind their landmark's
// flow, as corners on depth edges do) bend the estimate; ending each where its newest
// observation leaves the solved landmark by slide_px gives the accuracy of tracks without
// sliders back, and on tracks without sliders it costs nothing. Measured: 0.205 m off, 0.116 m
// on; without sliders 0.123 m off, 0.127 m on (0.3 px of noise ends about 340 tracks early).
// The Huber loss pulls with the same force however far a slider has gone; a Cauchy loss
// (omni's) lets it go as its residual grows, without ending it: 0.168 m with sliders, 0.134 m
// without.
TEST(EstimatorBackend, SlidingTracksEndWhereTheyLeaveTheirLandmark) {
  test::SyntheticTrackOptions to;
  to.per_camera = 60;
  to.pixel_sigma = 0.3;
  to.slider_fraction = 0.2;
  to.slider_lag = 0.1;
  EstimatorOptions eo;
  eo.slide_px = 0.0;
  const BackendRun off = RunBackend("driving_case1_smoke.yaml", 30.0, to, eo);
  eo.slide_px = 1.0;
  const BackendRun on = RunBackend("driving_case1_smoke.yaml", 30.0, to, eo);
  to.slider_fraction = 0.0;
  const BackendRun clean_on = RunBackend("driving_case1_smoke.yaml", 30.0, to, eo);
  eo.slide_px = 0.0;
  const BackendRun clean_off = RunBackend("driving_case1_smoke.yaml", 30.0, to, eo);
  eo.robust_loss = "cauchy";
  const BackendRun clean_cauchy = RunBackend("driving_case1_smoke.yaml", 30.0, to, eo);
  to.slider_fraction = 0.2;
  const BackendRun cauchy = RunBackend("driving_case1_smoke.yaml", 30.0, to, eo);
  std::printf(
      "sliders: ATE %.3f m off, %.3f m on (%d ended, %d outliers), %.3f m Cauchy; no sliders: "
      "%.3f m off, %.3f m on (%d ended), %.3f m Cauchy\n",
      off.eval.ate_rmse_m, on.eval.ate_rmse_m, on.rejected.slid, on.rejected.outliers,
      cauchy.eval.ate_rmse_m, clean_off.eval.ate_rmse_m, clean_on.eval.ate_rmse_m,
      clean_on.rejected.slid, clean_cauchy.eval.ate_rmse_m);
  ASSERT_GE(off.init_after_s, 0.0);
  ASSERT_GE(on.init_after_s, 0.0);
  ASSERT_GE(clean_on.init_after_s, 0.0);
  EXPECT_EQ(off.rejected.slid, 0);
  EXPECT_GT(on.rejected.slid, 100);
  EXPECT_LT(on.eval.ate_rmse_m, 0.7 * off.eval.ate_rmse_m);
  EXPECT_LT(clean_on.eval.ate_rmse_m, 1.2 * clean_off.eval.ate_rmse_m + 0.02);
  ASSERT_GE(cauchy.init_after_s, 0.0);
  ASSERT_GE(clean_cauchy.init_after_s, 0.0);
  EXPECT_EQ(cauchy.rejected.slid, 0);
  EXPECT_LT(cauchy.eval.ate_rmse_m, 0.9 * off.eval.ate_rmse_m);
  EXPECT_LT(clean_cauchy.eval.ate_rmse_m, 1.2 * clean_off.eval.ate_rmse_m + 0.02);
}

// max_scale_change: a track ends once its landmark's range has changed by more than the factor
// since its first solved sighting (a patch grown or shrunk that much). On a straight drive the
// front and rear cameras' tracks change range the most; a looser factor ends fewer of them, and
// off, none ends. Measured: 119 ended at 1.4, 60 at 2.0; ATE 0.131 m off, 0.132 / 0.130 m on.
// (On the rendered smoke scenarios it does not pay: docs/results.md, "Tracks that shrink".)
TEST(EstimatorBackend, ATrackEndsOnceItsRangeHasChangedByTheFactor) {
  test::SyntheticTrackOptions to;
  to.per_camera = 40;
  to.pixel_sigma = 0.3;
  EstimatorOptions eo;
  const BackendRun off = RunBackend("driving_case1_smoke.yaml", 12.0, to, eo);
  eo.max_scale_change = 1.4;
  const BackendRun tight = RunBackend("driving_case1_smoke.yaml", 12.0, to, eo);
  eo.max_scale_change = 2.0;
  const BackendRun loose = RunBackend("driving_case1_smoke.yaml", 12.0, to, eo);
  std::printf("ended by range change: %d at 1.4, %d at 2.0; ATE %.3f / %.3f / %.3f m\n",
              tight.rejected.scaled, loose.rejected.scaled, off.eval.ate_rmse_m,
              tight.eval.ate_rmse_m, loose.eval.ate_rmse_m);
  ASSERT_GE(off.init_after_s, 0.0);
  ASSERT_GE(tight.init_after_s, 0.0);
  EXPECT_EQ(off.rejected.scaled, 0);
  EXPECT_GT(tight.rejected.scaled, 50);
  EXPECT_GT(loose.rejected.scaled, 0);
  EXPECT_LT(loose.rejected.scaled, tight.rejected.scaled);
  // Exact landmarks lose only observations: the estimate stays where it was.
  EXPECT_LT(tight.eval.ate_rmse_m, 1.5 * off.eval.ate_rmse_m + 0.03);
}

// The loss is named in the options; a name the estimator does not know is refused in one line,
// not run as Huber.
TEST(EstimatorBackend, AnUnknownRobustLossIsRefused) {
  sim::SimulationOptions so;
  so.render = false;
  so.duration = 1.0;
  sim::Simulation sim(sim::LoadScenario(test::SourceDir() + "/scenarios/driving_case1_smoke.yaml",
                                        test::SourceDir()),
                      so);
  EstimatorOptions eo;
  eo.robust_loss = "tukey";
  try {
    Estimator est(sim.rig(), sim.imu_calibration(), eo);
    ADD_FAILURE() << "an unknown loss was taken";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("tukey"), std::string::npos) << e.what();
  }
  eo.robust_loss = "cauchy";
  EXPECT_NO_THROW(Estimator(sim.rig(), sim.imu_calibration(), eo));
}

// A tracker's error against a track's first pixel grows with the track's age (the real one:
// 0.26 px at ages 1-4, 1.16 px at 20-39, `mfvins track --against-truth`). Drift of that kind,
// a random walk with no preferred direction, is no bias: the window averages it out, and a
// factor that weighs an observation by the frames since its track's anchor
// (sigma_px_per_frame) changes little. So what makes old tracks harmful is their slide, not
// their age (docs/results.md, "Old observations weighed by age, and sliders ended with a
// noise-aware limit"). Measured: 0.134 m without drift; with 0.1 px per frame of drift 0.136 m,
// 0.126 m weighed by age.
TEST(EstimatorBackend, ARandomWalkDriftIsNoBiasAndWeighingByAgeChangesLittle) {
  test::SyntheticTrackOptions to;
  to.per_camera = 60;
  to.pixel_sigma = 0.3;
  EstimatorOptions eo;
  eo.robust_loss = "cauchy";
  const BackendRun clean = RunBackend("driving_case1_smoke.yaml", 30.0, to, eo);
  to.drift_px_per_frame = 0.1;
  const BackendRun flat = RunBackend("driving_case1_smoke.yaml", 30.0, to, eo);
  eo.sigma_px_per_frame = 0.1;
  const BackendRun aged = RunBackend("driving_case1_smoke.yaml", 30.0, to, eo);
  std::printf(
      "ATE %.3f m without drift; with 0.1 px per frame of drift %.3f m, %.3f m weighed by age\n",
      clean.eval.ate_rmse_m, flat.eval.ate_rmse_m, aged.eval.ate_rmse_m);
  ASSERT_GE(clean.init_after_s, 0.0);
  ASSERT_GE(flat.init_after_s, 0.0);
  ASSERT_GE(aged.init_after_s, 0.0);
  EXPECT_LT(flat.eval.ate_rmse_m, 1.2 * clean.eval.ate_rmse_m + 0.02);
  EXPECT_LT(aged.eval.ate_rmse_m, 1.1 * flat.eval.ate_rmse_m + 0.01);
  EXPECT_GT(aged.eval.ate_rmse_m, 0.7 * flat.eval.ate_rmse_m);
}

// White pixel noise crosses a 1 px slide limit now and then (about one solve in ten at
// 0.5 px), and ending those tracks for good starves the window: on tracks without sliders the
// run is lost. Asked to hold over slide_frames solves running, the slide test leaves most of
// them alone and the run keeps the accuracy it has without slide_px. Measured: 6.811 m with
// 642 tracks ended at once, 0.211 m with 341 ended over three solves.
// 60 tracks per camera with 0.5 px of white noise and no sliders, the slide tests' case of
// noise alone, and its run without any slide test (shared by the tests below, run once).
test::SyntheticTrackOptions WhiteNoiseTracks() {
  test::SyntheticTrackOptions to;
  to.per_camera = 60;
  to.pixel_sigma = 0.5;
  return to;
}
const BackendRun& WhiteNoiseRunWithoutSlideTest() {
  static const BackendRun run =
      RunBackend("driving_case1_smoke.yaml", 30.0, WhiteNoiseTracks(), EstimatorOptions{});
  return run;
}

TEST(EstimatorBackend, ASlideHeldOverFramesSparesNoisyTracks) {
  const test::SyntheticTrackOptions to = WhiteNoiseTracks();
  const BackendRun& off = WhiteNoiseRunWithoutSlideTest();
  EstimatorOptions eo;
  eo.slide_px = 1.0;
  const BackendRun once = RunBackend("driving_case1_smoke.yaml", 30.0, to, eo);
  eo.slide_frames = 3;
  const BackendRun held = RunBackend("driving_case1_smoke.yaml", 30.0, to, eo);
  std::printf(
      "0.5 px, no sliders: ATE %.3f m without slide_px; %.3f m ending at once (%d ended), "
      "%.3f m over 3 solves (%d ended)\n",
      off.eval.ate_rmse_m, once.eval.ate_rmse_m, once.rejected.slid, held.eval.ate_rmse_m,
      held.rejected.slid);
  ASSERT_GE(off.init_after_s, 0.0);
  ASSERT_GE(held.init_after_s, 0.0);
  EXPECT_LT(held.rejected.slid, once.rejected.slid * 3 / 4);
  EXPECT_LT(held.eval.ate_rmse_m, 1.5 * off.eval.ate_rmse_m + 0.02);
  EXPECT_GT(once.eval.ate_rmse_m, 3 * off.eval.ate_rmse_m);
}

// The slide test against the anchor's landmark keeps the anchor's own pixel noise in every
// residual of the track, the same on every solve, so asking for a slide held over two solves
// still ends good tracks that were born on an unlucky pixel. Against the static point that best
// explains all of the track's rays the anchor's noise is averaged with the others and two
// solves' residuals are nearly independent: on white noise almost no track ends, while the
// tracks that lag behind their landmark still end and the ATE falls. Measured (1 px, 3 medians,
// 2 solves; docs/results.md "The slide test against the best static point"): 0.5 px without
// sliders, 0.168 m without the test, 0.175 m with 93 tracks ended against the anchor, 0.166 m
// with 9 ended against the best point; 0.3 px with a fifth of the landmarks sliding, 0.205 m
// without the test, 0.134 m with 28 ended.
TEST(EstimatorBackend, TheBestStaticPointSparesNoisyTracksAndStillEndsSliders) {
  test::SyntheticTrackOptions to = WhiteNoiseTracks();
  const BackendRun& off = WhiteNoiseRunWithoutSlideTest();
  EstimatorOptions eo;
  eo.slide_px = 1.0;
  eo.slide_median_factor = 3.0;
  eo.slide_frames = 2;
  const BackendRun anchored = RunBackend("driving_case1_smoke.yaml", 30.0, to, eo);
  eo.slide_reference = "best_point";
  const BackendRun best = RunBackend("driving_case1_smoke.yaml", 30.0, to, eo);
  to.pixel_sigma = 0.3;
  to.slider_fraction = 0.2;
  to.slider_lag = 0.1;
  const BackendRun sliders = RunBackend("driving_case1_smoke.yaml", 30.0, to, eo);
  eo.slide_px = 0.0;
  const BackendRun sliders_off = RunBackend("driving_case1_smoke.yaml", 30.0, to, eo);
  std::printf(
      "0.5 px, no sliders: ATE %.3f m without the slide test; against the anchor %.3f m (%d "
      "ended), against the best point %.3f m (%d ended). 0.3 px, a fifth sliding: %.3f m without, "
      "%.3f m against the best point (%d ended)\n",
      off.eval.ate_rmse_m, anchored.eval.ate_rmse_m, anchored.rejected.slid, best.eval.ate_rmse_m,
      best.rejected.slid, sliders_off.eval.ate_rmse_m, sliders.eval.ate_rmse_m,
      sliders.rejected.slid);
  ASSERT_GE(off.init_after_s, 0.0);
  ASSERT_GE(best.init_after_s, 0.0);
  ASSERT_GE(sliders.init_after_s, 0.0);
  EXPECT_LT(best.rejected.slid, anchored.rejected.slid / 4);
  EXPECT_LT(best.eval.ate_rmse_m, 1.2 * off.eval.ate_rmse_m + 0.02);
  EXPECT_GT(sliders.rejected.slid, 10);
  EXPECT_LT(sliders.eval.ate_rmse_m, 0.8 * sliders_off.eval.ate_rmse_m);
}

// A newest pose that is off as a whole is no sign of sliding tracks. After an IMU gap the
// window knows it bridged one, and while the bridged interval is in the window no track ends
// for slide_px; the run keeps the accuracy it has without slide_px. Measured (0.3 px, no
// sliders, 0.2 s gap at 12 s): 0.140 m without slide_px, 0.130 m with it (173 frames vetoed;
// without the veto, on omni's rendered run, the same gap gave 0.912 m against 0.065 m).
TEST(EstimatorBackend, ANewestPoseOffAsAWholeEndsNoTrack) {
  test::SyntheticTrackOptions to;
  to.per_camera = 60;
  to.pixel_sigma = 0.3;
  ImuGap gap;
  gap.from = 12.0;
  gap.to = 12.2;
  EstimatorOptions eo;
  eo.slide_px = 0.0;
  const BackendRun off = RunBackend("driving_case1_smoke.yaml", 30.0, to, eo, {}, gap);
  eo.slide_px = 1.0;
  const BackendRun on = RunBackend("driving_case1_smoke.yaml", 30.0, to, eo, {}, gap);
  std::printf(
      "0.2 s IMU gap: ATE %.3f m without slide_px, %.3f m with it (%d ended, %d frames "
      "vetoed)\n",
      off.eval.ate_rmse_m, on.eval.ate_rmse_m, on.rejected.slid, on.rejected.slide_vetoed_frames);
  ASSERT_GE(on.init_after_s, 0.0);
  EXPECT_EQ(on.resets, 0);
  EXPECT_GT(on.rejected.slide_vetoed_frames, 0);
  EXPECT_LT(on.eval.ate_rmse_m, 1.2 * off.eval.ate_rmse_m + 0.02);
}

// The real EuRoC excerpt, the MAV standing still on the ground (rotors shaking it by up to
// ~0.8 px, ground truth within 3 mm): zero-velocity detection must initialize it at once,
// give poses from its first frame, and hold it within 1 cm.
TEST(EstimatorRealData, EurocStandingStillGetsPosesFromTheStartAndStaysPut) {
  const std::string dir = test::SharedDataDir() + "/euroc_V1_01_micro";
  const EurocDataset ds = LoadEurocDataset(dir);
  const double first_frame_s = ds.cameras[0].frames.front().first * 1e-9;
  EurocStream stream(ds);
  VioSystem vio(stream.rig(), stream.imu_calibration(),
                LoadSystemConfig(test::SourceDir() + "/config/euroc_stereo.yaml"));
  RunVio(stream, vio);
  EXPECT_GT(vio.timings().frames, 50);
  ASSERT_FALSE(vio.trajectory().empty()) << "never initialized";
  double worst = 0.0;
  for (const auto& p : vio.trajectory())
    worst = std::max(worst,
                     (p.T_w_b.translation() - vio.trajectory().front().T_w_b.translation()).norm());
  std::printf(
      "EuRoC standing still: %zu poses from %.2f s after the first frame, largest excursion %.4f "
      "m\n",
      vio.trajectory().size(), vio.trajectory().front().t - first_frame_s, worst);
  ASSERT_FALSE(vio.estimator().events().empty());
  std::printf("  events: %s\n", vio.estimator().events().back().what.c_str());
  EXPECT_EQ(vio.estimator().resets(), 0);
  EXPECT_LT(vio.trajectory().front().t - first_frame_s, 0.06);  // the first frame has a pose
  EXPECT_LT(worst, 0.01);
}

// The depth hook with a source that says how uncertain each range is (the learned network's
// uncertainty output): the synthetic tracks' true ranges, scaled by range_factor, each handed
// with a relative sigma.
struct DepthHookRun {
  DepthHookCounts counts;
  EvalResult eval;
};
DepthHookRun RunWithDepth(float sigma_rel, double range_factor, EstimatorOptions eo) {
  sim::SimulationOptions so;
  so.render = false;
  so.duration = 12.0;
  sim::Simulation sim(sim::LoadScenario(test::SourceDir() + "/scenarios/driving_case1_smoke.yaml",
                                        test::SourceDir()),
                      so);
  test::SyntheticTrackOptions to;
  to.per_camera = 40;
  test::SyntheticTracks tracks(sim, to);
  eo.use_depth = true;
  Estimator est(tracks.rig(), sim.imu_calibration(), eo);
  std::vector<StampedPose> traj, gt;
  size_t imu_i = 0;
  const auto& imu = sim.imu();
  for (double t_cam : sim.FrameTimes()) {
    while (imu_i < imu.size() && imu[imu_i].t <= t_cam + 0.03) {
      const auto& m = imu[imu_i++];
      est.AddImu({sim.ToNs(m.t), m.gyro, m.accel});
    }
    const FeatureFrame ff = tracks.Frame(t_cam);
    est.AddFrame(ff, tracks.RangeMaps(ff, t_cam, sigma_rel, range_factor));
    if (est.State().initialized) traj.push_back({t_cam, est.State().T_w_b});
  }
  for (double t = 0; t <= sim.duration(); t += 0.01) gt.push_back({t, sim.trajectory().Pose(t)});
  DepthHookRun r;
  r.counts = est.depth_hook_counts();
  if (traj.size() > 10) r.eval = EvaluateTrajectory(traj, gt, AlignMode::kPosYaw);
  return r;
}

TEST(EstimatorDepthHook, TheSourcesSigmaGatesTheRangeAndWeighsItsFactor) {
  EstimatorOptions gate;
  gate.depth_max_sigma_rel = 0.1;
  // Ranges the source is sure of pass the gate; ranges it doubts are refused, every one.
  const DepthHookRun sure = RunWithDepth(0.02f, 1.0, gate);
  EXPECT_GT(sure.counts.offered, 100);
  EXPECT_GT(sure.counts.adopted, sure.counts.offered / 4);
  EXPECT_EQ(sure.counts.refused_sigma, 0);
  const DepthHookRun doubtful = RunWithDepth(0.3f, 1.0, gate);
  EXPECT_GT(doubtful.counts.offered, 100);
  EXPECT_EQ(doubtful.counts.refused_sigma, doubtful.counts.offered);
  EXPECT_EQ(doubtful.counts.adopted, 0);
  // A factor weighed by the source's sigma: ranges 15 % long that claim 1 % pull the scale
  // off; the same ranges claiming 30 % (their real error) pull far less.
  EstimatorOptions factor;
  factor.depth_sigma_from_source = true;
  const DepthHookRun overconfident = RunWithDepth(0.01f, 1.15, factor);
  const DepthHookRun honest = RunWithDepth(0.3f, 1.15, factor);
  std::printf("ranges 15 %% long as a factor: claiming 1 %%: %s; claiming 30 %%: %s\n",
              EvalSummaryLine(overconfident.eval).c_str(), EvalSummaryLine(honest.eval).c_str());
  ASSERT_GT(overconfident.eval.ate_rmse_m, 0.0);
  ASSERT_GT(honest.eval.ate_rmse_m, 0.0);
  EXPECT_LT(honest.eval.ate_rmse_m, 0.5 * overconfident.eval.ate_rmse_m);
}

}  // namespace
}  // namespace mfvins
