#include "apps/sim_command.h"

#include <cstdio>

#include "sim/euroc_writer.h"

namespace mfvins::app {
namespace {

struct SimOptions {
  std::string scenario, out, renderer = "embree", root = ".", lidar = "config/lidar.yaml";
  double duration = 0.0, camera_rate = 20.0;
  bool no_render = false, no_depth = false, no_lidar = false, quiet = false;
};

}  // namespace

void AddSimCommand(CLI::App& app) {
  auto o = std::make_shared<SimOptions>();
  CLI::App* cmd = app.add_subcommand("sim", "Simulate a scenario and write an EuRoC/ASL dataset");
  cmd->add_option("--scenario", o->scenario, "Scenario YAML (scenarios/*.yaml)")->required();
  cmd->add_option("--out", o->out, "Output folder (gets mav0/ and the Kalibr files)")->required();
  cmd->add_option("--duration", o->duration, "Simulate only the first S seconds");
  cmd->add_option("--renderer", o->renderer, "embree or osmesa")
      ->check(CLI::IsMember({"embree", "osmesa"}))
      ->capture_default_str();
  cmd->add_option("--camera-rate", o->camera_rate, "Camera frame rate [Hz]")
      ->check(CLI::Range(1.0, 200.0))
      ->capture_default_str();
  cmd->add_flag("--no-render", o->no_render, "IMU and ground truth only (fast)");
  cmd->add_flag("--no-depth", o->no_depth, "Skip the per-camera range images");
  cmd->add_flag("--no-lidar", o->no_lidar, "Skip the LiDAR scans");
  cmd->add_flag("--quiet", o->quiet, "No progress bar");
  cmd->add_option("--lidar-config", o->lidar, "LiDAR yaml")->capture_default_str();
  cmd->add_option("--root", o->root, "Folder the scenario's rig paths are relative to")
      ->capture_default_str();
  cmd->callback([o]() {
    sim::SimulationOptions so;
    so.backend = render::ParseBackend(o->renderer);
    so.render = !o->no_render;
    so.duration = o->duration;
    so.camera_rate = o->camera_rate;
    so.lidar_config = o->lidar;
    sim::Simulation sim(sim::LoadScenario(o->scenario, o->root), so);
    sim::ExportOptions eo;
    eo.out = o->out;
    eo.images = !o->no_render;
    eo.depth = !o->no_depth;
    eo.lidar = !o->no_lidar && !o->no_render;
    eo.progress = !o->quiet;
    const sim::ExportSummary s = sim::ExportEuroc(sim, eo);
    std::printf(
        "%s: %.1f s, %.1f m -> %s: %d frames x %zu cameras, %d IMU samples, %d LiDAR scans in %.1f "
        "s\n",
        sim.scenario().name.c_str(), sim.duration(), sim.trajectory().DistanceAt(sim.duration()),
        o->out.c_str(), s.frames, sim.rig().cameras.size(), s.imu_samples, s.lidar_scans,
        s.seconds);
  });
}

}  // namespace mfvins::app
