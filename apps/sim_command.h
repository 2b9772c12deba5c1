#pragma once
// `mfvins sim`: renders a scenario into an EuRoC/ASL dataset folder.

#include <CLI/CLI.hpp>

namespace mfvins::app {

void AddSimCommand(CLI::App& app);

}  // namespace mfvins::app
