#include "mfvins/system/vio_system.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <future>
#include <stdexcept>

#include "mfvins/depth/learned_depth.h"

namespace mfvins {
namespace {

double MsSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace

VioSystem::VioSystem(const CameraRig& rig, const ImuCalibration& imu, const SystemConfig& config)
    : config_(config) {
  for (int c : config.cameras) {
    if (c < 0 || c >= static_cast<int>(rig.cameras.size())) {
      throw std::runtime_error("configuration '" + config.name + "' uses camera " +
                               std::to_string(c) + " but the rig has " +
                               std::to_string(rig.cameras.size()));
    }
    rig_.cameras.push_back(rig.cameras[c]);
    const int64_t shift = std::llround(rig.cameras[c].timeshift_cam_imu * 1e9);
    max_shift_ns_ = std::max(max_shift_ns_, shift);
  }
  EstimatorOptions eo = config.estimator;
  eo.sfm_cameras.clear();  // rig indices -> positions among the configured cameras
  for (int s : config.estimator.sfm_cameras) {
    for (size_t k = 0; k < config.cameras.size(); ++k)
      if (config.cameras[k] == s) eo.sfm_cameras.push_back(static_cast<int>(k));
  }
  for (size_t k = 0; k < config.cameras.size(); ++k) {  // then the others, as a fallback
    if (std::find(eo.sfm_cameras.begin(), eo.sfm_cameras.end(), static_cast<int>(k)) ==
        eo.sfm_cameras.end())
      eo.sfm_cameras.push_back(static_cast<int>(k));
  }
  frontend_ = std::make_unique<Frontend>(rig_, config.frontend);
  estimator_ = std::make_unique<Estimator>(rig_, imu, eo);
  if (config.estimator.use_depth && config.depth.source == DepthSourceOptions::Source::kLearned) {
    std::vector<std::unique_ptr<CameraModel>> models;
    std::vector<const CameraModel*> ptrs;
    for (const CameraCalibration& c : rig_.cameras) {
      models.push_back(MakeCameraModel(c));
      ptrs.push_back(models.back().get());
    }
    depth::DepthNetwork::SetThreads(config.depth.threads);
    learned_depth_ =
        std::make_unique<depth::LearnedDepth>(depth::DepthNetwork::Load(config.depth.model), ptrs);
    if (!learned_depth_->has_uncertainty() &&
        (config.estimator.depth_sigma_from_source || config.estimator.depth_max_sigma_rel > 0))
      std::fprintf(stderr,
                   "warning: %s has no uncertainty output: its ranges pass "
                   "estimator.depth_max_sigma_rel unchecked and get no depth_sigma_from_source "
                   "factor (retrain it with `mfvins depth train`)\n",
                   config.depth.model.c_str());
  }
  if (config.loop.enabled) {
    for (size_t k = 0; k < config.cameras.size(); ++k)
      if (config.cameras[k] == config.loop.camera) loop_camera_ = static_cast<int>(k);
    if (loop_camera_ < 0) {
      throw std::runtime_error("configuration '" + config.name + "': loop camera " +
                               std::to_string(config.loop.camera) + " is not among its cameras");
    }
    loop_ = std::make_unique<LoopClosure>(rig_.cameras[loop_camera_], config.loop);
    estimator_->on_keyframe_marginalized = [this](const WindowKeyframe& kf) {
      const auto it = loop_images_.find(kf.t_ns);
      if (it != loop_images_.end()) loop_->AddKeyframe(kf, it->second, loop_camera_);
    };
  }
}

VioSystem::~VioSystem() = default;

void VioSystem::Warn(const std::string& what) {
  if (faults_.warnings.size() < 20) faults_.warnings.push_back(what);
}

void VioSystem::AddImu(const ImuSample& s) {
  const double t = s.t_ns * 1e-9;
  char where[64];
  std::snprintf(where, sizeof(where), "IMU sample at %.3f s", t);
  if (!s.accel.allFinite() || !s.gyro.allFinite()) {
    ++faults_.imu_non_finite;
    Warn(std::string(where) + ": not finite, dropped");
    return;
  }
  const EstimatorOptions& eo = config_.estimator;
  if (s.accel.cwiseAbs().maxCoeff() >= 0.999 * eo.accel_range ||
      s.gyro.cwiseAbs().maxCoeff() >= 0.999 * eo.gyro_range) {
    ++faults_.imu_saturated;
    Warn(std::string(where) + ": at the sensor's range (saturated), dropped");
    return;
  }
  if (!imu_.empty() && s.t_ns <= imu_.back().t_ns) {
    if (s.t_ns == imu_.back().t_ns) {
      ++faults_.imu_duplicates;
      Warn(std::string(where) + ": duplicate stamp, dropped");
    } else {
      ++faults_.imu_out_of_order;
      Warn(std::string(where) + ": before the previous sample, dropped");
    }
    return;
  }
  if (!imu_.empty()) {
    const double gap = (s.t_ns - imu_.back().t_ns) * 1e-9;
    if (gap > eo.max_imu_gap_s) {
      ++faults_.imu_gaps;
      faults_.imu_longest_gap_s = std::max(faults_.imu_longest_gap_s, gap);
      char b[96];
      std::snprintf(b, sizeof(b), ": %.0f ms since the previous sample, gap bridged", 1e3 * gap);
      Warn(where + std::string(b));
    }
  }
  imu_.push_back(s);
  estimator_->AddImu(s);
  while (!pending_.empty() && imu_.back().t_ns >= pending_.front().t_ns + max_shift_ns_) {
    const FrameBundle f = std::move(pending_.front());
    pending_.pop_front();
    Process(f);
  }
}

void VioSystem::AddFrame(const FrameBundle& frame) {
  const int64_t last = !pending_.empty() ? pending_.back().t_ns : last_frame_ns_;
  if (frame.t_ns <= last) {
    ++faults_.frames_out_of_order;
    char b[96];
    std::snprintf(b, sizeof(b), "frame at %.3f s: not after the previous frame, dropped",
                  frame.t_ns * 1e-9);
    Warn(b);
    return;
  }
  FrameBundle sub;
  sub.t_ns = frame.t_ns;
  for (int c : config_.cameras) {
    sub.images.push_back(static_cast<size_t>(c) < frame.images.size() ? frame.images[c]
                                                                      : cv::Mat());
    if (!frame.depth.empty())
      sub.depth.push_back(static_cast<size_t>(c) < frame.depth.size() ? frame.depth[c] : cv::Mat());
  }
  if (!imu_.empty() && imu_.back().t_ns >= sub.t_ns + max_shift_ns_) {
    Process(sub);
  } else {
    pending_.push_back(std::move(sub));
  }
}

void VioSystem::Finish() {
  faults_.frames_without_imu += static_cast<int>(pending_.size());
  while (!pending_.empty()) {
    const FrameBundle f = std::move(pending_.front());
    pending_.pop_front();
    Process(f);
  }
  if (tracked_) {  // the last tracked frame's estimator step
    const auto t0 = std::chrono::steady_clock::now();
    Estimate(*tracked_);
    tracked_.reset();
    timings_.wall_ms += MsSince(t0);
  }
  if (loop_) {
    for (const WindowKeyframe& kf : estimator_->WindowKeyframes()) {
      const auto it = loop_images_.find(kf.t_ns);
      if (it != loop_images_.end()) loop_->AddKeyframe(kf, it->second, loop_camera_);
    }
    loop_images_.clear();
    loop_->Finish();
  }
}

std::vector<StampedPose> VioSystem::LoopTrajectory() const {
  return loop_ ? loop_->CorrectTrajectory(trajectory_) : trajectory_;
}

void VioSystem::Process(const FrameBundle& frame) {
  const auto t0 = std::chrono::steady_clock::now();
  last_frame_ns_ = std::max(last_frame_ns_, frame.t_ns);
  if (first_frame_s_ < 0) first_frame_s_ = frame.t_ns * 1e-9;
  if (!config_.pipeline) {
    Estimate(Track(frame, estimator_->gyro_bias()));
    EndSlidTracks();
    timings_.wall_ms += MsSince(t0);
    return;
  }
  // The bias is read before the estimator moves on: the frontend of frame k + 1 predicts
  // with the estimate after frame k - 1, whatever the threads' timing.
  const Vec3 gyro_bias = estimator_->gyro_bias();
  std::future<void> estimating;
  if (tracked_) {
    estimating = std::async(std::launch::async, [this, t = std::move(*tracked_)] { Estimate(t); });
    tracked_.reset();
  }
  std::optional<Tracked> next;
  try {
    next = Track(frame, gyro_bias);
  } catch (...) {
    if (estimating.valid()) estimating.wait();
    throw;
  }
  if (estimating.valid()) estimating.get();  // rethrows what the estimator threw
  EndSlidTracks();  // before frame k + 2: the threads' timing does not matter
  tracked_ = std::move(next);
  timings_.wall_ms += MsSince(t0);
}

void VioSystem::EndSlidTracks() {
  std::vector<uint64_t> ended = estimator_->TakeEndedTracks();
  if (config_.frontend.end_slid_tracks) frontend_->EndTracks(ended);
}

VioSystem::Tracked VioSystem::Track(const FrameBundle& frame, const Vec3& gyro_bias) {
  Tracked t;
  t.frame = frame;
  auto t0 = std::chrono::steady_clock::now();
  t.features = frontend_->Process(frame, imu_, gyro_bias);
  timings_.frontend_ms += MsSince(t0);
  if (feature_filter) feature_filter(frame, &t.features);
  if (learned_depth_) {
    t0 = std::chrono::steady_clock::now();
    const bool with_sigma =
        learned_depth_->has_uncertainty() &&
        (config_.estimator.depth_sigma_from_source || config_.estimator.depth_max_sigma_rel > 0);
    std::vector<cv::Mat> sigmas;
    t.ranges = learned_depth_->Infer(frame.images, with_sigma ? &sigmas : nullptr);
    // The estimator reads (range, relative sigma) from a two-channel map.
    for (size_t i = 0; i < sigmas.size(); ++i) {
      if (t.ranges[i].empty() || sigmas[i].empty()) continue;
      cv::Mat both;
      cv::merge(std::vector<cv::Mat>{t.ranges[i], sigmas[i]}, both);
      t.ranges[i] = both;
    }
    timings_.depth_ms += MsSince(t0);
    for (const cv::Mat& r : t.ranges) timings_.depth_images += r.empty() ? 0 : 1;
  }
  return t;
}

void VioSystem::Estimate(const Tracked& t) {
  const FrameBundle& frame = t.frame;
  const auto t0 = std::chrono::steady_clock::now();
  if (loop_ && static_cast<size_t>(loop_camera_) < frame.images.size())
    loop_images_[frame.t_ns] = frame.images[loop_camera_];
  estimator_->AddFrame(t.features, learned_depth_ ? t.ranges : frame.depth);
  timings_.estimator_ms += MsSince(t0);
  ++timings_.frames;
  const EstimatorState s = estimator_->State();
  if (s.initialized && s.t_ns == frame.t_ns) {
    if (initialized_at_s_ < 0) {
      initialized_at_s_ = frame.t_ns * 1e-9;
      // The first initialized window also gives poses to its earlier frames (a standing
      // start then has poses from its first frame on).
      const std::vector<EstimatorState> window = estimator_->WindowStates();
      for (size_t k = 0; k + 1 < window.size(); ++k) {
        trajectory_.push_back({window[k].t_ns * 1e-9, window[k].T_w_b});
        states_.push_back(window[k]);
      }
    }
    trajectory_.push_back({frame.t_ns * 1e-9, s.T_w_b});
    states_.push_back(s);
    if (loop_) relocalized_.push_back({frame.t_ns * 1e-9, loop_->Correction() * s.T_w_b});
  }
  if (loop_) {  // images of frames that left the window are no longer needed
    const std::vector<EstimatorState> window = estimator_->WindowStates();
    const int64_t oldest = window.empty() ? frame.t_ns : window.front().t_ns;
    loop_images_.erase(loop_images_.begin(), loop_images_.lower_bound(oldest));
  }
  if (on_frame) on_frame(frame, t.features);
}

bool RunVio(SensorStream& stream, VioSystem& system,
            const std::function<void(int, double)>& progress,
            const std::function<bool()>& keep_going) {
  int frames = 0;
  bool whole = true;
  while (auto e = stream.Next()) {
    if (e->type == SensorEvent::Type::kImu) {
      system.AddImu(e->imu);
    } else {
      system.AddFrame(e->frame);
      if (++frames % 100 == 0 && progress) progress(frames, e->frame.t_ns * 1e-9);
      if (keep_going && !keep_going()) {
        whole = false;
        break;
      }
    }
  }
  system.Finish();
  return whole;
}

}  // namespace mfvins
