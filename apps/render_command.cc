#include "apps/render_command.h"

#include <chrono>
#include <cstdio>
#include <opencv2/imgcodecs.hpp>

#include "renderer/render_rig.h"
#include "sim/simulation.h"

namespace mfvins::app {
namespace {

struct RenderOptions {
  std::string scenario;
  double time = 0.0;
  std::string out = "frame.png";
  std::string renderer = "embree";
  std::string root = ".";
  int supersample = 1;
};

}  // namespace

void AddRenderCommand(CLI::App& app) {
  auto o = std::make_shared<RenderOptions>();
  CLI::App* cmd =
      app.add_subcommand("render", "Render one frame of a scenario as a 2x2 camera + range mosaic");
  cmd->add_option("--scenario", o->scenario, "Scenario YAML (scenarios/*.yaml)")->required();
  cmd->add_option("--time", o->time, "Time along the scenario's trajectory [s]")
      ->capture_default_str();
  cmd->add_option("--out", o->out, "Output PNG")->capture_default_str();
  cmd->add_option("--renderer", o->renderer, "embree or osmesa")
      ->check(CLI::IsMember({"embree", "osmesa"}))
      ->capture_default_str();
  cmd->add_option("--supersample", o->supersample, "Embree: N x N rays per pixel")
      ->check(CLI::Range(1, 4))
      ->capture_default_str();
  cmd->add_option("--root", o->root, "Folder the scenario's rig paths are relative to")
      ->capture_default_str();
  cmd->callback([o]() {
    const auto t0 = std::chrono::steady_clock::now();
    sim::SimulationOptions so;
    so.backend = render::ParseBackend(o->renderer);
    so.imu = false;
    so.supersample = o->supersample;
    sim::Simulation sim(sim::LoadScenario(o->scenario, o->root), so);
    const auto t1 = std::chrono::steady_clock::now();
    // The frame stamped t (each camera sees the world at t + its time shift).
    const double t = std::clamp(o->time, 0.0, sim.trajectory().duration());
    const auto frames = sim.RenderFrame(t);
    const auto t2 = std::chrono::steady_clock::now();
    std::vector<std::string> labels;
    for (const auto& c : sim.renderer().rig()) labels.push_back(c.name);
    if (!cv::imwrite(o->out, render::MakeMosaic(frames, labels))) {
      throw std::runtime_error(o->out + ": cannot write image");
    }
    const Vec3 p = sim.trajectory().Pose(t).translation();
    std::printf(
        "%s: %s t=%.2f s of %.1f s (path %.1f m), body at (%.2f, %.2f, %.2f), %zu triangles; "
        "setup %.2f s, frame %.1f ms -> %s\n",
        sim.scenario().name.c_str(), sim.renderer().name().c_str(), t, sim.trajectory().duration(),
        sim.trajectory().length(), p.x(), p.y(), p.z(), sim.scene().TriangleCount(),
        std::chrono::duration<double>(t1 - t0).count(),
        std::chrono::duration<double, std::milli>(t2 - t1).count(), o->out.c_str());
  });
}

}  // namespace mfvins::app
