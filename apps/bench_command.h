#pragma once
// `mfvins bench`: the paper's tables regenerated on the simulated scenarios, our figures
// beside the published ones. Datasets are rendered once into a cache folder.

#include <CLI/CLI.hpp>

namespace mfvins::app {

void AddBenchCommand(CLI::App& app);

}  // namespace mfvins::app
