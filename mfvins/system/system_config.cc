#include "mfvins/system/system_config.h"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <filesystem>
#include <set>

#include "mfvins/io/config_error.h"

namespace mfvins {
namespace {

class Section {
 public:
  Section(const YAML::Node& node, std::string file, std::string prefix, std::set<std::string> known)
      : node_(node), file_(std::move(file)), prefix_(std::move(prefix)), known_(std::move(known)) {
    if (node_ && !node_.IsMap()) throw ConfigError(file_, prefix_, "expected a mapping");
    if (!node_) return;
    for (const auto& kv : node_) {
      const std::string key = kv.first.as<std::string>();
      if (known_.count(key)) continue;
      std::string hint;
      int best = 3;
      for (const std::string& k : known_) {
        const int d = EditDistance(key, k);
        if (d < best) {
          best = d;
          hint = k;
        }
      }
      throw ConfigError(file_, prefix_ + key,
                        hint.empty() ? "unknown key" : "unknown key, did you mean '" + hint + "'?");
    }
  }

  template <typename T>
  void Get(const std::string& key, T* out) const {
    if (!node_ || !node_[key]) return;
    try {
      *out = node_[key].as<T>();
    } catch (const YAML::Exception&) {
      throw ConfigError(file_, prefix_ + key, "has the wrong type");
    }
  }
  // A missing section has only missing children (not a null one, which is not a mapping).
  YAML::Node Child(const std::string& key) const { return node_ ? node_[key] : node_; }

 private:
  YAML::Node node_;
  std::string file_, prefix_;
  std::set<std::string> known_;
};

}  // namespace

SystemConfig LoadSystemConfig(const std::string& path, const std::vector<std::string>& overrides) {
  if (!std::filesystem::exists(path)) throw ConfigError(path, "", "file not found");
  YAML::Node root;
  try {
    root = YAML::LoadFile(path);
  } catch (const YAML::Exception& e) {
    throw ConfigError(path, "", std::string("not valid YAML: ") + e.what());
  }
  // Overrides go into the document before it is read, so they meet the same key and type
  // checks as the file's own lines.
  for (const std::string& o : overrides) {
    const size_t eq = o.find('=');
    if (eq == std::string::npos || eq == 0)
      throw ConfigError(path, o, "an override is section.key=value");
    const std::string key = o.substr(0, eq);
    YAML::Node value;
    try {
      value = YAML::Load(o.substr(eq + 1));
    } catch (const YAML::Exception& e) {
      throw ConfigError(path, key, std::string("override value is not valid YAML: ") + e.what());
    }
    std::vector<std::string> parts;
    for (size_t b = 0;;) {
      const size_t dot = key.find('.', b);
      parts.push_back(key.substr(b, dot == std::string::npos ? std::string::npos : dot - b));
      if (dot == std::string::npos) break;
      b = dot + 1;
    }
    if (std::any_of(parts.begin(), parts.end(), [](const std::string& p) { return p.empty(); }))
      throw ConfigError(path, key, "an override is section.key=value");
    std::vector<YAML::Node> chain = {root};  // yaml-cpp nodes are handles: keep each level
    for (size_t i = 0; i + 1 < parts.size(); ++i) {
      YAML::Node next = chain.back()[parts[i]];
      if (next.IsDefined() && !next.IsMap())
        throw ConfigError(path, key, "'" + parts[i] + "' is not a section");
      chain.push_back(next);
    }
    chain.back()[parts.back()] = value;
  }
  SystemConfig c;
  const Section top(root, path, "",
                    {"name", "cameras", "frontend", "estimator", "loop", "depth", "pipeline"});
  top.Get("name", &c.name);
  top.Get("pipeline", &c.pipeline);
  top.Get("cameras", &c.cameras);
  if (c.cameras.empty()) throw ConfigError(path, "cameras", "needs at least one camera");

  FrontendOptions& f = c.frontend;
  const Section fe(top.Child("frontend"), path, "frontend.",
                   {"detector",
                    "max_features",
                    "imu_prediction",
                    "ransac",
                    "outlier_filter",
                    "tau",
                    "lens_fov_deg",
                    "forward_backward",
                    "fast_threshold",
                    "fast_kernel",
                    "grid_rows",
                    "grid_cols",
                    "mask_radius",
                    "lk_window",
                    "lk_levels",
                    "lk_epsilon_px",
                    "lk_max_iterations",
                    "parallel",
                    "health_checks",
                    "dark_mean",
                    "covered_contrast",
                    "exposure_jump_ratio",
                    "reference_refine",
                    "reference_drop",
                    "reference_window",
                    "reference_lk_window",
                    "reference_min_zncc",
                    "reference_max_shift_px",
                    "reference_max_age",
                    "end_slid_tracks",
                    "long_baseline_lags",
                    "long_baseline_threshold_rad",
                    "long_baseline_split",
                    "split_age",
                    "cross_camera"});
  std::string detector = DetectorName(f.detector.type);
  fe.Get("detector", &detector);
  try {
    f.detector.type = ParseDetectorType(detector);
  } catch (const std::exception&) {
    throw ConfigError(path, "frontend.detector", "expected grid_fast, shi_tomasi or harris");
  }
  fe.Get("max_features", &f.max_features);
  fe.Get("imu_prediction", &f.imu_prediction);
  fe.Get("ransac", &f.ransac);
  fe.Get("outlier_filter", &f.normalized_plane_filter);
  fe.Get("tau", &f.tau);
  fe.Get("lens_fov_deg", &f.lens_fov_deg);
  fe.Get("forward_backward", &f.forward_backward);
  fe.Get("fast_threshold", &f.detector.fast_threshold);
  std::string fast_kernel = "auto";
  fe.Get("fast_kernel", &fast_kernel);
  try {
    f.detector.fast_kernel = ParseFast9Kernel(fast_kernel);
  } catch (const std::exception&) {
    throw ConfigError(path, "frontend.fast_kernel", "expected auto, avx2, avx512 or opencv");
  }
  if (!Fast9KernelAvailable(f.detector.fast_kernel))
    throw ConfigError(path, "frontend.fast_kernel",
                      "'" + fast_kernel + "' needs an instruction set this CPU lacks");
  fe.Get("grid_rows", &f.detector.grid_rows);
  fe.Get("grid_cols", &f.detector.grid_cols);
  fe.Get("mask_radius", &f.mask_radius);
  fe.Get("lk_window", &f.lk_window);
  fe.Get("lk_levels", &f.lk_levels);
  fe.Get("lk_epsilon_px", &f.lk_epsilon_px);
  fe.Get("lk_max_iterations", &f.lk_max_iterations);
  if (!(f.lk_epsilon_px > 0)) throw ConfigError(path, "frontend.lk_epsilon_px", "must be positive");
  if (f.lk_max_iterations < 1)
    throw ConfigError(path, "frontend.lk_max_iterations", "must be at least 1");
  fe.Get("parallel", &f.parallel);
  std::string refine = ReferenceRefineName(f.reference_refine);
  fe.Get("reference_refine", &refine);
  try {
    f.reference_refine = ParseReferenceRefine(refine);
  } catch (const std::exception&) {
    throw ConfigError(path, "frontend.reference_refine", "expected off, translation or affine");
  }
  fe.Get("reference_drop", &f.reference_drop);
  fe.Get("end_slid_tracks", &f.end_slid_tracks);
  fe.Get("long_baseline_lags", &f.long_baseline_lags);
  for (int lag : f.long_baseline_lags)
    if (lag < 1)
      throw ConfigError(path, "frontend.long_baseline_lags", "every lag must be at least 1 frame");
  fe.Get("long_baseline_threshold_rad", &f.long_baseline_threshold_rad);
  fe.Get("long_baseline_split", &f.long_baseline_split);
  fe.Get("split_age", &f.split_age);
  if (f.split_age < 0) throw ConfigError(path, "frontend.split_age", "must be 0 (off) or more");
  if (!(f.long_baseline_threshold_rad > 0))
    throw ConfigError(path, "frontend.long_baseline_threshold_rad", "must be positive");
  fe.Get("reference_window", &f.reference_window);
  fe.Get("reference_lk_window", &f.reference_lk_window);
  if (f.reference_lk_window != 0 && (f.reference_lk_window < 5 || f.reference_lk_window % 2 == 0))
    throw ConfigError(path, "frontend.reference_lk_window",
                      "must be 0 (lk_window) or odd and at least 5");
  fe.Get("reference_min_zncc", &f.reference_min_zncc);
  fe.Get("reference_max_shift_px", &f.reference_max_shift_px);
  if (f.reference_window < 5 || f.reference_window % 2 == 0)
    throw ConfigError(path, "frontend.reference_window", "must be odd and at least 5");
  fe.Get("reference_max_age", &f.reference_max_age);
  if (!(f.reference_max_shift_px > 0))
    throw ConfigError(path, "frontend.reference_max_shift_px", "must be positive");
  if (f.reference_max_age < 1)
    throw ConfigError(path, "frontend.reference_max_age", "must be at least 1");
  fe.Get("health_checks", &f.health_checks);
  fe.Get("dark_mean", &f.dark_mean);
  fe.Get("covered_contrast", &f.covered_contrast);
  fe.Get("exposure_jump_ratio", &f.exposure_jump_ratio);
  if (f.detector.fast_threshold < 0 || f.detector.fast_threshold > 255)
    throw ConfigError(path, "frontend.fast_threshold", "must be within [0, 255]");
  CrossCameraOptions& x = f.cross_camera;
  const Section xc(fe.Child("cross_camera"), path, "frontend.cross_camera.",
                   {"enabled", "margin_deg", "max_incidence_deg", "min_depth_m", "max_epipolar_px",
                    "min_zncc", "min_peak_ratio", "backward_px", "patch_half", "max_per_pair",
                    "every_frames", "prior_window"});
  xc.Get("enabled", &x.enabled);
  xc.Get("margin_deg", &x.margin_deg);
  xc.Get("max_incidence_deg", &x.max_incidence_deg);
  xc.Get("min_depth_m", &x.min_depth_m);
  xc.Get("max_epipolar_px", &x.max_epipolar_px);
  xc.Get("min_zncc", &x.min_zncc);
  xc.Get("min_peak_ratio", &x.min_peak_ratio);
  xc.Get("backward_px", &x.backward_px);
  xc.Get("patch_half", &x.patch_half);
  xc.Get("max_per_pair", &x.max_per_pair);
  xc.Get("every_frames", &x.every_frames);
  xc.Get("prior_window", &x.prior_window);
  if (!(x.prior_window == 0 || x.prior_window > 1))
    throw ConfigError(path, "frontend.cross_camera.prior_window", "must be 0 (off) or above 1");
  if (!(x.min_depth_m > 0))
    throw ConfigError(path, "frontend.cross_camera.min_depth_m", "must be positive");
  if (x.patch_half < 2 || x.patch_half > 15)
    throw ConfigError(path, "frontend.cross_camera.patch_half", "must be within [2, 15]");
  if (!(x.max_epipolar_px > 0))
    throw ConfigError(path, "frontend.cross_camera.max_epipolar_px", "must be positive");

  EstimatorOptions& e = c.estimator;
  const Section es(top.Child("estimator"), path, "estimator.",
                   {"window",
                    "sfm_cameras",
                    "sigma_px",
                    "sigma_px_per_frame",
                    "along_flow_sigma_factor",
                    "pixel_whitening",
                    "robust_px",
                    "robust_loss",
                    "keyframe_parallax_px",
                    "keyframe_min_tracked",
                    "max_iterations",
                    "max_solver_time_s",
                    "threads",
                    "min_depth",
                    "max_depth",
                    "outlier_px",
                    "slide_px",
                    "slide_frames",
                    "slide_median_factor",
                    "slide_max_fraction",
                    "max_scale_change",
                    "slide_reference",
                    "marginalize_live_tracks",
                    "time_offset_compensation",
                    "use_cross_camera",
                    "cross_camera_all_views",
                    "init_min_cross_landmarks",
                    "estimate_extrinsics",
                    "estimate_time_offsets",
                    "time_offset_prior_ms",
                    "time_offset_settle_s",
                    "extrinsic_prior_deg",
                    "extrinsic_prior_mm",
                    "extrinsic_update",
                    "extrinsic_support_deg",
                    "extrinsic_support_mm",
                    "use_depth",
                    "depth_delta",
                    "depth_sigma_rel",
                    "depth_sigma_from_source",
                    "depth_max_sigma_rel",
                    "depth_huber",
                    "depth_check_observations",
                    "depth_check_px",
                    "depth_edge_rel",
                    "depth_edge_radius_px",
                    "init_min_accel_std",
                    "init_min_parallax_deg",
                    "init_min_shared",
                    "init_min_travel_m",
                    "init_max_scale_sigma",
                    "init_min_keyframe_gap_s",
                    "init_keyframe_interval_s",
                    "init_max_gyro_bias",
                    "init_max_rotation_error_deg",
                    "accel_bias_prior_sigma",
                    "gyro_bias_prior_sigma",
                    "accel_range",
                    "gyro_range",
                    "max_imu_gap_s",
                    "gap_accel_sigma",
                    "gap_gyro_sigma",
                    "zero_velocity",
                    "zupt_max_px",
                    "zupt_min_tracks",
                    "zupt_max_accel_dev",
                    "zupt_max_gyro",
                    "static_init_min_s",
                    "zupt_sigma_v",
                    "level_ground_sigma_vz",
                    "zupt_sigma_p",
                    "zupt_sigma_deg"});
  es.Get("window", &e.window);
  es.Get("sfm_cameras", &e.sfm_cameras);
  es.Get("sigma_px", &e.sigma_px);
  es.Get("sigma_px_per_frame", &e.sigma_px_per_frame);
  es.Get("along_flow_sigma_factor", &e.along_flow_sigma_factor);
  es.Get("pixel_whitening", &e.pixel_whitening);
  es.Get("robust_px", &e.robust_px);
  es.Get("robust_loss", &e.robust_loss);
  if (e.robust_loss != "huber" && e.robust_loss != "cauchy")
    throw ConfigError(path, "estimator.robust_loss", "expected huber or cauchy");
  es.Get("keyframe_parallax_px", &e.keyframe_parallax_px);
  es.Get("keyframe_min_tracked", &e.keyframe_min_tracked);
  es.Get("max_iterations", &e.max_iterations);
  es.Get("max_solver_time_s", &e.max_solver_time_s);
  es.Get("threads", &e.threads);
  es.Get("min_depth", &e.min_depth);
  es.Get("max_depth", &e.max_depth);
  es.Get("outlier_px", &e.outlier_px);
  es.Get("slide_px", &e.slide_px);
  es.Get("slide_frames", &e.slide_frames);
  if (e.slide_frames < 1) throw ConfigError(path, "estimator.slide_frames", "must be at least 1");
  es.Get("slide_median_factor", &e.slide_median_factor);
  es.Get("slide_max_fraction", &e.slide_max_fraction);
  es.Get("max_scale_change", &e.max_scale_change);
  if (!(e.max_scale_change == 0.0 || e.max_scale_change > 1.0))
    throw ConfigError(path, "estimator.max_scale_change", "must be 0 (off) or more than 1");
  if (!(e.slide_max_fraction > 0 && e.slide_max_fraction <= 1))
    throw ConfigError(path, "estimator.slide_max_fraction", "must be within (0, 1]");
  es.Get("slide_reference", &e.slide_reference);
  if (e.slide_reference != "anchor" && e.slide_reference != "best_point")
    throw ConfigError(path, "estimator.slide_reference", "expected anchor or best_point");
  es.Get("marginalize_live_tracks", &e.marginalize_live_tracks);
  es.Get("time_offset_compensation", &e.time_offset_compensation);
  es.Get("use_cross_camera", &e.use_cross_camera);
  es.Get("cross_camera_all_views", &e.cross_camera_all_views);
  es.Get("init_min_cross_landmarks", &e.init_min_cross_landmarks);
  es.Get("estimate_extrinsics", &e.estimate_extrinsics);
  es.Get("estimate_time_offsets", &e.estimate_time_offsets);
  es.Get("time_offset_prior_ms", &e.time_offset_prior_ms);
  es.Get("time_offset_settle_s", &e.time_offset_settle_s);
  es.Get("extrinsic_prior_deg", &e.extrinsic_prior_deg);
  es.Get("extrinsic_prior_mm", &e.extrinsic_prior_mm);
  es.Get("extrinsic_update", &e.extrinsic_update);
  if (e.extrinsic_update != "all" && e.extrinsic_update != "supported")
    throw ConfigError(path, "estimator.extrinsic_update", "expected all or supported");
  es.Get("extrinsic_support_deg", &e.extrinsic_support_deg);
  es.Get("extrinsic_support_mm", &e.extrinsic_support_mm);
  if (!(e.extrinsic_support_deg > 0) || !(e.extrinsic_support_mm > 0))
    throw ConfigError(path, "estimator.extrinsic_support_deg",
                      "extrinsic_support_deg and _mm must be positive");
  es.Get("use_depth", &e.use_depth);
  es.Get("depth_delta", &e.depth_delta);
  es.Get("depth_sigma_rel", &e.depth_sigma_rel);
  es.Get("depth_sigma_from_source", &e.depth_sigma_from_source);
  es.Get("depth_max_sigma_rel", &e.depth_max_sigma_rel);
  if (!(e.depth_sigma_rel >= 0))
    throw ConfigError(path, "estimator.depth_sigma_rel", "must be >= 0");
  if (!(e.depth_max_sigma_rel >= 0))
    throw ConfigError(path, "estimator.depth_max_sigma_rel", "must be >= 0 (0: no gate)");
  es.Get("depth_huber", &e.depth_huber);
  es.Get("depth_check_observations", &e.depth_check_observations);
  es.Get("depth_check_px", &e.depth_check_px);
  es.Get("depth_edge_rel", &e.depth_edge_rel);
  es.Get("depth_edge_radius_px", &e.depth_edge_radius_px);
  if (e.depth_edge_radius_px < 0 || e.depth_edge_radius_px > 16)
    throw ConfigError(path, "estimator.depth_edge_radius_px", "must be within [0, 16]");
  es.Get("init_min_accel_std", &e.init_min_accel_std);
  es.Get("init_min_parallax_deg", &e.init_min_parallax_deg);
  es.Get("init_min_shared", &e.init_min_shared);
  es.Get("init_min_travel_m", &e.init_min_travel_m);
  es.Get("init_max_scale_sigma", &e.init_max_scale_sigma);
  es.Get("init_min_keyframe_gap_s", &e.init_min_keyframe_gap_s);
  es.Get("init_keyframe_interval_s", &e.init_keyframe_interval_s);
  es.Get("accel_bias_prior_sigma", &e.accel_bias_prior_sigma);
  es.Get("gyro_bias_prior_sigma", &e.gyro_bias_prior_sigma);
  es.Get("accel_range", &e.accel_range);
  es.Get("gyro_range", &e.gyro_range);
  es.Get("max_imu_gap_s", &e.max_imu_gap_s);
  es.Get("gap_accel_sigma", &e.gap_accel_sigma);
  es.Get("gap_gyro_sigma", &e.gap_gyro_sigma);
  es.Get("zero_velocity", &e.zero_velocity);
  es.Get("zupt_max_px", &e.zupt_max_px);
  es.Get("zupt_min_tracks", &e.zupt_min_tracks);
  es.Get("zupt_max_accel_dev", &e.zupt_max_accel_dev);
  es.Get("zupt_max_gyro", &e.zupt_max_gyro);
  es.Get("static_init_min_s", &e.static_init_min_s);
  es.Get("zupt_sigma_v", &e.zupt_sigma_v);
  es.Get("level_ground_sigma_vz", &e.level_ground_sigma_vz);
  es.Get("zupt_sigma_p", &e.zupt_sigma_p);
  es.Get("zupt_sigma_deg", &e.zupt_sigma_deg);
  es.Get("init_max_gyro_bias", &e.init_max_gyro_bias);
  es.Get("init_max_rotation_error_deg", &e.init_max_rotation_error_deg);
  if (e.window < 4) throw ConfigError(path, "estimator.window", "must be at least 4");
  if (e.sigma_px <= 0) throw ConfigError(path, "estimator.sigma_px", "must be positive");
  if (!(e.sigma_px_per_frame >= 0))
    throw ConfigError(path, "estimator.sigma_px_per_frame", "must be zero or positive");
  if (!(e.along_flow_sigma_factor >= 1.0))
    throw ConfigError(path, "estimator.along_flow_sigma_factor", "must be 1 (off) or more");
  for (int s : e.sfm_cameras) {
    if (std::find(c.cameras.begin(), c.cameras.end(), s) == c.cameras.end())
      throw ConfigError(path, "estimator.sfm_cameras",
                        "camera " + std::to_string(s) + " is not in 'cameras'");
  }

  LoopOptions& l = c.loop;
  const Section lo(top.Child("loop"), path, "loop.",
                   {"enabled",
                    "camera",
                    "vocabulary",
                    "threaded",
                    "corners",
                    "fast_threshold",
                    "min_age_s",
                    "min_normalized_score",
                    "candidates",
                    "consistency",
                    "consistency_window",
                    "max_hamming",
                    "ratio",
                    "min_inliers",
                    "ransac_px",
                    "max_roll_pitch_deg",
                    "max_drift_yaw_deg",
                    "max_drift_m",
                    "max_distance_m",
                    "sequential_edges",
                    "sigma_t",
                    "sigma_yaw_deg",
                    "odometry_drift",
                    "odometry_yaw_drift_deg_per_m",
                    "loop_sigma_t",
                    "loop_sigma_yaw_deg",
                    "loop_huber"});
  lo.Get("enabled", &l.enabled);
  lo.Get("camera", &l.camera);
  // The vocabulary: relative to the configuration file's folder; by default the one trained
  // for the garage, in the repository's vocab/.
  const std::filesystem::path dir = std::filesystem::path(path).parent_path();
  l.vocabulary = (dir / ".." / "vocab" / "garage_k10_l5.mfvoc").lexically_normal().string();
  std::string v;
  lo.Get("vocabulary", &v);
  if (!v.empty()) {
    l.vocabulary =
        std::filesystem::path(v).is_absolute() ? v : (dir / v).lexically_normal().string();
  }
  lo.Get("threaded", &l.threaded);
  lo.Get("corners", &l.corners);
  lo.Get("fast_threshold", &l.fast_threshold);
  lo.Get("min_age_s", &l.min_age_s);
  lo.Get("min_normalized_score", &l.min_normalized_score);
  lo.Get("candidates", &l.candidates);
  lo.Get("consistency", &l.consistency);
  lo.Get("consistency_window", &l.consistency_window);
  lo.Get("max_hamming", &l.max_hamming);
  lo.Get("ratio", &l.ratio);
  lo.Get("min_inliers", &l.min_inliers);
  lo.Get("ransac_px", &l.ransac_px);
  lo.Get("max_roll_pitch_deg", &l.max_roll_pitch_deg);
  lo.Get("max_drift_yaw_deg", &l.max_drift_yaw_deg);
  lo.Get("max_drift_m", &l.max_drift_m);
  lo.Get("max_distance_m", &l.max_distance_m);
  lo.Get("sequential_edges", &l.pose_graph.sequential_edges);
  lo.Get("sigma_t", &l.pose_graph.sigma_t);
  lo.Get("sigma_yaw_deg", &l.pose_graph.sigma_yaw_deg);
  lo.Get("odometry_drift", &l.pose_graph.odometry_drift);
  lo.Get("odometry_yaw_drift_deg_per_m", &l.pose_graph.odometry_yaw_drift_deg_per_m);
  lo.Get("loop_sigma_t", &l.pose_graph.loop_sigma_t);
  lo.Get("loop_sigma_yaw_deg", &l.pose_graph.loop_sigma_yaw_deg);
  lo.Get("loop_huber", &l.pose_graph.loop_huber);
  if (l.enabled && std::find(c.cameras.begin(), c.cameras.end(), l.camera) == c.cameras.end())
    throw ConfigError(path, "loop.camera",
                      "camera " + std::to_string(l.camera) + " is not in 'cameras'");
  if (l.min_inliers < 6) throw ConfigError(path, "loop.min_inliers", "must be at least 6");
  if (l.fast_threshold < 0 || l.fast_threshold > 255)
    throw ConfigError(path, "loop.fast_threshold", "must be within [0, 255]");

  DepthSourceOptions& d = c.depth;
  const Section de(
      top.Child("depth"), path, "depth.",
      {"source", "model", "threads", "sensor_noise", "bias_rel", "sigma_rel", "dropout"});
  std::string source = "sensor";
  de.Get("source", &source);
  if (source == "sensor") {
    d.source = DepthSourceOptions::Source::kSensor;
  } else if (source == "learned") {
    d.source = DepthSourceOptions::Source::kLearned;
  } else if (source == "rendered") {
    d.source = DepthSourceOptions::Source::kRendered;
  } else {
    throw ConfigError(path, "depth.source", "'" + source + "' is not sensor, learned or rendered");
  }
  for (const auto& [key, value] : {std::pair<const char*, double*>{"bias_rel", &d.bias_rel},
                                   {"sigma_rel", &d.sigma_rel},
                                   {"dropout", &d.dropout}}) {
    de.Get(key, value);
    if (*value != 0.0 && d.source != DepthSourceOptions::Source::kRendered)
      throw ConfigError(path, std::string("depth.") + key,
                        "is the error model of source: rendered only");
  }
  if (!(d.bias_rel > -0.5 && d.bias_rel < 0.5))
    throw ConfigError(path, "depth.bias_rel", "must be within (-0.5, 0.5)");
  if (!(d.sigma_rel >= 0.0 && d.sigma_rel < 0.5))
    throw ConfigError(path, "depth.sigma_rel", "must be within [0, 0.5)");
  if (!(d.dropout >= 0.0 && d.dropout < 1.0))
    throw ConfigError(path, "depth.dropout", "must be within [0, 1)");
  d.model = (dir / ".." / "models" / "fisheye_depth.pt").lexically_normal().string();
  std::string m;
  de.Get("model", &m);
  if (!m.empty())
    d.model = std::filesystem::path(m).is_absolute() ? m : (dir / m).lexically_normal().string();
  de.Get("threads", &d.threads);
  if (d.threads < 1) throw ConfigError(path, "depth.threads", "must be at least 1");
  de.Get("sensor_noise", &d.sensor_noise);
  if (d.sensor_noise != "none" && d.sensor_noise != "d455")
    throw ConfigError(path, "depth.sensor_noise", "'" + d.sensor_noise + "' is not none or d455");
  return c;
}

}  // namespace mfvins
