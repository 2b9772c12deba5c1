#pragma once
// `mfvins calib`: loads a Kalibr camchain (and optionally imu.yaml), validates it and prints
// what each lens sees: model, field of view, image extent in degrees, round-trip accuracy.

#include <CLI/CLI.hpp>

namespace mfvins::app {

void AddCalibCommand(CLI::App& app);

}  // namespace mfvins::app
