#pragma once
// `mfvins render`: one frame of a scenario at time t through either backend, written as a
// mosaic of the four cameras and their range images.

#include <CLI/CLI.hpp>

namespace mfvins::app {

void AddRenderCommand(CLI::App& app);

}  // namespace mfvins::app
