#include "apps/eval_command.h"

#include <cstdio>
#include <fstream>
#include <sstream>

#include "mfvins/eval/trajectory_eval.h"

namespace mfvins::app {
namespace {

struct EvalOptions {
  std::string gt, est, out, align = "posyaw", segments = "10,20,50";
  double max_gap = 0.1;
};

}  // namespace

void AddEvalCommand(CLI::App& app) {
  auto o = std::make_shared<EvalOptions>();
  CLI::App* cmd = app.add_subcommand("eval", "ATE and RPE of a trajectory against ground truth");
  cmd->add_option("--gt", o->gt, "Ground truth: TUM file or EuRoC state_groundtruth csv")
      ->required();
  cmd->add_option("--est", o->est, "Estimate: TUM file (or EuRoC csv)")->required();
  cmd->add_option("--align", o->align, "se3, posyaw, sim3 or none")
      ->check(CLI::IsMember({"se3", "posyaw", "sim3", "none"}))
      ->capture_default_str();
  cmd->add_option("--segments", o->segments, "RPE segment lengths [m], comma separated")
      ->capture_default_str();
  cmd->add_option("--max-gap", o->max_gap, "Longest ground-truth gap to interpolate across [s]")
      ->capture_default_str();
  cmd->add_option("--out", o->out, "Write the figures as JSON");
  cmd->callback([o]() {
    std::vector<double> lengths;
    std::stringstream ss(o->segments);
    std::string cell;
    while (std::getline(ss, cell, ',')) {
      if (!cell.empty()) lengths.push_back(std::stod(cell));
    }
    const auto gt = ReadTrajectory(o->gt);
    const auto est = ReadTrajectory(o->est);
    const EvalResult r = EvaluateTrajectory(est, gt, ParseAlignMode(o->align), lengths, o->max_gap);
    std::printf("%s\n", EvalSummaryLine(r).c_str());
    if (!o->out.empty()) {
      std::ofstream json(o->out);
      json << EvalJson(r, o->est, o->gt);
      if (!json) throw std::runtime_error(o->out + ": cannot write");
    }
  });
}

}  // namespace mfvins::app
