#pragma once
#include <CLI/CLI.hpp>

namespace mfvins::app {

// `mfvins vocab train`: the bag-of-words vocabulary from rendered garage images;
// `mfvins vocab info`: what a vocabulary file holds.
void AddVocabCommand(CLI::App& app);

}  // namespace mfvins::app
