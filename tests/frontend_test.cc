// The frontend: grid FAST's quota, the tau filter, RANSAC on bearings past 90 deg, IMU-aided
// prediction on a rotational scenario against the rendered truth, and KLT on real 16-bit
// TUM VI frames.
#include <gtest/gtest.h>

#include <map>
#include <opencv2/features2d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <random>
#include <set>

#include "mfvins/frontend/feature_tracker.h"
#include "mfvins/frontend/frontend_debug.h"
#include "mfvins/frontend/imu_rotation_predictor.h"
#include "renderer/render_rig.h"
#include "sim/simulation.h"
#include "support/test_paths.h"

namespace mfvins {
namespace {

Vec3 RandomUnit(std::mt19937& rng) {
  std::normal_distribution<double> n;
  return Vec3(n(rng), n(rng), n(rng)).normalized();
}

// Grid FAST against cv::FAST on a textured image, with a budget of one quota per cell: every
// cell short of its quota gets its strongest corners inside the mask up to what it lacks;
// cells already full of tracks get none; the budget of a cell the mask empties goes to the
// strongest corners left in the cells that were short. With every cell empty and with a
// quarter full (one whole-image pass), and with most full (FAST on the others only).
TEST(GridFast, FillsEachCellWithItsStrongestCornersUpToItsQuota) {
  cv::Mat img(360, 640, CV_8U);
  cv::randu(img, 0, 256);
  cv::GaussianBlur(img, img, cv::Size(5, 5), 1.2);
  DetectorOptions o;  // 4 x 8 cells of 80 x 90 pixels
  o.fast_threshold = 10;
  cv::Mat mask(img.size(), CV_8U, cv::Scalar(255));
  cv::circle(mask, cv::Point(300, 170), 60, cv::Scalar(0), -1);
  const int masked_cell = 2;  // columns 160-239, rows 0-89: no corners at all
  mask(cv::Rect(160, 0, 80, 90)).setTo(0);
  const auto detector = MakeFeatureDetector(o);
  const int cells = o.grid_rows * o.grid_cols, quota = 5, max_total = quota * cells;
  const auto cell_of = [&](cv::Point2f p) {
    return static_cast<int>(p.y * o.grid_rows / img.rows) * o.grid_cols +
           static_cast<int>(p.x * o.grid_cols / img.cols);
  };
  std::vector<cv::KeyPoint> all;
  cv::FAST(img, all, o.fast_threshold, true);
  std::vector<std::vector<float>> responses(
      cells);  // of the corners inside the mask, strongest first
  for (const auto& k : all)
    if (mask.at<uchar>(static_cast<int>(k.pt.y), static_cast<int>(k.pt.x)))
      responses[cell_of(k.pt)].push_back(k.response);
  for (auto& r : responses) std::sort(r.rbegin(), r.rend());
  ASSERT_TRUE(responses[masked_cell].empty());
  for (const int full_cells : {0, 8, 24}) {
    SCOPED_TRACE(std::to_string(full_cells) + " cells full");
    std::vector<cv::Point2f> existing;
    std::vector<int> have(cells, 0);
    for (int i = 0; i < full_cells; ++i) {
      const int c = (i * 5) % cells;  // spread over the grid, never the masked cell
      ASSERT_NE(c, masked_cell);
      have[c] = quota;
      for (int k = 0; k < quota; ++k)
        existing.emplace_back((c % o.grid_cols + 0.5f) * img.cols / o.grid_cols,
                              (c / o.grid_cols + 0.5f) * img.rows / o.grid_rows);
    }
    std::vector<cv::Point2f> out;
    detector->Detect(img, mask, existing, max_total, &out);
    ASSERT_EQ(static_cast<int>(out.size()), max_total - static_cast<int>(existing.size()));
    std::vector<std::vector<float>> picked(cells);
    for (const auto& p : out) {
      ASSERT_NE(mask.at<uchar>(static_cast<int>(p.y), static_cast<int>(p.x)), 0) << p;
      const auto it =
          std::find_if(all.begin(), all.end(), [&](const auto& k) { return k.pt == p; });
      ASSERT_NE(it, all.end()) << "not a FAST corner: " << p;
      picked[cell_of(p)].push_back(it->response);
    }
    float weakest_extra = 1e9f, strongest_left = -1.f;
    int extra = 0;
    for (int c = 0; c < cells; ++c) {
      const int need = quota - have[c], n = static_cast<int>(picked[c].size());
      if (have[c] >= quota || c == masked_cell) {
        EXPECT_EQ(n, 0) << "cell " << c;
        continue;
      }
      // Room for the need, the whole spill and one corner left out.
      ASSERT_GT(static_cast<int>(responses[c].size()), need + quota) << "cell " << c;
      ASSERT_GE(n, need) << "cell " << c;
      // The picks are the cell's strongest: the weakest ties the n-th strongest.
      std::sort(picked[c].rbegin(), picked[c].rend());
      EXPECT_EQ(picked[c].back(), responses[c][n - 1]) << "cell " << c;
      if (n > need) weakest_extra = std::min(weakest_extra, picked[c].back());
      strongest_left = std::max(strongest_left, responses[c][n]);
      extra += n - need;
    }
    EXPECT_EQ(extra, quota);  // the masked cell's share
    EXPECT_GE(weakest_extra, strongest_left);
  }
}

// The selection, exactly: each cell in turn takes its strongest corners up to what it lacks
// while the budget lasts, then the budget left goes to the strongest corners left over; equal
// FAST scores go in raster order (among the leftovers, cell by cell). A plain implementation
// with std::stable_sort is the reference, point for point and in order: with every cell
// empty and with some full (the whole-image pass; the cell-only pass differs from it on
// cell borders, see feature_detector.cc), and with budgets that run out part way through
// the cells and that the leftovers must fill.
TEST(GridFast, SelectsAsStableSortsWouldPointForPoint) {
  cv::Mat img(360, 640, CV_8U);
  cv::randu(img, 0, 256);
  cv::GaussianBlur(img, img, cv::Size(5, 5), 1.2);
  DetectorOptions o;
  o.fast_threshold = 10;
  cv::Mat mask(img.size(), CV_8U, cv::Scalar(255));
  cv::circle(mask, cv::Point(300, 170), 120, cv::Scalar(0), -1);
  const auto detector = MakeFeatureDetector(o);
  const int cells = o.grid_rows * o.grid_cols;
  const auto cell_of = [&](cv::Point2f p) {
    return std::clamp(static_cast<int>(p.y * o.grid_rows / img.rows), 0, o.grid_rows - 1) *
               o.grid_cols +
           std::clamp(static_cast<int>(p.x * o.grid_cols / img.cols), 0, o.grid_cols - 1);
  };
  std::vector<cv::KeyPoint> all;  // raster order
  cv::FAST(img, all, o.fast_threshold, true);
  const auto stronger = [](const cv::KeyPoint& a, const cv::KeyPoint& b) {
    return a.response > b.response;
  };
  size_t ties = 0;
  for (size_t i = 1; i < all.size(); ++i) ties += all[i].response == all[i - 1].response;
  ASSERT_GT(ties, 100u);  // scores are small integers: the order among equals matters
  for (const int max_total : {160, 100, 40}) {
    for (const int full_cells : {0, 8}) {
      SCOPED_TRACE(std::to_string(max_total) + " budget, " + std::to_string(full_cells) +
                   " cells full");
      const int quota = std::max(1, (max_total + cells - 1) / cells);
      std::vector<cv::Point2f> existing;
      std::vector<int> have(cells, 0);
      for (int i = 0; i < full_cells; ++i) {
        const int c = (i * 5) % cells;
        have[c] = quota;
        for (int k = 0; k < quota; ++k)
          existing.emplace_back((c % o.grid_cols + 0.5f) * img.cols / o.grid_cols,
                                (c / o.grid_cols + 0.5f) * img.rows / o.grid_rows);
      }
      const int max_new = max_total - static_cast<int>(existing.size());
      std::vector<std::vector<cv::KeyPoint>> per_cell(cells);
      for (const auto& k : all) {
        const int c = cell_of(k.pt);
        if (have[c] < quota && mask.at<uchar>(static_cast<int>(k.pt.y), static_cast<int>(k.pt.x)))
          per_cell[c].push_back(k);
      }
      std::vector<cv::Point2f> expected;
      std::vector<cv::KeyPoint> left;
      for (int c = 0; c < cells; ++c) {
        std::stable_sort(per_cell[c].begin(), per_cell[c].end(), stronger);
        for (size_t i = 0; i < per_cell[c].size(); ++i) {
          if (static_cast<int>(i) < quota - have[c] && static_cast<int>(expected.size()) < max_new)
            expected.push_back(per_cell[c][i].pt);
          else
            left.push_back(per_cell[c][i]);
        }
      }
      std::stable_sort(left.begin(), left.end(), stronger);
      for (size_t i = 0; i < left.size() && static_cast<int>(expected.size()) < max_new; ++i)
        expected.push_back(left[i].pt);
      std::vector<cv::Point2f> out;
      detector->Detect(img, mask, existing, max_total, &out);
      ASSERT_EQ(out.size(), expected.size());
      for (size_t i = 0; i < out.size(); ++i) ASSERT_EQ(out[i], expected[i]) << "corner " << i;
    }
  }
}

TEST(NormalizedPlaneFilter, RemovesExactlyTheFeaturesBeyondTau) {
  std::mt19937 rng(3);
  std::vector<Vec3> bearings;
  for (int i = 0; i < 5000; ++i) bearings.push_back(RandomUnit(rng));
  // On both sides of the boundary ||p_n|| = 6, and exactly on it.
  const double th = std::atan(6.0);
  for (double d : {-1e-9, 0.0, 1e-9})
    bearings.push_back(Vec3(std::sin(th + d), 0, std::cos(th + d)));
  const auto keep = NormalizedPlaneFilter(bearings, 6.0);
  int removed = 0;
  for (size_t i = 0; i < bearings.size(); ++i) {
    const Vec3& b = bearings[i];
    const bool beyond = b.z() <= 0 || std::hypot(b.x() / b.z(), b.y() / b.z()) > 6.0;
    EXPECT_EQ(keep[i] == 0, beyond) << i;
    removed += keep[i] == 0;
  }
  EXPECT_EQ(keep[bearings.size() - 3], 1);  // just inside
  EXPECT_EQ(keep[bearings.size() - 1], 0);  // just outside
  EXPECT_GT(removed, 2000);                 // every ray at or behind 90 deg, and more
}

struct TwoViews {
  std::vector<Vec3> b0, b1;
  std::vector<int> is_outlier;
};

// Points all around a camera (rays up to 180 deg), seen from two poses; a share of the
// second-view bearings replaced by wrong ones at least 3 deg off.
TwoViews MakeTwoViews(const Mat3& R_0_1, const Vec3& t_0_1, double outlier_share, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> depth(1.0, 8.0), uni(0.0, 1.0);
  std::normal_distribution<double> noise(0.0, 0.0005);
  TwoViews v;
  for (int i = 0; i < 300; ++i) {
    const Vec3 p0 = RandomUnit(rng) * depth(rng);
    const Vec3 p1 = R_0_1.transpose() * (p0 - t_0_1);
    const Vec3 f0 = (p0.normalized() + Vec3(noise(rng), noise(rng), noise(rng))).normalized();
    Vec3 f1 = (p1.normalized() + Vec3(noise(rng), noise(rng), noise(rng))).normalized();
    const bool outlier = uni(rng) < outlier_share;
    if (outlier) {
      Vec3 wrong;
      do {
        wrong = (f1 + 0.3 * RandomUnit(rng)).normalized();
      } while (std::acos(std::clamp(wrong.dot(f1), -1.0, 1.0)) < 3.0 * M_PI / 180.0);
      f1 = wrong;
    }
    v.b0.push_back(f0);
    v.b1.push_back(f1);
    v.is_outlier.push_back(outlier);
  }
  return v;
}

void ExpectRansacSeparates(const TwoViews& v) {
  RansacOptions o;
  o.threshold_rad = 0.004;
  o.max_iterations = 300;
  const auto keep = BearingRansac(v.b0, v.b1, o);
  int outliers = 0, outliers_removed = 0, inliers = 0, inliers_kept = 0, beyond_90_kept = 0;
  for (size_t i = 0; i < keep.size(); ++i) {
    if (v.is_outlier[i]) {
      ++outliers;
      outliers_removed += !keep[i];
    } else {
      ++inliers;
      inliers_kept += keep[i];
      beyond_90_kept += keep[i] && (v.b0[i].z() < 0 || v.b1[i].z() < 0);
    }
  }
  EXPECT_GE(outliers_removed, 0.95 * outliers);
  EXPECT_GE(inliers_kept, 0.95 * inliers);
  EXPECT_GT(beyond_90_kept, 50);  // rays behind the image plane are kept too
}

TEST(BearingRansac, RemovesMismatchesAndKeepsTrueMatchesPast90Deg) {
  // A general motion, and a pure rotation (a turn in place).
  ExpectRansacSeparates(
      MakeTwoViews(ExpSO3(Vec3(0.02, -0.05, 0.1)), Vec3(0.3, 0.05, -0.1), 0.2, 1));
  ExpectRansacSeparates(MakeTwoViews(ExpSO3(Vec3(0.0, 0.0, 0.08)), Vec3::Zero(), 0.25, 2));
}

TEST(ImuRotationPredictor, IntegratesConstantRateWithBiasRemoved) {
  std::vector<ImuSample> imu;
  const Vec3 w(0.1, -0.2, 0.9), bias(0.01, 0.02, -0.03);
  for (int k = 0; k <= 100; ++k)
    imu.push_back(ImuSample{k * 5000000LL, w + bias, Vec3(0, 0, 9.81)});
  // From 12 ms to 262 ms: both ends between samples.
  const Mat3 R = IntegrateGyro(imu, 12000000, 262000000, bias);
  EXPECT_LT((R - ExpSO3(w * 0.25)).norm(), 1e-12);
}

TEST(ImuAidedTracking, PredictionBeatsNoPredictionOnARotationalScenario) {
  const std::string root = test::SourceDir();
  sim::SimulationOptions so;
  sim::Simulation sim(sim::LoadScenario(root + "/scenarios/rotational_square.yaml", root), so);
  // The fastest moment of the first turn in place.
  double t_peak = 0, rate = 0;
  for (double t = 0; t < sim.trajectory().duration(); t += 0.01) {
    const double w = std::abs(sim.trajectory().StateAt(t).omega_b.z());
    if (w > rate) {
      rate = w;
      t_peak = t;
    }
  }
  ASSERT_GT(rate, 1.4);
  const double dt = 1.0 / 20.0;
  const double tk = std::round(t_peak * 20.0) / 20.0;
  std::vector<ImuSample> imu;
  for (const auto& m : sim.imu()) imu.push_back(ImuSample{sim.ToNs(m.t), m.gyro, m.accel});
  const auto fk = sim.RenderFrame(tk), fk1 = sim.RenderFrame(tk + dt);
  const auto rig = render::MakeRenderRig(sim.rig());
  std::vector<double> err_pred, err_none;
  for (size_t c = 0; c < rig.size(); ++c) {
    const auto model = MakeCameraModel(sim.rig().cameras[c]);
    const double shift = sim.rig().cameras[c].timeshift_cam_imu;
    const SE3 T_w_ck = sim.trajectory().Pose(tk + shift) * rig[c].T_b_c;
    const SE3 T_w_ck1 = sim.trajectory().Pose(tk + dt + shift) * rig[c].T_b_c;
    const Mat3 R = CameraRotation(
        IntegrateGyro(imu, sim.ToNs(tk + shift), sim.ToNs(tk + dt + shift), Vec3::Zero()),
        rig[c].T_b_c);
    std::vector<cv::KeyPoint> kps;
    cv::FAST(fk[c].gray, kps, 20, true);
    std::vector<Vec2> px;
    for (const auto& k : kps) px.emplace_back(k.pt.x, k.pt.y);
    const std::vector<Vec2> pred = PredictPixels(*model, px, R);
    for (size_t i = 0; i < px.size(); ++i) {
      // Truth: lift the pixel with its rendered range through the true lens, move it with
      // the true poses, project it through the true lens.
      const int u = static_cast<int>(std::lround(px[i].x())),
                v = static_cast<int>(std::lround(px[i].y()));
      const float range = fk[c].range.at<float>(v, u);
      const auto ray = rig[c].lens.Unproject(Vec2(u, v));
      if (range <= 0 || !ray) continue;
      const Vec3 p_w = T_w_ck * (*ray * range);
      const auto truth = rig[c].lens.Project(T_w_ck1.Inverse() * p_w);
      if (!truth) continue;
      const Vec2 offset = px[i] - Vec2(u, v);  // corner positions are sub-pixel in principle
      err_pred.push_back((pred[i] - (*truth + offset)).norm());
      err_none.push_back((px[i] - (*truth + offset)).norm());
    }
  }
  ASSERT_GT(err_pred.size(), 500u);
  auto median = [](std::vector<double> v) {
    std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
    return v[v.size() / 2];
  };
  const double mp = median(err_pred), mn = median(err_none);
  std::printf(
      "turn at %.2f rad/s: median error with IMU prediction %.3f px, without %.3f px (%zu "
      "corners)\n",
      rate, mp, mn, err_pred.size());
  EXPECT_LT(mp, 0.2 * mn);

  // Tracking through the turn, with and without the prediction. The frames are rendered
  // once and replayed. With a one-level pyramid (a search range of a few pixels, the cheap
  // tracker the prediction makes possible) features live much longer with it; with the
  // default three-level pyramid LK also finds 15 px jumps alone, and the two must be even.
  std::vector<FrameBundle> frames;
  for (double t = tk - 2.0; t < tk + 2.0; t += dt) {
    FrameBundle b;
    b.t_ns = sim.ToNs(t);
    for (auto& f : sim.RenderFrame(t)) b.images.push_back(f.gray);
    frames.push_back(std::move(b));
  }
  auto average_track = [&](bool prediction, int lk_levels) {
    FrontendOptions fo;
    fo.imu_prediction = prediction;
    fo.lk_levels = lk_levels;
    fo.parallel = false;
    Frontend frontend(sim.rig(), fo);
    for (const FrameBundle& b : frames) frontend.Process(b, imu);
    return frontend.Metrics().AverageTrackedFrames();
  };
  const int default_levels = FrontendOptions().lk_levels;
  const double shallow_off = average_track(false, 1), shallow_on = average_track(true, 1);
  const double deep_off = average_track(false, default_levels),
               deep_on = average_track(true, default_levels);
  std::printf(
      "average frames per tracked feature through the turn: pyramid 1: %.2f without, %.2f with "
      "prediction; "
      "pyramid %d: %.2f without, %.2f with\n",
      shallow_off, shallow_on, default_levels, deep_off, deep_on);
  EXPECT_GT(shallow_on, 1.1 * shallow_off);
  EXPECT_GE(deep_on, 0.99 * deep_off);
}

// Two real TUM VI fisheye frames (16-bit, 1024 x 1024) and their camera: the 512 calibration
// scaled by 2 (an approximation of the 1024 one), with options for its 190-degree lens.
struct TumViPair {
  cv::Mat f0, f1;
  CameraRig rig;
  FrontendOptions options;
};
TumViPair LoadTumViPair() {
  const std::string dir = test::SharedDataDir() + "/tumvi_fisheye/";
  TumViPair p;
  p.f0 = cv::imread(dir + "seq_1024_frame0.png", cv::IMREAD_UNCHANGED);
  p.f1 = cv::imread(dir + "seq_1024_frame1.png", cv::IMREAD_UNCHANGED);
  p.rig = LoadCamchain(dir + "kalibr_imucam_chain_512.yaml");
  p.rig.cameras.resize(1);
  for (double& k : p.rig.cameras[0].intrinsics) k *= 2.0;
  p.rig.cameras[0].width = 1024;
  p.rig.cameras[0].height = 1024;
  p.options.lens_fov_deg = 190.0;
  p.options.max_features = 300;
  return p;
}

TEST(Frontend, TracksRealTumViFrames16Bit) {
  const TumViPair tv = LoadTumViPair();
  const cv::Mat &f0 = tv.f0, &f1 = tv.f1;
  ASSERT_EQ(f0.depth(), CV_16U);
  Frontend frontend(tv.rig, tv.options);
  FrameBundle a{1000000000, {f0}, {}}, b{1050000000, {f1}, {}};
  frontend.Process(a, {});
  const FeatureFrame out = frontend.Process(b, {});
  const auto& dbg = out.cameras[0];
  std::printf(
      "TUM VI 1024: %zu tracks pass the forward-backward check and RANSAC (%d lost, %d failed FB, "
      "%d tau, "
      "%d RANSAC)\n",
      dbg.tracked.size(), dbg.lost_klt, dbg.rejected_fb, dbg.rejected_tau, dbg.rejected_ransac);
  EXPECT_GE(dbg.tracked.size(), 100u);
  int beyond_first = 0;
  for (const auto& o : out.features) beyond_first += o.track_length >= 2;
  EXPECT_EQ(beyond_first, static_cast<int>(dbg.tracked.size()));
}

// Tracks the estimator ended (EndTracks) leave the frontend at once: the next frame carries
// none of their ids, and new corners take their place, with the reference refinement's
// per-track state kept aligned for the tracks that stay.
TEST(Frontend, EndedTracksLeaveAndNewCornersTakeTheirPlace) {
  TumViPair tv = LoadTumViPair();
  const cv::Mat &f0 = tv.f0, &f1 = tv.f1;
  ASSERT_FALSE(f0.empty());
  tv.options.reference_refine = ReferenceRefine::kTranslation;
  Frontend kept(tv.rig, tv.options), ending(tv.rig, tv.options);
  const FrameBundle a{1000000000, {f0}, {}}, b{1050000000, {f1}, {}}, c{1100000000, {f0}, {}};
  kept.Process(a, {});
  ending.Process(a, {});
  const FeatureFrame out_b = kept.Process(b, {});
  ASSERT_EQ(ending.Process(b, {}).features.size(), out_b.features.size());
  std::vector<uint64_t> end;
  for (size_t i = 0; i < out_b.features.size(); i += 3) end.push_back(out_b.features[i].id);
  ending.EndTracks(end);
  const FeatureFrame kept_c = kept.Process(c, {}), ended_c = ending.Process(c, {});
  auto born = [](const FeatureFrame& f) {
    int n = 0;
    for (const auto& o : f.features) n += o.track_length == 1;
    return n;
  };
  std::set<uint64_t> ids;
  for (const auto& o : ended_c.features) ids.insert(o.id);
  int back = 0;
  for (uint64_t id : end) back += ids.count(id) > 0;
  // Every track that stays is where the frontend that ended none has it.
  std::map<uint64_t, Vec2> where;
  for (const auto& o : kept_c.features) where[o.id] = o.px;
  int stayed = 0, moved = 0;
  for (const auto& o : ended_c.features) {
    if (o.track_length == 1 || !where.count(o.id)) continue;
    ++stayed;
    moved += (where[o.id] - o.px).norm() > 1e-3;
  }
  std::printf("%zu ended: %d back; new corners %d against %d; %d stayed, %d moved\n", end.size(),
              back, born(ended_c), born(kept_c), stayed, moved);
  EXPECT_GT(end.size(), 30u);
  EXPECT_EQ(back, 0);
  EXPECT_GT(born(ended_c), born(kept_c) + static_cast<int>(end.size()) / 2);
  EXPECT_GT(stayed, 50);
  EXPECT_EQ(moved, 0);
}

// split_age: a track that reaches that many frames goes on under a new id from the same pixel
// (a new landmark), so no feature is ever older; the other tracks are untouched.
TEST(Frontend, ATrackAtSplitAgeGoesOnUnderANewId) {
  TumViPair tv = LoadTumViPair();
  ASSERT_FALSE(tv.f0.empty());
  tv.options.reference_refine = ReferenceRefine::kTranslation;
  Frontend kept(tv.rig, tv.options);
  tv.options.split_age = 3;
  Frontend split(tv.rig, tv.options);
  FeatureFrame k, s;
  for (int i = 0; i < 4; ++i) {
    const FrameBundle b{1000000000 + 50000000 * i, {i % 2 ? tv.f1 : tv.f0}, {}};
    k = kept.Process(b, {});
    s = split.Process(b, {});
    if (i < 3) {  // no track has reached the age yet: both frontends agree
      ASSERT_EQ(k.features.size(), s.features.size());
      for (size_t j = 0; j < k.features.size(); ++j) {
        EXPECT_EQ(k.features[j].id, s.features[j].id);
        EXPECT_EQ(k.features[j].px, s.features[j].px);
      }
    }
  }
  std::map<uint64_t, Vec2> old;  // the unsplit frontend's tracks now 4 frames long
  int longest = 0;
  for (const auto& o : k.features)
    if (o.track_length == 4) old[o.id] = o.px;
  std::vector<Vec2> reborn;
  for (const auto& o : s.features) {
    longest = std::max(longest, o.track_length);
    if (o.track_length == 1) reborn.push_back(o.px);
  }
  int found = 0;
  for (const auto& [id, px] : old) {
    for (const Vec2& q : reborn)
      if ((q - px).norm() < 1e-3) {
        ++found;
        break;
      }
  }
  std::printf("split_age 3: %zu tracks 4 frames old without it, %d of them reborn at their pixel\n",
              old.size(), found);
  EXPECT_LE(longest, 3);
  EXPECT_GT(old.size(), 50u);
  EXPECT_GE(found, static_cast<int>(0.9 * old.size()));
}

}  // namespace
}  // namespace mfvins

namespace mfvins {
namespace {

TEST(FrontendDebug, MosaicMarksDetectedTrackedAndPredicted) {
  std::vector<cv::Mat> images(4, cv::Mat(360, 640, CV_8U, cv::Scalar(100)));
  FeatureFrame f;
  f.cameras.resize(4);
  f.cameras[1].detected = {Vec2(100, 100)};
  f.cameras[1].tracked = {Vec2(300, 200)};
  f.cameras[1].predicted = {Vec2(320, 200)};
  const cv::Mat m = DrawFrontendMosaic(images, f);
  ASSERT_EQ(m.cols, 1280);
  ASSERT_EQ(m.rows, 720);
  // Camera 1 is the top-right tile. BGR: blue detected ring, red tracked ring, green
  // predicted dot.
  // (anti-aliased: the marker's channel dominates)
  auto dominant = [&](int v, int u) {
    const cv::Vec3b p = m.at<cv::Vec3b>(v, u);
    const int c = p[0] > p[1] && p[0] > p[2] ? 0 : (p[1] > p[2] ? 1 : 2);
    return p[c] > 150 && p[(c + 1) % 3] < 80 && p[(c + 2) % 3] < 80 ? c : -1;
  };
  EXPECT_EQ(dominant(100, 640 + 103), 0);                          // blue
  EXPECT_EQ(dominant(200, 640 + 303), 2);                          // red
  EXPECT_EQ(dominant(200, 640 + 320), 1);                          // green
  EXPECT_EQ(m.at<cv::Vec3b>(300, 100), cv::Vec3b(100, 100, 100));  // untouched elsewhere
}

}  // namespace
}  // namespace mfvins

namespace mfvins {
namespace {

// CornerStrength: the smaller eigenvalue of the mean structure tensor. A flat patch and a
// straight edge have none (an edge pins a feature across it only); a corner has one, and it
// grows with the square of the contrast.
TEST(CornerStrength, IsZeroOnFlatPatchesAndEdgesAndGrowsWithCornerContrast) {
  cv::Mat flat(64, 64, CV_8UC1, cv::Scalar(100));
  cv::Mat edge = flat.clone();
  edge(cv::Rect(32, 0, 32, 64)).setTo(180);
  cv::Mat corner = flat.clone();
  corner(cv::Rect(32, 32, 32, 32)).setTo(180);
  cv::Mat faint = flat.clone();
  faint(cv::Rect(32, 32, 32, 32)).setTo(140);
  const cv::Point2f c(32, 32);
  EXPECT_EQ(CornerStrength(flat, c, 10), 0.0);
  EXPECT_NEAR(CornerStrength(edge, c, 10), 0.0, 1e-9);
  const double strong = CornerStrength(corner, c, 10), weak = CornerStrength(faint, c, 10);
  EXPECT_GT(strong, 10.0);
  EXPECT_NEAR(strong / weak, 4.0, 1e-6);  // twice the contrast, four times the eigenvalue
  // At the image border the window is cut, not read outside.
  EXPECT_GE(CornerStrength(corner, cv::Point2f(0, 0), 10), 0.0);
  EXPECT_GE(CornerStrength(corner, cv::Point2f(63, 63), 10), 0.0);
}

// The density counts the corners inside the mask alone, per 10,000 of the mask's pixels:
// halving the mask around every corner doubles it, a mask away from them gives none.
TEST(FastCornerDensity, CountsTheCornersInsideTheMaskPerTenThousandPixels) {
  // Blurred noise on the left half (corners), flat gray on the right (none).
  cv::Mat img(120, 240, CV_8U, cv::Scalar(128)), noise(120, 120, CV_8U);
  cv::randu(noise, 0, 256);
  cv::GaussianBlur(noise, img(cv::Rect(0, 0, 120, 120)), cv::Size(3, 3), 0.8);
  img.colRange(114, 126).setTo(128);  // no corner straddles the halves' border
  std::vector<cv::KeyPoint> kps;
  cv::FAST(img, kps, 20, true);
  ASSERT_GT(kps.size(), 20u);
  for (const auto& k : kps) ASSERT_LT(k.pt.x, 120);
  const cv::Mat all(img.size(), CV_8U, cv::Scalar(255));
  cv::Mat left(img.size(), CV_8U, cv::Scalar(0)), right = left.clone();
  left(cv::Rect(0, 0, 120, 120)).setTo(255);
  right(cv::Rect(120, 0, 120, 120)).setTo(255);
  const double d_all = FastCornerDensity(img, all, 20);
  EXPECT_NEAR(d_all, 1e4 * kps.size() / (240.0 * 120.0), 1e-9);
  EXPECT_NEAR(FastCornerDensity(img, left, 20), 2.0 * d_all, 1e-9);
  EXPECT_EQ(FastCornerDensity(img, right, 20), 0.0);
  EXPECT_EQ(FastCornerDensity(img, cv::Mat(img.size(), CV_8U, cv::Scalar(0)), 20), 0.0);
  EXPECT_THROW(FastCornerDensity(img, cv::Mat(10, 10, CV_8U), 20), std::invalid_argument);
}

}  // namespace
}  // namespace mfvins
