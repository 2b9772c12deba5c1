#include "apps/sim_command.h"

#include <cstdio>
#include <filesystem>

#include "sim/euroc_writer.h"

namespace mfvins::app {
namespace fs = std::filesystem;
namespace {

struct SimOptions {
  std::string scenario, out, renderer = "embree", root = ".", lidar = "config/lidar.yaml";
  double duration = 0.0, camera_rate = 20.0;
  uint64_t noise_seed = 0;
  bool no_render = false, no_depth = false, no_lidar = false, quiet = false, atomic = false;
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
  cmd->add_option(
         "--noise-seed", o->noise_seed,
         "Redraw the sensor noise (IMU, images, vibration, walkers' and light phases) over "
         "the same world and path; 0 is the scenario's own")
      ->capture_default_str();
  cmd->add_flag("--no-render", o->no_render, "IMU and ground truth only (fast)");
  cmd->add_flag("--no-depth", o->no_depth, "Skip the per-camera range images");
  cmd->add_flag("--no-lidar", o->no_lidar, "Skip the LiDAR scans");
  cmd->add_flag("--quiet", o->quiet, "No progress bar");
  cmd->add_flag("--atomic", o->atomic,
                "Write into OUT.partial and rename it to OUT when complete (replacing OUT), so "
                "that an interrupted render is never taken for a dataset");
  cmd->add_option("--lidar-config", o->lidar, "LiDAR yaml")->capture_default_str();
  cmd->add_option("--root", o->root, "Folder the scenario's rig paths are relative to")
      ->capture_default_str();
  cmd->callback([o]() {
    sim::SimulationOptions so;
    so.backend = render::ParseBackend(o->renderer);
    so.render = !o->no_render;
    so.duration = o->duration;
    so.camera_rate = o->camera_rate;
    if (!o->no_lidar && !o->no_render) so.lidar_config = o->lidar;  // read only when scanned
    sim::Scenario scenario = sim::LoadScenario(o->scenario, o->root);
    sim::ApplyNoiseSeed(&scenario, o->noise_seed);
    sim::Simulation sim(std::move(scenario), so);
    sim::ExportOptions eo;
    const fs::path partial = o->out + ".partial";
    eo.out = o->atomic ? partial.string() : o->out;
    if (o->atomic) fs::remove_all(partial);
    eo.images = !o->no_render;
    eo.depth = !o->no_depth;
    eo.lidar = !o->no_lidar && !o->no_render;
    eo.progress = !o->quiet;
    const sim::ExportSummary s = sim::ExportEuroc(sim, eo);
    if (o->atomic) {
      fs::remove_all(o->out);
      fs::rename(partial, o->out);
    }
    std::printf(
        "%s: %.1f s, %.1f m -> %s: %d frames x %zu cameras, %d IMU samples, %d LiDAR scans in %.1f "
        "s\n",
        sim.scenario().name.c_str(), sim.duration(), sim.trajectory().DistanceAt(sim.duration()),
        o->out.c_str(), s.frames, sim.rig().cameras.size(), s.imu_samples, s.lidar_scans,
        s.seconds);
  });
}

}  // namespace mfvins::app
