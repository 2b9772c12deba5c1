#include "apps/track_command.h"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <memory>
#include <opencv2/imgcodecs.hpp>

#include "apps/frontend_run.h"
#include "mfvins/eval/track_accuracy.h"
#include "mfvins/io/euroc_dataset.h"
#include "mfvins/io/kalibr_yaml.h"
#include "mfvins/system/system_config.h"
#include "sim/simulation.h"

namespace mfvins::app {
namespace fs = std::filesystem;
namespace {

struct TrackOptions {
  std::string dataset, scenario, out = "results/track", debug_frames, detector = "grid_fast",
                                 root = ".";
  double duration = 0.0, tau = 6.0, lens_fov_deg = 183.0;
  bool no_prediction = false, no_ransac = false, no_tau = false, sequential = false, video = false,
       against_truth = false;
  int max_features = 150;
  std::string errors_csv;              // --against-truth: every observation's error
  std::string config;                  // frontend options from a system configuration
  std::vector<std::string> overrides;  // --set over it
};

// Mean FAST-9 corner density per camera over the frames (FastCornerDensity inside the
// frontend's lens circle, at the detector's own threshold): what the scene offers the detector.
struct CornerDensity {
  std::vector<cv::Mat> masks;
  std::vector<double> sum;
  std::vector<int> frames;
  CornerDensity(const CameraRig& rig, const FrontendOptions& fo)
      : sum(rig.cameras.size(), 0.0), frames(rig.cameras.size(), 0) {
    for (const CameraCalibration& c : rig.cameras)
      masks.push_back(
          LensMask(*MakeCameraModel(c), 0.5 * fo.lens_fov_deg * M_PI / 180.0, fo.border_px));
  }
  void Add(const FrameBundle& b, int threshold) {
    for (size_t c = 0; c < masks.size() && c < b.images.size(); ++c) {
      if (b.images[c].empty() || b.images[c].size() != masks[c].size()) continue;
      sum[c] += FastCornerDensity(ToGray8(b.images[c]), masks[c], threshold);
      ++frames[c];
    }
  }
  double Mean(size_t c) const { return frames[c] ? sum[c] / frames[c] : 0.0; }
};

// The speed-drift windows (TrackAccuracy::SpeedDriftWindows) of every camera (-1: all of them)
// and every kind of pixels, computed once for the JSON and the printout.
struct DriftReading {
  int camera = -1;
  TrackAccuracy::DriftPixels pixels = TrackAccuracy::DriftPixels::kAll;
  std::vector<TrackAccuracy::SpeedDrift> windows;
};

std::vector<DriftReading> DriftReadings(const TrackAccuracy& accuracy, int cameras) {
  using DP = TrackAccuracy::DriftPixels;
  std::vector<DriftReading> out;
  for (int c = -1; c < cameras; ++c)
    for (DP which : {DP::kAll, DP::kLiftedTracker, DP::kLiftedTruth})
      out.push_back({c, which, accuracy.SpeedDriftWindows(c, which)});
  return out;
}

// The frontend's per-frame counts of ended tracks, summed per camera.
struct TrackEnds {
  struct Counts {
    int64_t lost_klt = 0, rejected_fb = 0, rejected_tau = 0, rejected_ransac = 0;
    int64_t rejected_reference = 0, rejected_long_baseline = 0, rereferenced = 0;
  };
  std::vector<Counts> per_camera;
  void Add(const FeatureFrame& ff) {
    if (per_camera.size() < ff.cameras.size()) per_camera.resize(ff.cameras.size());
    for (size_t c = 0; c < ff.cameras.size(); ++c) {
      const CameraFrontendDebug& d = ff.cameras[c];
      Counts& e = per_camera[c];
      e.lost_klt += d.lost_klt;
      e.rejected_fb += d.rejected_fb;
      e.rejected_tau += d.rejected_tau;
      e.rejected_ransac += d.rejected_ransac;
      e.rejected_reference += d.rejected_reference;
      e.rejected_long_baseline += d.rejected_long_baseline;
      e.rereferenced += d.rereferenced;
    }
  }
};

void WriteJson(const std::string& path, const TrackOptions& o, const FrontendOptions& fo,
               const FrontendMetrics& m, double seconds, const TrackAccuracy* accuracy,
               const std::vector<DriftReading>& drift, const CornerDensity& density,
               const TrackEnds& ends) {
  FILE* f = std::fopen(path.c_str(), "w");
  if (!f) throw std::runtime_error(path + ": cannot write");
  std::fprintf(f, "{\n  \"input\": \"%s\",\n  \"config\": \"%s\",\n  \"detector\": \"%s\",\n",
               (o.dataset.empty() ? o.scenario : o.dataset).c_str(), o.config.c_str(),
               DetectorName(fo.detector.type).c_str());
  std::fprintf(f, "  \"imu_prediction\": %s,\n  \"max_features\": %d,\n",
               fo.imu_prediction ? "true" : "false", fo.max_features);
  std::fprintf(f, "  \"reference_refine\": \"%s\",\n  \"lk_window\": %d,\n",
               ReferenceRefineName(fo.reference_refine).c_str(), fo.lk_window);
  std::fprintf(f, "  \"ransac\": %s,\n  \"tau_filter\": %s,\n  \"tau\": %.3f,\n  \"frames\": %d,\n",
               fo.ransac ? "true" : "false", fo.normalized_plane_filter ? "true" : "false", fo.tau,
               m.frames);
  std::fprintf(f,
               "  \"duration_s\": %.3f,\n  \"detection_ms_per_camera\": %.4f,\n  "
               "\"detection_ms_by_camera\": [",
               m.duration_s, m.MeanDetectionMs());
  for (size_t c = 0; c < m.detection_ms_total.size(); ++c) {
    std::fprintf(f, "%s%.4f", c ? ", " : "",
                 m.detection_calls[c] ? m.detection_ms_total[c] / m.detection_calls[c] : 0.0);
  }
  std::fprintf(f, "],\n  \"detected\": %lld,\n  \"untracked\": %lld,\n  \"untracked_pct\": %.3f,\n",
               static_cast<long long>(m.detected), static_cast<long long>(m.untracked),
               m.UntrackedPercent());
  std::fprintf(f, "  \"untracked_per_100s\": %.2f,\n  \"tracked_features\": %lld,\n",
               m.UntrackedPer100s(), static_cast<long long>(m.tracked_features));
  std::fprintf(f, "  \"average_tracked_frames\": %.4f,\n  \"wall_time_s\": %.3f",
               m.AverageTrackedFrames(), seconds);
  std::fprintf(f, ",\n  \"fast_threshold\": %d,\n  \"fast_corners_per_10k_px\": [",
               fo.detector.fast_threshold);
  for (size_t c = 0; c < density.masks.size(); ++c)
    std::fprintf(f, "%s%.2f", c ? ", " : "", density.Mean(c));
  std::fprintf(f, "]");
  // Why tracks ended (or took a new reference), summed over the frames, per camera.
  std::fprintf(f, ",\n  \"track_ends\": [");
  for (size_t c = 0; c < ends.per_camera.size(); ++c) {
    const auto& e = ends.per_camera[c];
    std::fprintf(
        f,
        "%s\n    {\"camera\": %zu, \"lost_klt\": %lld, \"rejected_fb\": %lld, "
        "\"rejected_tau\": %lld, \"rejected_ransac\": %lld, \"rejected_reference\": %lld, "
        "\"rejected_long_baseline\": %lld, \"rereferenced\": %lld}",
        c ? "," : "", c, static_cast<long long>(e.lost_klt), static_cast<long long>(e.rejected_fb),
        static_cast<long long>(e.rejected_tau), static_cast<long long>(e.rejected_ransac),
        static_cast<long long>(e.rejected_reference),
        static_cast<long long>(e.rejected_long_baseline), static_cast<long long>(e.rereferenced));
  }
  std::fprintf(f, "]");
  if (!m.cross_pairs.empty()) {
    std::fprintf(f, ",\n  \"cross_camera\": [");
    bool first = true;
    for (const auto& [key, counts] : m.cross_pairs) {
      std::fprintf(f,
                   "%s\n    {\"a\": %d, \"b\": %d, \"tried\": %lld, \"matched\": %lld, "
                   "\"matched_per_frame\": %.3f}",
                   first ? "" : ",", key.first, key.second, static_cast<long long>(counts.first),
                   static_cast<long long>(counts.second),
                   m.frames ? static_cast<double>(counts.second) / m.frames : 0.0);
      first = false;
    }
    std::fprintf(f, "\n  ]");
  }
  if (accuracy) {
    std::fprintf(f,
                 ",\n  \"track_error\": {\"lifted\": %lld, \"skipped\": %lld, \"on_jump\": %lld, "
                 "\"skipped_on_jump\": %lld, \"cameras\": [",
                 static_cast<long long>(accuracy->lifted()),
                 static_cast<long long>(accuracy->skipped()),
                 static_cast<long long>(accuracy->on_jump()),
                 static_cast<long long>(accuracy->skipped_on_jump()));
    for (int c = -1; c < static_cast<int>(m.detection_calls.size()); ++c) {
      std::fprintf(f, "%s\n    {\"camera\": %d, \"bins\": [", c < 0 ? "" : ",", c);
      const auto bins = accuracy->Bins(c);
      for (size_t b = 0; b < bins.size(); ++b) {
        std::fprintf(f,
                     "%s{\"min_age\": %d, \"max_age\": %d, \"observations\": %lld, "
                     "\"median_px\": %.4f, \"p90_px\": %.4f, \"rms_px\": %.4f}",
                     b ? ", " : "", bins[b].min_age, bins[b].max_age,
                     static_cast<long long>(bins[b].observations), bins[b].median_px,
                     bins[b].p90_px, bins[b].rms_px);
      }
      std::fprintf(f, "]");
      if (c >= 0) {
        std::fprintf(f, ", \"flow_bias\": [");
        const auto fb = accuracy->FlowBiasBins(c);
        for (size_t b = 0; b < fb.size(); ++b)
          std::fprintf(f,
                       "%s{\"min_age\": %d, \"observations\": %lld, \"along_median_px\": %.4f, "
                       "\"along_mean_px\": %.4f, \"across_median_px\": %.4f, "
                       "\"across_mean_px\": %.4f}",
                       b ? ", " : "", fb[b].min_age, static_cast<long long>(fb[b].observations),
                       fb[b].along_median_px, fb[b].along_mean_px, fb[b].across_median_px,
                       fb[b].across_mean_px);
        std::fprintf(f, "]");
      }
      std::fprintf(f, "}");
    }
    std::fprintf(f, "\n  ]");
    // The speed change the tracks read, window by window (TrackAccuracy::SpeedDriftWindows).
    std::fprintf(f, ",\n  \"speed_drift\": [");
    const char* names[] = {"every_track", "lifted_tracker", "lifted_truth"};
    for (size_t r = 0; r < drift.size(); ++r) {
      const auto& windows = drift[r].windows;
      std::fprintf(f,
                   "%s\n    {\"camera\": %d, \"pixels\": \"%s\", \"pooled_per_s\": %.5f, "
                   "\"windows\": [",
                   r ? "," : "", drift[r].camera, names[static_cast<int>(drift[r].pixels)],
                   TrackAccuracy::PooledSpeedDrift(windows));
      for (size_t k = 0; k < windows.size(); ++k)
        std::fprintf(f,
                     "%s{\"t0_s\": %.2f, \"travel_m\": %.3f, \"tracks\": %d, "
                     "\"alpha_per_s\": %.5f}",
                     k ? ", " : "", windows[k].t0_s, windows[k].travel_m, windows[k].tracks,
                     windows[k].alpha_per_s);
      std::fprintf(f, "]}");
    }
    std::fprintf(f, "\n  ]}");
  }
  std::fprintf(f, "\n}\n");
  std::fclose(f);
}

}  // namespace

void AddTrackCommand(CLI::App& app) {
  auto o = std::make_shared<TrackOptions>();
  CLI::App* cmd =
      app.add_subcommand("track", "Run the frontend alone and report the paper's feature metrics");
  auto* input = cmd->add_option_group("input");
  input->add_option("--dataset", o->dataset, "EuRoC/ASL folder (simulated or real)");
  input->add_option("--scenario", o->scenario, "Scenario YAML, simulated in memory");
  input->require_option(1);
  cmd->add_option("--out", o->out, "Folder for frontend.json")->capture_default_str();
  cmd->add_option("--duration", o->duration, "Scenario input: seconds to simulate");
  cmd->add_option("--debug-frames", o->debug_frames,
                  "Write per-frame mosaics (blue new, red tracked, green predicted)");
  cmd->add_flag("--video", o->video,
                "Also assemble the mosaics into DIR/frontend.mp4 (needs ffmpeg)");
  cmd->add_option("--detector", o->detector, "grid_fast, shi_tomasi or harris")
      ->check(CLI::IsMember({"grid_fast", "shi_tomasi", "harris"}))
      ->capture_default_str();
  cmd->add_option("--max-features", o->max_features, "Features per camera")->capture_default_str();
  cmd->add_option("--tau", o->tau, "Normalized-plane filter threshold")->capture_default_str();
  cmd->add_option("--lens-fov", o->lens_fov_deg, "Lens field of view [deg]")->capture_default_str();
  cmd->add_flag("--no-imu-prediction", o->no_prediction, "Plain KLT (the ablation)");
  cmd->add_flag("--no-ransac", o->no_ransac, "Skip RANSAC on bearings");
  cmd->add_flag("--no-tau", o->no_tau, "Skip the normalized-plane filter");
  cmd->add_flag("--sequential", o->sequential, "One camera after another (deterministic timing)");
  auto* config = cmd->add_option("--config", o->config,
                                 "Take the frontend options from this configuration's frontend "
                                 "section (config/omni.yaml, ...) instead of the flags above; "
                                 "every camera of the input is tracked");
  cmd->add_option("--set", o->overrides,
                  "With --config: override a key, section.key=value (repeatable)")
      ->needs(config);
  for (const char* flag : {"--detector", "--max-features", "--tau", "--lens-fov",
                           "--no-imu-prediction", "--no-ransac", "--no-tau"})
    config->excludes(flag);
  cmd->add_flag("--against-truth", o->against_truth,
                "Dataset input: pixel error of the tracks against the truth, by track age (needs "
                "the dataset's ground truth and range images, as the simulator writes them)");
  cmd->add_option("--errors-csv", o->errors_csv,
                  "With --against-truth: write every judged observation (t_ns, id, camera, age, "
                  "pixel, true pixel, error) to this CSV");
  cmd->add_option("--root", o->root, "Folder the scenario's rig paths are relative to")
      ->capture_default_str();
  cmd->callback([o]() {
    std::unique_ptr<sim::Simulation> simulation;
    std::unique_ptr<SensorStream> stream;
    std::unique_ptr<TrackAccuracy> accuracy;
    if (o->against_truth && o->dataset.empty())
      throw std::runtime_error("--against-truth needs --dataset (a rendered or real dataset)");
    if (!o->dataset.empty()) {
      EurocDataset ds = LoadEurocDataset(o->dataset);
      for (const std::string& w : ds.warnings) std::fprintf(stderr, "warning: %s\n", w.c_str());
      if (ds.dropped_imu_out_of_order + ds.dropped_imu_non_finite + ds.dropped_frames_out_of_order >
          0) {
        std::fprintf(stderr,
                     "warning: dropped %d out-of-order and %d non-finite IMU samples, %d "
                     "out-of-order frames\n",
                     ds.dropped_imu_out_of_order, ds.dropped_imu_non_finite,
                     ds.dropped_frames_out_of_order);
      }
      if (o->against_truth) {
        if (ds.ground_truth.empty() || ds.depth.empty())
          throw std::runtime_error(o->dataset +
                                   ": --against-truth needs ground truth and range images "
                                   "(mav0/state_groundtruth_estimate0, mav0/depth*)");
        std::vector<StampedPose> gt;
        for (const auto& g : ds.ground_truth) gt.push_back({g.t_ns * 1e-9, g.T_w_b});
        // Judged through the rig that rendered the data, where it differs from the one handed.
        accuracy = std::make_unique<TrackAccuracy>(TrueRigOf(o->dataset, ds.rig), std::move(gt));
        if (!o->errors_csv.empty()) {
          auto csv = std::make_shared<std::ofstream>(o->errors_csv);
          if (!*csv) throw std::runtime_error(o->errors_csv + ": cannot write");
          *csv << "t_ns,id,camera,age,u,v,u_true,v_true,error_px,corner_strength,scale\n";
          accuracy->on_error = [csv](int64_t t_ns, const FeatureObservation& ob, const Vec2& tp,
                                     double e, double scale) {
            *csv << t_ns << ',' << ob.id << ',' << ob.camera << ',' << ob.track_length - 1 << ','
                 << ob.px.x() << ',' << ob.px.y() << ',' << tp.x() << ',' << tp.y() << ',' << e
                 << ',' << ob.corner_strength << ',' << scale << '\n';
          };
        }
      }
      stream = std::make_unique<EurocStream>(std::move(ds), o->against_truth);
    } else {
      sim::SimulationOptions so;
      so.duration = o->duration;
      simulation = std::make_unique<sim::Simulation>(sim::LoadScenario(o->scenario, o->root), so);
      stream = std::make_unique<sim::SimulatedStream>(*simulation);
    }
    FrontendOptions fo;
    if (!o->config.empty()) {
      fo = LoadSystemConfig(o->config, o->overrides).frontend;
      if (o->sequential) fo.parallel = false;
    } else {
      fo.detector.type = ParseDetectorType(o->detector);
      fo.max_features = o->max_features;
      fo.imu_prediction = !o->no_prediction;
      fo.ransac = !o->no_ransac;
      fo.normalized_plane_filter = !o->no_tau;
      fo.tau = o->tau;
      fo.lens_fov_deg = o->lens_fov_deg;
      fo.parallel = !o->sequential;
    }
    fs::create_directories(o->out);
    CornerDensity density(stream->rig(), fo);
    TrackEnds ends;
    const FrontendFrameCallback on_frame = [&](const FrameBundle& b, const FeatureFrame& ff) {
      density.Add(b, fo.detector.fast_threshold);
      ends.Add(ff);
      if (accuracy) accuracy->Add(ff, b.depth);
    };
    const FrontendRun run = RunFrontend(*stream, fo, o->debug_frames, "track", on_frame);
    const FrontendMetrics& m = run.metrics;
    const double seconds = run.wall_seconds;
    const std::string json = (fs::path(o->out) / "frontend.json").string();
    const std::vector<DriftReading> drift =
        accuracy ? DriftReadings(*accuracy, static_cast<int>(m.detection_calls.size()))
                 : std::vector<DriftReading>{};
    WriteJson(json, *o, fo, m, seconds, accuracy.get(), drift, density, ends);
    std::printf(
        "%d frames: detection %.3f ms/camera, %lld detected, %lld untracked (%.2f %%, %.1f per 100 "
        "s), "
        "%.2f frames per tracked feature -> %s\n",
        m.frames, m.MeanDetectionMs(), static_cast<long long>(m.detected),
        static_cast<long long>(m.untracked), m.UntrackedPercent(), m.UntrackedPer100s(),
        m.AverageTrackedFrames(), json.c_str());
    std::printf("FAST-9 corners at threshold %d per 10,000 px inside the lens circle, by camera:",
                fo.detector.fast_threshold);
    for (size_t c = 0; c < density.masks.size(); ++c) std::printf(" %.1f", density.Mean(c));
    std::printf("\n");
    if (accuracy) {
      const auto print_bins = [](const std::vector<TrackErrorBin>& bins) {
        for (const TrackErrorBin& b : bins) {
          char ages[32];
          if (b.max_age < 0)
            std::snprintf(ages, sizeof(ages), "%d+", b.min_age);
          else
            std::snprintf(ages, sizeof(ages), "%d-%d", b.min_age, b.max_age);
          std::printf(
              "  age %-6s frames: %8lld observations, median %.3f px, 90 %% %.3f px, RMS "
              "%.3f px\n",
              ages, static_cast<long long>(b.observations), b.median_px, b.p90_px, b.rms_px);
        }
      };
      std::printf("pixel error against the truth (%lld features lifted, %lld on depth edges):\n",
                  static_cast<long long>(accuracy->lifted()),
                  static_cast<long long>(accuracy->skipped()));
      print_bins(accuracy->Bins());
      std::printf(
          "first pixels on a jump of the range (an outline, not a grazing surface): %lld of %lld, "
          "%lld of the %lld on depth edges\n",
          static_cast<long long>(accuracy->on_jump()),
          static_cast<long long>(accuracy->lifted() + accuracy->skipped()),
          static_cast<long long>(accuracy->skipped_on_jump()),
          static_cast<long long>(accuracy->skipped()));
      std::printf(
          "the same features against the static point that best explains each whole track:\n");
      print_bins(accuracy->StaticPointBins(TrackAccuracy::FirstPixel::kLifted));
      std::printf(
          "features on depth edges of grazing surfaces, against their best static point:\n");
      print_bins(accuracy->StaticPointBins(TrackAccuracy::FirstPixel::kGrazing));
      std::printf("features on outlines (a jump of the range), against their best static point:\n");
      print_bins(accuracy->StaticPointBins(TrackAccuracy::FirstPixel::kOutline));
      std::printf(
          "the lifted features' error along and across the true flow (negative along: behind "
          "the motion), median [mean] px:\n");
      for (int c = 0; c < static_cast<int>(m.detection_calls.size()); ++c) {
        for (const TrackAccuracy::FlowBias& b : accuracy->FlowBiasBins(c)) {
          char ages[32];
          std::snprintf(ages, sizeof(ages), b.min_age >= 20 ? "%d+" : "%d-19", b.min_age);
          std::printf(
              "  camera %d, age %-5s %8lld observations, along %+.3f [%+.3f], across %+.3f "
              "[%+.3f]\n",
              c, ages, static_cast<long long>(b.observations), b.along_median_px, b.along_mean_px,
              b.across_median_px, b.across_mean_px);
        }
      }
      // What the tracks read as a change of speed, window by window (TrackAccuracy).
      std::printf(
          "the speed change the tracks read over 2 s windows of travel (0 on exact pixels), "
          "median [quartiles] %% per second, and pooled (the windows' summed cost):\n");
      using DP = TrackAccuracy::DriftPixels;
      for (const DriftReading& r : drift) {
        if (r.pixels == DP::kAll)
          std::printf("  %-8s",
                      r.camera < 0 ? "all" : ("camera " + std::to_string(r.camera)).c_str());
        std::vector<double> a;
        for (const auto& d : r.windows) a.push_back(100.0 * d.alpha_per_s);
        const char* label = r.pixels == DP::kAll             ? "every track:"
                            : r.pixels == DP::kLiftedTracker ? "| lifted, tracker:"
                                                             : "| lifted, truth:";
        if (a.empty()) {
          std::printf("  %s none", label);
        } else {
          std::sort(a.begin(), a.end());
          const auto q = [&](double f) { return a[std::min(a.size() - 1, size_t(f * a.size()))]; };
          std::printf("  %s %2zu windows %+.2f [%+.2f, %+.2f] pooled %+.2f", label, a.size(),
                      q(0.5), q(0.25), q(0.75), 100.0 * TrackAccuracy::PooledSpeedDrift(r.windows));
        }
        if (r.pixels == DP::kLiftedTruth) std::printf("\n");
      }
      const auto pairs = accuracy->CrossPairs();
      if (!pairs.empty()) {
        std::printf("cross-camera matches against the truth (camera a -> b):\n");
        const double frames = std::max<int64_t>(accuracy->frames(), 1);
        for (const CrossPairAccuracy& p : pairs)
          std::printf(
              "  %d -> %d: %6.1f per frame, pixel in b median %.3f px, 90 %% %.3f px; range "
              "error median %.2f %% within 5 m (%lld), %.2f %% within 10 m (%lld), bias %+.2f %%\n",
              p.a, p.b, p.matched / frames, p.median_px, p.p90_px, 100.0 * p.range_rel_median_5m,
              static_cast<long long>(p.within_5m), 100.0 * p.range_rel_median_10m,
              static_cast<long long>(p.within_10m), 100.0 * p.range_bias_10m);
      }
    }
    if (o->video && !o->debug_frames.empty()) {
      if (std::system("command -v ffmpeg >/dev/null 2>&1") != 0) {
        std::printf("ffmpeg not found: mosaics left as PNGs in %s\n", o->debug_frames.c_str());
      } else {
        const std::string cmdline = "ffmpeg -loglevel error -y -framerate 20 -i '" +
                                    o->debug_frames + "/%06d.png' -pix_fmt yuv420p '" +
                                    o->debug_frames + "/frontend.mp4'";
        if (std::system(cmdline.c_str()) == 0)
          std::printf("video: %s/frontend.mp4\n", o->debug_frames.c_str());
      }
    }
  });
}

}  // namespace mfvins::app
