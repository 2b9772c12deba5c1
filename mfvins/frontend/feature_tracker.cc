#include "mfvins/frontend/feature_tracker.h"

#include <tbb/parallel_for.h>

#include <chrono>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <opencv2/video/tracking.hpp>

#include "mfvins/frontend/imu_rotation_predictor.h"

namespace mfvins {

struct Frontend::CameraState {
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
  std::vector<Vec2> velocity;  // [px/s], aligned with px
  // Results of the parallel part, merged in camera order.
  std::vector<Vec2> new_corners;
  std::vector<int> finished_lengths;
  CameraFrontendDebug debug;
};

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
    st->model = MakeCameraModel(c);
    st->T_b_c = c.T_b_c();
    st->timeshift_s = c.timeshift_cam_imu;
    st->lens_mask = cv::Mat(c.height, c.width, CV_8U, cv::Scalar(0));
    st->detect_mask = cv::Mat(c.height, c.width, CV_8U, cv::Scalar(0));
    for (int v = options_.border_px; v < c.height - options_.border_px; ++v)
      for (int u = options_.border_px; u < c.width - options_.border_px; ++u) {
        const auto b = st->model->Unproject(Vec2(u, v));
        if (!b) continue;
        // One degree inside the lens limit so corners never sit on the dark rim.
        const double theta = IncidenceAngle(*b);
        if (theta < max_theta - M_PI / 180.0) st->lens_mask.at<uchar>(v, u) = 255;
        if (theta < std::min(detect_theta, max_theta - M_PI / 180.0))
          st->detect_mask.at<uchar>(v, u) = 255;
      }
    cams_.push_back(std::move(st));
  }
  metrics_.detection_ms_total.assign(cams_.size(), 0.0);
  metrics_.detection_calls.assign(cams_.size(), 0);
  metrics_.camera_faults.assign(cams_.size(), {});
  metrics_.camera_exclusions.assign(cams_.size(), 0);
  metrics_.exposure_compensations.assign(cams_.size(), 0);
}

Frontend::~Frontend() = default;

const CameraModel& Frontend::camera(size_t i) const { return *cams_.at(i)->model; }

FeatureFrame Frontend::Process(const FrameBundle& frame, const std::vector<ImuSample>& imu,
                               const Vec3& bg) {
  FeatureFrame out;
  out.t_ns = frame.t_ns;
  out.cameras.resize(cams_.size());
  if (first_t_ns_ < 0) first_t_ns_ = frame.t_ns;
  last_t_ns_ = frame.t_ns;

  auto process_camera = [&](size_t c) {
    CameraState& st = *cams_[c];
    st.new_corners.clear();
    st.finished_lengths.clear();
    st.debug = CameraFrontendDebug();
    if (c >= frame.images.size() || frame.images[c].empty()) {  // no image: tracks wait
      st.health = st.debug.health = CameraHealth::kMissing;
      return;
    }
    const cv::Mat image = ToGray8(frame.images[c]);
    if (image.cols != st.lens_mask.cols || image.rows != st.lens_mask.rows) {
      st.health = st.debug.health = CameraHealth::kMissing;
      return;
    }
    double mean = cv::mean(image, st.lens_mask)[0];
    if (options_.health_checks) {
      CameraHealth h = CameraHealth::kOk;
      cv::Mat thumb;
      cv::resize(image, thumb, cv::Size(40, 23), 0, 0, cv::INTER_AREA);
      cv::Scalar m, sd;
      cv::meanStdDev(thumb, m, sd);
      if (mean < options_.dark_mean) {
        h = CameraHealth::kDark;
      } else if (!st.prev_raw.empty() && st.prev_raw.size() == frame.images[c].size() &&
                 st.prev_raw.type() == frame.images[c].type() &&
                 cv::norm(st.prev_raw, frame.images[c], cv::NORM_INF) == 0.0) {
        h = CameraHealth::kFrozen;
      } else if (sd[0] < options_.covered_contrast) {
        h = CameraHealth::kCovered;
      }
      st.prev_raw = frame.images[c];
      st.health = st.debug.health = h;
      if (h != CameraHealth::kOk) {  // out of the window until it recovers
        for (int l : st.length) st.finished_lengths.push_back(l);
        st.ids.clear();
        st.px.clear();
        st.length.clear();
        st.velocity.clear();
        st.prev_image.release();
        st.prev_pyramid.clear();
        st.prev_mean = -1.0;
        return;
      }
    }
    // The image's LK pyramid with its derivatives, built once: forward LK reads it as the
    // target, the backward check as the source, and the next frame as its previous one.
    const cv::Size win(options_.lk_window, options_.lk_window);
    const auto build_pyramid = [&](const cv::Mat& img, std::vector<cv::Mat>* pyr) {
      cv::buildOpticalFlowPyramid(img, *pyr, win, options_.lk_levels, true, cv::BORDER_REFLECT_101,
                                  cv::BORDER_CONSTANT, false);
    };
    std::vector<cv::Mat> pyramid;
    build_pyramid(image, &pyramid);
    // A sudden exposure change: bring the previous image to this one's brightness for LK.
    std::vector<cv::Mat> compensated;
    const std::vector<cv::Mat>* prev_for_lk = &st.prev_pyramid;
    if (!st.prev_image.empty() && st.prev_mean > 0 && mean > 0) {
      const double r = mean / st.prev_mean;
      if (r > options_.exposure_jump_ratio || r < 1.0 / options_.exposure_jump_ratio) {
        cv::Mat scaled;
        st.prev_image.convertTo(scaled, CV_8U, r);
        build_pyramid(scaled, &compensated);
        prev_for_lk = &compensated;
        st.debug.exposure_compensated = true;
      }
    }
    st.prev_mean = mean;

    if (!st.prev_image.empty() && !st.prev_pyramid.empty() && !st.px.empty()) {
      const int64_t shift = static_cast<int64_t>(std::llround(st.timeshift_s * 1e9));
      const Mat3 R_bk_bk1 = IntegrateGyro(imu, st.prev_t_ns + shift, frame.t_ns + shift, bg);
      const Mat3 R_ck_ck1 = CameraRotation(R_bk_bk1, st.T_b_c);
      const std::vector<Vec2> predicted =
          options_.imu_prediction ? PredictPixels(*st.model, st.px, R_ck_ck1) : st.px;
      std::vector<cv::Point2f> p0, p1, back;
      for (size_t i = 0; i < st.px.size(); ++i) {
        p0.emplace_back(st.px[i].x(), st.px[i].y());
        p1.emplace_back(predicted[i].x(), predicted[i].y());
      }
      std::vector<uchar> status, status_back;
      std::vector<float> err;
      const cv::TermCriteria crit(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 30, 0.01);
      cv::calcOpticalFlowPyrLK(*prev_for_lk, pyramid, p0, p1, status, err, win, options_.lk_levels,
                               crit, cv::OPTFLOW_USE_INITIAL_FLOW);
      if (options_.forward_backward) {
        back = p0;
        cv::calcOpticalFlowPyrLK(pyramid, *prev_for_lk, p1, back, status_back, err, win,
                                 options_.lk_levels, crit, cv::OPTFLOW_USE_INITIAL_FLOW);
      }
      std::vector<size_t> alive;
      std::vector<Vec3> f0, f1;
      for (size_t i = 0; i < p0.size(); ++i) {
        const Vec2 q(p1[i].x, p1[i].y);
        const int u = static_cast<int>(std::lround(q.x())),
                  v = static_cast<int>(std::lround(q.y()));
        const bool inside =
            u >= 0 && v >= 0 && u < image.cols && v < image.rows && st.lens_mask.at<uchar>(v, u);
        if (!status[i] || !inside) {
          ++st.debug.lost_klt;
          continue;
        }
        if (options_.forward_backward &&
            (!status_back[i] || cv::norm(back[i] - p0[i]) > options_.fb_threshold_px)) {
          ++st.debug.rejected_fb;
          continue;
        }
        const auto b0 = st.model->Unproject(st.px[i]);
        const auto b1 = st.model->Unproject(q);
        if (!b0 || !b1) {
          ++st.debug.lost_klt;
          continue;
        }
        if (options_.normalized_plane_filter && NormalizedPlaneRadius(*b1) > options_.tau) {
          ++st.debug.rejected_tau;
          continue;
        }
        alive.push_back(i);
        f0.push_back(*b0);
        f1.push_back(*b1);
      }
      std::vector<uint8_t> keep(alive.size(), 1);
      if (options_.ransac) keep = BearingRansac(f0, f1, options_.ransac_options, frame.t_ns + c);
      std::vector<uint64_t> ids;
      std::vector<Vec2> px;
      std::vector<int> length;
      std::vector<Vec2> velocity;
      const double dt = (frame.t_ns - st.prev_t_ns) * 1e-9;
      std::vector<uint8_t> survived(st.px.size(), 0);
      for (size_t k = 0; k < alive.size(); ++k) {
        if (!keep[k]) {
          ++st.debug.rejected_ransac;
          continue;
        }
        const size_t i = alive[k];
        survived[i] = 1;
        ids.push_back(st.ids[i]);
        px.emplace_back(p1[i].x, p1[i].y);
        length.push_back(st.length[i] + 1);
        velocity.push_back(dt > 0 ? Vec2((px.back() - st.px[i]) / dt) : Vec2::Zero());
        st.debug.tracked.push_back(px.back());
        st.debug.predicted.push_back(predicted[i]);
      }
      for (size_t i = 0; i < st.px.size(); ++i)
        if (!survived[i]) st.finished_lengths.push_back(st.length[i]);
      st.ids = std::move(ids);
      st.px = std::move(px);
      st.length = std::move(length);
      st.velocity = std::move(velocity);
    } else {
      for (int l : st.length) st.finished_lengths.push_back(l);
      st.ids.clear();
      st.px.clear();
      st.length.clear();
      st.velocity.clear();
    }

    // New corners where tracks are missing.
    const int wanted = options_.max_features - static_cast<int>(st.px.size());
    if (wanted > 0) {
      cv::Mat mask = st.detect_mask.clone();
      for (const Vec2& p : st.px) {
        cv::circle(mask, cv::Point(static_cast<int>(p.x()), static_cast<int>(p.y())),
                   static_cast<int>(options_.mask_radius), cv::Scalar(0), -1);
      }
      std::vector<cv::Point2f> corners, existing;
      for (const Vec2& p : st.px) existing.emplace_back(p.x(), p.y());
      const auto t0 = std::chrono::steady_clock::now();
      detector_->Detect(image, mask, existing, options_.max_features, &corners);
      st.debug.detection_ms =
          std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
      for (const auto& p : corners) st.new_corners.emplace_back(p.x, p.y);
      st.debug.detected = st.new_corners;
    }
    st.prev_image = image;
    st.prev_pyramid = std::move(pyramid);
    st.prev_t_ns = frame.t_ns;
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
    for (const Vec2& p : st.new_corners) {
      st.ids.push_back(next_id_++);
      st.px.push_back(p);
      st.length.push_back(1);
      st.velocity.push_back(Vec2::Zero());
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
      out.features.push_back(o);
    }
    out.cameras[c] = st.debug;
  }
  return out;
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
