#include "mfvins/loop/loop_closure.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <map>
#include <opengv/absolute_pose/CentralAbsoluteAdapter.hpp>
#include <opengv/absolute_pose/methods.hpp>
#include <opengv/sac/Ransac.hpp>
#include <opengv/sac_problems/absolute_pose/AbsolutePoseSacProblem.hpp>
#include <stdexcept>

namespace mfvins {
namespace {

double MsSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

double WrapDeg(double rad) { return std::atan2(std::sin(rad), std::cos(rad)) * 180.0 / M_PI; }

// Angle between the gravity-relative tilts (roll and pitch) of two rotations [deg].
double TiltDifferenceDeg(const Mat3& a, const Mat3& b) {
  const Vec3 za = a.transpose() * Vec3::UnitZ(), zb = b.transpose() * Vec3::UnitZ();
  return std::acos(std::clamp(za.dot(zb), -1.0, 1.0)) * 180.0 / M_PI;
}

}  // namespace

struct LoopClosure::Keyframe {
  int64_t t_ns = 0;
  SE3 T_w_b;  // odometry
  int segment = 0;
  int node = -1;
  std::vector<Descriptor> desc;  // tracked features first, then FAST corners
  std::vector<Vec3> bearing;
  BowVector bow;
};

LoopClosure::LoopClosure(const CameraCalibration& camera, const LoopOptions& options,
                         const std::string& root)
    : options_(options),
      model_(MakeCameraModel(camera, "loop camera " + camera.label)),
      T_b_c_(camera.T_b_c()),
      focal_(camera.intrinsics.empty() ? 196.0 : camera.intrinsics[0]),
      graph_(options.pose_graph) {
  std::filesystem::path vp(options.vocabulary);
  if (vp.is_relative()) vp = std::filesystem::path(root) / vp;
  vocabulary_ = Vocabulary::Load(vp.string());
  DetectorOptions d;
  d.type = DetectorType::kGridFast;
  d.fast_threshold = options.fast_threshold;
  detector_ = MakeFeatureDetector(d);
  if (options_.threaded) worker_ = std::thread([this] { Worker(); });
}

LoopClosure::~LoopClosure() {
  {
    std::lock_guard<std::mutex> lock(queue_mutex_);
    stop_ = true;
  }
  cv_.notify_all();
  if (worker_.joinable()) worker_.join();
}

void LoopClosure::AddKeyframe(const WindowKeyframe& kf, const cv::Mat& image, int camera_index) {
  if (!options_.threaded) {
    Process(kf, image, camera_index);
    return;
  }
  {
    std::lock_guard<std::mutex> lock(queue_mutex_);
    queue_.emplace_back(kf, image.clone(), camera_index);
  }
  cv_.notify_one();
}

void LoopClosure::Worker() {
  for (;;) {
    std::tuple<WindowKeyframe, cv::Mat, int> job;
    {
      std::unique_lock<std::mutex> lock(queue_mutex_);
      cv_.wait(lock, [this] { return stop_ || !queue_.empty(); });
      if (queue_.empty()) return;  // stop_ and nothing left
      job = std::move(queue_.front());
      queue_.pop_front();
      ++busy_;
    }
    Process(std::get<0>(job), std::get<1>(job), std::get<2>(job));
    {
      std::lock_guard<std::mutex> lock(queue_mutex_);
      --busy_;
    }
    cv_.notify_all();
  }
}

void LoopClosure::Finish() {
  if (worker_.joinable()) {
    {
      std::lock_guard<std::mutex> lock(queue_mutex_);
      stop_ = true;
    }
    cv_.notify_all();
    worker_.join();  // the worker drains the queue before it returns
  }
  if (graph_.loops() > 0 && !keyframes_.empty()) {
    const double ms = graph_.Optimize();
    std::lock_guard<std::mutex> lock(mutex_);
    ++stats_.pose_graph_runs;
    stats_.pose_graph_ms += ms;
    correction_ = graph_.Correction(keyframes_.back()->node);
  }
}

void LoopClosure::Process(const WindowKeyframe& wk, const cv::Mat& image, int camera_index) {
  if (image.empty()) return;
  auto t0 = std::chrono::steady_clock::now();
  auto kf = std::make_unique<Keyframe>();
  kf->t_ns = wk.t_ns;
  kf->T_w_b = wk.T_w_b;
  kf->segment = wk.segment;
  const cv::Mat prepared = brief_.Prepare(image);
  // The tracked features with a world point: the query side of verification.
  std::vector<Vec2> tracked_px;
  std::vector<Vec3> tracked_w;
  for (const KeyframePoint& p : wk.points) {
    if (p.camera != camera_index) continue;
    tracked_px.push_back(p.px);
    tracked_w.push_back(p.p_w);
  }
  std::vector<bool> valid;
  const std::vector<Descriptor> tracked_desc = brief_.Describe(prepared, tracked_px, &valid);
  std::vector<Descriptor> query_desc;
  std::vector<Vec3> query_w;
  std::vector<cv::Point2f> existing;
  for (size_t i = 0; i < tracked_px.size(); ++i) {
    existing.emplace_back(static_cast<float>(tracked_px[i].x()),
                          static_cast<float>(tracked_px[i].y()));
    if (!valid[i]) continue;
    const auto f = model_->Unproject(tracked_px[i]);
    if (!f) continue;
    query_desc.push_back(tracked_desc[i]);
    query_w.push_back(tracked_w[i]);
    kf->desc.push_back(tracked_desc[i]);
    kf->bearing.push_back(f->normalized());
  }
  // FAST corners over the image: the database side.
  cv::Mat gray = image;
  if (gray.depth() == CV_16U) gray.convertTo(gray, CV_8U, 1.0 / 256.0);
  std::vector<cv::Point2f> corners;
  detector_->Detect(gray, cv::Mat(), existing, options_.corners + static_cast<int>(existing.size()),
                    &corners);
  std::vector<Vec2> corner_px;
  for (const auto& c : corners) corner_px.emplace_back(c.x, c.y);
  const std::vector<Descriptor> corner_desc = brief_.Describe(prepared, corner_px, &valid);
  for (size_t i = 0; i < corner_px.size(); ++i) {
    if (!valid[i]) continue;
    const auto f = model_->Unproject(corner_px[i]);
    if (!f) continue;
    kf->desc.push_back(corner_desc[i]);
    kf->bearing.push_back(f->normalized());
  }
  kf->bow = vocabulary_.Transform(kf->desc);
  const double describe_ms = MsSince(t0);

  // Into the pose graph, moved by the current correction (a new segment starts uncorrected).
  SE3 correction;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (!keyframes_.empty() && keyframes_.back()->segment != kf->segment) correction_ = SE3();
    correction = correction_;
  }
  kf->node = graph_.AddNode(kf->t_ns, kf->T_w_b, kf->segment, correction * kf->T_w_b);

  // Candidates: L1 scores over the inverted index, normalized by the previous keyframe's.
  t0 = std::chrono::steady_clock::now();
  std::vector<std::pair<double, int>> ranked;
  const int64_t latest_ns = kf->t_ns - static_cast<int64_t>(options_.min_age_s * 1e9);
  const bool queried = !keyframes_.empty() && !kf->bow.empty();
  if (queried) {
    const double s_prev = BowScore(kf->bow, keyframes_.back()->bow);
    std::map<int, double> score;
    for (const auto& [w, x] : kf->bow) {
      if (w >= inverted_.size()) continue;
      for (const auto& [k, y] : inverted_[w])
        if (keyframes_[k]->t_ns <= latest_ns) score[k] += std::min(x, y);
    }
    if (s_prev > 0.005) {
      for (const auto& [k, s] : score)
        if (s / s_prev >= options_.min_normalized_score) ranked.emplace_back(s, k);
    }
    std::sort(ranked.rbegin(), ranked.rend());
    if (static_cast<int>(ranked.size()) > options_.candidates) ranked.resize(options_.candidates);
  }
  // Temporal consistency with the previous queries.
  std::vector<int> now;
  for (const auto& r : ranked) now.push_back(r.second);
  bool near_previous = false;
  for (int a : now)
    for (int b : last_candidates_) near_previous |= std::abs(a - b) <= options_.consistency_window;
  consistent_ = now.empty() ? 0 : (near_previous ? consistent_ + 1 : 1);
  last_candidates_ = now;
  const double query_ms = MsSince(t0);

  t0 = std::chrono::steady_clock::now();
  std::vector<LoopCandidateLog> logs;
  bool accepted = false;
  if (consistent_ >= options_.consistency &&
      query_desc.size() >= static_cast<size_t>(options_.min_inliers)) {
    Keyframe query = *kf;  // with its 3-D points for verification
    query.desc = query_desc;
    query.bearing.clear();
    for (const Vec3& p : query_w) query.bearing.push_back(p);  // world points ride along
    for (const auto& [s, k] : ranked) {
      LoopCandidateLog log;
      log.query_ns = kf->t_ns;
      log.match_ns = keyframes_[k]->t_ns;
      log.score = s;
      SE3 T_m_q;
      if (Verify(query, *keyframes_[k], &T_m_q, &log)) {
        graph_.AddLoop(keyframes_[k]->node, kf->node, T_m_q);
        log.T_match_query = T_m_q;
        log.accepted = accepted = true;
      }
      logs.push_back(log);
      if (accepted) break;
    }
  }
  const double verify_ms = MsSince(t0);
  double pgo_ms = 0.0;
  SE3 new_correction = correction;
  if (accepted) {
    pgo_ms = graph_.Optimize();
    new_correction = graph_.Correction(kf->node);
  }
  // Into the database.
  const int index = static_cast<int>(keyframes_.size());
  for (const auto& [w, x] : kf->bow) {
    if (w >= inverted_.size()) inverted_.resize(w + 1);
    inverted_[w].emplace_back(index, x);
  }
  keyframes_.push_back(std::move(kf));

  std::lock_guard<std::mutex> lock(mutex_);
  correction_ = new_correction;
  ++stats_.keyframes;
  stats_.queries += queried;
  stats_.candidates += static_cast<int>(ranked.size());
  stats_.verified += static_cast<int>(logs.size());
  stats_.accepted += accepted;
  stats_.pose_graph_runs += accepted;
  stats_.describe_ms += describe_ms;
  stats_.query_ms += query_ms;
  stats_.verify_ms += verify_ms;
  stats_.pose_graph_ms += pgo_ms;
  log_.insert(log_.end(), logs.begin(), logs.end());
}

// `query.bearing` holds the query's world points here (see Process).
bool LoopClosure::Verify(const Keyframe& query, const Keyframe& match, SE3* T_m_q,
                         LoopCandidateLog* log) const {
  opengv::bearingVectors_t f;
  opengv::points_t P;
  for (size_t i = 0; i < query.desc.size(); ++i) {
    int best = 257, second = 257, arg = -1;
    for (size_t j = 0; j < match.desc.size(); ++j) {
      const int h = Hamming(query.desc[i], match.desc[j]);
      if (h < best) {
        second = best;
        best = h;
        arg = static_cast<int>(j);
      } else if (h < second) {
        second = h;
      }
    }
    if (arg < 0 || best > options_.max_hamming || best > options_.ratio * second) continue;
    f.push_back(match.bearing[arg]);
    P.push_back(query.bearing[i]);
  }
  log->matches = static_cast<int>(f.size());
  if (log->matches < options_.min_inliers) {
    log->why = "too few descriptor matches";
    return false;
  }
  opengv::absolute_pose::CentralAbsoluteAdapter adapter(f, P);
  using Problem = opengv::sac_problems::absolute_pose::AbsolutePoseSacProblem;
  opengv::sac::Ransac<Problem> ransac;
  ransac.sac_model_ = std::make_shared<Problem>(adapter, Problem::KNEIP, false);
  ransac.threshold_ = 1.0 - std::cos(options_.ransac_px / focal_);
  ransac.max_iterations_ = 300;
  if (!ransac.computeModel()) {
    log->why = "RANSAC found no pose";
    return false;
  }
  adapter.sett(ransac.model_coefficients_.col(3));
  adapter.setR(ransac.model_coefficients_.block<3, 3>(0, 0));
  const opengv::transformation_t T =
      opengv::absolute_pose::optimize_nonlinear(adapter, ransac.inliers_);
  // Count the inliers of the refined pose.
  const SE3 T_w_c(Mat3(T.block<3, 3>(0, 0)), Vec3(T.col(3)));
  const SE3 T_c_w = T_w_c.Inverse();
  const double cos_thr = std::cos(options_.ransac_px / focal_);
  int inliers = 0;
  for (size_t i = 0; i < f.size(); ++i) {
    const Vec3 p = T_c_w * P[i];
    if (p.norm() > 0 && p.normalized().dot(f[i]) >= cos_thr) ++inliers;
  }
  log->inliers = inliers;
  if (inliers < options_.min_inliers) {
    log->why = "too few RANSAC inliers";
    return false;
  }
  const SE3 T_w_m = T_w_c * T_b_c_.Inverse();  // the match's body, in the query's odometry frame
  if (TiltDifferenceDeg(T_w_m.R(), match.T_w_b.R()) > options_.max_roll_pitch_deg) {
    log->why = "roll/pitch disagree with the odometry";
    return false;
  }
  *T_m_q = T_w_m.Inverse() * query.T_w_b;
  if (T_m_q->translation().norm() > options_.max_distance_m) {
    log->why = "keyframes too far apart";
    return false;
  }
  if (match.segment == query.segment) {
    const double dyaw = std::abs(WrapDeg(YawOf(T_w_m.R()) - YawOf(match.T_w_b.R())));
    const double dp = (T_w_m.translation() - match.T_w_b.translation()).norm();
    if (dyaw > options_.max_drift_yaw_deg || dp > options_.max_drift_m) {
      log->why = "drift beyond bounds";
      return false;
    }
  }
  return true;
}

SE3 LoopClosure::Correction() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return correction_;
}

std::vector<StampedPose> LoopClosure::Keyframes() const {
  std::vector<StampedPose> out;
  for (const auto& kf : keyframes_) out.push_back({kf->t_ns * 1e-9, graph_.Pose(kf->node)});
  return out;
}

std::vector<StampedPose> LoopClosure::CorrectTrajectory(const std::vector<StampedPose>& odo) const {
  std::vector<StampedPose> out;
  out.reserve(odo.size());
  for (const StampedPose& p : odo) {
    SE3 c;
    if (!keyframes_.empty()) {
      const int64_t t_ns = std::llround(p.t * 1e9);
      auto it = std::upper_bound(
          keyframes_.begin(), keyframes_.end(), t_ns,
          [](int64_t t, const std::unique_ptr<Keyframe>& k) { return t < k->t_ns; });
      const Keyframe& k = it == keyframes_.begin() ? **it : **(it - 1);
      c = graph_.Correction(k.node);
    }
    out.push_back({p.t, c * p.T_w_b});
  }
  return out;
}

LoopStats LoopClosure::stats() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return stats_;
}

std::vector<LoopCandidateLog> LoopClosure::log() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return log_;
}

}  // namespace mfvins
