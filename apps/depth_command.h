#pragma once
#include <CLI/CLI.hpp>

namespace mfvins::app {

// `mfvins depth train`: the fisheye depth network from LiDAR-projected targets on garages no
// scored scenario uses; `mfvins depth eval`: its errors against the rendered range on a
// scenario; `mfvins depth infer`: dense inverse-depth maps per camera for a dataset or
// scenario; `mfvins depth info`: what a model file holds.
void AddDepthCommand(CLI::App& app);

}  // namespace mfvins::app
