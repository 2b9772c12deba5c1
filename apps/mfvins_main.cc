// The mfvins command line: one binary, one subcommand per task.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <exception>
#include <opencv2/core/utility.hpp>

#include "apps/bench_command.h"
#include "apps/calib_command.h"
#include "apps/depth_command.h"
#include "apps/eval_command.h"
#include "apps/render_command.h"
#include "apps/run_command.h"
#include "apps/sim_command.h"
#include "apps/stop_signals.h"
#include "apps/track_command.h"
#include "apps/vocab_command.h"

int main(int argc, char** argv) {
  // The pipeline runs its stages and cameras in parallel itself (TBB). OpenCV's own threads
  // inside a camera's detection or KLT then only compete with them: on the 2-core host,
  // Shi-Tomasi in the running frontend took 14.6 ms per camera with them and 6.1 ms without
  // (`mfvins bench --table 3 --quick`, 2026-12-17).
  cv::setNumThreads(1);
  CLI::App app{"MFVINS: multiple-fisheye visual-inertial SLAM and its simulation harness"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "mfvins 0.1.0");
  mfvins::app::AddCalibCommand(app);
  mfvins::app::AddRenderCommand(app);
  mfvins::app::AddSimCommand(app);
  mfvins::app::AddTrackCommand(app);
  mfvins::app::AddRunCommand(app);
  mfvins::app::AddEvalCommand(app);
  mfvins::app::AddBenchCommand(app);
  mfvins::app::AddVocabCommand(app);
  mfvins::app::AddDepthCommand(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  } catch (const mfvins::app::ExitStatus& e) {
    std::fflush(stdout);
    return e.code;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  }
  return 0;
}
