#include "apps/vio_run.h"

#include <yaml-cpp/yaml.h>

#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <opencv2/imgcodecs.hpp>
#include <sstream>

#include "apps/stop_signals.h"
#include "mfvins/eval/track_oracle.h"
#include "mfvins/eval/trajectory_plot.h"
#include "mfvins/frontend/frontend_debug.h"
#include "mfvins/io/euroc_dataset.h"
#include "mfvins/system/vio_system.h"
#include "sim/depth_sensor.h"
#include "sim/simulation.h"

namespace mfvins::app {
namespace fs = std::filesystem;
namespace {

std::string JsonEscape(const std::string& s) {
  std::string o;
  for (char c : s) {
    if (c == '"' || c == '\\') o += '\\';
    o += c;
  }
  return o;
}

// The noise seed a simulated dataset was rendered with (its sim_info.yaml; written as 0 or
// absent before noise seeds existed), -1 for a dataset the simulator did not write.
int64_t SimulatedNoiseSeed(const std::string& dataset) {
  const fs::path info = fs::path(dataset) / "sim_info.yaml";
  if (!fs::exists(info)) return -1;
  try {
    const YAML::Node n = YAML::LoadFile(info.string());
    return n["noise_seed"] ? n["noise_seed"].as<int64_t>() : 0;
  } catch (const YAML::Exception& e) {
    throw std::runtime_error(info.string() + ": unreadable (" + e.what() + ")");
  }
}

// The calibration a run ends with (the estimator's, where it estimates any) against the one it
// was handed and, for a simulated rig, the truth: result.json "calibration", and a Kalibr
// camchain of the configured cameras beside the trajectory.
struct CalibrationSample {
  double t = 0.0;  // data seconds from the first frame
  std::vector<double> shift_s;
  std::vector<SE3> T_b_c;
  // extrinsic_update "supported": per camera, the translation and rotation directions the
  // window's information pins (Estimator::ExtrinsicSupport).
  std::vector<std::array<int, 2>> support;
};

double AngleDeg(const Quat& a, const Quat& b) {
  return 2.0 * std::asin(std::min(1.0, (a.conjugate() * b).vec().norm())) * 180.0 / M_PI;
}

std::string JsonList(const std::vector<double>& v, double scale) {
  std::string s = "[";
  char b[32];
  for (size_t i = 0; i < v.size(); ++i) {
    std::snprintf(b, sizeof(b), "%s%.4f", i ? ", " : "", v[i] * scale);
    s += b;
  }
  return s + "]";
}

// Errors of a calibration sample against a rig: time shift [s], rotation [deg], translation [m].
void CalibrationErrors(const CalibrationSample& c, const CameraRig& truth, std::vector<double>* dt,
                       std::vector<double>* rot, std::vector<double>* trans) {
  for (size_t k = 0; k < c.shift_s.size() && k < truth.cameras.size(); ++k) {
    const SE3 T = truth.cameras[k].T_b_c();
    dt->push_back(c.shift_s[k] - truth.cameras[k].timeshift_cam_imu);
    rot->push_back(AngleDeg(c.T_b_c[k].rotation(), T.rotation()));
    trans->push_back((c.T_b_c[k].translation() - T.translation()).norm());
  }
}

std::string CalibrationJson(const CameraRig& handed, const CalibrationSample& final_c,
                            const std::vector<CalibrationSample>& over_time, const CameraRig* truth,
                            const EstimatorOptions& eo) {
  std::ostringstream j;
  j << "{\"estimated\": {\"time_offsets\": " << (eo.estimate_time_offsets ? "true" : "false")
    << ", \"extrinsics\": " << (eo.estimate_extrinsics ? "true" : "false")
    << ", \"extrinsic_update\": \"" << eo.extrinsic_update
    << "\"}, \"truth\": " << (truth ? "true" : "false");
  CalibrationSample h;
  for (const CameraCalibration& c : handed.cameras) {
    h.shift_s.push_back(c.timeshift_cam_imu);
    h.T_b_c.push_back(c.T_b_c());
  }
  j << ", \"timeshift_ms\": {\"handed\": " << JsonList(h.shift_s, 1e3)
    << ", \"final\": " << JsonList(final_c.shift_s, 1e3) << "}";
  auto errors = [&](const CalibrationSample& c, const CameraRig& against) {
    std::vector<double> dt, rot, trans;
    CalibrationErrors(c, against, &dt, &rot, &trans);
    return "{\"timeshift_ms\": " + JsonList(dt, 1e3) + ", \"rotation_deg\": " + JsonList(rot, 1.0) +
           ", \"translation_mm\": " + JsonList(trans, 1e3) + "}";
  };
  j << ", \"final_from_handed\": " << errors(final_c, handed);
  if (truth) {
    j << ", \"handed_error\": " << errors(h, *truth)
      << ", \"final_error\": " << errors(final_c, *truth);
  }
  j << ", \"over_time\": [";
  for (size_t i = 0; i < over_time.size(); ++i) {
    char t[32];
    std::snprintf(t, sizeof(t), "%.1f", over_time[i].t);
    j << (i ? ",\n    " : "\n    ") << "{\"t\": " << t
      << ", \"timeshift_ms\": " << JsonList(over_time[i].shift_s, 1e3);
    if (truth) j << ", \"error\": " << errors(over_time[i], *truth);
    if (eo.estimate_extrinsics && eo.extrinsic_update == "supported") {
      j << ", \"extrinsic_support\": [";
      for (size_t c = 0; c < over_time[i].support.size(); ++c)
        j << (c ? ", " : "") << "{\"translation\": " << over_time[i].support[c][0]
          << ", \"rotation\": " << over_time[i].support[c][1] << "}";
      j << "]";
    }
    j << "}";
  }
  j << "]}";
  return j.str();
}

// Unreadable images: the first few named in result.json and on stderr, the rest counted.
constexpr size_t kListedUnreadable = 20;

void ReportUnreadable(const std::vector<std::string>& warnings, size_t* reported) {
  for (; *reported < warnings.size(); ++*reported) {
    if (*reported < kListedUnreadable)
      std::fprintf(stderr, "warning: %s; that camera's image is skipped\n",
                   warnings[*reported].c_str());
    else if (*reported == kListedUnreadable)
      std::fprintf(stderr, "warning: more unreadable images; result.json counts them\n");
  }
}

// The estimator's velocity and biases per frame, for plots against the truth's.
void WriteStates(const std::string& path, const std::vector<EstimatorState>& states) {
  std::ofstream f(path);
  f << "# t [s], v_w (x y z) [m/s], accel bias (x y z) [m/s^2], gyro bias (x y z) [rad/s]\n";
  char line[320];
  for (const EstimatorState& s : states) {
    std::snprintf(line, sizeof(line), "%.9f,%.6f,%.6f,%.6f,%.7f,%.7f,%.7f,%.8f,%.8f,%.8f\n",
                  s.t_ns * 1e-9, s.v_w.x(), s.v_w.y(), s.v_w.z(), s.accel_bias.x(),
                  s.accel_bias.y(), s.accel_bias.z(), s.gyro_bias.x(), s.gyro_bias.y(),
                  s.gyro_bias.z());
    f << line;
  }
}

// Ground truth as StampedPose (seconds).
std::vector<StampedPose> FromStates(const std::vector<GroundTruthState>& gt) {
  std::vector<StampedPose> out;
  for (const auto& s : gt) out.push_back({s.t_ns * 1e-9, s.T_w_b});
  return out;
}

}  // namespace

VioRunOutput RunVioJob(const VioRunInput& in) {
  SystemConfig config = LoadSystemConfig(in.config, in.overrides);
  if (in.tweak) in.tweak(config);
  const bool with_depth = config.NeedsSensorDepth();
  const bool read_range = with_depth || !in.track_oracle.empty();  // the oracle lifts with it
  std::unique_ptr<sim::Simulation> simulation;
  // The stream the system reads, and the ones it wraps (destroyed after it): clean_stream
  // under injected faults, exact_depth_stream under a depth sensor model.
  std::unique_ptr<SensorStream> clean_stream, exact_depth_stream, stream;
  std::array<int, 3> reader_drops = {0, 0, 0};  // IMU out of order, IMU non-finite, frames
  std::vector<StampedPose> gt;
  std::string input_name;
  int64_t noise_seed = -1;
  if (!in.dataset.empty()) {
    EurocDataset ds = LoadEurocDataset(in.dataset);
    for (const std::string& w : ds.warnings) std::fprintf(stderr, "warning: %s\n", w.c_str());
    if (config.estimator.use_depth &&
        config.depth.source == DepthSourceOptions::Source::kRendered &&
        (!fs::exists(fs::path(in.dataset) / "sim_info.yaml") || ds.depth.empty()))
      throw std::runtime_error(in.dataset +
                               ": depth.source rendered reads a simulated dataset's own range "
                               "images (sim_info.yaml and mav0/depth*), and this one has none");
    if (with_depth && ds.depth.empty())
      throw std::runtime_error(in.dataset + ": configuration '" + config.name +
                               "' uses depth but the dataset has no depth{i} folders");
    if (!in.track_oracle.empty() && (ds.depth.empty() || ds.ground_truth.empty()))
      throw std::runtime_error(in.dataset +
                               ": --track-oracle needs ground truth and range images "
                               "(mav0/state_groundtruth_estimate0, mav0/depth*)");
    gt = FromStates(ds.ground_truth);
    input_name = in.dataset;
    reader_drops = {ds.dropped_imu_out_of_order, ds.dropped_imu_non_finite,
                    ds.dropped_frames_out_of_order};
    stream = std::make_unique<EurocStream>(std::move(ds), read_range);
    noise_seed = SimulatedNoiseSeed(in.dataset);
  } else {
    sim::SimulationOptions so;
    so.duration = in.duration;
    sim::Scenario scenario = sim::LoadScenario(in.scenario, in.root);
    sim::ApplyNoiseSeed(&scenario, in.noise_seed);
    noise_seed = static_cast<int64_t>(in.noise_seed);
    simulation = std::make_unique<sim::Simulation>(std::move(scenario), so);
    for (double t = 0.0; t <= simulation->duration(); t += 0.01) {
      gt.push_back({simulation->ToNs(t) * 1e-9, simulation->trajectory().Pose(t)});
    }
    input_name = in.scenario;
    stream = std::make_unique<sim::SimulatedStream>(*simulation, read_range);
    if (!simulation->scenario().faults.empty()) {
      clean_stream = std::move(stream);
      stream =
          std::make_unique<sim::FaultInjectingStream>(*clean_stream, simulation->scenario().faults);
    }
  }
  const sim::RenderedDepthError rendered_error{config.depth.bias_rel, config.depth.sigma_rel,
                                               config.depth.dropout};
  if (with_depth && config.depth.source == DepthSourceOptions::Source::kRendered &&
      !rendered_error.exact()) {
    exact_depth_stream = std::move(stream);
    stream = std::make_unique<sim::DepthSensorStream>(
        *exact_depth_stream,
        sim::RenderedDepthModel(rendered_error,
                                sim::NoiseSeedFor(77, noise_seed > 0 ? noise_seed : 0)));
  } else if (with_depth && config.depth.sensor_noise == "d455") {
    exact_depth_stream = std::move(stream);
    sim::DepthSensorModel d455;
    d455.seed = sim::NoiseSeedFor(d455.seed, noise_seed > 0 ? noise_seed : 0);
    stream = std::make_unique<sim::DepthSensorStream>(*exact_depth_stream, d455);
  }
  fs::create_directories(in.out);
  VioSystem vio(stream->rig(), stream->imu_calibration(), config);
  if (config.frontend.cross_camera.enabled)
    std::fprintf(stderr, "cross-camera matching on camera pairs: %s\n",
                 DescribeCameraPairs(vio.frontend().camera_pairs()).c_str());
  // The rig that made the data, where it is known: a simulated dataset's truth/ (written when
  // its calibration was perturbed), else its own calibration; a scenario's camchain.
  std::unique_ptr<CameraRig> truth_rig;
  {
    CameraRig full;
    bool known = false;
    if (simulation) {
      full = simulation->rig();
      known = true;
    } else if (noise_seed >= 0) {
      full = TrueRigOf(in.dataset, stream->rig());
      known = true;
    }
    if (known) {
      truth_rig = std::make_unique<CameraRig>();
      for (int c : config.cameras)
        if (c >= 0 && static_cast<size_t>(c) < full.cameras.size())
          truth_rig->cameras.push_back(full.cameras[c]);
      if (truth_rig->cameras.size() != vio.rig().cameras.size()) truth_rig.reset();
    }
  }
  std::unique_ptr<TrackOracle> oracle;
  if (!in.track_oracle.empty()) {
    TrackOracleOptions oo;
    oo.mode = ParseTrackOracleMode(in.track_oracle);
    oo.noise_px = in.track_noise_px;
    oo.max_error_px = in.track_max_error_px;
    oo.max_range_spread = in.track_max_range_spread;
    oo.error_on = ParseTrackErrorOn(in.track_error_on);
    oo.error_cameras = in.track_error_cameras;
    oo.max_scale_change = in.track_max_scale_change;
    oo.seed = sim::NoiseSeedFor(1, noise_seed > 0 ? noise_seed : 0);  // a draw per noise seed
    if (exact_depth_stream)
      throw std::runtime_error(
          "--track-oracle lifts with exact ranges: it does not run under "
          "depth.sensor_noise " +
          config.depth.sensor_noise);
    // The truth's pixels come from the rig that rendered the data, not the one handed over.
    oracle = std::make_unique<TrackOracle>(truth_rig ? *truth_rig : vio.rig(), gt, oo);
    vio.feature_filter = [&oracle](const FrameBundle& f, FeatureFrame* ff) {
      oracle->Apply(ff, f.depth);
    };
  }
  int frame_no = 0;
  if (!in.debug_frames.empty()) {
    fs::create_directories(in.debug_frames);
    vio.on_frame = [&](const FrameBundle& f, const FeatureFrame& ff) {
      char name[64];
      std::snprintf(name, sizeof(name), "%06d.png", ++frame_no);
      cv::imwrite((fs::path(in.debug_frames) / name).string(), DrawFrontendMosaic(f.images, ff));
    };
  }
  std::vector<CalibrationSample> calibration_over_time;
  auto sample_calibration = [&vio](double t) {
    return CalibrationSample{t, vio.estimator().TimeShifts(), vio.estimator().Extrinsics(),
                             vio.estimator().ExtrinsicSupport()};
  };
  // Images that data.csv lists but that cannot be read: one line each as the run meets them.
  const auto* euroc = dynamic_cast<const EurocStream*>(stream.get());
  size_t reported_unreadable = 0;
  // The trajectory goes to its file as it is estimated, so that a stopped run keeps it.
  TumTrajectoryWriter trajectory_file((fs::path(in.out) / "trajectory.tum").string());
  VioRunOutput out;
  const auto t0 = std::chrono::steady_clock::now();
  RunVio(
      *stream, vio,
      [&](int frames, double t) {
        if (!in.quiet)
          std::fprintf(stderr, "\r[run %s] %d frames, %.1f s of data%s", config.name.c_str(),
                       frames, t - vio.first_frame_s(),
                       vio.estimator().initialized() ? "" : " (initializing)");
      },
      [&]() {
        trajectory_file.Append(vio.trajectory());
        if (euroc) ReportUnreadable(euroc->warnings(), &reported_unreadable);
        const double t = vio.frontend().Metrics().duration_s;
        if (calibration_over_time.empty() || t >= calibration_over_time.back().t + 1.0)
          calibration_over_time.push_back(sample_calibration(t));
        if (in.stop_signal) out.interrupted_by = in.stop_signal();
        return out.interrupted_by == 0;
      });
  if (!in.quiet) std::fprintf(stderr, "\n");
  if (out.interrupted_by)
    std::fprintf(stderr, "[run %s] %s: stopped after %.1f s of data; writing what was computed\n",
                 config.name.c_str(), SignalName(out.interrupted_by).c_str(),
                 vio.frontend().Metrics().duration_s);
  out.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const auto& traj = vio.trajectory();
  const VioTimings& vt = vio.timings();
  out.data_s = vio.frontend().Metrics().duration_s;  // first to last processed frame
  // Real time is judged on the odometry's own wall time (frontend, learned depth and
  // estimator, overlapped when pipelined), not on reading or rendering the input.
  out.processing_s = vt.wall_ms * 1e-3;
  out.realtime_factor = out.processing_s > 0 ? out.data_s / out.processing_s : 0.0;
  out.initialized = !traj.empty();
  out.resets = vio.estimator().resets();
  if (vio.initialized_at_s() >= 0) out.init_after_s = vio.initialized_at_s() - vio.first_frame_s();
  trajectory_file.Append(traj);  // the poses Finish() added
  WriteStates((fs::path(in.out) / "states.csv").string(), vio.states());
  if (!gt.empty()) WriteTumTrajectory((fs::path(in.out) / "groundtruth.tum").string(), gt);
  out.has_ground_truth = !gt.empty() && traj.size() >= 3;
  if (out.has_ground_truth) {
    out.eval = EvaluateTrajectory(traj, gt, AlignMode::kPosYaw);
    cv::imwrite((fs::path(in.out) / "trajectory.png").string(),
                DrawTrajectoryPlot(traj, gt, out.eval.alignment,
                                   config.name + " on " + fs::path(input_name).stem().string()));
  }

  // Loop closure: the corrected trajectories, and each accepted loop checked against the truth.
  std::string loop_json = "null";
  if (vio.loop()) {
    out.loop_enabled = true;
    out.loop = vio.loop()->stats();
    const std::vector<StampedPose> looped = vio.LoopTrajectory();
    WriteTumTrajectory((fs::path(in.out) / "trajectory_loop.tum").string(), looped);
    WriteTumTrajectory((fs::path(in.out) / "trajectory_relocalized.tum").string(),
                       vio.relocalized_trajectory());
    WriteTumTrajectory((fs::path(in.out) / "loop_keyframes.tum").string(), vio.loop()->Keyframes());
    std::ostringstream lj;
    const LoopStats& ls = out.loop;
    lj << "{\"keyframes\": " << ls.keyframes << ", \"queries\": " << ls.queries
       << ", \"candidates\": " << ls.candidates << ", \"verified\": " << ls.verified
       << ", \"accepted\": " << ls.accepted << ", \"pose_graph_runs\": " << ls.pose_graph_runs
       << ", \"ms_per_keyframe\": {\"describe\": " << ls.describe_ms / std::max(1, ls.keyframes)
       << ", \"query\": " << ls.query_ms / std::max(1, ls.keyframes)
       << ", \"verify\": " << ls.verify_ms / std::max(1, ls.keyframes)
       << "}, \"pose_graph_ms_per_run\": " << ls.pose_graph_ms / std::max(1, ls.pose_graph_runs);
    if (out.has_ground_truth) {
      out.eval_loop = EvaluateTrajectory(looped, gt, AlignMode::kPosYaw);
      out.eval_relocalized =
          EvaluateTrajectory(vio.relocalized_trajectory(), gt, AlignMode::kPosYaw);
      lj << ", \"ate_odometry_m\": " << out.eval.ate_rmse_m
         << ", \"ate_loop_m\": " << out.eval_loop.ate_rmse_m
         << ", \"ate_relocalized_m\": " << out.eval_relocalized.ate_rmse_m;
    }
    lj << ", \"loops\": [";
    bool first = true;
    for (const LoopCandidateLog& c : vio.loop()->log()) {
      if (!c.accepted && !in.loop_log_all) continue;
      lj << (first ? "\n    " : ",\n    ");
      first = false;
      lj << "{\"t_query\": " << c.query_ns * 1e-9 - vio.first_frame_s()
         << ", \"t_match\": " << c.match_ns * 1e-9 - vio.first_frame_s()
         << ", \"matches\": " << c.matches << ", \"inliers\": " << c.inliers
         << ", \"accepted\": " << (c.accepted ? "true" : "false");
      if (!c.accepted) lj << ", \"why\": \"" << JsonEscape(c.why) << "\"";
      const auto a = InterpolatePose(gt, c.query_ns * 1e-9),
                 b = InterpolatePose(gt, c.match_ns * 1e-9);
      if (a && b) {
        const double d = (a->translation() - b->translation()).norm();
        const double yaw =
            std::abs(std::remainder(YawOf(a->R()) - YawOf(b->R()), 2 * M_PI)) * 180.0 / M_PI;
        lj << ", \"true_distance_m\": " << d << ", \"true_yaw_deg\": " << yaw;
        if (c.accepted) {  // the edge against the truth: the query's body in the match's
          const SE3 truth = b->Inverse() * *a;
          lj << ", \"edge_error_m\": "
             << (c.T_match_query.translation() - truth.translation()).norm()
             << ", \"edge_error_yaw_deg\": "
             << std::abs(std::remainder(YawOf(c.T_match_query.R()) - YawOf(truth.R()), 2 * M_PI)) *
                    180.0 / M_PI;
        }
        if (c.accepted) out.loop_max_error_m = std::max(out.loop_max_error_m, d);
        if (c.accepted && (d > 1.0 || yaw > 10.0)) ++out.loops_false;
      }
      lj << "}";
    }
    std::map<std::string, int> refused;
    for (const LoopCandidateLog& c : vio.loop()->log())
      if (!c.accepted) ++refused[c.why];
    lj << "], \"false_loops\": " << out.loops_false << ", \"refused\": {";
    first = true;
    for (const auto& [why, n] : refused) {
      lj << (first ? "" : ", ") << "\"" << JsonEscape(why) << "\": " << n;
      first = false;
    }
    lj << "}}";
    loop_json = lj.str();
  }

  // Faults: what the reader dropped, what the system dropped or bridged, what each camera
  // showed, and (for a scenario with a fault plan) what was injected.
  std::ostringstream fj;
  {
    const InputFaults& f = vio.faults();
    const FrontendMetrics fm = vio.frontend().Metrics();
    fj << "{\"reader\": {\"imu_out_of_order\": " << reader_drops[0]
       << ", \"imu_non_finite\": " << reader_drops[1]
       << ", \"frames_out_of_order\": " << reader_drops[2];
    if (euroc) {
      ReportUnreadable(euroc->warnings(), &reported_unreadable);
      fj << ", \"unreadable_images\": " << euroc->warnings().size() << ", \"unreadable\": [";
      for (size_t i = 0; i < euroc->warnings().size() && i < kListedUnreadable; ++i)
        fj << (i ? ", " : "") << "\"" << JsonEscape(euroc->warnings()[i]) << "\"";
      fj << "]";
    }
    fj << "}, \"imu\": {\"duplicates_dropped\": " << f.imu_duplicates
       << ", \"out_of_order_dropped\": " << f.imu_out_of_order
       << ", \"non_finite_dropped\": " << f.imu_non_finite
       << ", \"saturated_dropped\": " << f.imu_saturated << ", \"gaps_bridged\": " << f.imu_gaps
       << ", \"longest_gap_s\": " << f.imu_longest_gap_s
       << "}, \"frames_out_of_order_dropped\": " << f.frames_out_of_order << ", \"cameras\": [";
    for (size_t c = 0; c < fm.camera_faults.size(); ++c) {
      fj << (c ? ", " : "") << "{\"camera\": " << config.cameras[c]
         << ", \"excluded\": " << fm.camera_exclusions[c]
         << ", \"exposure_compensated\": " << fm.exposure_compensations[c] << ", \"frames\": {";
      bool first = true;
      for (const auto& [what, n] : fm.camera_faults[c]) {
        fj << (first ? "" : ", ") << "\"" << what << "\": " << n;
        first = false;
      }
      fj << "}}";
    }
    fj << "], \"injected\": {";
    if (auto* fs = dynamic_cast<sim::FaultInjectingStream*>(stream.get())) {
      bool first = true;
      for (const auto& [what, n] : fs->injector().injected()) {
        fj << (first ? "" : ", ") << "\"" << what << "\": " << n;
        first = false;
      }
    }
    fj << "}, \"warnings\": [";
    for (size_t i = 0; i < f.warnings.size(); ++i)
      fj << (i ? ", " : "") << "\"" << JsonEscape(f.warnings[i]) << "\"";
    fj << "]}";
    if (!in.quiet)
      for (size_t i = 0; i < f.warnings.size() && i < 5; ++i)
        std::fprintf(stderr, "warning: %s\n", f.warnings[i].c_str());
  }

  char line[512];
  if (out.has_ground_truth) {
    std::snprintf(
        line, sizeof(line),
        "%s: ATE %.3f m (%.2f %% of %.1f m, posyaw) over %d poses, initialized after "
        "%.1f s, %d resets, %.2fx real time",
        config.name.c_str(), out.eval.ate_rmse_m,
        out.eval.path_length_m > 0 ? 100 * out.eval.ate_rmse_m / out.eval.path_length_m : 0.0,
        out.eval.path_length_m, out.eval.poses, out.init_after_s, out.resets, out.realtime_factor);
  } else {
    std::snprintf(line, sizeof(line), "%s: %zu poses, %s, %d resets, %.2fx real time",
                  config.name.c_str(), traj.size(),
                  out.initialized ? "initialized" : "not initialized (waiting for excitation)",
                  out.resets, out.realtime_factor);
  }
  out.summary = line;
  if (out.interrupted_by) {
    std::snprintf(line, sizeof(line), "; interrupted by %s after %.1f s of data",
                  SignalName(out.interrupted_by).c_str(), out.data_s);
    out.summary += line;
  }
  if (out.loop_enabled) {
    std::snprintf(line, sizeof(line), "; loop closure: %d loops accepted (%d false by the truth)",
                  out.loop.accepted, out.loops_false);
    out.summary += line;
    if (out.has_ground_truth) {
      std::snprintf(line, sizeof(line),
                    ", ATE after the pose graph %.3f m, relocalized live %.3f m",
                    out.eval_loop.ate_rmse_m, out.eval_relocalized.ate_rmse_m);
      out.summary += line;
    }
  }
  const FrontendMetrics m = vio.frontend().Metrics();
  const EstimatorTimings& et = vio.estimator().timings();
  const double nf = std::max(vt.frames, 1);
  std::ofstream j((fs::path(in.out) / "result.json").string());
  j << "{\n  \"config\": \"" << JsonEscape(config.name) << "\",\n  \"config_file\": \""
    << JsonEscape(in.config) << "\",\n  \"input\": \"" << JsonEscape(input_name) << "\",\n";
  j << "  \"summary\": \"" << JsonEscape(out.summary) << "\",\n";
  j << "  \"config_overrides\": [";
  for (size_t i = 0; i < in.overrides.size(); ++i)
    j << (i ? ", " : "") << "\"" << JsonEscape(in.overrides[i]) << "\"";
  j << "],\n";
  j << "  \"interrupted\": " << (out.interrupted_by ? "true" : "false");
  if (out.interrupted_by)
    j << ",\n  \"interrupted_by\": \"" << SignalName(out.interrupted_by) << "\"";
  j << ",\n";
  j << "  \"noise_seed\": " << (noise_seed >= 0 ? std::to_string(noise_seed) : "null") << ",\n";
  if (oracle) {
    const TrackOracleStats& st = oracle->stats();
    j << "  \"track_oracle\": {\"mode\": \"" << TrackOracleModeName(oracle->options().mode)
      << "\", \"noise_px\": " << oracle->options().noise_px
      << ", \"max_error_px\": " << oracle->options().max_error_px << ", \"max_range_spread\": "
      << (std::isfinite(oracle->options().max_range_spread)
              ? std::to_string(oracle->options().max_range_spread)
              : std::string("null"))
      << ", \"features\": " << st.features << ", \"passed\": " << st.passed
      << ", \"observations\": " << st.observations << ", \"cut\": " << st.cut
      << ", \"cut_by_scale\": " << st.cut_by_scale << "},\n";
  }
  j << "  \"cameras\": " << config.cameras.size() << ",\n  \"frames\": " << vt.frames
    << ",\n  \"data_duration_s\": " << out.data_s << ",\n  \"wall_time_s\": " << out.wall_s
    << ",\n  \"processing_time_s\": " << out.processing_s
    << ",\n  \"pipelined\": " << (config.pipeline ? "true" : "false")
    << ",\n  \"realtime_factor\": " << out.realtime_factor << ",\n";
  j << "  \"initialized\": " << (out.initialized ? "true" : "false")
    << ",\n  \"initialized_after_s\": " << out.init_after_s << ",\n  \"resets\": " << out.resets
    << ",\n  \"poses\": " << traj.size() << ",\n";
  j << "  \"timing_ms_per_frame\": {\"wall\": " << vt.wall_ms / nf
    << ", \"frontend\": " << vt.frontend_ms / nf << ", \"estimator\": " << vt.estimator_ms / nf
    << ", \"learned_depth\": " << vt.depth_ms / nf
    << ", \"learned_depth_per_camera\": " << (vt.depth_images ? vt.depth_ms / vt.depth_images : 0.0)
    << ", \"preintegration\": " << et.preintegration_ms / nf
    << ", \"triangulation\": " << et.triangulation_ms / nf << ", \"solve\": " << et.solve_ms / nf
    << ", \"marginalization\": " << et.marginalization_ms / nf
    << ", \"initialization\": " << et.initialization_ms / nf
    << ", \"solve_build\": " << et.build_ms / nf
    << ", \"solve_evaluation\": " << et.jacobian_ms / nf
    << ", \"solve_linear\": " << et.linear_solver_ms / nf << ", \"solver_iterations_per_solve\": "
    << (et.solves ? static_cast<double>(et.iterations) / et.solves : 0.0)
    << ", \"keyframes_per_s\": " << (out.data_s > 0 ? et.keyframes / out.data_s : 0.0) << "},\n";
  j << "  \"features\": {\"detection_ms_per_camera\": " << m.MeanDetectionMs()
    << ", \"detected\": " << m.detected << ", \"untracked_pct\": " << m.UntrackedPercent()
    << ", \"average_tracked_frames\": " << m.AverageTrackedFrames() << "},\n";
  if (!m.cross_pairs.empty()) {
    // Cross-camera matching per ordered pair (a's features found in b).
    j << "  \"cross_camera\": [";
    bool first = true;
    for (const auto& [key, counts] : m.cross_pairs) {
      j << (first ? "" : ", ") << "{\"a\": " << key.first << ", \"b\": " << key.second
        << ", \"tried\": " << counts.first << ", \"matched\": " << counts.second
        << ", \"matched_per_frame\": "
        << (m.frames ? static_cast<double>(counts.second) / m.frames : 0.0) << "}";
      first = false;
    }
    j << "],\n";
  }
  {
    const EstimatorState st = vio.estimator().State();
    auto v3 = [](const Vec3& v) {
      char b[96];
      std::snprintf(b, sizeof(b), "[%.6f, %.6f, %.6f]", v.x(), v.y(), v.z());
      return std::string(b);
    };
    const ImuConsistency& ic = vio.estimator().imu_consistency();
    j << "  \"imu_consistency\": {\"solves\": " << ic.solves << ", \"mean\": " << ic.Mean()
      << ", \"max\": " << ic.max << ", \"solves_above_10\": " << ic.above_10
      << ", \"solves_above_100\": " << ic.above_100 << "},\n";
    const TrackRejections& tr = vio.estimator().track_rejections();
    j << "  \"tracks_rejected\": {\"outliers\": " << tr.outliers << ", \"slid\": " << tr.slid
      << ", \"slide_vetoed_frames\": " << tr.slide_vetoed_frames << ", \"scaled\": " << tr.scaled
      << "},\n";
    const DepthHookCounts& dh = vio.estimator().depth_hook_counts();
    j << "  \"depth_hook\": {\"offered\": " << dh.offered << ", \"adopted\": " << dh.adopted
      << ", \"refused_sigma\": " << dh.refused_sigma << "},\n";
    j << "  \"final_state\": {\"velocity\": " << v3(st.v_w)
      << ", \"accel_bias\": " << v3(st.accel_bias) << ", \"gyro_bias\": " << v3(st.gyro_bias)
      << "},\n";
  }
  {
    const CalibrationSample final_c = sample_calibration(out.data_s);
    j << "  \"calibration\": "
      << CalibrationJson(vio.rig(), final_c, calibration_over_time, truth_rig.get(),
                         config.estimator)
      << ",\n";
    if (config.estimator.estimate_time_offsets || config.estimator.estimate_extrinsics) {
      CameraRig estimated = vio.rig();
      for (size_t k = 0; k < estimated.cameras.size(); ++k) {
        estimated.cameras[k].timeshift_cam_imu = final_c.shift_s[k];
        estimated.cameras[k].T_c_b = final_c.T_b_c[k].Inverse();
      }
      SaveCamchain(estimated, (fs::path(in.out) / "camchain_estimated.yaml").string());
    }
  }
  j << "  \"events\": [";
  const auto& ev = vio.estimator().events();
  for (size_t i = 0; i < ev.size() && i < 50; ++i) {
    char ts[32];
    std::snprintf(ts, sizeof(ts), "%.3f", ev[i].t_ns * 1e-9 - vio.first_frame_s());
    j << (i ? ",\n    " : "\n    ") << "{\"t\": " << ts << ", \"what\": \""
      << JsonEscape(ev[i].what) << "\"}";
  }
  j << "\n  ],\n  \"faults\": " << fj.str() << ",\n  \"loop\": " << loop_json
    << ",\n  \"evaluation\": ";
  if (out.has_ground_truth) {
    std::string e = EvalJson(out.eval, "trajectory.tum", "ground truth");
    while (!e.empty() && (e.back() == '\n')) e.pop_back();
    j << e << "\n}\n";
  } else {
    j << "null\n}\n";
  }
  out.config_name = config.name;
  out.noise_seed = noise_seed;
  out.frontend_ms = vt.frontend_ms / nf;
  out.estimator_ms = vt.estimator_ms / nf;
  out.depth_ms = vt.depth_ms / nf;
  out.depth_ms_per_camera = vt.depth_images ? vt.depth_ms / vt.depth_images : 0.0;
  out.solve_ms = et.solve_ms / nf;
  return out;
}

}  // namespace mfvins::app
