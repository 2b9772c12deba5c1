#pragma once
// `mfvins track`: the frontend alone over a dataset folder or a simulated scenario, with
// the paper's feature metrics and, on request, the per-frame debugging mosaics and a video.

#include <CLI/CLI.hpp>

namespace mfvins::app {

void AddTrackCommand(CLI::App& app);

}  // namespace mfvins::app
