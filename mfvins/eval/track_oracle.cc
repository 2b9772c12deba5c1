#include "mfvins/eval/track_oracle.h"

#include <algorithm>
#include <limits>
#include <set>
#include <stdexcept>

namespace mfvins {

TrackOracleMode ParseTrackOracleMode(const std::string& name) {
  if (name == "subset") return TrackOracleMode::kSubset;
  if (name == "exact") return TrackOracleMode::kExact;
  if (name == "inliers") return TrackOracleMode::kInliers;
  if (name == "flipped") return TrackOracleMode::kFlipped;
  if (name == "along") return TrackOracleMode::kAlong;
  if (name == "across") return TrackOracleMode::kAcross;
  if (name == "walk") return TrackOracleMode::kWalk;
  throw std::invalid_argument("unknown track oracle mode '" + name +
                              "' (subset, exact, inliers, flipped, along, across or walk)");
}

TrackErrorOn ParseTrackErrorOn(const std::string& name) {
  if (name == "all") return TrackErrorOn::kAll;
  if (name == "outline") return TrackErrorOn::kOutline;
  if (name == "surface") return TrackErrorOn::kSurface;
  throw std::invalid_argument("unknown track error selection '" + name +
                              "' (all, outline or surface)");
}

std::string TrackOracleModeName(TrackOracleMode mode) {
  switch (mode) {
    case TrackOracleMode::kSubset:
      return "subset";
    case TrackOracleMode::kExact:
      return "exact";
    case TrackOracleMode::kInliers:
      return "inliers";
    case TrackOracleMode::kFlipped:
      return "flipped";
    case TrackOracleMode::kAlong:
      return "along";
    case TrackOracleMode::kAcross:
      return "across";
    case TrackOracleMode::kWalk:
      return "walk";
  }
  return "?";
}

TrackOracle::TrackOracle(const CameraRig& rig, std::vector<StampedPose> truth,
                         const TrackOracleOptions& options)
    // By default every first pixel with a range is lifted, depth edges included: FAST puts it
    // on a whole pixel, where the rendered range is exact, and a corner where two surfaces
    // meet is then held to the motion of the surface under its pixel.
    : truth_(rig, std::move(truth), options.max_range_spread),
      options_(options),
      rng_(options.seed) {
  if (!(options_.noise_px >= 0.0)) throw std::invalid_argument("track oracle: noise_px < 0");
  if (!(options_.max_error_px > 0.0))
    throw std::invalid_argument("track oracle: max_error_px must be > 0");
}

void TrackOracle::Apply(FeatureFrame* frame, const std::vector<cv::Mat>& range) {
  static const cv::Mat kNone;
  std::normal_distribution<double> noise(0.0, 1.0);
  std::bernoulli_distribution coin(0.5);
  std::vector<FeatureObservation> kept;
  kept.reserve(frame->features.size());
  for (FeatureObservation o : frame->features) {
    if (o.camera < 0 || o.camera >= static_cast<int>(truth_.cameras())) continue;
    auto it = features_.find(o.id);
    if (it == features_.end()) {
      // First met here. One met only after its first frame is not lifted late (the pixel the
      // tracker carried there has already drifted).
      Feature f;
      ++stats_.features;
      const cv::Mat& r = static_cast<size_t>(o.camera) < range.size() ? range[o.camera] : kNone;
      if (o.track_length <= 1) {
        if (const auto P_w = truth_.Lift(o.camera, frame->t_ns, o.px, r)) {
          f.ok = true;
          f.P_w = *P_w;
          if (const auto T_w_c = truth_.CameraPose(o.camera, frame->t_ns))
            f.birth_range = (*P_w - T_w_c->translation()).norm();
          // Drawn in every mode but exact, whose noise stream stays the one it had before
          // the flipped mode existed (its figures and tests reproduce to the last digit).
          if (options_.mode != TrackOracleMode::kExact) f.sign = coin(rng_) ? 1.0 : -1.0;
          f.outline = TrackTruth::OnRangeJump(o.px, r);
          ++stats_.passed;
        }
      }
      it = features_.emplace(o.id, f).first;
    }
    Feature& f = it->second;
    if (!f.ok) continue;
    const auto truth_px = truth_.Project(o.camera, frame->t_ns, f.P_w);
    if (!truth_px) continue;  // behind the camera or off the lens: this frame only
    if (options_.max_scale_change > 1.0 && f.birth_range > 0.0) {
      const auto T_w_c = truth_.CameraPose(o.camera, frame->t_ns);
      const double s = T_w_c ? f.birth_range / (f.P_w - T_w_c->translation()).norm() : 1.0;
      if (s > options_.max_scale_change || s * options_.max_scale_change < 1.0) {
        f.ok = false;
        ++stats_.cut_by_scale;
        continue;
      }
    }
    // The true flow since this track's last handed-on frame, for along and across.
    const Vec2 flow = f.has_truth ? Vec2(*truth_px - f.last_truth_px) : Vec2::Zero();
    f.last_truth_px = *truth_px;
    f.has_truth = true;
    TrackOracleMode mode = options_.mode;
    const bool on_camera = options_.error_cameras.empty() ||
                           std::find(options_.error_cameras.begin(), options_.error_cameras.end(),
                                     o.camera) != options_.error_cameras.end();
    const bool keeps_error =
        on_camera && (options_.error_on == TrackErrorOn::kAll ||
                      (options_.error_on == TrackErrorOn::kOutline) == f.outline);
    if (!keeps_error && mode != TrackOracleMode::kInliers) mode = TrackOracleMode::kExact;
    switch (mode) {
      case TrackOracleMode::kSubset:
        break;
      case TrackOracleMode::kInliers:
        if ((o.px - *truth_px).norm() > options_.max_error_px) {
          f.ok = false;
          ++stats_.cut;
          continue;
        }
        break;
      default: {
        // The error handed on in place of the tracker's (the tracker's e, changed per mode).
        Vec2 handed = Vec2::Zero();
        if (mode == TrackOracleMode::kExact || mode == TrackOracleMode::kWalk) {
          handed = options_.noise_px * Vec2(noise(rng_), noise(rng_));
          if (mode == TrackOracleMode::kWalk) {
            if (o.track_length > 1) f.walk += handed;
            handed = f.walk;
          }
        } else if (mode == TrackOracleMode::kFlipped) {
          handed = f.sign * (o.px - *truth_px);
        } else {  // along or across
          // No flow (the first frame, or a still pixel): no direction to split by, and the
          // error is then all "across" (the along part needs a motion to lag behind).
          const Vec2 e = o.px - *truth_px;
          const double n = flow.norm();
          const Vec2 u = n > 1e-9 ? Vec2(flow / n) : Vec2::Zero();
          const Vec2 along = u.dot(e) * u;
          handed = mode == TrackOracleMode::kAlong ? along : Vec2(e - along);
        }
        const Vec2 px = *truth_px + handed;
        const double dt = (frame->t_ns - f.last_t_ns) * 1e-9;
        o.velocity = o.track_length > 1 && dt > 0 ? Vec2((px - f.last_px) / dt) : Vec2::Zero();
        o.px = px;
        const auto b = truth_.model(o.camera).Unproject(px);
        if (!b) continue;
        o.bearing = *b;
        break;
      }
    }
    f.last_px = o.px;
    f.last_t_ns = frame->t_ns;
    kept.push_back(o);
  }
  // Cross-camera matches of the kept features: judged (or replaced) like their own camera's
  // pixel, with the feature's world point projected into the other camera.
  std::set<uint64_t> kept_ids;
  for (const FeatureObservation& o : kept) kept_ids.insert(o.id);
  std::vector<CrossObservation> cross;
  for (CrossObservation x : frame->cross) {
    if (!kept_ids.count(x.id) || x.camera < 0 || x.camera >= static_cast<int>(truth_.cameras()))
      continue;
    const Feature& f = features_.at(x.id);
    const auto truth_px = truth_.Project(x.camera, frame->t_ns, f.P_w);
    if (!truth_px) continue;
    if (options_.mode == TrackOracleMode::kInliers &&
        (x.px - *truth_px).norm() > options_.max_error_px)
      continue;
    if (options_.mode == TrackOracleMode::kExact) {
      x.px = *truth_px + options_.noise_px * Vec2(noise(rng_), noise(rng_));
      const auto b =
          truth_.model(x.camera).Unproject(x.px - x.velocity * truth_.timeshift(x.camera));
      if (!b) continue;
      x.bearing = *b;
    }
    cross.push_back(x);
  }
  frame->cross = std::move(cross);
  // Ids never come back once gone from the frontend: forget those not in this frame.
  if (features_.size() > 20000) {
    std::set<uint64_t> live;
    for (const FeatureObservation& o : frame->features) live.insert(o.id);
    for (auto i = features_.begin(); i != features_.end();)
      i = live.count(i->first) ? std::next(i) : features_.erase(i);
  }
  stats_.observations += static_cast<int64_t>(kept.size());
  frame->features = std::move(kept);
}

}  // namespace mfvins
