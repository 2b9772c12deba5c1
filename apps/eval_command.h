#pragma once
// `mfvins eval`: ATE (with alignment) and RPE of an estimate against ground truth.

#include <CLI/CLI.hpp>

namespace mfvins::app {

void AddEvalCommand(CLI::App& app);

}  // namespace mfvins::app
