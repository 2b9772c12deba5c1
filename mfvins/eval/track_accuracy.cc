#include "mfvins/eval/track_accuracy.h"

#include <algorithm>
#include <cmath>
#include <set>
#include <stdexcept>

namespace mfvins {
namespace {

constexpr int kBinStart[] = {1, 5, 10, 20, 40};
constexpr int kBins = 5;

int BinOf(int age) {
  int b = 0;
  while (b + 1 < kBins && age >= kBinStart[b + 1]) ++b;
  return b;
}

}  // namespace

TrackTruth::TrackTruth(const CameraRig& rig, std::vector<StampedPose> truth,
                       double max_range_spread)
    : rig_(rig), truth_(std::move(truth)), max_range_spread_(max_range_spread) {
  if (truth_.empty()) throw std::invalid_argument("track truth: no ground truth");
  for (const auto& c : rig_.cameras) models_.push_back(MakeCameraModel(c, "track truth"));
}

TrackTruth::~TrackTruth() = default;

std::optional<SE3> TrackTruth::CameraPose(int camera, int64_t t_ns) const {
  const CameraCalibration& c = rig_.cameras[camera];
  const auto T_w_b = InterpolatePose(truth_, t_ns * 1e-9 + c.timeshift_cam_imu);
  if (!T_w_b) return std::nullopt;
  return *T_w_b * c.T_c_b.Inverse();
}

std::optional<Vec3> TrackTruth::BodyPosition(int camera, int64_t t_ns) const {
  const auto T_w_b = InterpolatePose(truth_, t_ns * 1e-9 + rig_.cameras[camera].timeshift_cam_imu);
  if (!T_w_b) return std::nullopt;
  return T_w_b->translation();
}

std::optional<Vec3> TrackTruth::Lift(int camera, int64_t t_ns, const Vec2& px,
                                     const cv::Mat& r) const {
  const int u = static_cast<int>(std::lround(px.x()));
  const int v = static_cast<int>(std::lround(px.y()));
  if (r.empty() || r.type() != CV_32F || u < 1 || v < 1 || u + 1 >= r.cols || v + 1 >= r.rows)
    return std::nullopt;
  const auto T_w_c = CameraPose(camera, t_ns);
  if (!T_w_c) return std::nullopt;
  float lo = r.at<float>(v, u), hi = lo;
  for (int dv = -1; dv <= 1; ++dv)
    for (int du = -1; du <= 1; ++du) {
      lo = std::min(lo, r.at<float>(v + dv, u + du));
      hi = std::max(hi, r.at<float>(v + dv, u + du));
    }
  const auto ray = models_[camera]->Unproject(px);
  if (!ray || !(lo > 0) || !std::isfinite(hi) ||
      hi > static_cast<float>(1.0 + max_range_spread_) * lo)
    return std::nullopt;
  return *T_w_c * (*ray * static_cast<double>(r.at<float>(v, u)));
}

bool TrackTruth::OnRangeJump(const Vec2& px, const cv::Mat& r, double rel) {
  const int u = static_cast<int>(std::lround(px.x()));
  const int v = static_cast<int>(std::lround(px.y()));
  if (r.empty() || r.type() != CV_32F || u < 1 || v < 1 || u + 1 >= r.cols || v + 1 >= r.rows)
    return true;
  const auto inv = [&](int du, int dv) {
    const float x = r.at<float>(v + dv, u + du);
    return x > 0 && std::isfinite(x) ? 1.0 / x : 0.0;
  };
  const double c = inv(0, 0);
  if (!(c > 0)) return true;
  for (const auto& [du, dv] :
       {std::pair{1, 0}, std::pair{0, 1}, std::pair{1, 1}, std::pair{1, -1}}) {
    const double a = inv(-du, -dv), b = inv(du, dv);
    if (!(a > 0) || !(b > 0) || std::abs(a - 2.0 * c + b) > rel * c) return true;
  }
  return false;
}

std::optional<Vec2> TrackTruth::Project(int camera, int64_t t_ns, const Vec3& P_w) const {
  const auto T_w_c = CameraPose(camera, t_ns);
  if (!T_w_c) return std::nullopt;
  return models_[camera]->Project(T_w_c->Inverse() * P_w);
}

TrackAccuracy::TrackAccuracy(const CameraRig& rig, std::vector<StampedPose> truth)
    : truth_(rig, std::move(truth)) {
  errors_.assign(truth_.cameras(), std::vector<std::vector<double>>(kBins));
  flow_.resize(truth_.cameras());
  static_residuals_.assign(3, std::vector<std::vector<double>>(kBins));
}

TrackAccuracy::~TrackAccuracy() = default;

void TrackAccuracy::Add(const FeatureFrame& frame, const std::vector<cv::Mat>& range) {
  static const cv::Mat kNone;
  for (const FeatureObservation& o : frame.features) {
    if (o.camera < 0 || o.camera >= static_cast<int>(truth_.cameras())) continue;
    Sighting* sighting = nullptr;
    const std::optional<SE3> T_w_c = truth_.CameraPose(o.camera, frame.t_ns);
    if (T_w_c) {
      auto r = rays_.find(o.id);
      if (const auto p_w_b = truth_.BodyPosition(o.camera, frame.t_ns)) {
        sightings_.push_back(Sighting{frame.t_ns, o.id, o.camera, *T_w_c, *p_w_b, o.px});
        sighting = &sightings_.back();
      }
      if (o.track_length <= 1 || r != rays_.end()) {
        if (r == rays_.end()) r = rays_.emplace(o.id, std::vector<Ray>{}).first;
        r->second.push_back(Ray{o.camera, o.track_length - 1, *T_w_c, o.px});
      }
    }
    auto it = features_.find(o.id);
    // A feature met only after its first frame (gone from the map) is not lifted late: its
    // age would no longer count from the lift.
    if (it == features_.end() && o.track_length > 1) continue;
    if (o.track_length <= 1) {
      // A first observation: lift it where the range is smooth around the pixel.
      Feature f;
      f.camera = o.camera;
      const cv::Mat& r = static_cast<size_t>(o.camera) < range.size() ? range[o.camera] : kNone;
      if (const auto P_w = truth_.Lift(o.camera, frame.t_ns, o.px, r)) {
        f.P_w = *P_w;
        f.ok = true;
        if (T_w_c) f.birth_range = (*P_w - T_w_c->translation()).norm();
      }
      f.ok ? ++lifted_ : ++skipped_;
      if (f.ok && sighting) {
        sighting->has_truth = true;
        sighting->true_px = o.px;
      }
      if (TrackTruth::OnRangeJump(o.px, r)) {
        f.jump = true;
        ++on_jump_;
        if (!f.ok) ++skipped_on_jump_;
      }
      features_[o.id] = f;
      continue;
    }
    Feature& f = it->second;
    if (!f.ok || f.camera != o.camera) continue;
    const auto px = truth_.Project(o.camera, frame.t_ns, f.P_w);
    if (!px) {
      f.has_last = false;
      continue;
    }
    if (sighting) {
      sighting->has_truth = true;
      sighting->true_px = *px;
    }
    const double e = (o.px - *px).norm();
    errors_[o.camera][BinOf(o.track_length - 1)].push_back(e);
    if (f.has_last) {
      const Vec2 flow = *px - f.last_true_px;
      if (flow.norm() >= 1.0 && e <= 20.0) {
        const Vec2 d = flow.normalized();
        const Vec2 err = o.px - *px;
        flow_[o.camera][o.track_length - 1 >= 20 ? 1 : 0].push_back(
            Vec2(err.dot(d), err.dot(Vec2(-d.y(), d.x()))));
      }
    }
    f.has_last = true;
    f.last_true_px = *px;
    if (on_error) {
      const double range = T_w_c ? (f.P_w - T_w_c->translation()).norm() : 0.0;
      on_error(frame.t_ns, o, *px, e, range > 0.0 ? f.birth_range / range : 0.0);
    }
  }
  ++frames_;
  if (!frame.cross.empty()) {
    std::map<uint64_t, const FeatureObservation*> by_id;
    for (const FeatureObservation& o : frame.features) by_id[o.id] = &o;
    for (const CrossObservation& x : frame.cross) {
      const auto it = by_id.find(x.id);
      if (it == by_id.end()) continue;
      const FeatureObservation& o = *it->second;
      CrossErrors& ce = cross_[{o.camera, x.camera}];
      ++ce.matched;
      if (o.camera < 0 || static_cast<size_t>(o.camera) >= range.size() ||
          x.camera >= static_cast<int>(truth_.cameras()))
        continue;
      const auto P_w = truth_.Lift(o.camera, frame.t_ns, o.px, range[o.camera]);
      const auto T_w_ca = truth_.CameraPose(o.camera, frame.t_ns);
      if (!P_w || !T_w_ca) continue;
      const auto px_b = truth_.Project(x.camera, frame.t_ns, *P_w);
      if (!px_b) continue;
      ce.px.push_back((x.px - *px_b).norm());
      const double r_true = (T_w_ca->Inverse() * *P_w).norm();
      const double rel = std::abs(x.range - r_true) / r_true;
      if (r_true <= 5.0) ce.rel_5m.push_back(rel);
      if (r_true <= 10.0) {
        ce.rel_10m.push_back(rel);
        ce.signed_10m.push_back((x.range - r_true) / r_true);
      }
    }
  }
  // Tracks not in this frame have ended (the frontend never revives an id): judge them.
  if (!rays_.empty()) {
    std::set<uint64_t> here;
    for (const FeatureObservation& o : frame.features) here.insert(o.id);
    for (auto it = rays_.begin(); it != rays_.end();) {
      if (here.count(it->first)) {
        ++it;
        continue;
      }
      JudgeStatic(it->first, it->second, &static_residuals_);
      it = rays_.erase(it);
    }
  }
  // Features gone from the frontend are never seen again under their id: drop them.
  if (features_.size() > 20000) {
    std::map<uint64_t, Feature> live;
    for (const FeatureObservation& o : frame.features) {
      const auto it = features_.find(o.id);
      if (it != features_.end()) live.insert(*it);
    }
    features_.swap(live);
  }
}

namespace {
double Quantile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  const size_t k = std::min(v.size() - 1, static_cast<size_t>(q * v.size()));
  std::nth_element(v.begin(), v.begin() + k, v.end());
  return v[k];
}
}  // namespace

std::vector<CrossPairAccuracy> TrackAccuracy::CrossPairs() const {
  std::vector<CrossPairAccuracy> out;
  for (const auto& [key, ce] : cross_) {
    CrossPairAccuracy p;
    p.a = key.first;
    p.b = key.second;
    p.matched = ce.matched;
    p.judged = static_cast<int64_t>(ce.px.size());
    p.median_px = Quantile(ce.px, 0.5);
    p.p90_px = Quantile(ce.px, 0.9);
    p.within_5m = static_cast<int64_t>(ce.rel_5m.size());
    p.within_10m = static_cast<int64_t>(ce.rel_10m.size());
    p.range_rel_median_5m = Quantile(ce.rel_5m, 0.5);
    p.range_rel_median_10m = Quantile(ce.rel_10m, 0.5);
    p.range_bias_10m = Quantile(ce.signed_10m, 0.5);
    out.push_back(p);
  }
  return out;
}

namespace {

// The least squares point of rays (c_i, d_i) weighted by inverse squared range (three rounds).
Vec3 NearestPoint(const std::vector<Vec3>& c, const std::vector<Vec3>& d) {
  Vec3 P = c[0] + 100.0 * d[0];
  std::vector<double> w(c.size(), 1.0);
  for (int round = 0; round < 4; ++round) {
    Mat3 A = 1e-9 * Mat3::Identity();
    Vec3 rhs = 1e-9 * (c[0] + 100.0 * d[0]);
    for (size_t i = 0; i < c.size(); ++i) {
      const Mat3 Ai = w[i] * (Mat3::Identity() - d[i] * d[i].transpose());
      A += Ai;
      rhs += Ai * c[i];
    }
    P = A.ldlt().solve(rhs);
    for (size_t i = 0; i < c.size(); ++i) w[i] = 1.0 / std::max(1e-4, (P - c[i]).squaredNorm());
  }
  return P;
}

}  // namespace

// The point minimizing the rays' angular distances: least squares on the distances to each
// ray, each weighted by the inverse squared range of the last estimate (three rounds), with a
// faint pull to 100 m along the first ray where the rays are parallel.
void TrackAccuracy::JudgeStatic(uint64_t id, const std::vector<Ray>& rays,
                                StaticResiduals* residuals) const {
  const auto f = features_.find(id);
  if (rays.size() < 3 || f == features_.end()) return;
  std::vector<std::vector<double>>& out = (*residuals)[f->second.ok ? 0 : f->second.jump ? 2 : 1];
  std::vector<Vec3> c, d;
  for (const Ray& r : rays) {
    const auto b = truth_.model(r.camera).Unproject(r.px);
    if (!b) return;
    c.push_back(r.T_w_c.translation());
    d.push_back((r.T_w_c.R() * *b).normalized());
  }
  const Vec3 P = NearestPoint(c, d);
  for (const Ray& r : rays) {
    const auto px = truth_.model(r.camera).Project(r.T_w_c.Inverse() * P);
    out[BinOf(std::max(1, r.age))].push_back(px ? (r.px - *px).norm() : 1e3);
  }
}

namespace {
TrackErrorBin MakeBin(int b, std::vector<double> e) {
  TrackErrorBin bin;
  bin.min_age = kBinStart[b];
  bin.max_age = b + 1 < kBins ? kBinStart[b + 1] - 1 : -1;
  bin.observations = static_cast<int64_t>(e.size());
  if (!e.empty()) {
    double ss = 0;
    for (double x : e) ss += x * x;
    bin.rms_px = std::sqrt(ss / e.size());
    std::nth_element(e.begin(), e.begin() + e.size() / 2, e.end());
    bin.median_px = e[e.size() / 2];
    std::nth_element(e.begin(), e.begin() + (e.size() * 9) / 10, e.end());
    bin.p90_px = e[(e.size() * 9) / 10];
  }
  return bin;
}
}  // namespace

std::vector<TrackErrorBin> TrackAccuracy::StaticPointBins(FirstPixel group) const {
  StaticResiduals e = static_residuals_;
  // The tracks still followed at the last frame, judged as they stand.
  for (const auto& [id, rays] : rays_) JudgeStatic(id, rays, &e);
  std::vector<TrackErrorBin> out;
  for (int b = 0; b < kBins; ++b) out.push_back(MakeBin(b, e[static_cast<int>(group)][b]));
  return out;
}

std::vector<TrackErrorBin> TrackAccuracy::Bins(int camera) const {
  std::vector<TrackErrorBin> out;
  for (int b = 0; b < kBins; ++b) {
    std::vector<double> e;
    for (size_t c = 0; c < errors_.size(); ++c)
      if (camera < 0 || static_cast<int>(c) == camera)
        e.insert(e.end(), errors_[c][b].begin(), errors_[c][b].end());
    out.push_back(MakeBin(b, std::move(e)));
  }
  return out;
}

std::vector<TrackAccuracy::FlowBias> TrackAccuracy::FlowBiasBins(int camera) const {
  std::vector<FlowBias> out;
  for (int b = 0; b < 2; ++b) {
    FlowBias bin;
    bin.min_age = b == 0 ? 1 : 20;
    bin.max_age = b == 0 ? 19 : std::numeric_limits<int>::max();
    std::vector<double> along, across;
    for (size_t c = 0; c < flow_.size(); ++c) {
      if (camera >= 0 && static_cast<int>(c) != camera) continue;
      for (const Vec2& e : flow_[c][b]) {
        along.push_back(e.x());
        across.push_back(e.y());
      }
    }
    bin.observations = static_cast<int64_t>(along.size());
    auto median = [](std::vector<double> v) {
      if (v.empty()) return 0.0;
      std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
      return v[v.size() / 2];
    };
    auto mean = [](const std::vector<double>& v) {
      double s = 0.0;
      for (double x : v) s += x;
      return v.empty() ? 0.0 : s / static_cast<double>(v.size());
    };
    bin.along_median_px = median(along);
    bin.along_mean_px = mean(along);
    bin.across_median_px = median(across);
    bin.across_mean_px = mean(across);
    out.push_back(bin);
  }
  return out;
}

namespace {

constexpr int kDriftSteps = 20;       // the grid of alpha: -20 .. 20 steps
constexpr double kDriftStep = 0.005;  // [1/s]

// The alpha of a grid's least cost, refined by a parabola through its neighbours.
double GridMinimum(const std::vector<double>& cost) {
  size_t best = 0;
  for (size_t k = 1; k < cost.size(); ++k)
    if (cost[k] < cost[best]) best = k;
  const double at = (static_cast<double>(best) - kDriftSteps) * kDriftStep;
  if (best == 0 || best + 1 == cost.size()) return at;
  const double lo = cost[best - 1], mid = cost[best], hi = cost[best + 1];
  const double curvature = lo - 2.0 * mid + hi;
  return curvature > 0 ? at + 0.5 * kDriftStep * (lo - hi) / curvature : at;
}

}  // namespace

double TrackAccuracy::PooledSpeedDrift(const std::vector<SpeedDrift>& windows) {
  if (windows.empty()) return 0.0;
  std::vector<double> sum(windows[0].grid_cost.size(), 0.0);
  for (const SpeedDrift& w : windows)
    for (size_t k = 0; k < sum.size() && k < w.grid_cost.size(); ++k) sum[k] += w.grid_cost[k];
  return GridMinimum(sum);
}

std::vector<TrackAccuracy::SpeedDrift> TrackAccuracy::SpeedDriftWindows(int camera,
                                                                        DriftPixels pixels,
                                                                        double window_s,
                                                                        double min_travel_m) const {
  std::vector<SpeedDrift> out;
  if (sightings_.empty() || !(window_s > 0)) return out;
  const int64_t w_ns = static_cast<int64_t>(window_s * 1e9);
  const int64_t first = sightings_.front().t_ns, last = sightings_.back().t_ns;
  size_t begin = 0;
  for (int64_t t0 = first; t0 + w_ns <= last; t0 += w_ns) {
    while (begin < sightings_.size() && sightings_[begin].t_ns < t0) ++begin;
    size_t end = begin;
    while (end < sightings_.size() && sightings_[end].t_ns < t0 + w_ns) ++end;
    if (end == begin) continue;
    // The window's tracks, each with its sightings in it, and the body's start and travel.
    std::map<uint64_t, std::vector<const Sighting*>> tracks;
    const Sighting* start = &sightings_[begin];
    for (size_t i = begin; i < end; ++i) {
      const Sighting& s = sightings_[i];
      if (camera >= 0 && s.camera != camera) continue;
      if (pixels != DriftPixels::kAll && !s.has_truth) continue;
      tracks[s.id].push_back(&s);
    }
    for (auto it = tracks.begin(); it != tracks.end();)
      it = it->second.size() < 4 ? tracks.erase(it) : std::next(it);
    SpeedDrift d;
    d.t0_s = (t0 - first) * 1e-9;
    d.tracks = static_cast<int>(tracks.size());
    d.travel_m = (sightings_[end - 1].p_w_b - start->p_w_b).norm();
    if (d.tracks < 10 || d.travel_m < min_travel_m) continue;
    const Vec3 p0 = start->p_w_b;
    const double t0s = start->t_ns * 1e-9;
    const auto pixel = [pixels](const Sighting& s) -> const Vec2& {
      return pixels == DriftPixels::kLiftedTruth ? s.true_px : s.px;
    };
    // What does not change with alpha, once per sighting: its ray's direction, and how far
    // alpha moves its camera centre (per unit of alpha).
    struct Ray {
      const Sighting* s;
      Mat3 R_c_w;
      Vec3 centre, dir, shift;
    };
    std::vector<std::vector<Ray>> rays;
    for (const auto& [id, seen] : tracks) {
      std::vector<Ray> r;
      for (const Sighting* s : seen)
        if (const auto b = truth_.model(s->camera).Unproject(pixel(*s)))
          r.push_back({s, s->T_w_c.R().transpose(), s->T_w_c.translation(),
                       (s->T_w_c.R() * *b).normalized(),
                       0.5 * (s->t_ns * 1e-9 - t0s) * (s->p_w_b - p0)});
      if (r.size() >= 4) rays.push_back(std::move(r));
    }
    auto cost = [&](double alpha) {
      double total = 0.0;
      std::vector<Vec3> c, dir;
      for (const std::vector<Ray>& track : rays) {
        c.clear();
        dir.clear();
        for (const Ray& r : track) {
          c.push_back(r.centre + alpha * r.shift);
          dir.push_back(r.dir);
        }
        const Vec3 P = NearestPoint(c, dir);
        for (size_t j = 0; j < track.size(); ++j) {
          const Sighting& s = *track[j].s;
          const auto px = truth_.model(s.camera).Project(track[j].R_c_w * (P - c[j]));
          const double r2 = px ? (pixel(s) - *px).squaredNorm() : 100.0;
          total += std::log1p(r2);  // Cauchy at 1 px
        }
      }
      return total;
    };
    // The cost on a grid of alpha (kept, so that windows can be pooled), then a parabola
    // through the best point and its neighbours.
    for (int k = -kDriftSteps; k <= kDriftSteps; ++k) d.grid_cost.push_back(cost(k * kDriftStep));
    d.alpha_per_s = GridMinimum(d.grid_cost);
    out.push_back(d);
  }
  return out;
}

}  // namespace mfvins
