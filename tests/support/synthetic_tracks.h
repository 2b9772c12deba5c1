#pragma once
// Feature tracks without images, for testing the estimator alone (DESIGN 5b, "backend
// alone"): random landmarks in the garage's volume are projected through each camera's
// calibrated model at the camera's own exposure time (stamp + time shift), tracked while
// visible, topped up to a per-camera budget, and disturbed by Gaussian pixel noise. The
// frames carry the same fields the frontend fills (pixel, bearing, velocity).

#include <algorithm>
#include <cmath>
#include <map>
#include <memory>
#include <opencv2/core.hpp>
#include <random>
#include <set>
#include <vector>

#include "mfvins/frontend/feature_tracker.h"
#include "sim/simulation.h"

namespace mfvins::test {

struct SyntheticTrackOptions {
  int landmarks = 5000;
  int per_camera = 100;
  double pixel_sigma = 0.5;
  double max_incidence_deg = 80.0;
  double min_range = 1.0, max_range = 25.0;
  uint64_t seed = 5;
  std::vector<int> cameras = {0, 1, 2, 3};  // rig cameras; indices in frames are positions
  bool time_shifts = true;                  // false: every camera exposes at its stamp
  // Sliders: this fraction of the landmarks is no surface point but, like a T-junction where
  // a near edge crosses a far one, a corner whose tracks lag behind the flow: a track of it
  // is seen slider_lag of its way short of where the landmark's own pixel has moved since the
  // track began, so its error grows with its displacement and points against the motion.
  double slider_fraction = 0.0;
  double slider_lag = 0.0;
  // Drift: each track's pixel also wanders off by a random walk of this step [px per frame]
  // from where it began, as a tracker's error against its first pixel grows with age.
  double drift_px_per_frame = 0.0;
};

class SyntheticTracks {
 public:
  SyntheticTracks(const sim::Simulation& sim, const SyntheticTrackOptions& o)
      : sim_(sim), o_(o), rng_(o.seed) {
    std::uniform_real_distribution<double> ux(0.0, 64.0), uy(0.0, 40.0), uz(0.1, 3.0);
    std::uniform_real_distribution<double> u01(0.0, 1.0);
    std::mt19937_64 slide_rng(o.seed + 1);  // its own stream: the other draws stay as they were
    for (int i = 0; i < o.landmarks; ++i) {
      points_.emplace_back(ux(rng_), uy(rng_), uz(rng_));
      slider_.push_back(u01(slide_rng) < o.slider_fraction);
    }
    for (int c : o.cameras) {
      rig_.cameras.push_back(sim.rig().cameras[c]);
      if (!o.time_shifts) rig_.cameras.back().timeshift_cam_imu = 0.0;
      models_.push_back(MakeCameraModel(sim.rig().cameras[c]));
    }
    tracked_.resize(o.cameras.size());
    start_.resize(o.cameras.size());
    drift_.resize(o.cameras.size());
    length_.resize(o.cameras.size());
  }
  const CameraRig& rig() const { return rig_; }

  // What a depth source would give for frame `ff` (taken at t_cam by Frame): per camera a
  // CV_32FC2 map (range [m] times range_factor, sigma_rel) holding each feature's true range in
  // the 3 x 3 pixels around its pixel, 0 elsewhere.
  std::vector<cv::Mat> RangeMaps(const FeatureFrame& ff, double t_cam, float sigma_rel,
                                 double range_factor = 1.0) const {
    std::vector<cv::Mat> maps;
    for (const CameraCalibration& cal : rig_.cameras)
      maps.emplace_back(cal.height, cal.width, CV_32FC2, cv::Scalar::all(0));
    for (const FeatureObservation& o : ff.features) {
      const CameraCalibration& cal = rig_.cameras[o.camera];
      const SE3 T_c_w =
          (sim_.trajectory().Pose(t_cam + cal.timeshift_cam_imu) * cal.T_b_c()).Inverse();
      const float r = static_cast<float>(range_factor * (T_c_w * points_[o.id / 16]).norm());
      const int u = static_cast<int>(std::lround(o.px.x())),
                v = static_cast<int>(std::lround(o.px.y()));
      cv::Mat& m = maps[o.camera];
      for (int dv = -1; dv <= 1; ++dv)
        for (int du = -1; du <= 1; ++du)
          if (u + du >= 0 && v + dv >= 0 && u + du < m.cols && v + dv < m.rows)
            m.at<cv::Vec2f>(v + dv, u + du) = cv::Vec2f(r, sigma_rel);
    }
    return maps;
  }

  FeatureFrame Frame(double t_cam) {
    FeatureFrame ff;
    ff.t_ns = sim_.ToNs(t_cam);
    std::normal_distribution<double> noise(0.0, o_.pixel_sigma);
    for (size_t k = 0; k < rig_.cameras.size(); ++k) {
      const CameraCalibration& cal = rig_.cameras[k];
      const SE3 T_c_w =
          (sim_.trajectory().Pose(t_cam + cal.timeshift_cam_imu) * cal.T_b_c()).Inverse();
      auto visible = [&](int id, Vec2* px) {
        const Vec3 p = T_c_w * points_[id];
        const double r = p.norm();
        if (r < o_.min_range || r > o_.max_range) return false;
        if (IncidenceAngle(p) > o_.max_incidence_deg * M_PI / 180.0) return false;
        const auto uv = models_[k]->Project(p);
        if (!uv || !models_[k]->IsInImage(*uv, 8.0)) return false;
        *px = *uv;
        return true;
      };
      std::map<int, Vec2> now;
      for (const auto& [id, prev] : tracked_[k]) {
        Vec2 px;
        if (visible(id, &px)) now[id] = px;
      }
      std::vector<int> order(points_.size());
      for (size_t i = 0; i < order.size(); ++i) order[i] = static_cast<int>(i);
      std::shuffle(order.begin(), order.end(), rng_);
      for (int id : order) {
        if (static_cast<int>(now.size()) >= o_.per_camera) break;
        Vec2 px;
        if (!now.count(id) && visible(id, &px)) now[id] = px;
      }
      std::map<int, Vec2> next;
      std::map<int, Vec2> start;
      std::map<int, Vec2> drift;
      std::map<int, int> length;
      std::normal_distribution<double> step(0.0, std::max(1e-9, o_.drift_px_per_frame));
      for (auto [id, px_true] : now) {
        FeatureObservation o;
        o.id = static_cast<uint64_t>(id) * 16 + k;
        o.camera = static_cast<int>(k);
        const auto s0 = start_[k].find(id);
        start[id] = s0 == start_[k].end() ? px_true : s0->second;
        if (slider_[id]) px_true -= o_.slider_lag * (px_true - start[id]);
        const auto d0 = drift_[k].find(id);
        const auto l0 = length_[k].find(id);
        length[id] = l0 == length_[k].end() ? 1 : l0->second + 1;
        o.track_length = length[id];
        if (o_.drift_px_per_frame > 0) {
          Vec2 d = Vec2::Zero();  // a track's first pixel has not drifted yet
          if (d0 != drift_[k].end()) d = d0->second + Vec2(step(drift_rng_), step(drift_rng_));
          drift[id] = d;
          px_true += d;
        }
        o.px = px_true + Vec2(noise(rng_), noise(rng_));
        const auto f = models_[k]->Unproject(o.px);
        if (!f) continue;
        o.bearing = *f;
        const auto it = tracked_[k].find(id);
        if (it != tracked_[k].end() && last_t_ >= 0) {
          o.velocity = (o.px - it->second) / (t_cam - last_t_);
        }
        next[id] = o.px;
        ff.features.push_back(o);
      }
      tracked_[k] = std::move(next);
      start_[k] = std::move(start);
      drift_[k] = std::move(drift);
      length_[k] = std::move(length);
    }
    last_t_ = t_cam;
    return ff;
  }

 private:
  const sim::Simulation& sim_;
  SyntheticTrackOptions o_;
  std::mt19937_64 rng_;
  std::vector<Vec3> points_;
  std::vector<bool> slider_;  // per landmark (see slider_fraction)
  CameraRig rig_;
  std::vector<std::unique_ptr<CameraModel>> models_;
  std::vector<std::map<int, Vec2>> tracked_;  // per camera: landmark -> last noisy pixel
  std::vector<std::map<int, Vec2>> start_;    // per camera: landmark -> true pixel at its start
  std::vector<std::map<int, Vec2>> drift_;    // per camera: landmark -> its drift so far
  std::vector<std::map<int, int>> length_;    // per camera: landmark -> frames tracked
  std::mt19937_64 drift_rng_{o_.seed + 2};    // its own stream: the other draws stay as they were
  double last_t_ = -1.0;
};

}  // namespace mfvins::test
