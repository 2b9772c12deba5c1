#pragma once
#include <CLI/CLI.hpp>

namespace mfvins::app {

// `mfvins run`: the odometry on a dataset folder or a simulated scenario.
void AddRunCommand(CLI::App& app);

}  // namespace mfvins::app
