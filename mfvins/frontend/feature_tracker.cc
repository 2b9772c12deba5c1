#include "mfvins/frontend/feature_tracker.h"

#include <tbb/parallel_for.h>

#include <chrono>
#include <cmath>
#include <deque>
#include <map>
#include <memory>
#include <opencv2/imgproc.hpp>
#include <opencv2/video/tracking.hpp>
#include <stdexcept>
#include <unordered_set>

#include "mfvins/frontend/imu_rotation_predictor.h"
#include "mfvins/frontend/reference_patch.h"

namespace mfvins {

// One camera's side of the frontend: its tracks, its last image, and the stages a frame goes
// through, in the order ProcessImage calls them.
struct Frontend::CameraState {
  // A frame's tracks between the stages: where LK put them and which are still in.
  struct Candidates {
    std::vector<cv::Point2f> p1;  // tracked position, aligned with the tracks
    std::vector<Vec2> predicted;  // where the IMU put them
    std::vector<uint8_t> alive;   // still in after the stage so far
    std::vector<uint8_t> split;   // long_baseline_split: goes on under a new id
  };
  const FrontendOptions* options = nullptr;
  int index = 0;  // in the rig (RANSAC's seed)
  std::unique_ptr<CameraModel> model;
  SE3 T_b_c;
  double timeshift_s = 0.0;
  cv::Mat lens_mask;    // 255 where the lens sees and LK has room: where tracks may go
  cv::Mat detect_mask;  // where new corners may start (inside tau when the filter is on)
  cv::Mat prev_image;
  std::vector<cv::Mat> prev_pyramid;  // prev_image's LK pyramid, with its derivatives
  cv::Mat prev_raw;                   // the last image as received (frozen-frame check)
  double prev_mean = -1.0;
  int64_t prev_t_ns = -1;
  CameraHealth health = CameraHealth::kOk;
  bool was_ok = true;  // the last frame with an image was usable
  std::vector<uint64_t> ids;
  std::vector<Vec2> px;
  std::vector<int> length;
  std::vector<Vec2> velocity;   // [px/s], aligned with px
  std::vector<float> strength;  // CornerStrength at birth, aligned with px
  // reference_refine: each track's reference (affine: its patch and its warp into the last
  // image; translation: the reference image's full-resolution LK level and the pixel there),
  // and the frames since it was taken. A null reference is renewed in KeepTracks.
  using ReferenceImage = std::shared_ptr<const std::vector<cv::Mat>>;
  std::vector<std::shared_ptr<const ReferencePatch>> ref;
  std::vector<ReferenceImage> ref_image;
  std::vector<Vec2> ref_px;
  ReferenceImage this_image;  // translation: this frame's, for the tracks referenced in it
  std::vector<Mat2> warp;
  std::vector<int> ref_age;
  cv::Mat current;  // this frame's image (8-bit), while its stages run and the merge
  // long_baseline_lags: the tracks' ids and bearings in this camera's last frames (oldest
  // first), as many frames as the longest lag.
  struct PastFrame {
    std::unordered_map<uint64_t, Vec3> bearing;
  };
  std::deque<PastFrame> past;
  // Results of the parallel part, merged in camera order.
  std::vector<Vec2> new_corners;
  std::vector<float> new_strength;  // aligned with new_corners
  std::vector<int> finished_lengths;
  CameraFrontendDebug debug;

  // The stages.
  void ProcessImage(const cv::Mat& raw, int64_t t_ns, const std::vector<ImuSample>& imu,
                    const Vec3& bg, FeatureDetector& detector);
  bool CheckHealth(const cv::Mat& raw, const cv::Mat& image, double mean);
  std::vector<cv::Mat> BuildPyramid(const cv::Mat& image) const;
  const std::vector<cv::Mat>* PreviousForLk(double mean, std::vector<cv::Mat>* compensated);
  Candidates FollowTracks(const std::vector<cv::Mat>& prev, const std::vector<cv::Mat>& pyramid,
                          int64_t t_ns, const std::vector<ImuSample>& imu, const Vec3& bg);
  void RejectOutliers(Candidates* c, int64_t t_ns);
  void RefineAgainstReferences(const std::vector<cv::Mat>& pyramid, Candidates* c);
  void RefineTranslation(const std::vector<cv::Mat>& pyramid, Candidates* c);
  void RefineAffine(Candidates* c);
  void RejectAgainstThePast(Candidates* c, int64_t t_ns);
  void Remember();
  void Accept(Candidates* c, size_t i, const Vec2& refined, bool ok);
  // A new reference for track i (the one being kept or born) at pixel p of this frame.
  void PushReference(const Vec2& p);
  void DropReference(size_t i) {
    ref[i].reset();
    ref_image[i].reset();
  }
  void KeepTracks(const Candidates& c, int64_t t_ns);
  void EndAllTracks();
  // Removes the tracks whose id is in `end`; returns their lengths.
  std::vector<int> EndTracks(const std::unordered_set<uint64_t>& end);
  void DetectCorners(const cv::Mat& image, FeatureDetector& detector);
};

ReferenceRefine ParseReferenceRefine(const std::string& name) {
  if (name == "off") return ReferenceRefine::kOff;
  if (name == "translation") return ReferenceRefine::kTranslation;
  if (name == "affine") return ReferenceRefine::kAffine;
  throw std::invalid_argument("unknown reference_refine '" + name +
                              "' (off, translation or affine)");
}

std::string ReferenceRefineName(ReferenceRefine r) {
  switch (r) {
    case ReferenceRefine::kOff:
      return "off";
    case ReferenceRefine::kTranslation:
      return "translation";
    case ReferenceRefine::kAffine:
      return "affine";
  }
  return "?";
}

double FrontendMetrics::MeanDetectionMs() const {
  double ms = 0;
  int calls = 0;
  for (size_t i = 0; i < detection_ms_total.size(); ++i) {
    ms += detection_ms_total[i];
    calls += detection_calls[i];
  }
  return calls ? ms / calls : 0.0;
}

std::string CameraHealthName(CameraHealth h) {
  switch (h) {
    case CameraHealth::kOk:
      return "ok";
    case CameraHealth::kMissing:
      return "missing";
    case CameraHealth::kDark:
      return "dark";
    case CameraHealth::kFrozen:
      return "frozen";
    case CameraHealth::kCovered:
      return "covered";
  }
  return "?";
}

namespace {

cv::TermCriteria LkCriteria(const FrontendOptions& o) {
  return cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, o.lk_max_iterations,
                          o.lk_epsilon_px);
}

}  // namespace

double CornerStrength(const cv::Mat& gray, const cv::Point2f& p, int half) {
  const int cx = static_cast<int>(std::lround(p.x)), cy = static_cast<int>(std::lround(p.y));
  double xx = 0, xy = 0, yy = 0;
  int n = 0;
  for (int y = std::max(cy - half, 1); y <= std::min(cy + half, gray.rows - 2); ++y) {
    const uint8_t* up = gray.ptr<uint8_t>(y - 1);
    const uint8_t* row = gray.ptr<uint8_t>(y);
    const uint8_t* dn = gray.ptr<uint8_t>(y + 1);
    for (int x = std::max(cx - half, 1); x <= std::min(cx + half, gray.cols - 2); ++x) {
      const double gx = 0.5 * (row[x + 1] - row[x - 1]), gy = 0.5 * (dn[x] - up[x]);
      xx += gx * gx;
      xy += gx * gy;
      yy += gy * gy;
      ++n;
    }
  }
  if (!n) return 0.0;
  xx /= n, xy /= n, yy /= n;
  const double tr = 0.5 * (xx + yy), det = xx * yy - xy * xy;
  return tr - std::sqrt(std::max(tr * tr - det, 0.0));
}

cv::Mat ToGray8(const cv::Mat& image) {
  cv::Mat gray = image;
  if (gray.channels() == 3) cv::cvtColor(gray, gray, cv::COLOR_BGR2GRAY);
  if (gray.depth() == CV_16U) {
    double lo, hi;
    cv::minMaxLoc(gray, &lo, &hi);
    cv::Mat out;
    gray.convertTo(out, CV_8U, hi > lo ? 255.0 / (hi - lo) : 1.0,
                   hi > lo ? -lo * 255.0 / (hi - lo) : 0.0);
    return out;
  }
  return gray;
}

cv::Mat LensMask(const CameraModel& model, double max_theta_rad, int border_px) {
  const int W = model.width(), H = model.height();
  cv::Mat mask(H, W, CV_8U, cv::Scalar(0));
  for (int v = border_px; v < H - border_px; ++v)
    for (int u = border_px; u < W - border_px; ++u) {
      const auto b = model.Unproject(Vec2(u, v));
      if (b && IncidenceAngle(*b) < max_theta_rad - M_PI / 180.0) mask.at<uchar>(v, u) = 255;
    }
  return mask;
}

Frontend::Frontend(const CameraRig& rig, const FrontendOptions& options)
    : options_(options), rig_(rig), detector_(MakeFeatureDetector(options.detector)) {
  // Detect and track only inside the lens circle, and, with the normalized-plane filter
  // on, only where it would keep a feature (||p_n|| <= tau): corners found beyond would be
  // removed on their first tracked frame.
  const double max_theta = 0.5 * options_.lens_fov_deg * M_PI / 180.0;
  const double detect_theta =
      options_.normalized_plane_filter ? std::min(max_theta, std::atan(options_.tau)) : max_theta;
  for (const CameraCalibration& c : rig_.cameras) {
    auto st = std::make_unique<CameraState>();
    st->options = &options_;
    st->index = static_cast<int>(cams_.size());
    st->model = MakeCameraModel(c);
    st->T_b_c = c.T_b_c();
    st->timeshift_s = c.timeshift_cam_imu;
    st->lens_mask = LensMask(*st->model, max_theta, options_.border_px);
    st->detect_mask =
        LensMask(*st->model, std::min(detect_theta + M_PI / 180.0, max_theta), options_.border_px);
    cams_.push_back(std::move(st));
  }
  if (options_.cross_camera.enabled)
    pairs_ = FindCameraPairs(rig_, options_.lens_fov_deg, options_.cross_camera.margin_deg);
  metrics_.detection_ms_total.assign(cams_.size(), 0.0);
  metrics_.detection_calls.assign(cams_.size(), 0);
  metrics_.camera_faults.assign(cams_.size(), {});
  metrics_.camera_exclusions.assign(cams_.size(), 0);
  metrics_.exposure_compensations.assign(cams_.size(), 0);
}

Frontend::~Frontend() = default;

const CameraModel& Frontend::camera(size_t i) const { return *cams_.at(i)->model; }

void Frontend::CameraState::EndAllTracks() {
  past.clear();
  for (int l : length) finished_lengths.push_back(l);
  ids.clear();
  px.clear();
  length.clear();
  velocity.clear();
  strength.clear();
  ref.clear();
  ref_image.clear();
  ref_px.clear();
  warp.clear();
  ref_age.clear();
}

// Missing, dark, frozen or covered: false, and the camera is out of the window until it
// recovers (its tracks end).
bool Frontend::CameraState::CheckHealth(const cv::Mat& raw, const cv::Mat& image, double mean) {
  CameraHealth h = CameraHealth::kOk;
  cv::Mat thumb;
  cv::resize(image, thumb, cv::Size(40, 23), 0, 0, cv::INTER_AREA);
  cv::Scalar m, sd;
  cv::meanStdDev(thumb, m, sd);
  if (mean < options->dark_mean) {
    h = CameraHealth::kDark;
  } else if (!prev_raw.empty() && prev_raw.size() == raw.size() && prev_raw.type() == raw.type() &&
             cv::norm(prev_raw, raw, cv::NORM_INF) == 0.0) {
    h = CameraHealth::kFrozen;
  } else if (sd[0] < options->covered_contrast) {
    h = CameraHealth::kCovered;
  }
  prev_raw = raw;
  health = debug.health = h;
  if (h == CameraHealth::kOk) return true;
  EndAllTracks();
  prev_image.release();
  prev_pyramid.clear();
  prev_mean = -1.0;
  return false;
}

// The image's LK pyramid with its derivatives, built once: forward LK reads it as the target,
// the backward check as the source, and the next frame as its previous one.
std::vector<cv::Mat> Frontend::CameraState::BuildPyramid(const cv::Mat& image) const {
  std::vector<cv::Mat> pyr;
  cv::buildOpticalFlowPyramid(image, pyr, cv::Size(options->lk_window, options->lk_window),
                              options->lk_levels, true, cv::BORDER_REFLECT_101, cv::BORDER_CONSTANT,
                              false);
  return pyr;
}

// A sudden exposure change: the previous image brought to this one's brightness for LK.
const std::vector<cv::Mat>* Frontend::CameraState::PreviousForLk(
    double mean, std::vector<cv::Mat>* compensated) {
  const std::vector<cv::Mat>* prev = &prev_pyramid;
  if (!prev_image.empty() && prev_mean > 0 && mean > 0) {
    const double r = mean / prev_mean;
    if (r > options->exposure_jump_ratio || r < 1.0 / options->exposure_jump_ratio) {
      cv::Mat scaled;
      prev_image.convertTo(scaled, CV_8U, r);
      *compensated = BuildPyramid(scaled);
      prev = compensated;
      debug.exposure_compensated = true;
    }
  }
  prev_mean = mean;
  return prev;
}

// IMU-aided pyramidal LK from the previous frame, with the forward-backward check; tracks
// that leave the lens are lost.
Frontend::CameraState::Candidates Frontend::CameraState::FollowTracks(
    const std::vector<cv::Mat>& prev, const std::vector<cv::Mat>& pyramid, int64_t t_ns,
    const std::vector<ImuSample>& imu, const Vec3& bg) {
  const FrontendOptions& o = *options;
  const cv::Size win(o.lk_window, o.lk_window);
  const int64_t shift = static_cast<int64_t>(std::llround(timeshift_s * 1e9));
  const Mat3 R_bk_bk1 = IntegrateGyro(imu, prev_t_ns + shift, t_ns + shift, bg);
  const Mat3 R_ck_ck1 = CameraRotation(R_bk_bk1, T_b_c);
  Candidates c;
  c.predicted = o.imu_prediction ? PredictPixels(*model, px, R_ck_ck1) : px;
  std::vector<cv::Point2f> p0, back;
  for (size_t i = 0; i < px.size(); ++i) {
    p0.emplace_back(px[i].x(), px[i].y());
    c.p1.emplace_back(c.predicted[i].x(), c.predicted[i].y());
  }
  std::vector<uchar> status, status_back;
  std::vector<float> err;
  const cv::TermCriteria crit = LkCriteria(o);
  cv::calcOpticalFlowPyrLK(prev, pyramid, p0, c.p1, status, err, win, o.lk_levels, crit,
                           cv::OPTFLOW_USE_INITIAL_FLOW);
  if (o.forward_backward) {
    back = p0;
    cv::calcOpticalFlowPyrLK(pyramid, prev, c.p1, back, status_back, err, win, o.lk_levels, crit,
                             cv::OPTFLOW_USE_INITIAL_FLOW);
  }
  c.alive.assign(p0.size(), 0);
  for (size_t i = 0; i < p0.size(); ++i) {
    const int u = static_cast<int>(std::lround(c.p1[i].x)),
              v = static_cast<int>(std::lround(c.p1[i].y));
    const bool inside =
        u >= 0 && v >= 0 && u < lens_mask.cols && v < lens_mask.rows && lens_mask.at<uchar>(v, u);
    if (!status[i] || !inside) {
      ++debug.lost_klt;
    } else if (o.forward_backward &&
               (!status_back[i] || cv::norm(back[i] - p0[i]) > o.fb_threshold_px)) {
      ++debug.rejected_fb;
    } else {
      c.alive[i] = 1;
    }
  }
  return c;
}

// The normalized-plane filter (||p_n|| <= tau), then RANSAC on the bearings' motion.
void Frontend::CameraState::RejectOutliers(Candidates* c, int64_t t_ns) {
  std::vector<size_t> in;
  std::vector<Vec3> f0, f1;
  for (size_t i = 0; i < c->p1.size(); ++i) {
    if (!c->alive[i]) continue;
    const auto b0 = model->Unproject(px[i]);
    const auto b1 = model->Unproject(Vec2(c->p1[i].x, c->p1[i].y));
    if (!b0 || !b1) {
      ++debug.lost_klt;
      c->alive[i] = 0;
      continue;
    }
    if (options->normalized_plane_filter && NormalizedPlaneRadius(*b1) > options->tau) {
      ++debug.rejected_tau;
      c->alive[i] = 0;
      continue;
    }
    in.push_back(i);
    f0.push_back(*b0);
    f1.push_back(*b1);
  }
  if (!options->ransac) return;
  const std::vector<uint8_t> keep = BearingRansac(f0, f1, options->ransac_options, t_ns + index);
  for (size_t k = 0; k < in.size(); ++k) {
    if (keep[k]) continue;
    ++debug.rejected_ransac;
    c->alive[in[k]] = 0;
  }
}

// long_baseline_lags: RANSAC between each track's bearing now and L frames ago.
void Frontend::CameraState::RejectAgainstThePast(Candidates* c, int64_t t_ns) {
  for (int lag : options->long_baseline_lags) {
    if (lag < 1 || static_cast<size_t>(lag) > past.size()) continue;
    const PastFrame& then = past[past.size() - lag];
    std::vector<size_t> in;
    std::vector<Vec3> f0, f1;
    for (size_t i = 0; i < c->p1.size(); ++i) {
      if (!c->alive[i]) continue;
      const auto it = then.bearing.find(ids[i]);
      if (it == then.bearing.end()) continue;
      const auto b1 = model->Unproject(Vec2(c->p1[i].x, c->p1[i].y));
      if (!b1) continue;
      in.push_back(i);
      f0.push_back(it->second);
      f1.push_back(*b1);
    }
    RansacOptions ro = options->ransac_options;
    ro.threshold_rad = options->long_baseline_threshold_rad;
    const std::vector<uint8_t> keep =
        BearingRansac(f0, f1, ro, static_cast<uint64_t>(t_ns) + 16 * lag + index);
    for (size_t k = 0; k < in.size(); ++k) {
      if (keep[k]) continue;
      ++debug.rejected_long_baseline;
      if (options->long_baseline_split) {
        c->split.resize(c->p1.size(), 0);
        c->split[in[k]] = 1;
      } else {
        c->alive[in[k]] = 0;
      }
    }
  }
}

// This frame's tracks, for the long-baseline test of the frames to come.
void Frontend::CameraState::Remember() {
  if (options->long_baseline_lags.empty()) return;
  size_t keep = 0;
  for (int lag : options->long_baseline_lags) keep = std::max<size_t>(keep, std::max(lag, 0));
  PastFrame f;
  for (size_t i = 0; i < px.size(); ++i)
    if (const auto b = model->Unproject(px[i])) f.bearing.emplace(ids[i], *b);
  past.push_back(std::move(f));
  while (past.size() > keep) past.pop_front();
}

void Frontend::CameraState::PushReference(const Vec2& p) {
  const bool affine = options->reference_refine == ReferenceRefine::kAffine;
  ref.push_back(affine ? CutReferencePatch(current, p, options->reference_window / 2) : nullptr);
  ref_image.push_back(affine ? nullptr : this_image);
  ref_px.push_back(p);
  warp.push_back(Mat2::Identity());
  ref_age.push_back(0);
}

// reference_refine: each surviving track refined against its reference (see FrontendOptions).
void Frontend::CameraState::RefineAgainstReferences(const std::vector<cv::Mat>& pyramid,
                                                    Candidates* c) {
  for (size_t i = 0; i < c->p1.size(); ++i) {
    if (!c->alive[i]) continue;
    if (++ref_age[i] > options->reference_max_age) DropReference(i);
  }
  if (options->reference_refine == ReferenceRefine::kAffine) {
    RefineAffine(c);
  } else {
    RefineTranslation(pyramid, c);
  }
}

// The outcome of one track's refinement: its refined pixel, or a renewed reference (or its
// end, with reference_drop) when the refinement failed, left the lens or moved it too far.
void Frontend::CameraState::Accept(Candidates* c, size_t i, const Vec2& refined, bool ok) {
  const int u = static_cast<int>(std::lround(refined.x())),
            v = static_cast<int>(std::lround(refined.y()));
  const bool inside =
      u >= 0 && v >= 0 && u < lens_mask.cols && v < lens_mask.rows && lens_mask.at<uchar>(v, u);
  const Vec2 p1(c->p1[i].x, c->p1[i].y);
  if (ok && inside && (refined - p1).norm() <= options->reference_max_shift_px) {
    c->p1[i] = cv::Point2f(static_cast<float>(refined.x()), static_cast<float>(refined.y()));
    ++debug.refined;
  } else if (options->reference_drop) {
    c->alive[i] = 0;
    ++debug.rejected_reference;
  } else {
    DropReference(i);
  }
}

// Tracks sharing a reference image in one LK call, from their reference pixels.
void Frontend::CameraState::RefineTranslation(const std::vector<cv::Mat>& pyramid, Candidates* c) {
  std::map<const std::vector<cv::Mat>*, std::vector<size_t>> by_image;
  for (size_t i = 0; i < c->p1.size(); ++i)
    if (c->alive[i] && ref_image[i]) by_image[ref_image[i].get()].push_back(i);
  const int w =
      options->reference_lk_window > 0 ? options->reference_lk_window : options->lk_window;
  const cv::Size win(w, w);
  const cv::TermCriteria crit = LkCriteria(*options);
  for (const auto& [image, members] : by_image) {
    std::vector<cv::Point2f> from, to;
    for (size_t i : members) {
      from.emplace_back(ref_px[i].x(), ref_px[i].y());
      to.push_back(c->p1[i]);
    }
    std::vector<uchar> status;
    std::vector<float> err;
    cv::calcOpticalFlowPyrLK(*image, pyramid, from, to, status, err, win, 0, crit,
                             cv::OPTFLOW_USE_INITIAL_FLOW);
    for (size_t k = 0; k < members.size(); ++k)
      Accept(c, members[k], Vec2(to[k].x, to[k].y), status[k] != 0);
  }
}

void Frontend::CameraState::RefineAffine(Candidates* c) {
  for (size_t i = 0; i < c->p1.size(); ++i) {
    if (!c->alive[i] || !ref[i]) continue;
    const AffineFit fit = FitAffine(*ref[i], current, Vec2(c->p1[i].x, c->p1[i].y), warp[i]);
    const bool ok = fit.converged && fit.zncc >= options->reference_min_zncc;
    if (ok) warp[i] = fit.A;
    Accept(c, i, fit.px, ok);
  }
}

// The surviving tracks move to their new pixels; the others end.
void Frontend::CameraState::KeepTracks(const Candidates& c, int64_t t_ns) {
  const double dt = (t_ns - prev_t_ns) * 1e-9;
  const bool refine = options->reference_refine != ReferenceRefine::kOff;
  std::vector<uint64_t> n_ids;
  std::vector<Vec2> n_px, n_velocity;
  std::vector<int> n_length;
  std::vector<float> n_strength;
  // The references of the kept tracks: moved aside, and the kept or renewed ones pushed back.
  auto o_ref = std::move(ref);
  auto o_ref_image = std::move(ref_image);
  auto o_ref_px = std::move(ref_px);
  auto o_warp = std::move(warp);
  auto o_ref_age = std::move(ref_age);
  ref.clear();
  ref_image.clear();
  ref_px.clear();
  warp.clear();
  ref_age.clear();
  for (size_t i = 0; i < px.size(); ++i) {
    if (!c.alive[i]) {
      finished_lengths.push_back(length[i]);
      continue;
    }
    const Vec2 q(c.p1[i].x, c.p1[i].y);
    const bool aged = options->split_age > 0 && length[i] + 1 > options->split_age;
    if ((i < c.split.size() && c.split[i]) || aged) {  // ends here, starts again as a new corner
      finished_lengths.push_back(length[i]);
      new_corners.push_back(q);
      new_strength.push_back(strength[i]);
      continue;
    }
    n_ids.push_back(ids[i]);
    n_px.push_back(q);
    n_length.push_back(length[i] + 1);
    n_strength.push_back(strength[i]);
    n_velocity.push_back(dt > 0 ? Vec2((q - px[i]) / dt) : Vec2::Zero());
    debug.tracked.push_back(q);
    debug.predicted.push_back(c.predicted[i]);
    if (!refine) continue;
    if (o_ref[i] || o_ref_image[i]) {
      ref.push_back(o_ref[i]);
      ref_image.push_back(o_ref_image[i]);
      ref_px.push_back(o_ref_px[i]);
      warp.push_back(o_warp[i]);
      ref_age.push_back(o_ref_age[i]);
    } else {
      PushReference(q);
      ++debug.rereferenced;
    }
  }
  ids = std::move(n_ids);
  px = std::move(n_px);
  length = std::move(n_length);
  velocity = std::move(n_velocity);
  strength = std::move(n_strength);
}

std::vector<int> Frontend::CameraState::EndTracks(const std::unordered_set<uint64_t>& end) {
  std::vector<int> ended;
  const bool refs = options->reference_refine != ReferenceRefine::kOff;
  size_t k = 0;
  for (size_t i = 0; i < ids.size(); ++i) {
    if (end.count(ids[i])) {
      ended.push_back(length[i]);
      continue;
    }
    if (k != i) {
      ids[k] = ids[i];
      px[k] = px[i];
      length[k] = length[i];
      velocity[k] = velocity[i];
      strength[k] = strength[i];
      if (refs) {
        ref[k] = std::move(ref[i]);
        ref_image[k] = std::move(ref_image[i]);
        ref_px[k] = ref_px[i];
        warp[k] = warp[i];
        ref_age[k] = ref_age[i];
      }
    }
    ++k;
  }
  ids.resize(k);
  px.resize(k);
  length.resize(k);
  velocity.resize(k);
  strength.resize(k);
  if (refs) {
    ref.resize(k);
    ref_image.resize(k);
    ref_px.resize(k);
    warp.resize(k);
    ref_age.resize(k);
  }
  return ended;
}

// New corners where tracks are missing.
void Frontend::CameraState::DetectCorners(const cv::Mat& image, FeatureDetector& detector) {
  // Split tracks (long_baseline_split) are already among this frame's new corners.
  const int wanted =
      options->max_features - static_cast<int>(px.size()) - static_cast<int>(new_corners.size());
  if (wanted <= 0) return;
  cv::Mat mask = detect_mask.clone();
  std::vector<cv::Point2f> corners, existing;
  for (const std::vector<Vec2>* set : {&px, &new_corners})
    for (const Vec2& p : *set) {
      cv::circle(mask, cv::Point(static_cast<int>(p.x()), static_cast<int>(p.y())),
                 static_cast<int>(options->mask_radius), cv::Scalar(0), -1);
      existing.emplace_back(p.x(), p.y());
    }
  const auto t0 = std::chrono::steady_clock::now();
  detector.Detect(image, mask, existing, options->max_features, &corners);
  debug.detection_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  for (const auto& p : corners) {
    new_corners.emplace_back(p.x, p.y);
    new_strength.push_back(static_cast<float>(CornerStrength(image, p, options->lk_window / 2)));
  }
  debug.detected = new_corners;
}

// One camera's frame through the stages.
void Frontend::CameraState::ProcessImage(const cv::Mat& raw, int64_t t_ns,
                                         const std::vector<ImuSample>& imu, const Vec3& bg,
                                         FeatureDetector& detector) {
  new_corners.clear();
  new_strength.clear();
  finished_lengths.clear();
  debug = CameraFrontendDebug();
  if (raw.empty()) {  // no image: tracks wait
    health = debug.health = CameraHealth::kMissing;
    return;
  }
  const cv::Mat image = ToGray8(raw);
  current = image;
  if (image.cols != lens_mask.cols || image.rows != lens_mask.rows) {
    health = debug.health = CameraHealth::kMissing;
    return;
  }
  const double mean = cv::mean(image, lens_mask)[0];
  if (options->health_checks && !CheckHealth(raw, image, mean)) return;
  std::vector<cv::Mat> pyramid = BuildPyramid(image);
  if (options->reference_refine == ReferenceRefine::kTranslation)
    this_image = std::make_shared<const std::vector<cv::Mat>>(
        std::vector<cv::Mat>{pyramid[0], pyramid[1]});  // level 0 and its derivatives
  std::vector<cv::Mat> compensated;
  const std::vector<cv::Mat>* prev = PreviousForLk(mean, &compensated);
  if (!prev_image.empty() && !prev_pyramid.empty() && !px.empty()) {
    Candidates c = FollowTracks(*prev, pyramid, t_ns, imu, bg);
    RejectOutliers(&c, t_ns);
    if (options->reference_refine != ReferenceRefine::kOff) RefineAgainstReferences(pyramid, &c);
    RejectAgainstThePast(&c, t_ns);
    KeepTracks(c, t_ns);
    Remember();
  } else {
    EndAllTracks();
  }
  DetectCorners(image, detector);
  prev_image = image;
  prev_pyramid = std::move(pyramid);
  prev_t_ns = t_ns;
}

void Frontend::EndTracks(const std::vector<uint64_t>& ids) {
  if (ids.empty()) return;
  const std::unordered_set<uint64_t> end(ids.begin(), ids.end());
  for (auto& cam : cams_) {
    for (int l : cam->EndTracks(end)) {
      ++metrics_.tracked_features;  // an ended track was followed over two frames at least
      metrics_.tracked_frames_sum += l;
    }
  }
}

FeatureFrame Frontend::Process(const FrameBundle& frame, const std::vector<ImuSample>& imu,
                               const Vec3& bg) {
  FeatureFrame out;
  out.t_ns = frame.t_ns;
  out.cameras.resize(cams_.size());
  if (first_t_ns_ < 0) first_t_ns_ = frame.t_ns;
  last_t_ns_ = frame.t_ns;
  static const cv::Mat kNoImage;
  auto process_camera = [&](size_t c) {
    cams_[c]->ProcessImage(c < frame.images.size() ? frame.images[c] : kNoImage, frame.t_ns, imu,
                           bg, *detector_);
  };
  if (options_.parallel) {
    tbb::parallel_for(size_t(0), cams_.size(), process_camera);
  } else {
    for (size_t c = 0; c < cams_.size(); ++c) process_camera(c);
  }

  // Sequential merge: ids in camera order, metrics, observations.
  ++metrics_.frames;
  for (size_t c = 0; c < cams_.size(); ++c) {
    CameraState& st = *cams_[c];
    if (st.debug.health != CameraHealth::kOk) {
      ++metrics_.camera_faults[c][CameraHealthName(st.debug.health)];
      if (st.debug.health != CameraHealth::kMissing && st.was_ok) ++metrics_.camera_exclusions[c];
    }
    if (st.debug.exposure_compensated) ++metrics_.exposure_compensations[c];
    if (st.debug.health != CameraHealth::kMissing) st.was_ok = st.debug.health == CameraHealth::kOk;
    for (int l : st.finished_lengths) {
      if (l >= 2) {
        ++metrics_.tracked_features;
        metrics_.tracked_frames_sum += l;
      } else {
        ++metrics_.untracked;
      }
    }
    if (!st.debug.detected.empty() || st.debug.detection_ms > 0) {
      metrics_.detection_ms_total[c] += st.debug.detection_ms;
      ++metrics_.detection_calls[c];
    }
    for (size_t k = 0; k < st.new_corners.size(); ++k) {
      const Vec2& p = st.new_corners[k];
      st.ids.push_back(next_id_++);
      st.px.push_back(p);
      st.length.push_back(1);
      st.velocity.push_back(Vec2::Zero());
      st.strength.push_back(st.new_strength[k]);
      if (options_.reference_refine != ReferenceRefine::kOff) st.PushReference(p);
      ++metrics_.detected;
    }
    if (st.debug.health != CameraHealth::kOk) {  // nothing from this camera this frame
      out.cameras[c] = st.debug;
      continue;
    }
    for (size_t i = 0; i < st.px.size(); ++i) {
      FeatureObservation o;
      o.id = st.ids[i];
      o.camera = static_cast<int>(c);
      o.px = st.px[i];
      const auto b = st.model->Unproject(o.px);
      o.bearing = b ? *b : Vec3::UnitZ();
      o.track_length = st.length[i];
      o.velocity = st.velocity[i];
      o.corner_strength = st.strength[i];
      out.features.push_back(o);
    }
    out.cameras[c] = st.debug;
  }
  if (!pairs_.empty()) MatchAcrossCameras(&out);
  return out;
}

void Frontend::MatchAcrossCameras(FeatureFrame* out) {
  // Half-resolution images for the epipolar search, once per camera.
  std::vector<cv::Mat> half(cams_.size());
  auto halve = [&](size_t c) {
    if (cams_[c]->debug.health == CameraHealth::kOk) cv::pyrDown(cams_[c]->current, half[c]);
  };
  if (options_.parallel) {
    tbb::parallel_for(size_t(0), cams_.size(), halve);
  } else {
    for (size_t c = 0; c < cams_.size(); ++c) halve(c);
  }
  std::vector<std::vector<CrossObservation>> found(pairs_.size());
  out->pairs.assign(pairs_.size(), {});
  cross_prior_.resize(pairs_.size());
  auto match_pair = [&](size_t k) {
    const CameraPair& pair = pairs_[k];
    CrossPairDebug& dbg = out->pairs[k];
    dbg.a = pair.a;
    dbg.b = pair.b;
    const CameraState& a = *cams_[pair.a];
    const CameraState& b = *cams_[pair.b];
    // The prior ranges (only with prior_window on): rebuilt below from this frame's matches
    // and the tracks not tried.
    const bool use_prior = options_.cross_camera.prior_window > 1.0;
    std::unordered_map<uint64_t, double> last;
    last.swap(cross_prior_[k]);
    if (a.debug.health != CameraHealth::kOk || b.debug.health != CameraHealth::kOk) return;
    // Longest tracks first: their landmarks live longest in the window.
    std::vector<size_t> order(a.px.size());
    for (size_t i = 0; i < order.size(); ++i) order[i] = i;
    std::stable_sort(order.begin(), order.end(),
                     [&](size_t i, size_t j) { return a.length[i] > a.length[j]; });
    const int cap = options_.cross_camera.max_per_pair;
    const int every = std::max(1, options_.cross_camera.every_frames);
    std::unordered_map<uint64_t, double>& prior = cross_prior_[k];
    for (size_t i : order) {
      const auto it = use_prior ? last.find(a.ids[i]) : last.end();
      const double prior_range = it != last.end() ? it->second : 0.0;
      if ((cap > 0 && dbg.matched >= cap) || (a.length[i] - 1) % every != 0) {
        if (prior_range > 0.0) prior[a.ids[i]] = prior_range;
        continue;
      }
      const CrossMatch m = MatchAcross(
          pair, *a.model, *b.model, a.current, b.current, a.px[i], a.velocity[i], a.timeshift_s,
          b.timeshift_s, options_.cross_camera, half[pair.a], half[pair.b], prior_range);
      if (m.why == "outside") continue;
      ++dbg.tried;
      if (!m.ok) {
        ++dbg.rejected[m.why];
        continue;
      }
      ++dbg.matched;
      if (use_prior) prior[a.ids[i]] = m.range_a;
      CrossObservation o;
      o.id = a.ids[i];
      o.camera = pair.b;
      o.px = m.px_b;
      o.bearing = m.bearing_b;
      o.velocity = m.velocity_b;
      o.range = m.range_a;
      found[k].push_back(o);
    }
  };
  if (options_.parallel) {
    tbb::parallel_for(size_t(0), pairs_.size(), match_pair);
  } else {
    for (size_t k = 0; k < pairs_.size(); ++k) match_pair(k);
  }
  for (size_t k = 0; k < pairs_.size(); ++k) {
    out->cross.insert(out->cross.end(), found[k].begin(), found[k].end());
    auto& counts = metrics_.cross_pairs[{pairs_[k].a, pairs_[k].b}];
    counts.first += out->pairs[k].tried;
    counts.second += out->pairs[k].matched;
  }
}

FrontendMetrics Frontend::Metrics() const {
  FrontendMetrics m = metrics_;
  for (const auto& st : cams_) {
    for (int l : st->length) {
      if (l >= 2) {
        ++m.tracked_features;
        m.tracked_frames_sum += l;
      } else {
        ++m.untracked;
      }
    }
  }
  m.duration_s = first_t_ns_ >= 0 ? (last_t_ns_ - first_t_ns_) * 1e-9 : 0.0;
  return m;
}

}  // namespace mfvins
