#include "apps/bench_command.h"

#include <yaml-cpp/yaml.h>

#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>

#include "apps/frontend_run.h"
#include "mfvins/io/euroc_dataset.h"
#include "sim/euroc_writer.h"

namespace mfvins::app {
namespace fs = std::filesystem;
namespace {

struct BenchOptions {
  int table = 3;
  bool quick = false;
  std::string out = "results/bench", cache = "results/cache", root = ".";
};

std::string Shell(const char* cmd) {
  std::string out;
  if (FILE* p = popen(cmd, "r")) {
    char buf[256];
    while (std::fgets(buf, sizeof(buf), p)) out += buf;
    pclose(p);
  }
  while (!out.empty() && (out.back() == '\n' || out.back() == '\r')) out.pop_back();
  return out;
}

std::string MachineLine() {
  std::ifstream cpu("/proc/cpuinfo");
  std::string line, model = "unknown CPU";
  while (std::getline(cpu, line)) {
    if (line.rfind("model name", 0) == 0) {
      model = line.substr(line.find(':') + 2);
      break;
    }
  }
  const std::string commit = Shell("git rev-parse --short HEAD 2>/dev/null");
  char date[64];
  const std::time_t now = std::time(nullptr);
  std::strftime(date, sizeof(date), "%Y-%m-%d %H:%M UTC", std::gmtime(&now));
  return std::string(date) + ", " + std::to_string(std::thread::hardware_concurrency()) +
         " cores, " + model + ", commit " + (commit.empty() ? "unknown" : commit);
}

// The scenario's dataset in the cache, rendered on first use (images only: no depth, no LiDAR).
std::string CachedDataset(const BenchOptions& o, const std::string& scenario) {
  const fs::path dir = fs::path(o.cache) / scenario;
  if (fs::exists(dir / "sim_info.yaml") && fs::exists(dir / "mav0" / "cam0" / "data.csv")) {
    std::printf("[bench] using cached %s\n", dir.c_str());
    return dir.string();
  }
  std::printf("[bench] rendering %s into %s\n", scenario.c_str(), dir.c_str());
  sim::Simulation sim(
      sim::LoadScenario((fs::path(o.root) / "scenarios" / (scenario + ".yaml")).string(), o.root));
  sim::ExportOptions eo;
  eo.out = dir.string();
  eo.depth = false;
  eo.lidar = false;
  sim::ExportEuroc(sim, eo);
  return dir.string();
}

FrontendMetrics Track(const std::string& dataset, DetectorType detector, bool prediction) {
  EurocStream stream(LoadEurocDataset(dataset));
  FrontendOptions fo;
  fo.detector.type = detector;
  fo.imu_prediction = prediction;
  return RunFrontend(stream, fo, "", "bench").metrics;
}

void Table3(const BenchOptions& o) {
  const std::string scenario = o.quick ? "driving_case1_smoke" : "driving_case1";
  const std::string dataset = CachedDataset(o, scenario);
  const YAML::Node paper =
      YAML::LoadFile((fs::path(o.root) / "bench" / "paper_figures.yaml").string());
  std::ostringstream md, js;
  md << "## Table 3: feature detection (" << scenario << ")\n\n"
     << "Machine: " << MachineLine() << ". Command: `mfvins bench --table 3"
     << (o.quick ? " --quick" : "") << "`.\n\n"
     << "| method (paper) | detector | ms/camera paper | ms/camera ours | untracked paper | "
        "untracked ours | "
        "untracked % paper | untracked % ours | frames per tracked feature ours |\n"
     << "|---|---|---|---|---|---|---|---|---|\n";
  js << "{\n  \"table\": 3,\n  \"scenario\": \"" << scenario << "\",\n  \"machine\": \""
     << MachineLine() << "\",\n  \"rows\": [";
  bool first = true;
  for (const auto& row : paper["table3_feature_detection"]) {
    const std::string det = row["detector"].as<std::string>();
    const FrontendMetrics m = Track(dataset, ParseDetectorType(det), true);
    char line[512];
    std::snprintf(
        line, sizeof(line), "| %s (%s) | %s | %.2f | %.3f | %d | %lld | %.2f | %.2f | %.2f |\n",
        row["method"].as<std::string>().c_str(), row["device"].as<std::string>().c_str(),
        det.c_str(), row["ms_per_camera"].as<double>(), m.MeanDetectionMs(),
        row["untracked"].as<int>(), static_cast<long long>(m.untracked),
        row["untracked_pct"].as<double>(), m.UntrackedPercent(), m.AverageTrackedFrames());
    md << line;
    std::snprintf(line, sizeof(line),
                  "%s\n    {\"detector\": \"%s\", \"ms_per_camera\": %.4f, \"detected\": %lld, "
                  "\"untracked\": %lld, "
                  "\"untracked_pct\": %.3f, \"average_tracked_frames\": %.4f, \"frames\": %d}",
                  first ? "" : ",", det.c_str(), m.MeanDetectionMs(),
                  static_cast<long long>(m.detected), static_cast<long long>(m.untracked),
                  m.UntrackedPercent(), m.AverageTrackedFrames(), m.frames);
    js << line;
    first = false;
  }
  js << "\n  ]\n}\n";
  md << "\nOurs: four 640x360 cameras, every frame, 150 features per camera; detection time is the "
        "mean "
        "cost per camera and frame in the running frontend (cameras in parallel on two cores). The "
        "paper's "
        "untracked figure counts one sequence of its rig; ours counts the whole simulated run.\n";
  fs::create_directories(o.out);
  std::ofstream(fs::path(o.out) / "table3.md") << md.str();
  std::ofstream(fs::path(o.out) / "table3.json") << js.str();
  std::printf("%s", md.str().c_str());
}

void Table4(const BenchOptions& o) {
  const YAML::Node paper =
      YAML::LoadFile((fs::path(o.root) / "bench" / "paper_figures.yaml").string());
  const YAML::Node t4 = paper["table4_imu_aided_tracker"];
  std::ostringstream md, js;
  md << "## Table 4: IMU-aided tracker, average frames per tracked feature\n\n"
     << "Machine: " << MachineLine() << ". Command: `mfvins bench --table 4"
     << (o.quick ? " --quick" : "") << "`. ATE columns wait for the estimator (`mfvins run`).\n\n"
     << "| scenario | off paper | off ours | on paper | on ours |\n|---|---|---|---|---|\n";
  js << "{\n  \"table\": 4,\n  \"machine\": \"" << MachineLine() << "\",\n  \"rows\": [";
  for (size_t i = 0; i < t4["scenarios"].size(); ++i) {
    const std::string base = t4["scenarios"][i].as<std::string>();
    const std::string scenario = o.quick ? base + "_smoke" : base;
    const std::string dataset = CachedDataset(o, scenario);
    const FrontendMetrics off = Track(dataset, DetectorType::kGridFast, false);
    const FrontendMetrics on = Track(dataset, DetectorType::kGridFast, true);
    char line[512];
    std::snprintf(line, sizeof(line), "| %s | %.2f | %.2f | %.2f | %.2f |\n", scenario.c_str(),
                  t4["avg_tracked_frames_off"][i].as<double>(), off.AverageTrackedFrames(),
                  t4["avg_tracked_frames_on"][i].as<double>(), on.AverageTrackedFrames());
    md << line;
    std::snprintf(line, sizeof(line),
                  "%s\n    {\"scenario\": \"%s\", \"avg_tracked_frames_off\": %.4f, "
                  "\"avg_tracked_frames_on\": %.4f}",
                  i ? "," : "", scenario.c_str(), off.AverageTrackedFrames(),
                  on.AverageTrackedFrames());
    js << line;
  }
  js << "\n  ]\n}\n";
  fs::create_directories(o.out);
  std::ofstream(fs::path(o.out) / "table4.md") << md.str();
  std::ofstream(fs::path(o.out) / "table4.json") << js.str();
  std::printf("%s", md.str().c_str());
}

}  // namespace

void AddBenchCommand(CLI::App& app) {
  auto o = std::make_shared<BenchOptions>();
  CLI::App* cmd =
      app.add_subcommand("bench", "Regenerate the paper's tables on the simulated scenarios");
  cmd->add_option("--table", o->table,
                  "3 (feature detection) or 4 (IMU-aided tracker); 2 and 5 need `run`")
      ->check(CLI::IsMember({2, 3, 4, 5}))
      ->required();
  cmd->add_flag("--quick", o->quick, "Use the _smoke variants");
  cmd->add_option("--out", o->out, "Output folder (markdown and JSON)")->capture_default_str();
  cmd->add_option("--cache", o->cache, "Rendered datasets, reused across runs")
      ->capture_default_str();
  cmd->add_option("--root", o->root, "Repository root (scenarios/, bench/)")->capture_default_str();
  cmd->callback([o]() {
    if (o->table == 3) return Table3(*o);
    if (o->table == 4) return Table4(*o);
    throw std::runtime_error("table " + std::to_string(o->table) +
                             " needs the estimator (mfvins run), which has not landed yet");
  });
}

}  // namespace mfvins::app
