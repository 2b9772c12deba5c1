#include "apps/run_command.h"

#include <cstdio>

#include "apps/stop_signals.h"
#include "apps/vio_run.h"

namespace mfvins::app {

void AddRunCommand(CLI::App& app) {
  auto o = std::make_shared<VioRunInput>();
  o->config = "config/omni.yaml";
  o->out = "results/run";
  CLI::App* cmd = app.add_subcommand("run", "Run MFVINS on a dataset and evaluate it");
  auto* input = cmd->add_option_group("input");
  input->add_option("--dataset", o->dataset, "EuRoC/ASL folder (simulated or real)");
  input->add_option("--scenario", o->scenario, "Scenario YAML, simulated in memory");
  input->require_option(1);
  cmd->add_option("--config", o->config, "Configuration (config/omni.yaml, front.yaml, ...)")
      ->capture_default_str();
  cmd->add_option("--set", o->overrides,
                  "Override a configuration key, section.key=value (YAML value), repeatable: "
                  "--set frontend.max_features=150")
      ->allow_extra_args(false);
  cmd->add_option("--out", o->out, "Folder for trajectory.tum, result.json, trajectory.png")
      ->capture_default_str();
  cmd->add_option("--duration", o->duration, "Scenario input: seconds to simulate");
  cmd->add_option("--noise-seed", o->noise_seed,
                  "Scenario input: redraw the sensor noise over the same world and path (0: the "
                  "scenario's own)")
      ->capture_default_str();
  cmd->add_option("--root", o->root, "Folder the scenario's rig paths are relative to")
      ->capture_default_str();
  cmd->add_option("--debug-frames", o->debug_frames, "Write per-frame frontend mosaics here");
  cmd->add_flag("--quiet", o->quiet, "No progress line");
  cmd->add_flag("--loop-log-all", o->loop_log_all,
                "result.json lists every verified loop candidate (accepted or not)");
  cmd->add_option(
         "--track-oracle", o->track_oracle,
         "Probe: screen or replace the frontend's tracks with the truth before the "
         "estimator (subset: the liftable tracks as tracked; exact: their true pixels "
         "plus --track-noise-px; inliers: tracks end beyond --track-max-error-px; "
         "flipped: the true pixels plus the tracker's error, negated on a random half "
         "of the tracks; along / across: the true pixels plus the part of the "
         "tracker's error along / across the true flow; walk: the true pixels plus a random "
         "walk from each track's birth, steps of --track-noise-px). "
         "Needs ground truth and range images")
      ->check(CLI::IsMember({"subset", "exact", "inliers", "flipped", "along", "across", "walk"}));
  cmd->add_option("--track-noise-px", o->track_noise_px,
                  "--track-oracle exact: white pixel noise added, per axis; walk: each step's")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--track-max-error-px", o->track_max_error_px,
                  "--track-oracle inliers: a track ends at its first pixel this far from the truth")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  cmd->add_option("--track-error-on", o->track_error_on,
                  "--track-oracle subset, flipped, along, across: keep the tracker's error on "
                  "all tracks, or only on those born on an outline (a jump of the range) or "
                  "on a surface; the others get their true pixels plus --track-noise-px")
      ->capture_default_str()
      ->check(CLI::IsMember({"all", "outline", "surface"}));
  cmd->add_option("--track-max-scale-change", o->track_max_scale_change,
                  "--track-oracle: a track ends once its point's true range has changed by more "
                  "than this factor since its birth (> 1; 0: off)")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--track-error-cameras", o->track_error_cameras,
                  "--track-oracle subset, flipped, along, across: keep the tracker's error only "
                  "on these cameras' tracks (indices; the others get their true pixels plus "
                  "--track-noise-px); default: every camera")
      ->delimiter(',');
  cmd->add_option("--track-max-range-spread", o->track_max_range_spread,
                  "--track-oracle: lift (and pass) only features whose first pixel's 3x3 range "
                  "spans at most this, relative (0.02: none on depth edges; default: no limit)")
      ->check(CLI::NonNegativeNumber);
  auto loop = std::make_shared<std::string>();
  cmd->add_option("--loop", *loop, "Loop closure on or off (default: the configuration's)")
      ->check(CLI::IsMember({"on", "off"}));
  cmd->callback([o, loop]() {
    if (o->noise_seed != 0 && o->scenario.empty())
      throw CLI::ValidationError("--noise-seed",
                                 "applies to --scenario only (a dataset's noise is in its files)");
    if (!loop->empty()) {
      const bool on = *loop == "on";
      o->tweak = [on](SystemConfig& c) { c.loop.enabled = on; };
    }
    StopSignals stop;  // SIGINT / SIGTERM: stop between frames and keep what was computed
    o->stop_signal = [] { return StopSignals::Received(); };
    const VioRunOutput r = RunVioJob(*o);
    std::printf("%s -> %s/result.json\n", r.summary.c_str(), o->out.c_str());
    if (r.interrupted_by) throw ExitStatus{128 + r.interrupted_by};
  });
}

}  // namespace mfvins::app
