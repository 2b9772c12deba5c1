#include "mfvins/estimator/estimator.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <set>
#include <stdexcept>

#include "mfvins/estimator/reprojection_factor.h"
#include "mfvins/estimator/structure_from_motion.h"
#include "mfvins/estimator/visual_inertial_alignment.h"
#include "mfvins/frontend/cross_camera.h"
#include "mfvins/imu/imu_factor.h"

namespace mfvins {
namespace {

using Clock = std::chrono::steady_clock;
double MsSince(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

SE3 BlockToSE3(const double* b) {
  return SE3(Quat(b[6], b[3], b[4], b[5]), Vec3(b[0], b[1], b[2]));
}
void SE3ToBlock(const SE3& T, double* b) {
  const Vec3& t = T.translation();
  const Quat& q = T.rotation();
  b[0] = t.x();
  b[1] = t.y();
  b[2] = t.z();
  b[3] = q.x();
  b[4] = q.y();
  b[5] = q.z();
  b[6] = q.w();
}

// Range [m] at a pixel of a range image, 0 when there is none or the 3x3 neighbourhood spans
// a depth edge (a corner on a silhouette could take either side's range).
// The range [m] at `px` of a depth source's map: CV_32F range, or CV_32FC2 (range, the
// source's relative standard deviation of it). 0 where there is none or the neighbourhood
// spreads by more than edge_rel (a depth edge). *sigma_rel gets the source's sigma (0: none).
double SampleRange(const cv::Mat& range, const Vec2& px, double edge_rel, int radius,
                   double* sigma_rel) {
  *sigma_rel = 0.0;
  if (range.empty() || (range.type() != CV_32F && range.type() != CV_32FC2)) return 0.0;
  const bool with_sigma = range.type() == CV_32FC2;
  auto at = [&](int v, int u) {
    return with_sigma ? range.at<cv::Vec2f>(v, u)[0] : range.at<float>(v, u);
  };
  const int u = static_cast<int>(std::lround(px.x())), v = static_cast<int>(std::lround(px.y()));
  if (u < radius || v < radius || u >= range.cols - radius || v >= range.rows - radius) return 0.0;
  float lo = std::numeric_limits<float>::max(), hi = 0.0f;
  for (int dv = -radius; dv <= radius; ++dv) {
    for (int du = -radius; du <= radius; ++du) {
      const float d = at(v + dv, u + du);
      if (!(d > 0.0f) || !std::isfinite(d)) return 0.0;
      lo = std::min(lo, d);
      hi = std::max(hi, d);
    }
  }
  if (hi - lo > edge_rel * lo) return 0.0;
  if (with_sigma) {
    const float s = range.at<cv::Vec2f>(v, u)[1];
    if (!(s > 0.0f) || !std::isfinite(s)) return 0.0;
    *sigma_rel = s;
  }
  return at(v, u);
}

// Relative range factor on an inverse depth: r = (1 / lambda - D) / (rel D).
struct DepthResidual {
  DepthResidual(double range, double rel) : range_(range), sigma_(rel * range) {}
  template <typename T>
  bool operator()(const T* lambda, T* r) const {
    r[0] = (T(1.0) / lambda[0] - T(range_)) / T(sigma_);
    return true;
  }
  double range_, sigma_;
};

// The window's gauge: visual-inertial odometry cannot observe position and yaw, and neither
// does the marginalization prior (its null space), so the oldest frame's position and yaw are
// held where they are by a stiff factor; roll and pitch stay free for gravity to correct.
struct GaugeResidual {
  GaugeResidual(const double* pose) : p0_(pose[0], pose[1], pose[2]), yaw0_(Yaw(pose)) {}
  template <typename T>
  static T Yaw(const T* b) {
    return atan2(T(2.0) * (b[6] * b[5] + b[3] * b[4]),
                 T(1.0) - T(2.0) * (b[4] * b[4] + b[5] * b[5]));
  }
  template <typename T>
  bool operator()(const T* pose, T* r) const {
    for (int i = 0; i < 3; ++i) r[i] = (pose[i] - T(p0_[i])) / T(1e-3);
    T dyaw = Yaw(pose) - T(yaw0_);
    if (dyaw > T(M_PI)) dyaw -= T(2 * M_PI);
    if (dyaw < T(-M_PI)) dyaw += T(2 * M_PI);
    r[3] = dyaw / T(1e-4);
    return true;
  }
  Vec3 p0_;
  double yaw0_;
};

// Standing still: zero velocity.
struct ZeroVelocityResidual {
  explicit ZeroVelocityResidual(double sigma) : w_(1.0 / sigma) {}
  template <typename T>
  bool operator()(const T* sb, T* r) const {
    for (int i = 0; i < 3; ++i) r[i] = sb[i] * T(w_);
    return true;
  }
  double w_;
};

// A ground vehicle on a level floor: the world-frame vertical velocity is about zero. A tilt
// of the estimate would make the drive climb or sink in its own world frame; this holds it.
struct VerticalVelocityResidual {
  explicit VerticalVelocityResidual(double sigma) : w_(1.0 / sigma) {}
  template <typename T>
  bool operator()(const T* sb, T* r) const {
    r[0] = sb[2] * T(w_);
    return true;
  }
  double w_;
};

// Standing still: two frames share one pose.
struct NoMotionResidual {
  NoMotionResidual(double sigma_p, double sigma_rad) : wp_(1.0 / sigma_p), wq_(1.0 / sigma_rad) {}
  template <typename T>
  bool operator()(const T* a, const T* b, T* r) const {
    for (int i = 0; i < 3; ++i) r[i] = (b[i] - a[i]) * T(wp_);
    const Eigen::Quaternion<T> qa(a[6], a[3], a[4], a[5]), qb(b[6], b[3], b[4], b[5]);
    const Eigen::Quaternion<T> d = qa.conjugate() * qb;
    const T sign = d.w() < T(0) ? T(-1) : T(1);
    r[3] = T(2) * sign * d.x() * T(wq_);
    r[4] = T(2) * sign * d.y() * T(wq_);
    r[5] = T(2) * sign * d.z() * T(wq_);
    return true;
  }
  double wp_, wq_;
};

// The biases at initialization: N(0, sigma) per axis. Driving straight leaves the
// accelerometer bias and roll/pitch (nearly) unobservable together; without an absolute
// anchor the pair wanders along that direction.
struct BiasPriorResidual {
  BiasPriorResidual(double sa, double sg, const Vec3& bg0) : sa_(sa), sg_(sg), bg0_(bg0) {}
  template <typename T>
  bool operator()(const T* sb, T* r) const {
    for (int i = 0; i < 3; ++i) {
      r[i] = sb[3 + i] / T(sa_);
      r[3 + i] = (sb[6 + i] - T(bg0_[i])) / T(sg_);
    }
    return true;
  }
  double sa_, sg_;
  Vec3 bg0_;  // a standing start measures the gyro bias: the prior is centred there
};

// The calibration priors (EstimatorOptions::estimate_*): a time offset about its mean, an
// extrinsic pose about its mean (translation, and the rotation's small angle).
struct TimeOffsetPriorResidual {
  TimeOffsetPriorResidual(double mean, double sigma) : mean_(mean), w_(1.0 / sigma) {}
  template <typename T>
  bool operator()(const T* dt, T* r) const {
    r[0] = (dt[0] - T(mean_)) * T(w_);
    return true;
  }
  double mean_, w_;
};

struct ExtrinsicPriorResidual {
  ExtrinsicPriorResidual(const double* mean, double sigma_rad, double sigma_m)
      : t0_(mean[0], mean[1], mean[2]),
        q0_(mean[6], mean[3], mean[4], mean[5]),
        wr_(1.0 / sigma_rad),
        wt_(1.0 / sigma_m) {}
  template <typename T>
  bool operator()(const T* ex, T* r) const {
    for (int i = 0; i < 3; ++i) r[i] = (ex[i] - T(t0_[i])) * T(wt_);
    const Eigen::Quaternion<T> q(ex[6], ex[3], ex[4], ex[5]);
    const Eigen::Quaternion<T> d = q0_.cast<T>().conjugate() * q;
    const T s = d.w() < T(0) ? T(-2.0) : T(2.0);
    for (int i = 0; i < 3; ++i) r[3 + i] = s * d.vec()[i] * T(wr_);
    return true;
  }
  Vec3 t0_;
  Quat q0_;
  double wr_, wt_;
};

// A manifold that moves only along given directions of another's tangent: x [+] (B d).
class SubspaceManifold final : public ceres::Manifold {
 public:
  SubspaceManifold(const ceres::Manifold* base, Eigen::MatrixXd basis)
      : base_(base),
        B_(std::move(basis)),
        B_pinv_((B_.transpose() * B_).ldlt().solve(B_.transpose())) {}
  int AmbientSize() const override { return base_->AmbientSize(); }
  int TangentSize() const override { return static_cast<int>(B_.cols()); }
  bool Plus(const double* x, const double* delta, double* x_plus_delta) const override {
    const Eigen::VectorXd d = B_ * Eigen::Map<const Eigen::VectorXd>(delta, B_.cols());
    return base_->Plus(x, d.data(), x_plus_delta);
  }
  bool PlusJacobian(const double* x, double* jacobian) const override {
    RowMatrix P(base_->AmbientSize(), base_->TangentSize());
    if (!base_->PlusJacobian(x, P.data())) return false;
    Eigen::Map<RowMatrix>(jacobian, base_->AmbientSize(), B_.cols()) = P * B_;
    return true;
  }
  bool Minus(const double* y, const double* x, double* y_minus_x) const override {
    Eigen::VectorXd d(base_->TangentSize());
    if (!base_->Minus(y, x, d.data())) return false;
    Eigen::Map<Eigen::VectorXd>(y_minus_x, B_.cols()) = B_pinv_ * d;
    return true;
  }
  bool MinusJacobian(const double* x, double* jacobian) const override {
    RowMatrix M(base_->TangentSize(), base_->AmbientSize());
    if (!base_->MinusJacobian(x, M.data())) return false;
    Eigen::Map<RowMatrix>(jacobian, B_.cols(), base_->AmbientSize()) = B_pinv_ * M;
    return true;
  }

 private:
  using RowMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
  const ceres::Manifold* base_;
  Eigen::MatrixXd B_, B_pinv_;
};

}  // namespace

struct Estimator::Observation {
  Vec2 px = Vec2::Zero();  // as measured
  Vec3 bearing = Vec3::UnitZ();
  double range = 0.0;            // from a depth source, 0 = none
  double range_sigma_rel = 0.0;  // the source's relative sigma of it, 0 = not given
  int age = 1;                   // frames its feature had been tracked in, this one included
  // The same landmark seen by other cameras of this frame (cross-camera matches).
  struct CrossView {
    int camera = 0;
    Vec3 bearing = Vec3::UnitZ();
  };
  std::vector<CrossView> cross;
};

struct Estimator::Track {
  int camera = 0;
  int start = 0;  // window index of the first observation (the anchor)
  std::vector<Observation> obs;
  double inv_depth = 0.1;
  bool solved = false;
  bool from_depth = false;
  bool range_counted = false;  // its birth range is in depth_hook_counts_
  bool reborn = false;         // its birth observation has left the window: reads no range again
  int over_slide = 0;  // consecutive solves whose newest observation was beyond the slide limit
  bool has_birth_centre = false;     // max_scale_change: birth_centre is set
  Vec3 birth_centre = Vec3::Zero();  // the camera centre at its first solved sighting
  // Rays on the landmark: its own camera's and every cross-camera view.
  int Views() const {
    int n = static_cast<int>(obs.size());
    for (const Observation& o : obs) n += static_cast<int>(o.cross.size());
    return n;
  }
};

struct Estimator::Frame {
  int64_t t_ns = 0;
  double t = 0.0;
  double pose[7] = {0, 0, 0, 0, 0, 0, 1};
  double sb[9] = {0, 0, 0, 0, 0, 0, 0, 0, 0};
  std::unique_ptr<ImuPreintegration> pre;  // previous window frame -> this one
  Vec3 gyro = Vec3::Zero();  // estimate_time_offsets: the mean gyro reading at the stamp
  bool stationary = false;   // the interval from the previous frame
};

Estimator::Estimator(const CameraRig& rig, const ImuCalibration& imu,
                     const EstimatorOptions& options)
    : rig_(rig),
      imu_calibration_(imu),
      options_(options),
      pose_manifold_(MakePoseManifold()),
      loss_(options.robust_loss == "cauchy"
                ? static_cast<ceres::LossFunction*>(
                      new ceres::CauchyLoss(options.robust_px / options.sigma_px))
                : new ceres::HuberLoss(options.robust_px / options.sigma_px)),
      depth_loss_(options.depth_huber > 0 ? new ceres::HuberLoss(options.depth_huber) : nullptr) {
  if (options.extrinsic_update != "all" && options.extrinsic_update != "supported")
    throw std::invalid_argument("estimator: extrinsic_update must be all or supported, not '" +
                                options.extrinsic_update + "'");
  if (options.slide_reference != "anchor" && options.slide_reference != "best_point")
    throw std::invalid_argument("estimator: slide_reference must be anchor or best_point, not '" +
                                options.slide_reference + "'");
  if (options.robust_loss != "huber" && options.robust_loss != "cauchy")
    throw std::invalid_argument("estimator: robust_loss must be huber or cauchy, not '" +
                                options.robust_loss + "'");
  for (size_t c = 0; c < rig.cameras.size(); ++c) {
    const CameraCalibration& cal = rig.cameras[c];
    models_.push_back(MakeCameraModel(cal, "camera " + cal.label));
    shift_s_.push_back(cal.timeshift_cam_imu);
    std::array<double, 7> ex;
    SE3ToBlock(cal.T_b_c(), ex.data());
    extrinsics_.push_back(ex);
  }
  // Estimated offsets are the whole shifts, starting from the calibration's: each bearing is
  // then moved by the rate the states predict, never by the tracker's image velocity (see
  // fixed_compensation_).
  fixed_compensation_ = options_.time_offset_compensation && !options_.estimate_time_offsets;
  dt_ = options_.estimate_time_offsets ? shift_s_ : std::vector<double>(rig.cameras.size(), 0.0);
  dt_prior_ = dt_;
  extrinsics_prior_ = extrinsics_;
  if (!rig.cameras.empty() && !rig.cameras[0].intrinsics.empty())
    focal_ = rig.cameras[0].intrinsics[0];
  options_.window = std::max(options_.window, 4);
}

Estimator::~Estimator() = default;

void Estimator::Event(const std::string& what) {
  const int64_t t = frames_.empty() ? 0 : frames_.back()->t_ns;
  events_.push_back({t, what});
}

void Estimator::AddImu(const ImuSample& s) {
  if (!imu_.empty() && s.t_ns <= imu_.back().t_ns) return;  // not after the last one
  if (!s.gyro.allFinite() || !s.accel.allFinite()) return;
  imu_.push_back(s);
  // Keep what the window still needs (plus a second).
  if (imu_.size() > 4000 && !frames_.empty()) {
    const int64_t keep_from = frames_.front()->t_ns - 1000000000;
    const auto it = std::lower_bound(imu_.begin(), imu_.end(), keep_from,
                                     [](const ImuSample& a, int64_t t) { return a.t_ns < t; });
    if (it - imu_.begin() > 1000) imu_.erase(imu_.begin(), it);
  }
}

std::unique_ptr<ImuPreintegration> Estimator::Preintegrate(double t0, double t1) const {
  const Frame& prev = *frames_.back();
  auto pre =
      std::make_unique<ImuPreintegration>(imu_calibration_, Vec3(prev.sb + 3), Vec3(prev.sb + 6));
  if (imu_.empty()) return pre;
  {
    // An IMU gap anywhere under the interval (samples spanning it further apart than
    // max_imu_gap_s) marks every step of it: the motion there was not measured.
    const int64_t a_ns = std::llround(t0 * 1e9), b_ns = std::llround(t1 * 1e9);
    auto lo = std::upper_bound(imu_.begin(), imu_.end(), a_ns,
                               [](int64_t x, const ImuSample& s) { return x < s.t_ns; });
    if (lo != imu_.begin()) --lo;
    int64_t worst = 0;
    for (auto it = lo; it + 1 != imu_.end() && it->t_ns < b_ns; ++it)
      worst = std::max(worst, (it + 1)->t_ns - it->t_ns);
    if (worst * 1e-9 > options_.max_imu_gap_s) {
      pre->SetGapModel(1e-9, options_.gap_accel_sigma, options_.gap_gyro_sigma);
    }
  }
  auto at = [&](double t) -> ImuSample {
    const int64_t tn = static_cast<int64_t>(std::llround(t * 1e9));
    const auto it = std::lower_bound(imu_.begin(), imu_.end(), tn,
                                     [](const ImuSample& a, int64_t x) { return a.t_ns < x; });
    if (it == imu_.begin()) return *it;
    if (it == imu_.end()) return imu_.back();  // held past the last sample
    const ImuSample& a = *(it - 1);
    const ImuSample& b = *it;
    const double w = static_cast<double>(tn - a.t_ns) / static_cast<double>(b.t_ns - a.t_ns);
    ImuSample s;
    s.t_ns = tn;
    s.gyro = (1 - w) * a.gyro + w * b.gyro;
    s.accel = (1 - w) * a.accel + w * b.accel;
    return s;
  };
  const ImuSample s0 = at(t0);
  pre->Add(t0, s0.accel, s0.gyro);
  const int64_t t0_ns = static_cast<int64_t>(std::llround(t0 * 1e9));
  for (auto it = std::upper_bound(imu_.begin(), imu_.end(), t0_ns,
                                  [](int64_t x, const ImuSample&a) { return x < a.t_ns; });
       it != imu_.end(); ++it) {
    const double t = it->t_ns * 1e-9;
    if (t <= t0) continue;
    if (t >= t1) break;
    pre->Add(t, it->accel, it->gyro);
  }
  const ImuSample s1 = at(t1);
  pre->Add(t1, s1.accel, s1.gyro);
  return pre;
}

SE3 Estimator::BodyPose(size_t k) const { return BlockToSE3(frames_[k]->pose); }
SE3 Estimator::CameraPose(size_t k, int camera) const {
  return BodyPose(k) * BlockToSE3(extrinsics_[camera].data());
}

void Estimator::AddFrame(const FeatureFrame& ff, const std::vector<cv::Mat>& depth) {
  const auto t_start = Clock::now();
  ++timings_.frames;
  auto frame = std::make_unique<Frame>();
  frame->t_ns = ff.t_ns;
  frame->t = ff.t_ns * 1e-9;
  if (!frames_.empty()) {
    const Frame& prev = *frames_.back();
    if (frame->t <= prev.t) {
      Event("frame stamp not after the previous one: ignored");
      return;
    }
    frame->pre = Preintegrate(prev.t, frame->t);
    std::copy(prev.sb, prev.sb + 9, frame->sb);
    if (initialized_) {
      Vec3 p, v;
      Quat q;
      frame->pre->Predict(Vec3(prev.pose),
                          Quat(prev.pose[6], prev.pose[3], prev.pose[4], prev.pose[5]),
                          Vec3(prev.sb), &p, &q, &v, options_.gravity);
      SE3ToBlock(SE3(q, p), frame->pose);
      frame->sb[0] = v.x();
      frame->sb[1] = v.y();
      frame->sb[2] = v.z();
    } else {
      std::copy(prev.pose, prev.pose + 7, frame->pose);
    }
    if (frame->t - prev.t > 1.0) Event("no frame for more than a second");
  }
  if (options_.estimate_time_offsets) {
    Vec3 accel;
    constexpr int64_t kHalfSpan = 10000000;  // [ns]
    MeanImu(frame->t_ns - kHalfSpan, frame->t_ns + kHalfSpan, &accel, &frame->gyro);
  }
  const SE3 predicted = BlockToSE3(frame->pose);
  frames_.push_back(std::move(frame));
  timings_.preintegration_ms += MsSince(t_start);

  // Observations into tracks. An id ended by slide_px stays ended while it is tracked.
  const int idx = static_cast<int>(frames_.size()) - 1;
  if (!ended_.empty()) {
    std::set<uint64_t> still;
    for (const FeatureObservation& o : ff.features)
      if (ended_.count(o.id)) still.insert(o.id);
    ended_.swap(still);
  }
  for (const FeatureObservation& o : ff.features) {
    if (o.camera < 0 || o.camera >= static_cast<int>(models_.size())) continue;
    if (ended_.count(o.id)) continue;
    Observation ob;
    ob.px = o.px;
    ob.bearing = o.bearing;
    ob.age = std::max(1, o.track_length);
    if (fixed_compensation_ && shift_s_[o.camera] != 0.0) {
      const Vec2 px = o.px - o.velocity * shift_s_[o.camera];
      if (auto f = models_[o.camera]->Unproject(px)) ob.bearing = *f;
    }
    if (!ob.bearing.allFinite()) continue;
    if (options_.use_depth && static_cast<size_t>(o.camera) < depth.size()) {
      ob.range = SampleRange(depth[o.camera], o.px, options_.depth_edge_rel,
                             options_.depth_edge_radius_px, &ob.range_sigma_rel);
    }
    auto it = tracks_.find(o.id);
    if (it != tracks_.end() && (it->second.start + static_cast<int>(it->second.obs.size()) != idx ||
                                it->second.camera != o.camera)) {
      tracks_.erase(it);
      it = tracks_.end();
    }
    if (it == tracks_.end()) {
      Track t;
      t.camera = o.camera;
      t.start = idx;
      it = tracks_.emplace(o.id, std::move(t)).first;
    }
    it->second.obs.push_back(ob);
  }
  // Cross-camera matches join the observation their track has in this frame.
  if (options_.use_cross_camera) {
    for (const CrossObservation& x : ff.cross) {
      if (x.camera < 0 || x.camera >= static_cast<int>(models_.size())) continue;
      auto it = tracks_.find(x.id);
      if (it == tracks_.end() || it->second.camera == x.camera ||
          it->second.start + static_cast<int>(it->second.obs.size()) - 1 != idx)
        continue;
      Observation::CrossView v;
      v.camera = x.camera;
      v.bearing = x.bearing;  // the frontend has moved it to the bundle's time
      if (!fixed_compensation_) {
        if (auto f = models_[x.camera]->Unproject(x.px)) v.bearing = *f;
      }
      if (!v.bearing.allFinite()) continue;
      it->second.obs.back().cross.push_back(v);
    }
  }
  if (idx > 0) frames_.back()->stationary = Stationary(idx);

  const bool keyframe = IsKeyframe();
  const size_t full = static_cast<size_t>(options_.window) + 1;
  if (!initialized_) {
    if (options_.zero_velocity && TryStaticInitialize()) {
      initialized_ = true;
      Optimize(options_.init_iterations);
      SlideWindow(keyframe);
      return;
    }
    if (frames_.size() >= full) {
      const auto t0 = Clock::now();
      const bool ok = TryInitialize();
      timings_.initialization_ms += MsSince(t0);
      if (ok) {
        initialized_ = true;
        // The whole window with every camera and the IMU, run to convergence: structure from
        // motion on one camera leaves scale and gravity a few percent and degrees off.
        Optimize(options_.init_iterations);
        RejectOutliers();
        TriangulateTracks();
        Optimize(options_.init_iterations);
        RejectOutliers();
      }
      SlideWindow(keyframe);
    } else if (!keyframe && frames_.size() >= 3 && options_.init_min_keyframe_gap_s > 0) {
      DropSecondNewest();  // the gap holds while the window fills, too
    }
    return;
  }

  auto t0 = Clock::now();
  TriangulateTracks();
  timings_.triangulation_ms += MsSince(t0);
  Optimize();
  RejectOutliers();
  std::string why;
  if (FailureDetected(predicted, &why)) {
    Event("failure detected (" + why + "): reset");
    Reset();
    return;
  }
  SlideWindow(keyframe);
}

bool Estimator::IsKeyframe() const {
  const int n = static_cast<int>(frames_.size()) - 1;  // newest
  if (n < 2) return true;
  // Before initialization a standing start must not fill the window with frames of one
  // instant: a frame also counts as a keyframe once it is far enough in time from the last.
  if (!initialized_ && frames_[n - 1]->t - frames_[n - 2]->t < options_.init_min_keyframe_gap_s)
    return false;
  if (!initialized_ && frames_[n - 1]->t - frames_[n - 2]->t >= options_.init_keyframe_interval_s)
    return true;
  int tracked = 0, common = 0;
  double parallax = 0.0;
  for (const auto& [id, t] : tracks_) {
    const int last = t.start + static_cast<int>(t.obs.size()) - 1;
    if (last == n && t.start < n) ++tracked;
    if (t.start <= n - 2 && last >= n - 1) {
      const Vec3& a = t.obs[n - 2 - t.start].bearing;
      const Vec3& b = t.obs[n - 1 - t.start].bearing;
      parallax += std::atan2(a.cross(b).norm(), a.dot(b));
      ++common;
    }
  }
  if (tracked < options_.keyframe_min_tracked || common == 0) return true;
  return focal_ * parallax / common >= options_.keyframe_parallax_px;
}

int Estimator::MeanImu(int64_t t0_ns, int64_t t1_ns, Vec3* accel, Vec3* gyro) const {
  Vec3 a = Vec3::Zero(), w = Vec3::Zero();
  int n = 0;
  // The samples are in time order: start at the first one in the span.
  const auto first = std::lower_bound(imu_.begin(), imu_.end(), t0_ns,
                                      [](const ImuSample& s, int64_t t) { return s.t_ns < t; });
  for (auto it = first; it != imu_.end() && it->t_ns <= t1_ns; ++it) {
    const ImuSample& s = *it;
    a += s.accel;
    w += s.gyro;
    ++n;
  }
  *accel = n ? Vec3(a / n) : a;
  *gyro = n ? Vec3(w / n) : w;
  return n;
}

bool Estimator::Stationary(size_t k) const {
  if (k == 0 || k >= frames_.size()) return false;
  std::vector<double> moved;
  for (const auto& [id, t] : tracks_) {
    const int start = t.start, last = t.start + static_cast<int>(t.obs.size()) - 1;
    if (start > static_cast<int>(k) - 1 || last < static_cast<int>(k)) continue;
    moved.push_back((t.obs[k - start].px - t.obs[k - 1 - start].px).norm());
  }
  if (static_cast<int>(moved.size()) < options_.zupt_min_tracks) return false;
  std::nth_element(moved.begin(), moved.begin() + moved.size() / 2, moved.end());
  if (moved[moved.size() / 2] > options_.zupt_max_px) return false;
  const ImuPreintegration* pre = frames_[k]->pre.get();
  if (!pre || pre->dt() <= 0) return false;
  Vec3 a, w;
  if (MeanImu(frames_[k - 1]->t_ns, frames_[k]->t_ns, &a, &w) < 2) return false;
  return std::abs(a.norm() - options_.gravity) < options_.zupt_max_accel_dev &&
         w.norm() < options_.zupt_max_gyro;
}

bool Estimator::TryStaticInitialize() {
  if (frames_.size() < 2) return false;
  for (size_t k = 1; k < frames_.size(); ++k)
    if (!frames_[k]->stationary) return false;
  if (frames_.back()->t - frames_.front()->t < options_.static_init_min_s) return false;
  Vec3 a, w;
  const int n = MeanImu(frames_.front()->t_ns, frames_.back()->t_ns, &a, &w);
  if (n < 10) return false;
  // The body's up is the mean specific force; yaw zero.
  Quat q = Quat::FromTwoVectors(a.normalized(), Vec3::UnitZ());
  const Mat3 R = q.toRotationMatrix();
  q = Quat(Eigen::AngleAxisd(-std::atan2(R(1, 0), R(0, 0)), Vec3::UnitZ())) * q;
  for (auto& f : frames_) {
    SE3ToBlock(SE3(q, Vec3::Zero()), f->pose);
    for (int i = 0; i < 3; ++i) {
      f->sb[i] = 0.0;
      f->sb[3 + i] = 0.0;
      f->sb[6 + i] = w[i];
    }
  }
  for (size_t k = 1; k < frames_.size(); ++k) frames_[k]->pre->Repropagate(Vec3::Zero(), w);
  for (auto& [id, t] : tracks_) t.solved = false;
  bias_prior_sb_ = frames_[0]->sb;
  gyro_prior_mean_ = w;
  char msg[200];
  std::snprintf(msg, sizeof(msg),
                "initialized standing still: %.2f s without motion, gravity from %d samples "
                "(|a| %.3f m/s^2), gyro bias [%.4f %.4f %.4f]",
                frames_.back()->t - frames_.front()->t, n, a.norm(), w.x(), w.y(), w.z());
  Event(msg);
  return true;
}

bool Estimator::TryInitialize() {
  // IMU excitation: the spread of the mean acceleration over the window's intervals.
  std::vector<Vec3> acc;
  for (size_t k = 1; k < frames_.size(); ++k) {
    const ImuPreintegration& p = *frames_[k]->pre;
    if (p.dt() > 0) acc.push_back(p.beta() / p.dt());
  }
  Vec3 mean = Vec3::Zero();
  for (const Vec3& a : acc) mean += a;
  mean /= std::max<size_t>(acc.size(), 1);
  double var = 0.0;
  for (const Vec3& a : acc) var += (a - mean).squaredNorm();
  const double accel_std = std::sqrt(var / std::max<size_t>(acc.size() - 1, 1));
  std::string why;
  auto wait = [&](const std::string& reason) {
    if (events_.empty() || events_.back().what != "waiting: " + reason) Event("waiting: " + reason);
    return false;
  };
  if (accel_std < options_.init_min_accel_std) {
    return wait("not enough IMU excitation");
  }

  SfmResult sfm;
  int sfm_cam = -1;
  for (int c : options_.sfm_cameras) {
    if (c < 0 || c >= static_cast<int>(models_.size())) continue;
    std::vector<std::map<uint64_t, Vec3>> obs(frames_.size());
    for (const auto& [id, t] : tracks_) {
      if (t.camera != c || t.obs.size() < 2) continue;
      for (size_t j = 0; j < t.obs.size(); ++j) obs[t.start + j][id] = t.obs[j].bearing;
    }
    SfmOptions so;
    so.min_shared = options_.init_min_shared;
    so.min_parallax_deg = options_.init_min_parallax_deg;
    so.sigma_rad = options_.sigma_px / rig_.cameras[c].intrinsics[0];
    sfm = SolveStructureFromMotion(obs, so);
    if (sfm.ok) {
      sfm_cam = c;
      break;
    }
    why = "structure from motion on camera " + std::to_string(c) + ": " + sfm.why;
  }
  if (sfm_cam < 0) return wait(why.empty() ? "no camera for structure from motion" : why);

  AlignmentInput in;
  in.T_c0_c = sfm.T_c0_c;
  in.T_b_c = BlockToSE3(extrinsics_[sfm_cam].data());
  int metric_landmarks = 0;
  in.known_scale = CrossCameraScale(sfm, sfm_cam, &metric_landmarks);
  for (size_t k = 1; k < frames_.size(); ++k) in.pre.push_back(frames_[k]->pre.get());
  const AlignmentResult al = AlignVisualInertial(in, options_.gravity);
  if (!al.ok) return wait("visual-inertial alignment: " + al.why);
  if (options_.init_max_scale_sigma > 0 && al.scale_rel_sigma > options_.init_max_scale_sigma)
    return wait("scale not yet observable");
  if (al.gyro_bias.norm() > options_.init_max_gyro_bias)
    return wait("gyroscope bias from structure from motion implausible");
  // The camera rotations must agree with the gyroscope once its bias is removed: a wrong
  // structure from motion (moving objects, too little parallax) shows here first.
  double worst_deg = 0.0;
  const Quat q_b_c = in.T_b_c.rotation();
  for (size_t k = 0; k + 1 < frames_.size(); ++k) {
    const Quat q_bk_bk1 = q_b_c * sfm.T_c0_c[k].rotation().conjugate() *
                          sfm.T_c0_c[k + 1].rotation() * q_b_c.conjugate();
    worst_deg =
        std::max(worst_deg, q_bk_bk1.angularDistance(frames_[k + 1]->pre->gamma()) * 180.0 / M_PI);
  }
  if (worst_deg > options_.init_max_rotation_error_deg)
    return wait("structure from motion disagrees with the gyroscope");
  // Enough travel for the accelerations to tell gravity from motion: a window that moved a
  // few centimetres leaves the attitude to noise, and a wrong roll or pitch is then held by
  // the accelerometer bias for the rest of the run.
  const double travel =
      al.scale * (sfm.T_c0_c.back().translation() - sfm.T_c0_c.front().translation()).norm();
  if (travel < options_.init_min_travel_m) return wait("not enough travel in the window");

  // Body poses in c0 at metric scale, then a world frame with gravity along -z and the first
  // body's yaw zero.
  const SE3 T_c_b = in.T_b_c.Inverse();
  std::vector<SE3> T_c0_b(frames_.size());
  for (size_t k = 0; k < frames_.size(); ++k) {
    const SE3 T_c0_ck(sfm.T_c0_c[k].rotation(), al.scale * sfm.T_c0_c[k].translation());
    T_c0_b[k] = T_c0_ck * T_c_b;
  }
  Quat R_w_c0 = Quat::FromTwoVectors(al.gravity_c0.normalized(), Vec3(0, 0, -1));
  const Mat3 R_w_b0 = (R_w_c0 * T_c0_b[0].rotation()).toRotationMatrix();
  const double yaw = std::atan2(R_w_b0(1, 0), R_w_b0(0, 0));
  R_w_c0 = Quat(Eigen::AngleAxisd(-yaw, Vec3::UnitZ())) * R_w_c0;
  const SE3 T_w_c0 = SE3(R_w_c0, Vec3::Zero()) * SE3(Quat::Identity(), -T_c0_b[0].translation());
  for (size_t k = 0; k < frames_.size(); ++k) {
    Frame& f = *frames_[k];
    const SE3 T_w_b = T_w_c0 * T_c0_b[k];
    SE3ToBlock(T_w_b, f.pose);
    const Vec3 v_w = T_w_b.rotation() * al.velocities_b[k];
    for (int i = 0; i < 3; ++i) {
      f.sb[i] = v_w[i];
      f.sb[3 + i] = 0.0;
      f.sb[6 + i] = al.gyro_bias[i];
    }
  }
  for (size_t k = 1; k < frames_.size(); ++k)
    frames_[k]->pre->Repropagate(Vec3::Zero(), al.gyro_bias);
  for (auto& [id, t] : tracks_) t.solved = false;
  TriangulateTracks();
  bias_prior_sb_ = frames_[0]->sb;
  char msg[256];
  std::snprintf(
      msg, sizeof(msg),
      "initialized on camera %d: scale %.4f (sigma %.1f %%)%s, gyro bias [%.4f %.4f %.4f], "
      "rotations "
      "within %.2f deg of the gyroscope, accel spread %.3f m/s^2, travel %.2f m over "
      "the window's %.2f s, %d tracks",
      sfm_cam, al.scale, 100.0 * al.scale_rel_sigma,
      in.known_scale > 0
          ? (" (from " + std::to_string(metric_landmarks) + " two-camera landmarks)").c_str()
          : "",
      al.gyro_bias.x(), al.gyro_bias.y(), al.gyro_bias.z(), worst_deg, accel_std, travel,
      (frames_.back()->t_ns - frames_.front()->t_ns) * 1e-9, SolvedTracks());
  Event(msg);
  return true;
}

double Estimator::CrossCameraScale(const SfmResult& sfm, int camera, int* used) const {
  *used = 0;
  if (!options_.use_cross_camera || options_.init_min_cross_landmarks <= 0) return 0.0;
  // Per landmark of the SfM camera seen by a second camera in some frame k: its metric
  // inverse depth there (two rays, the extrinsic baseline) against SfM's (up to scale).
  // The scale s maps SfM lengths to metres, rho_sfm = s rho_metric. The metric inverse depth
  // (two rays 0.2 m apart) is the noisy one, with noise about even in inverse depth; SfM's,
  // from the whole window, is far better.
  std::vector<std::pair<double, double>> rho;  // (metric, sfm)
  for (const auto& [id, t] : tracks_) {
    if (t.camera != camera) continue;
    const auto p = sfm.points.find(id);
    if (p == sfm.points.end()) continue;
    for (size_t j = 0; j < t.obs.size(); ++j) {
      if (t.obs[j].cross.empty()) continue;
      const size_t k = t.start + j;
      if (k >= sfm.T_c0_c.size()) break;
      // The frame's first cross view, one frame per landmark.
      const Observation::CrossView& v = t.obs[j].cross.front();
      const double r_sfm = (sfm.T_c0_c[k].Inverse() * p->second).norm();
      const SE3 T_cb_ca = BlockToSE3(extrinsics_[v.camera].data()).Inverse() *
                          BlockToSE3(extrinsics_[camera].data());
      CameraPair pair;
      pair.R_b_a = T_cb_ca.rotation().toRotationMatrix();
      pair.t_b_a = T_cb_ca.translation();
      const auto r = TriangulatePairRange(pair, t.obs[j].bearing, v.bearing);
      if (!r || !(r_sfm > 0)) continue;
      if (*r < options_.min_depth || *r > options_.max_depth) continue;
      rho.push_back({1.0 / *r, 1.0 / r_sfm});
      break;
    }
  }
  if (static_cast<int>(rho.size()) < options_.init_min_cross_landmarks) return 0.0;
  std::vector<double> ratio;
  for (const auto& [m, f] : rho) ratio.push_back(f / m);
  std::nth_element(ratio.begin(), ratio.begin() + ratio.size() / 2, ratio.end());
  const double s0 = ratio[ratio.size() / 2];
  // Least squares of the noisy metric inverse depths on SfM's, rho_metric = rho_sfm / s, over
  // the landmarks within 30 % of the median: s = sum rho_sfm^2 / sum rho_sfm rho_metric.
  double num = 0, den = 0;
  for (const auto& [m, f] : rho) {
    if (std::abs(f / m / s0 - 1.0) > 0.3) continue;
    num += f * f;
    den += f * m;
    ++*used;
  }
  if (*used < options_.init_min_cross_landmarks || !(den > 0)) return 0.0;
  return num / den;  // metres = s * SfM lengths, as the alignment's scale
}

void Estimator::TriangulateTracks() {
  for (auto& [id, t] : tracks_) {
    if (t.solved) continue;
    AdoptAnchorRange(t);
    if (t.solved) continue;
    if (t.Views() < 2) continue;
    std::vector<SE3> T_w_c;
    std::vector<Vec3> f;
    for (size_t j = 0; j < t.obs.size(); ++j) {
      T_w_c.push_back(CameraPose(t.start + j, t.camera));
      f.push_back(t.obs[j].bearing);
      for (const Observation::CrossView& v : t.obs[j].cross) {
        T_w_c.push_back(CameraPose(t.start + j, v.camera));
        f.push_back(v.bearing);
      }
    }
    const auto P = TriangulateBearings(T_w_c, f, 1.0 * M_PI / 180.0);
    if (!P) continue;
    const Vec3 P_c = T_w_c[0].Inverse() * *P;
    const double r = P_c.norm();
    if (P_c.dot(f[0]) <= 0.0 || r < options_.min_depth || r > options_.max_depth) continue;
    t.inv_depth = 1.0 / r;
    t.solved = true;
    t.from_depth = false;
  }
}

void Estimator::Optimize(int iterations) {
  const auto t0 = Clock::now();
  ceres::Problem::Options po;
  po.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  po.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  po.enable_fast_removal = false;
  const bool supported_only =
      options_.estimate_extrinsics && options_.extrinsic_update == "supported";
  std::vector<std::unique_ptr<ceres::Manifold>> subspaces;  // outlive the problem
  ceres::Problem problem(po);
  for (auto& f : frames_) {
    problem.AddParameterBlock(f->pose, 7, pose_manifold_.get());
    problem.AddParameterBlock(f->sb, 9);
  }
  extrinsic_basis_.resize(extrinsics_.size());
  for (size_t c = 0; c < extrinsics_.size(); ++c) {
    double* ex = extrinsics_[c].data();
    const Eigen::MatrixXd& B = extrinsic_basis_[c];
    if (supported_only && B.cols() > 0 && B.cols() < 6) {
      subspaces.push_back(std::make_unique<SubspaceManifold>(pose_manifold_.get(), B));
      problem.AddParameterBlock(ex, 7, subspaces.back().get());
    } else {
      problem.AddParameterBlock(ex, 7, pose_manifold_.get());
    }
    if (!options_.estimate_extrinsics || (supported_only && B.cols() == 0))
      problem.SetParameterBlockConstant(ex);
  }
  if (initialized_ && initialized_t_ < 0) initialized_t_ = frames_.back()->t;
  if (OffsetsActive())
    for (double& dt : dt_) problem.AddParameterBlock(&dt, 1);
  for (CrossFactor& x : CalibrationPriors()) problem.AddResidualBlock(x.cost, nullptr, x.blocks);
  if (!prior_) {
    problem.SetParameterBlockConstant(frames_[0]->pose);  // the gauge at the start
  } else {
    problem.AddResidualBlock(prior_->MakeFactor(), nullptr, prior_->kept_blocks());
    problem.AddResidualBlock(
        new ceres::AutoDiffCostFunction<GaugeResidual, 4, 7>(new GaugeResidual(frames_[0]->pose)),
        nullptr, frames_[0]->pose);
  }
  if (bias_prior_sb_) problem.AddResidualBlock(MakeBiasPrior(), nullptr, bias_prior_sb_);
  if (options_.zero_velocity) {
    for (size_t k = 1; k < frames_.size(); ++k) {
      if (!frames_[k]->stationary) continue;
      problem.AddResidualBlock(new ceres::AutoDiffCostFunction<ZeroVelocityResidual, 3, 9>(
                                   new ZeroVelocityResidual(options_.zupt_sigma_v)),
                               nullptr, frames_[k]->sb);
      problem.AddResidualBlock(
          new ceres::AutoDiffCostFunction<NoMotionResidual, 6, 7, 7>(
              new NoMotionResidual(options_.zupt_sigma_p, options_.zupt_sigma_deg * M_PI / 180.0)),
          nullptr, frames_[k - 1]->pose, frames_[k]->pose);
    }
  }
  if (options_.level_ground_sigma_vz > 0) {
    for (auto& f : frames_)
      problem.AddResidualBlock(new ceres::AutoDiffCostFunction<VerticalVelocityResidual, 1, 9>(
                                   new VerticalVelocityResidual(options_.level_ground_sigma_vz)),
                               nullptr, f->sb);
  }
  for (size_t k = 1; k < frames_.size(); ++k) {
    const ImuPreintegration* pre = frames_[k]->pre.get();
    if (!pre || pre->dt() <= 0.0 || pre->dt() > 10.0) continue;
    problem.AddResidualBlock(MakeImuFactor(pre, options_.gravity), nullptr, frames_[k - 1]->pose,
                             frames_[k - 1]->sb, frames_[k]->pose, frames_[k]->sb);
  }
  for (auto& [id, t] : tracks_) {
    if (!t.solved || t.Views() < 2) continue;
    for (size_t j = 1; j < t.obs.size(); ++j) {
      CrossFactor x = TrackFactor(t, j);
      problem.AddResidualBlock(x.cost, loss_.get(), x.blocks);
    }
    for (CrossFactor& x : CrossFactors(t)) problem.AddResidualBlock(x.cost, loss_.get(), x.blocks);
    if (const double rel = DepthFactorSigma(t); rel > 0) {
      problem.AddResidualBlock(new ceres::AutoDiffCostFunction<DepthResidual, 1, 1>(
                                   new DepthResidual(t.obs[0].range, rel)),
                               depth_loss_.get(), &t.inv_depth);
    }
    problem.SetParameterLowerBound(&t.inv_depth, 0, 1.0 / options_.max_depth);
  }
  ceres::Solver::Options so;
  so.linear_solver_type = ceres::DENSE_SCHUR;
  // Ceres picks the blocks to eliminate itself: the inverse depths and some speed-bias blocks.
  // Giving it the inverse depths alone runs a faster Schur kernel but within the noise here, and
  // makes the result depend on memory addresses (a ParameterBlockOrdering is a set of pointers).
  so.trust_region_strategy_type = ceres::DOGLEG;
  // The inverse depths' lower bound is kept by projecting each step onto it. Ceres would also
  // run an Armijo line search along every projected step, a third of the solve's residual
  // evaluations, which its source calls "not terribly effective": it is off.
  so.max_num_line_search_step_size_iterations = 0;
  so.max_num_iterations = iterations > 0 ? iterations : options_.max_iterations;
  if (options_.max_solver_time_s > 0) so.max_solver_time_in_seconds = options_.max_solver_time_s;
  so.num_threads = options_.threads;
  so.minimizer_progress_to_stdout = false;
  so.logging_type = ceres::SILENT;
  ceres::Solver::Summary summary;
  const double build_ms = MsSince(t0);
  ceres::Solve(so, &problem, &summary);
  timings_.build_ms += build_ms;
  timings_.jacobian_ms += 1e3 * (summary.jacobian_evaluation_time_in_seconds +
                                 summary.residual_evaluation_time_in_seconds);
  timings_.linear_solver_ms += 1e3 * summary.linear_solver_time_in_seconds;
  ++timings_.solves;
  timings_.iterations += static_cast<int>(summary.iterations.size());
  timings_.solve_ms += MsSince(t0);
  if (initialized_) UpdateImuConsistency();
  if (supported_only) UpdateExtrinsicSupport(&problem);
}

void Estimator::UpdateExtrinsicSupport(ceres::Problem* problem) {
  // Every extrinsic block in full, so that the information is had in all six directions.
  std::vector<double*> keep;
  for (auto& ex : extrinsics_) {
    problem->SetManifold(ex.data(), pose_manifold_.get());
    problem->SetParameterBlockVariable(ex.data());
    keep.push_back(ex.data());
  }
  std::set<double*> depths;
  for (auto& [id, t] : tracks_)
    if (problem->HasParameterBlock(&t.inv_depth)) depths.insert(&t.inv_depth);
  const Eigen::MatrixXd H = MarginalInformation(problem, keep, depths);
  // Whitened by the support sigmas: a direction is supported where its eigenvalue reaches 1.
  Eigen::Matrix<double, 6, 1> s;
  s << Vec3::Constant(options_.extrinsic_support_mm * 1e-3),
      Vec3::Constant(options_.extrinsic_support_deg * M_PI / 180.0);
  const int n = static_cast<int>(extrinsics_.size());
  for (int c = 0; c < n; ++c) {
    // This camera's marginal information: the other cameras' extrinsics eliminated.
    Eigen::MatrixXd Hc = H.block(6 * c, 6 * c, 6, 6);
    if (n > 1) {
      std::vector<int> other;
      for (int i = 0; i < 6 * n; ++i)
        if (i / 6 != c) other.push_back(i);
      Eigen::MatrixXd Hco(6, other.size()), Hoo(other.size(), other.size());
      for (size_t j = 0; j < other.size(); ++j) {
        Hco.col(j) = H.block(6 * c, other[j], 6, 1);
        for (size_t i = 0; i < other.size(); ++i) Hoo(i, j) = H(other[i], other[j]);
      }
      Hc -= Hco * SymmetricPseudoInverse(Hoo) * Hco.transpose();
    }
    const Eigen::MatrixXd Hw = s.asDiagonal() * (0.5 * (Hc + Hc.transpose())) * s.asDiagonal();
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(Hw);
    std::vector<int> cols;
    for (int i = 0; i < 6; ++i)
      if (es.eigenvalues()[i] >= 1.0) cols.push_back(i);
    Eigen::MatrixXd B(6, cols.size());
    for (size_t j = 0; j < cols.size(); ++j)
      B.col(j) = s.asDiagonal() * es.eigenvectors().col(cols[j]);
    extrinsic_basis_[c] = B;
  }
}

std::vector<std::array<int, 2>> Estimator::ExtrinsicSupport() const {
  std::vector<std::array<int, 2>> out(extrinsics_.size(), {0, 0});
  if (!options_.estimate_extrinsics) return out;
  for (size_t c = 0; c < extrinsics_.size(); ++c) {
    if (options_.extrinsic_update != "supported") {
      out[c] = {3, 3};
      continue;
    }
    if (c >= extrinsic_basis_.size()) continue;  // no solve yet: the first one holds them all
    const Eigen::MatrixXd& B = extrinsic_basis_[c];
    for (int j = 0; j < B.cols(); ++j) {
      // Whitened, so that a millimetre and a tenth of a degree weigh alike.
      const double t = B.col(j).head<3>().norm() / (options_.extrinsic_support_mm * 1e-3);
      const double r = B.col(j).tail<3>().norm() / (options_.extrinsic_support_deg * M_PI / 180.0);
      ++out[c][t >= r ? 0 : 1];
    }
  }
  return out;
}

Estimator::CrossFactor Estimator::TrackFactor(Track& t, size_t j) {
  // The tracker's error between two observations of one track grows with the frames between
  // them (sigma_px_per_frame); the anchor and observation j are that many frames apart.
  const int gap = std::max(0, t.obs[j].age - t.obs[0].age);
  const double sigma = (options_.sigma_px + options_.sigma_px_per_frame * gap) /
                       rig_.cameras[t.camera].intrinsics[0];
  std::vector<double*> blocks = {frames_[t.start]->pose, frames_[t.start + j]->pose,
                                 extrinsics_[t.camera].data(), &t.inv_depth};
  ceres::CostFunction* cost = nullptr;
  if (!OffsetsActive()) {
    cost = MakeSameCameraReprojectionFactor(t.obs[0].bearing, t.obs[j].bearing, sigma);
  } else {
    blocks.push_back(&dt_[t.camera]);
    const Vec3 P_w = CameraPose(t.start, t.camera) * (t.obs[0].bearing / t.inv_depth);
    cost = MakeTimeOffsetReprojectionFactor(t.obs[0].bearing, BearingRate(t.start, t.camera, P_w),
                                            t.obs[j].bearing,
                                            BearingRate(t.start + j, t.camera, P_w), sigma);
  }
  if (options_.along_flow_sigma_factor != 1.0) {
    // The track's motion into observation j, from the one before it in the window.
    const Vec3 d = t.obs[j].bearing - t.obs[j - 1].bearing;
    cost = MakeWhitenedFactor(
        cost, AlongFlowWhitening(t.obs[j].bearing, d, options_.along_flow_sigma_factor));
  }
  if (options_.pixel_whitening) {
    Mat23 J;
    if (models_[t.camera]->Project(t.obs[j].bearing, &J)) {
      const Eigen::Matrix2d W =
          PixelWhitening(t.obs[j].bearing, J, rig_.cameras[t.camera].intrinsics[0]);
      if (W.allFinite() && std::abs(W.determinant()) > 1e-6) cost = MakeWhitenedFactor(cost, W);
    }
  }
  return {cost, blocks};
}

Vec3 Estimator::BearingRate(size_t k, int camera, const Vec3& P_w) const {
  const Frame& f = *frames_[k];
  const SE3 T_w_b = BlockToSE3(f.pose);
  const SE3 T_b_c = BlockToSE3(extrinsics_[camera].data());
  const Vec3 w_b = f.gyro - Vec3(f.sb + 6);
  // The camera centre's velocity: the body's, and the lever arm turning with it.
  const Vec3 v_w = Vec3(f.sb) + T_w_b.rotation() * w_b.cross(T_b_c.translation());
  const Quat R_c_w = (T_w_b.rotation() * T_b_c.rotation()).conjugate();
  const Vec3 P_c = (T_w_b * T_b_c).Inverse() * P_w;
  const double r = P_c.norm();
  if (!(r > 1e-9)) return Vec3::Zero();
  const Vec3 dP_c = -(T_b_c.rotation().conjugate() * w_b).cross(P_c) - R_c_w * v_w;
  const Vec3 f_c = P_c / r;
  return -(dP_c - f_c * f_c.dot(dP_c)) / r;
}

bool Estimator::OffsetsActive() const {
  return options_.estimate_time_offsets && initialized_ && !frames_.empty() &&
         initialized_t_ >= 0 && frames_.back()->t - initialized_t_ >= options_.time_offset_settle_s;
}

std::vector<Estimator::CrossFactor> Estimator::CalibrationPriors() {
  std::vector<CrossFactor> out;
  for (size_t c = 0; c < extrinsics_.size(); ++c) {
    if (options_.estimate_extrinsics && extrinsic_prior_pending_)
      out.push_back(
          {new ceres::AutoDiffCostFunction<ExtrinsicPriorResidual, 6, 7>(new ExtrinsicPriorResidual(
               extrinsics_prior_[c].data(), options_.extrinsic_prior_deg * M_PI / 180.0,
               options_.extrinsic_prior_mm * 1e-3)),
           {extrinsics_[c].data()}});
    if (OffsetsActive() && offset_prior_pending_)
      out.push_back(
          {new ceres::AutoDiffCostFunction<TimeOffsetPriorResidual, 1, 1>(
               new TimeOffsetPriorResidual(dt_prior_[c], options_.time_offset_prior_ms * 1e-3)),
           {&dt_[c]}});
  }
  return out;
}

Vec3 Estimator::Bearing(const Track& t, size_t j, const Vec3& P_w) const {
  const Vec3& f = t.obs[j].bearing;
  if (!OffsetsActive() || dt_[t.camera] == 0.0) return f;
  return (f + BearingRate(t.start + j, t.camera, P_w) * dt_[t.camera]).normalized();
}

std::vector<double> Estimator::TimeShifts() const {
  return options_.estimate_time_offsets ? dt_ : shift_s_;
}

std::vector<SE3> Estimator::Extrinsics() const {
  std::vector<SE3> out;
  for (const auto& ex : extrinsics_) out.push_back(BlockToSE3(ex.data()));
  return out;
}

std::vector<Estimator::CrossFactor> Estimator::CrossFactors(Track& t) {
  std::vector<CrossFactor> out;
  for (size_t j = 0; j < t.obs.size(); ++j) {
    for (const Observation::CrossView& v : t.obs[j].cross) {
      const double sigma = options_.sigma_px / rig_.cameras[v.camera].intrinsics[0];
      double* ex_a = extrinsics_[t.camera].data();
      double* ex_b = extrinsics_[v.camera].data();
      if (j == 0 && OffsetsActive()) {
        // Both cameras' clocks: each bearing along the rate the states predict.
        const Vec3 P_w = CameraPose(t.start, t.camera) * (t.obs[0].bearing / t.inv_depth);
        const Vec3 g_a = BearingRate(t.start, t.camera, P_w);
        const Vec3 g_b = BearingRate(t.start, v.camera, P_w);
        if (!options_.estimate_extrinsics) {
          const SE3 T_cb_ca = BlockToSE3(ex_b).Inverse() * BlockToSE3(ex_a);
          out.push_back({MakeFixedRigDepthTimeOffsetFactor(t.obs[0].bearing, g_a, v.bearing, g_b,
                                                           T_cb_ca, sigma),
                         {&t.inv_depth, &dt_[t.camera], &dt_[v.camera]}});
        } else {
          out.push_back(
              {MakeSameFrameTimeOffsetFactor(t.obs[0].bearing, g_a, v.bearing, g_b, sigma),
               {ex_a, ex_b, &t.inv_depth, &dt_[t.camera], &dt_[v.camera]}});
        }
      } else if (j == 0 && !options_.estimate_extrinsics) {
        const SE3 T_cb_ca = BlockToSE3(ex_b).Inverse() * BlockToSE3(ex_a);
        out.push_back(
            {MakeFixedRigDepthFactor(t.obs[0].bearing, v.bearing, T_cb_ca, sigma), {&t.inv_depth}});
      } else if (j == 0) {
        out.push_back({MakeSameFrameReprojectionFactor(t.obs[0].bearing, v.bearing, sigma),
                       {ex_a, ex_b, &t.inv_depth}});
      } else {
        out.push_back(
            {MakeReprojectionFactor(t.obs[0].bearing, v.bearing, sigma),
             {frames_[t.start]->pose, frames_[t.start + j]->pose, ex_a, ex_b, &t.inv_depth}});
      }
    }
    // first: the earliest frame of the window with cross-camera views, alone.
    if (!out.empty() && !options_.cross_camera_all_views) break;
  }
  return out;
}

void Estimator::UpdateImuConsistency() {
  double sum = 0;
  int n = 0;
  for (size_t k = 1; k < frames_.size(); ++k) {
    const ImuPreintegration* pre = frames_[k]->pre.get();
    if (!pre || pre->dt() <= 0.0 || pre->dt() > 10.0) continue;
    sum += ImuResidualAt(*pre, frames_[k - 1]->pose, frames_[k - 1]->sb, frames_[k]->pose,
                         frames_[k]->sb, options_.gravity)
               .squaredNorm() /
           15.0;
    ++n;
  }
  if (!n) return;
  ImuConsistency& c = imu_consistency_;
  c.last = sum / n;
  ++c.solves;
  c.sum += c.last;
  c.max = std::max(c.max, c.last);
  c.above_10 += c.last > 10;
  c.above_100 += c.last > 100;
}

void Estimator::RejectOutliers() {
  const size_t newest = frames_.size() - 1;
  std::vector<std::pair<uint64_t, Track*>> live;  // solved tracks seen in the newest frame
  std::vector<double> live_px;                    // their newest observation's residual [px]
  std::vector<uint64_t> scaled;                   // max_scale_change: to end here
  for (auto it = tracks_.begin(); it != tracks_.end();) {
    Track& t = it->second;
    bool bad = false;
    if (t.solved) {
      const double r = 1.0 / t.inv_depth;
      if (!(t.inv_depth > 0) || r < options_.min_depth || r > options_.max_depth) {
        bad = true;
      } else {
        const double fx = rig_.cameras[t.camera].intrinsics[0];
        const Vec3 P_w = CameraPose(t.start, t.camera) * (t.obs[0].bearing * r);
        double last_px = 0.0;
        for (size_t j = 1; j < t.obs.size() && !bad; ++j) {
          const Vec3 P_c = CameraPose(t.start + j, t.camera).Inverse() * P_w;
          const Vec3 f = Bearing(t, j, P_w);
          last_px = std::atan2(P_c.cross(f).norm(), P_c.dot(f)) * fx;
          if (last_px > options_.outlier_px) bad = true;
        }
        if (!bad && options_.max_scale_change > 1.0 && !ended_.count(it->first)) {
          if (!t.has_birth_centre && !t.reborn) {
            t.birth_centre = CameraPose(t.start, t.camera).translation();
            t.has_birth_centre = true;
          }
          const size_t last = t.start + t.obs.size() - 1;
          if (t.has_birth_centre && last == newest) {
            const double now = (P_w - CameraPose(last, t.camera).translation()).norm();
            const double s = (P_w - t.birth_centre).norm() / std::max(now, 1e-9);
            if (s > options_.max_scale_change || s * options_.max_scale_change < 1.0)
              scaled.push_back(it->first);
          }
        }
        if (!bad && options_.slide_px > 0 && t.obs.size() >= 3 &&
            t.start + t.obs.size() - 1 == newest) {
          live.push_back({it->first, &t});
          live_px.push_back(options_.slide_reference == "best_point"
                                ? NewestResidualAgainstBestPoint(t, P_w)
                                : last_px);
        }
        // A cross-camera view that disagrees goes alone: the track's own camera may be right.
        for (size_t j = 0; j < t.obs.size() && !bad; ++j) {
          auto& cross = t.obs[j].cross;
          cross.erase(
              std::remove_if(
                  cross.begin(), cross.end(),
                  [&](const Observation::CrossView& v) {
                    const Vec3 P_c = CameraPose(t.start + j, v.camera).Inverse() * P_w;
                    const double ang = std::atan2(P_c.cross(v.bearing).norm(), P_c.dot(v.bearing));
                    return !(ang * rig_.cameras[v.camera].intrinsics[0] <= options_.outlier_px);
                  }),
              cross.end());
        }
      }
    }
    if (bad) {
      ++track_rejections_.outliers;
      it = tracks_.erase(it);
    } else {
      ++it;
    }
  }
  // Grown or shrunk beyond max_scale_change: its observations so far stay, the rest are not
  // taken.
  for (uint64_t id : scaled) {  // only tracks kept above
    ended_.insert(id);
    newly_ended_.push_back(id);
    ++track_rejections_.scaled;
  }
  // Sliding off its landmark: a track whose newest observation is more than slide_px off (and,
  // with slide_median_factor, stands out from the newest frame's other tracks) on slide_frames
  // solves in a row ends before those observations, unless so many do that the newest pose is
  // what is off (slide_max_fraction). A slider's residual grows from frame to frame; white
  // pixel noise crosses the limit now and then (correlated over solves through the anchor's
  // own noise, so a run of three halves the false ends, measured at 0.5 px).
  if (live.empty()) return;
  double limit = options_.slide_px;
  if (options_.slide_median_factor > 0) {
    std::vector<double> sorted = live_px;
    std::nth_element(sorted.begin(), sorted.begin() + sorted.size() / 2, sorted.end());
    limit = std::max(limit, options_.slide_median_factor * sorted[sorted.size() / 2]);
  }
  const int runs = std::max(1, options_.slide_frames);
  size_t beyond = 0;
  for (size_t i = 0; i < live.size(); ++i)
    if (live_px[i] > limit && live[i].second->over_slide + 1 >= runs) ++beyond;
  // An IMU gap bridged anywhere in the window (a dropout, saturated or non-finite samples
  // taken out) leaves poses that the IMU did not hold: residuals there say nothing of a track,
  // and are not counted towards a run either.
  const bool bridged = std::any_of(frames_.begin(), frames_.end(),
                                   [](const auto& f) { return f->pre && f->pre->gap_steps() > 0; });
  if (bridged) {
    if (beyond > 0) ++track_rejections_.slide_vetoed_frames;
    return;
  }
  if (beyond > options_.slide_max_fraction * live.size()) {
    ++track_rejections_.slide_vetoed_frames;
    return;
  }
  for (size_t i = 0; i < live.size(); ++i) {
    Track& t = *live[i].second;
    if (live_px[i] <= limit) {
      t.over_slide = 0;
      continue;
    }
    if (++t.over_slide < runs) continue;
    // The run's observations go (those of frames still in the window); two stay at least.
    for (int k = 0; k < t.over_slide && t.obs.size() > 2; ++k) t.obs.pop_back();
    ended_.insert(live[i].first);
    newly_ended_.push_back(live[i].first);
    ++track_rejections_.slid;
  }
}

double Estimator::NewestResidualAgainstBestPoint(const Track& t, const Vec3& P0) const {
  const size_t n = t.obs.size();
  std::vector<SE3> poses(n);
  std::vector<Vec3> rays(n);  // observed bearings in the world frame
  for (size_t j = 0; j < n; ++j) {
    poses[j] = CameraPose(t.start + j, t.camera);
    rays[j] = poses[j].rotation() * Bearing(t, j, P0);
  }
  // Iteratively reweighted: the point closest to every ray, each distance divided by the ray's
  // range (an angle), the ranges from the previous iterate. A weak regularizer towards P0
  // keeps the along-ray direction of a low-parallax track where the window had it.
  Vec3 P = P0;
  for (int it = 0; it < 3; ++it) {
    Mat3 H = Mat3::Zero();
    Vec3 g = Vec3::Zero();
    for (size_t j = 0; j < n; ++j) {
      const Vec3 c = poses[j].translation();
      const double r2 = std::max((P - c).squaredNorm(), 1e-6);
      const Mat3 A = (Mat3::Identity() - rays[j] * rays[j].transpose()) / r2;
      H += A;
      g += A * c;
    }
    const double eps = 1e-6 * H.trace();
    H += eps * Mat3::Identity();
    g += eps * P;
    const Vec3 next = H.ldlt().solve(g);
    if (!next.allFinite()) break;
    P = next;
  }
  const Vec3 P_c = poses[n - 1].Inverse() * P;
  const Vec3 f = Bearing(t, n - 1, P);
  return std::atan2(P_c.cross(f).norm(), P_c.dot(f)) * rig_.cameras[t.camera].intrinsics[0];
}

bool Estimator::FailureDetected(const SE3& predicted, std::string* why) const {
  const Frame& f = *frames_.back();
  if (Vec3(f.sb + 3).norm() > options_.max_accel_bias) {
    *why = "accelerometer bias too large";
    return true;
  }
  if (Vec3(f.sb + 6).norm() > options_.max_gyro_bias) {
    *why = "gyroscope bias too large";
    return true;
  }
  for (const auto& fr : frames_) {
    if (!Eigen::Map<const Eigen::Matrix<double, 7, 1>>(fr->pose).allFinite() ||
        !Eigen::Map<const Eigen::Matrix<double, 9, 1>>(fr->sb).allFinite()) {
      *why = "non-finite state";
      return true;
    }
  }
  const SE3 T = BlockToSE3(f.pose);
  if ((T.translation() - predicted.translation()).norm() > options_.max_step_m) {
    *why = "position jumped against the IMU prediction";
    return true;
  }
  const double ang = predicted.rotation().angularDistance(T.rotation()) * 180.0 / M_PI;
  if (ang > options_.max_step_deg) {
    *why = "rotation jumped against the IMU prediction";
    return true;
  }
  return false;
}

void Estimator::SlideWindow(bool keyframe) {
  if (frames_.size() < static_cast<size_t>(options_.window) + 1) return;
  const auto t0 = Clock::now();
  if (keyframe) {
    MarginalizeOldest();
    ++timings_.keyframes;
  } else {
    DropSecondNewest();
  }
  timings_.marginalization_ms += MsSince(t0);
}

void Estimator::Reanchor(Track& t, size_t j) {
  if (!t.solved) return;
  const Vec3 P_w = CameraPose(t.start, t.camera) * (t.obs[0].bearing / t.inv_depth);
  const Vec3 P_c = CameraPose(t.start + j, t.camera).Inverse() * P_w;
  const double r = P_c.norm();
  if (P_c.dot(t.obs[j].bearing) <= 0 || r < options_.min_depth || r > options_.max_depth) {
    t.solved = false;
    return;
  }
  t.inv_depth = 1.0 / r;
}

bool Estimator::DropAnchor(Track& t) {
  if (t.obs.size() < 2) return false;
  Reanchor(t, 1);
  t.obs.erase(t.obs.begin());
  // A range is read at a track's birth only. The range under a later pixel is no measurement
  // of the same point once that pixel has left it (a slider; a track carried across an
  // occluder), and the birth range, where it was kept as a factor, is already in the
  // marginalization prior with the leaving anchor: read again it would count twice.
  t.reborn = true;
  t.from_depth = false;
  return true;
}

std::map<double*, const ceres::Manifold*> Estimator::PoseManifolds() {
  std::map<double*, const ceres::Manifold*> m;
  for (auto& f : frames_) m[f->pose] = pose_manifold_.get();
  for (auto& ex : extrinsics_) m[ex.data()] = pose_manifold_.get();
  return m;
}

bool Estimator::RangeAgreesWithTrack(const Track& t, double D) const {
  if (options_.depth_check_observations <= 0 || !initialized_) return true;
  if (static_cast<int>(t.obs.size()) < options_.depth_check_observations) return false;
  const Vec3 P_w = CameraPose(t.start, t.camera) * (t.obs[0].bearing * D);
  const double max_angle = options_.depth_check_px / rig_.cameras[t.camera].intrinsics[0];
  for (size_t j = 1; j < t.obs.size(); ++j) {
    const Vec3 P_c = CameraPose(t.start + j, t.camera).Inverse() * P_w;
    const double angle = std::atan2(P_c.cross(t.obs[j].bearing).norm(), P_c.dot(t.obs[j].bearing));
    if (!(angle <= max_angle)) return false;
  }
  return true;
}

double Estimator::DepthFactorSigma(const Track& t) const {
  if (!t.from_depth) return 0.0;
  const double source = t.obs[0].range_sigma_rel;
  if (options_.depth_sigma_from_source && source > 0.0)
    return std::max(source, options_.depth_sigma_rel);
  return options_.depth_sigma_rel;
}

void Estimator::AdoptAnchorRange(Track& t) {
  if (t.reborn) return;
  const double D = t.obs[0].range;
  const bool refused_sigma =
      options_.depth_max_sigma_rel > 0.0 && t.obs[0].range_sigma_rel > options_.depth_max_sigma_rel;
  t.from_depth = options_.use_depth && D > 0.0 && D < options_.depth_delta && !refused_sigma;
  const bool first = options_.use_depth && D > 0.0 && !t.range_counted;
  if (first) {
    t.range_counted = true;
    ++depth_hook_counts_.offered;
    if (refused_sigma) ++depth_hook_counts_.refused_sigma;
  }
  if (t.from_depth && !t.solved) {
    if (!RangeAgreesWithTrack(t, D)) {
      t.from_depth = false;
      return;
    }
    t.inv_depth = 1.0 / D;
    t.solved = true;
    ++depth_hook_counts_.adopted;
  }
}

void Estimator::MarginalizeOldest() {
  Frame& f0 = *frames_[0];
  if (initialized_ && on_keyframe_marginalized) on_keyframe_marginalized(KeyframeAt(0));
  std::set<uint64_t> marginalized;  // tracks whose observations entered the prior
  if (initialized_) {
    std::vector<LinearizableResidual> res;
    std::set<double*> drop = {f0.pose, f0.sb};
    auto no_delete = [](ceres::LossFunction*) {};
    std::shared_ptr<ceres::LossFunction> loss(loss_.get(), no_delete);
    std::shared_ptr<ceres::LossFunction> depth_loss(depth_loss_.get(), no_delete);
    if (prior_)
      res.push_back({std::shared_ptr<ceres::CostFunction>(prior_->MakeFactor()), nullptr,
                     prior_->kept_blocks()});
    if (bias_prior_sb_ == f0.sb) {
      res.push_back({std::shared_ptr<ceres::CostFunction>(MakeBiasPrior()), nullptr, {f0.sb}});
      bias_prior_sb_ = nullptr;  // from now on it lives in the marginalization prior
    }
    if (options_.level_ground_sigma_vz > 0) {
      res.push_back({std::make_shared<ceres::AutoDiffCostFunction<VerticalVelocityResidual, 1, 9>>(
                         new VerticalVelocityResidual(options_.level_ground_sigma_vz)),
                     nullptr,
                     {f0.sb}});
    }
    // The calibration priors live in the marginalization prior from now on.
    for (CrossFactor& x : CalibrationPriors())
      res.push_back({std::shared_ptr<ceres::CostFunction>(x.cost), nullptr, x.blocks});
    if (options_.estimate_extrinsics) extrinsic_prior_pending_ = false;
    if (OffsetsActive()) offset_prior_pending_ = false;
    const ImuPreintegration* pre = frames_[1]->pre.get();
    if (pre && pre->dt() > 0 && pre->dt() <= 10.0) {
      res.push_back({std::shared_ptr<ceres::CostFunction>(MakeImuFactor(pre, options_.gravity)),
                     nullptr,
                     {f0.pose, f0.sb, frames_[1]->pose, frames_[1]->sb}});
    }
    for (auto& [id, t] : tracks_) {
      if (t.start != 0 || !t.solved || t.Views() < 2) continue;
      if (!options_.marginalize_live_tracks && t.obs.size() >= frames_.size()) continue;
      marginalized.insert(id);
      for (size_t j = 1; j < t.obs.size(); ++j) {
        CrossFactor x = TrackFactor(t, j);
        res.push_back({std::shared_ptr<ceres::CostFunction>(x.cost), loss, x.blocks});
      }
      for (CrossFactor& x : CrossFactors(t))
        res.push_back({std::shared_ptr<ceres::CostFunction>(x.cost), loss, x.blocks});
      if (const double rel = DepthFactorSigma(t); rel > 0) {
        res.push_back({std::shared_ptr<ceres::CostFunction>(
                           new ceres::AutoDiffCostFunction<DepthResidual, 1, 1>(
                               new DepthResidual(t.obs[0].range, rel))),
                       depth_loss,
                       {&t.inv_depth}});
      }
      drop.insert(&t.inv_depth);
    }
    // Blocks that only the dropped residuals reach are kept as they are; the prior must not
    // refer to inverse depths that will be re-anchored, so all of those are in `drop`.
    prior_ = MarginalizationPrior::Build(res, drop, PoseManifolds());
  }
  // Move the tracks one frame down; tracks anchored in the leaving frame move their anchor.
  for (auto it = tracks_.begin(); it != tracks_.end();) {
    Track& t = it->second;
    if (t.start == 0) {
      // A track in the prior lives on only as VINS-Mono has it (marginalize_live_tracks).
      const bool in_prior = marginalized.count(it->first) > 0;
      if ((in_prior && !options_.marginalize_live_tracks) || !DropAnchor(t)) {
        it = tracks_.erase(it);
        continue;
      }
    } else {
      --t.start;
    }
    ++it;
  }
  frames_.pop_front();
}

void Estimator::RemoveFrameFromPrior(size_t k) {
  if (!prior_) return;
  const auto& kept = prior_->kept_blocks();
  Frame& f = *frames_[k];
  const bool involved = std::find(kept.begin(), kept.end(), f.pose) != kept.end() ||
                        std::find(kept.begin(), kept.end(), f.sb) != kept.end();
  if (!involved) return;
  std::vector<LinearizableResidual> res = {
      {std::shared_ptr<ceres::CostFunction>(prior_->MakeFactor()), nullptr, kept}};
  prior_ = MarginalizationPrior::Build(res, {f.pose, f.sb}, PoseManifolds());
}

void Estimator::DropSecondNewest() {
  const int n = static_cast<int>(frames_.size());
  const int k = n - 2, newest = n - 1;
  if (initialized_) RemoveFrameFromPrior(k);
  // The newest frame's interval now starts where the dropped frame's began.
  frames_[newest]->stationary = frames_[newest]->stationary && frames_[k]->stationary;
  if (frames_[k]->pre) {
    frames_[k]->pre->Append(*frames_[newest]->pre);
    frames_[newest]->pre = std::move(frames_[k]->pre);
  } else {
    frames_[newest]->pre.reset();
  }
  for (auto it = tracks_.begin(); it != tracks_.end();) {
    Track& t = it->second;
    const int last = t.start + static_cast<int>(t.obs.size()) - 1;
    if (t.start == newest) {
      t.start = k;
    } else if (t.start == k) {
      if (!DropAnchor(t)) {
        it = tracks_.erase(it);
        continue;
      }
    } else if (t.start < k && last >= k) {
      t.obs.erase(t.obs.begin() + (k - t.start));
    }
    ++it;
  }
  frames_.erase(frames_.begin() + k);
}

ceres::CostFunction* Estimator::MakeBiasPrior() const {
  return new ceres::AutoDiffCostFunction<BiasPriorResidual, 6, 9>(new BiasPriorResidual(
      options_.accel_bias_prior_sigma, options_.gyro_bias_prior_sigma, gyro_prior_mean_));
}

void Estimator::Reset() {
  // The calibration learned so far survives; its prior restarts about it.
  extrinsic_prior_pending_ = offset_prior_pending_ = true;
  extrinsic_basis_.clear();  // the prior alone supports nothing
  initialized_t_ = -1.0;
  dt_prior_ = dt_;
  extrinsics_prior_ = extrinsics_;
  bias_prior_sb_ = nullptr;
  gyro_prior_mean_ = Vec3::Zero();
  frames_.clear();
  tracks_.clear();
  ended_.clear();
  prior_.reset();
  initialized_ = false;
  ++resets_;
}

EstimatorState Estimator::State() const {
  EstimatorState s;
  s.initialized = initialized_;
  if (frames_.empty()) return s;
  const Frame& f = *frames_.back();
  s.t_ns = f.t_ns;
  s.T_w_b = BlockToSE3(f.pose);
  s.v_w = Vec3(f.sb);
  s.accel_bias = Vec3(f.sb + 3);
  s.gyro_bias = Vec3(f.sb + 6);
  return s;
}

std::vector<EstimatorState> Estimator::WindowStates() const {
  std::vector<EstimatorState> out;
  for (const auto& f : frames_) {
    EstimatorState s;
    s.initialized = initialized_;
    s.t_ns = f->t_ns;
    s.T_w_b = BlockToSE3(f->pose);
    s.v_w = Vec3(f->sb);
    s.accel_bias = Vec3(f->sb + 3);
    s.gyro_bias = Vec3(f->sb + 6);
    out.push_back(s);
  }
  return out;
}

Vec3 Estimator::gyro_bias() const {
  if (frames_.empty() || !initialized_) return Vec3::Zero();
  return Vec3(frames_.back()->sb + 6);
}

int Estimator::SolvedTracks() const {
  int n = 0;
  for (const auto& [id, t] : tracks_) n += t.solved && t.Views() >= 2;
  return n;
}

WindowKeyframe Estimator::KeyframeAt(size_t k) const {
  WindowKeyframe kf;
  kf.t_ns = frames_[k]->t_ns;
  kf.T_w_b = BodyPose(k);
  kf.segment = resets_;
  for (const auto& [id, t] : tracks_) {
    const size_t start = static_cast<size_t>(t.start);
    if (!t.solved || k < start || k >= start + t.obs.size()) continue;
    KeyframePoint p;
    p.id = id;
    p.camera = t.camera;
    p.px = t.obs[k - start].px;
    p.p_w = CameraPose(start, t.camera) * (t.obs[0].bearing / t.inv_depth);
    if (p.p_w.allFinite()) kf.points.push_back(p);
  }
  return kf;
}

std::vector<WindowKeyframe> Estimator::WindowKeyframes() const {
  std::vector<WindowKeyframe> out;
  if (!initialized_) return out;
  for (size_t k = 0; k < frames_.size(); ++k) out.push_back(KeyframeAt(k));
  return out;
}

std::vector<Vec3> Estimator::WindowPoints() const {
  std::vector<Vec3> pts;
  for (const auto& [id, t] : tracks_) {
    if (!t.solved) continue;
    pts.push_back(CameraPose(t.start, t.camera) * (t.obs[0].bearing / t.inv_depth));
  }
  return pts;
}

}  // namespace mfvins
