#include "apps/bench_command.h"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>
#include <thread>
#include <vector>

#include "apps/frontend_run.h"
#include "apps/vio_run.h"
#include "mfvins/io/euroc_dataset.h"
#include "sim/euroc_writer.h"

namespace mfvins::app {
namespace fs = std::filesystem;
namespace {

struct BenchOptions {
  int table = 3;
  bool quick = false;
  bool reuse = false;  // read a job's earlier result when the code it ran is the same
  std::string out = "results/bench", cache = "results/cache", root = ".";
  std::vector<std::string> scenarios, configs;  // filters (empty: all of the table's)
};

bool Selected(const std::vector<std::string>& filter, const std::string& name) {
  return filter.empty() || std::find(filter.begin(), filter.end(), name) != filter.end();
}

void Keep(const std::vector<std::string>& filter, std::vector<std::string>* names) {
  names->erase(std::remove_if(names->begin(), names->end(),
                              [&](const std::string& n) { return !Selected(filter, n); }),
               names->end());
}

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

// The command line that reproduces a table, as the markdown names it.
std::string Command(const BenchOptions& o) {
  auto join = [](const std::vector<std::string>& v) {
    std::string r;
    for (const auto& x : v) r += (r.empty() ? "" : ",") + x;
    return r;
  };
  std::string c = "mfvins bench --table " + std::to_string(o.table) + (o.quick ? " --quick" : "");
  if (!o.scenarios.empty()) c += " --scenarios " + join(o.scenarios);
  if (!o.configs.empty()) c += " --configs " + join(o.configs);
  if (o.reuse) c += " --reuse";
  return c;
}

// What a run's result depends on: the code (the simulator's too, which rendered the cached
// dataset), the scenarios, the configurations and the trained models. The key hashes (FNV-1a)
// their git listing at HEAD, and, when the working tree differs there, the diff against HEAD
// and the untracked files too, so that uncommitted code is never mistaken for a commit. This
// file is left out: it only assembles tables. Empty outside a git checkout (nothing reused).
constexpr const char* kKeyPaths = " -- mfvins apps sim renderer scenarios config models vocab";

bool TreeDiffers(const BenchOptions& o) {
  static const bool differs = !Shell(("git -C '" + o.root + "' status --porcelain" + kKeyPaths +
                                      " ':(exclude)apps/bench_command.cc' 2>/dev/null")
                                         .c_str())
                                   .empty();
  return differs;
}

std::string CodeKey(const BenchOptions& o) {
  static const std::string key = [&o] {
    const std::string git = "git -C '" + o.root + "' ";
    uint64_t h = 1469598103934665603ull;
    auto add = [&h](const std::string& text) {
      for (const unsigned char ch : text) h = (h ^ ch) * 1099511628211ull;
    };
    // ls-tree takes no exclude pathspec: its listing is filtered here.
    const std::string listing = Shell((git + "ls-tree -r HEAD" + kKeyPaths).c_str());
    if (listing.find("\tmfvins/") == std::string::npos) return std::string();  // not a checkout
    std::istringstream lines(listing);
    for (std::string line; std::getline(lines, line);)
      if (line.find("\tapps/bench_command.cc") == std::string::npos) add(line + "\n");
    if (TreeDiffers(o)) {
      add(Shell((git + "diff HEAD" + kKeyPaths + " ':(exclude)apps/bench_command.cc'").c_str()));
      std::istringstream untracked(
          Shell((git + "ls-files --others --exclude-standard" + kKeyPaths).c_str()));
      for (std::string f; std::getline(untracked, f);) {
        std::ifstream in(fs::path(o.root) / f, std::ios::binary);
        add(f + "\n" + std::string(std::istreambuf_iterator<char>(in), {}));
      }
    }
    char hex[17];
    std::snprintf(hex, sizeof(hex), "%016llx", static_cast<unsigned long long>(h));
    return std::string(hex);
  }();
  return key;
}

// Whether a csv has a row under its header line.
bool HasRows(const fs::path& csv) {
  std::ifstream in(csv);
  std::string line;
  return std::getline(in, line) && std::getline(in, line) && !line.empty();
}

// The scenario's dataset in the cache, rendered on first use (no LiDAR; range images only
// when asked for, and a cached copy without them is rendered again when they are). A render
// goes to <name>.partial and takes its name only when complete, so an interrupted one is
// never taken for a dataset.
std::string CachedDataset(const BenchOptions& o, const std::string& scenario, bool depth = false) {
  const fs::path dir = fs::path(o.cache) / scenario;
  if (fs::exists(dir / "sim_info.yaml") && HasRows(dir / "mav0" / "cam0" / "data.csv") &&
      (!depth || HasRows(dir / "mav0" / "depth0" / "data.csv"))) {
    std::printf("[bench] using cached %s\n", dir.c_str());
    return dir.string();
  }
  std::printf("[bench] rendering %s into %s\n", scenario.c_str(), dir.c_str());
  const fs::path partial = fs::path(o.cache) / (scenario + ".partial");
  fs::remove_all(partial);
  sim::Simulation sim(
      sim::LoadScenario((fs::path(o.root) / "scenarios" / (scenario + ".yaml")).string(), o.root));
  sim::ExportOptions eo;
  eo.out = partial.string();
  eo.depth = depth;
  eo.lidar = false;
  sim::ExportEuroc(sim, eo);
  fs::remove_all(dir);
  fs::rename(partial, dir);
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
     << "Machine: " << MachineLine() << ". Command: `" << Command(o) << "`.\n\n"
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

struct JobResult {
  std::string scenario, config;
  VioRunOutput run;
  std::string reused_from;  // the machine line of the bench that ran it, when reused
};

// The figures a table needs from a run, kept beside its result.json so that a later bench
// with the same code can reuse them (`--reuse`).
void SaveJob(const BenchOptions& o, const std::string& dir, const std::string& key,
             const VioRunOutput& r) {
  YAML::Emitter e;
  e << YAML::BeginMap << YAML::Key << "code" << YAML::Value << key << YAML::Key << "machine"
    << YAML::Value << MachineLine() + (TreeDiffers(o) ? " with uncommitted changes" : "")
    << YAML::Key << "summary" << YAML::Value << r.summary << YAML::Key << "has_ground_truth"
    << YAML::Value << r.has_ground_truth << YAML::Key << "initialized" << YAML::Value
    << r.initialized << YAML::Key << "ate_rmse_m" << YAML::Value << r.eval.ate_rmse_m << YAML::Key
    << "path_length_m" << YAML::Value << r.eval.path_length_m << YAML::Key << "poses" << YAML::Value
    << r.eval.poses << YAML::Key << "init_after_s" << YAML::Value << r.init_after_s << YAML::Key
    << "resets" << YAML::Value << r.resets << YAML::Key << "frontend_ms" << YAML::Value
    << r.frontend_ms << YAML::Key << "estimator_ms" << YAML::Value << r.estimator_ms << YAML::Key
    << "solve_ms" << YAML::Value << r.solve_ms << YAML::Key << "depth_ms" << YAML::Value
    << r.depth_ms << YAML::Key << "depth_ms_per_camera" << YAML::Value << r.depth_ms_per_camera
    << YAML::Key << "realtime_factor" << YAML::Value << r.realtime_factor << YAML::EndMap;
  std::ofstream(fs::path(dir) / "bench_job.yaml") << e.c_str() << "\n";
}

bool LoadJob(const std::string& dir, const std::string& key, VioRunOutput* r,
             std::string* machine) {
  const fs::path p = fs::path(dir) / "bench_job.yaml";
  if (key.empty() || !fs::exists(p)) return false;
  try {
    const YAML::Node n = YAML::LoadFile(p.string());
    if (n["code"].as<std::string>() != key) return false;
    *machine = n["machine"].as<std::string>();
    r->summary = n["summary"].as<std::string>() + " (reused: " + *machine + ")";
    r->has_ground_truth = n["has_ground_truth"].as<bool>();
    r->initialized = n["initialized"].as<bool>();
    r->eval.ate_rmse_m = n["ate_rmse_m"].as<double>();
    r->eval.path_length_m = n["path_length_m"].as<double>();
    r->eval.poses = n["poses"].as<int>();
    r->init_after_s = n["init_after_s"].as<double>();
    r->resets = n["resets"].as<int>();
    r->frontend_ms = n["frontend_ms"].as<double>();
    r->estimator_ms = n["estimator_ms"].as<double>();
    r->solve_ms = n["solve_ms"].as<double>();
    r->depth_ms = n["depth_ms"].as<double>();
    r->depth_ms_per_camera = n["depth_ms_per_camera"].as<double>();
    r->realtime_factor = n["realtime_factor"].as<double>();
    return true;
  } catch (const YAML::Exception& e) {
    std::printf("[bench] %s: unreadable (%s), running again\n", p.c_str(), e.what());
    return false;
  }
}

JobResult RunJob(const BenchOptions& o, const std::string& table, const std::string& scenario,
                 const std::string& config, const std::string& dataset,
                 const std::function<void(SystemConfig&)>& tweak = nullptr,
                 const std::string& label = "") {
  VioRunInput in;
  in.dataset = dataset;
  in.config = (fs::path(o.root) / "config" / (config + ".yaml")).string();
  in.out = (fs::path(o.out) / table / scenario / (label.empty() ? config : label)).string();
  in.quiet = true;
  in.tweak = tweak;
  JobResult r{scenario, label.empty() ? config : label, {}, ""};
  const std::string key = CodeKey(o);
  if (!(o.reuse && LoadJob(in.out, key, &r.run, &r.reused_from))) {
    r.run = RunVioJob(in);
    if (!key.empty()) SaveJob(o, in.out, key, r.run);
  }
  std::printf("[bench] %s %s: %s\n", scenario.c_str(), r.config.c_str(), r.run.summary.c_str());
  std::fflush(stdout);
  return r;
}

std::string Cell(const VioRunOutput& r) {
  if (!r.has_ground_truth) return "not initialized";
  char b[64];
  std::snprintf(b, sizeof(b), "%.3f", r.eval.ate_rmse_m);
  return b;
}

std::string PaperCell(const YAML::Node& v) {
  if (!v || v.IsNull()) return "-";
  char b[32];
  std::snprintf(b, sizeof(b), "%.3f", v.as<double>());
  return b;
}

// The paper's orderings, as measured: a < b on every scenario where both ran.
std::string Ordering(const std::vector<JobResult>& jobs, const std::string& a,
                     const std::string& b) {
  int holds = 0, total = 0;
  std::string detail;
  for (const auto& ja : jobs) {
    if (ja.config != a || !ja.run.has_ground_truth) continue;
    for (const auto& jb : jobs) {
      if (jb.config != b || jb.scenario != ja.scenario || !jb.run.has_ground_truth) continue;
      ++total;
      if (ja.run.eval.ate_rmse_m < jb.run.eval.ate_rmse_m) ++holds;
    }
  }
  if (total == 0) return "- " + a + " < " + b + ": no scenario ran both\n";
  return "- " + a + " < " + b + ": holds on " + std::to_string(holds) + " of " +
         std::to_string(total) + " scenarios" +
         (holds == total ? "" : " (does not hold everywhere)") + "\n";
}

std::string TimingTable(const std::vector<JobResult>& jobs) {
  std::ostringstream md;
  md << "\n### Timing (per frame, this machine)\n\n";
  int reused = 0;
  for (const auto& j : jobs) reused += !j.reused_from.empty();
  if (reused)
    md << reused << " of " << jobs.size()
       << " runs were reused from earlier benches of the same code (rows marked *): their "
          "figures were measured then, on the machine their `bench_job.yaml` names.\n\n";
  md << "| scenario | config | frontend ms | learned depth ms (per camera) | estimator ms | of "
        "which solve ms | real-time factor |\n|---|---|---|---|---|---|---|\n";
  for (const auto& j : jobs) {
    char line[256], depth[64] = "-";
    if (j.run.depth_ms > 0)
      std::snprintf(depth, sizeof(depth), "%.1f (%.1f)", j.run.depth_ms, j.run.depth_ms_per_camera);
    std::snprintf(line, sizeof(line), "| %s | %s%s | %.1f | %s | %.1f | %.1f | %.2f |\n",
                  j.scenario.c_str(), j.config.c_str(), j.reused_from.empty() ? "" : " *",
                  j.run.frontend_ms, depth, j.run.estimator_ms, j.run.solve_ms,
                  j.run.realtime_factor);
    md << line;
  }
  return md.str();
}

std::string JobsJson(int table, const std::vector<JobResult>& jobs) {
  std::ostringstream js;
  js << "{\n  \"table\": " << table << ",\n  \"machine\": \"" << MachineLine()
     << "\",\n  \"runs\": [";
  for (size_t i = 0; i < jobs.size(); ++i) {
    const auto& j = jobs[i];
    js << (i ? "," : "") << "\n    {\"scenario\": \"" << j.scenario << "\", \"config\": \""
       << j.config << "\", \"initialized\": " << (j.run.initialized ? "true" : "false")
       << ", \"ate_rmse_m\": " << (j.run.has_ground_truth ? j.run.eval.ate_rmse_m : -1.0)
       << ", \"path_length_m\": " << j.run.eval.path_length_m
       << ", \"init_after_s\": " << j.run.init_after_s << ", \"resets\": " << j.run.resets
       << ", \"frontend_ms\": " << j.run.frontend_ms << ", \"estimator_ms\": " << j.run.estimator_ms
       << ", \"realtime_factor\": " << j.run.realtime_factor << "}";
  }
  js << "\n  ]\n}\n";
  return js.str();
}

void Table2(const BenchOptions& o) {
  const YAML::Node paper =
      YAML::LoadFile((fs::path(o.root) / "bench" / "paper_figures.yaml").string());
  const YAML::Node t2 = paper["table2_localization"];
  std::vector<std::string> scenarios = {"driving_case1",  "driving_case2", "driving_case3",
                                        "driving_case4",  "driving_case5", "occlusion_case1",
                                        "occlusion_case2"};
  if (o.quick) scenarios = {"driving_case1", "occlusion_case1"};
  // The paper's six rows, then the RGB-D pinhole baseline (VINS-RGBD-like, not in the paper).
  std::vector<std::string> configs = {
      "front_pinhole",    "front",      "front_rear",         "omni",
      "front_rear_depth", "omni_depth", "front_pinhole_depth"};
  Keep(o.scenarios, &scenarios);
  Keep(o.configs, &configs);
  std::vector<JobResult> jobs;
  for (const std::string& base : scenarios) {
    const std::string scenario = o.quick ? base + "_smoke" : base;
    const bool occlusion = base.rfind("occlusion", 0) == 0;
    const std::string dataset = CachedDataset(o, scenario, !occlusion);
    for (const std::string& c : configs) {
      // The paper runs no depth variant on the occlusion sequences.
      if (occlusion && c.find("_depth") != std::string::npos) continue;
      jobs.push_back(RunJob(o, "table2", scenario, c, dataset));
    }
  }
  std::ostringstream md;
  md << "## Table 2: ATE RMSE [m] (posyaw alignment, before loop closure)\n\n"
     << "Machine: " << MachineLine() << ". Command: `" << Command(o)
     << "`. Paper: real garage, Jetson; ours: the simulated "
     << "scenarios"
     << (o.quick ? " (30 s smoke variants, so the paper's column is not comparable in length)" : "")
     << ".\n\n| config | paper method |";
  for (const auto& s : scenarios) md << " " << s << " paper | ours |";
  md << "\n|---|---|";
  for (size_t i = 0; i < scenarios.size(); ++i) md << "---|---|";
  md << "\n";
  const std::vector<std::string> cols = t2["columns"].as<std::vector<std::string>>();
  for (const std::string& c : configs) {
    std::string method = "-";
    YAML::Node paper_row;
    for (const auto& row : t2["rows"]) {
      if (row["config"].as<std::string>() == c) {
        method = row["method"].as<std::string>();
        paper_row.reset(row);  // the last matching row: MFVINS where MCVIO shares the config
      }
    }
    if (c == "front_pinhole_depth") method = "RGB-D baseline (not in the paper)";
    md << "| " << c << " | " << method << " |";
    for (const auto& s : scenarios) {
      const auto col = std::find(cols.begin(), cols.end(), s) - cols.begin();
      md << " " << (paper_row ? PaperCell(paper_row["ate"][col]) : "-") << " | ";
      std::string ours = "-";
      for (const auto& j : jobs)
        if (j.config == c && j.scenario == (o.quick ? s + "_smoke" : s)) ours = Cell(j.run);
      md << ours << " |";
    }
    md << "\n";
  }
  md << "\n### The paper's orderings, as measured here\n\n"
     << Ordering(jobs, "omni", "front_rear") << Ordering(jobs, "front_rear", "front")
     << Ordering(jobs, "omni_depth", "omni") << Ordering(jobs, "front_rear_depth", "front_rear")
     << Ordering(jobs, "front_pinhole_depth", "front_pinhole");
  md << TimingTable(jobs);
  fs::create_directories(o.out);
  std::ofstream(fs::path(o.out) / "table2.md") << md.str();
  std::ofstream(fs::path(o.out) / "table2.json") << JobsJson(2, jobs);
  std::printf("%s", md.str().c_str());
}

void Table5(const BenchOptions& o) {
  const YAML::Node paper =
      YAML::LoadFile((fs::path(o.root) / "bench" / "paper_figures.yaml").string());
  const YAML::Node t5 = paper["table5_outlier_filter"];
  const std::vector<std::string> cols = t5["columns"].as<std::vector<std::string>>();
  std::vector<std::string> scenarios = cols;
  if (o.quick) scenarios = {"driving_case1", "occlusion_case1"};
  Keep(o.scenarios, &scenarios);
  std::vector<JobResult> jobs;
  for (const std::string& base : scenarios) {
    const std::string scenario = o.quick ? base + "_smoke" : base;
    const std::string dataset = CachedDataset(o, scenario, base.rfind("occlusion", 0) != 0);
    jobs.push_back(RunJob(
        o, "table5", scenario, "omni", dataset,
        [](SystemConfig& c) { c.frontend.normalized_plane_filter = false; }, "filter_off"));
    // The filter on is the default omni: the same run as Table 2's (reused from it with --reuse).
    jobs.push_back(RunJob(o, "table2", scenario, "omni", dataset));
    jobs.back().config = "filter_on";
  }
  std::ostringstream md;
  md << "## Table 5: the normalized-plane outlier filter (omni), ATE RMSE [m]\n\n"
     << "Machine: " << MachineLine() << ". Command: `" << Command(o)
     << "`.\n\n| scenario | off paper | off ours | on paper | on ours |\n|---|---|---|---|---|\n";
  for (const std::string& base : scenarios) {
    const auto col = std::find(cols.begin(), cols.end(), base) - cols.begin();
    const std::string scenario = o.quick ? base + "_smoke" : base;
    std::string off = "-", on = "-";
    for (const auto& j : jobs) {
      if (j.scenario != scenario) continue;
      (j.config == "filter_off" ? off : on) = Cell(j.run);
    }
    md << "| " << scenario << " | " << PaperCell(t5["ate_off"][col]) << " | " << off << " | "
       << PaperCell(t5["ate_on"][col]) << " | " << on << " |\n";
  }
  md << "\n### The paper's ordering, as measured here\n\n"
     << Ordering(jobs, "filter_on", "filter_off");
  md << TimingTable(jobs);
  fs::create_directories(o.out);
  std::ofstream(fs::path(o.out) / "table5.md") << md.str();
  std::ofstream(fs::path(o.out) / "table5.json") << JobsJson(5, jobs);
  std::printf("%s", md.str().c_str());
}

void Table4(const BenchOptions& o) {
  const YAML::Node paper =
      YAML::LoadFile((fs::path(o.root) / "bench" / "paper_figures.yaml").string());
  const YAML::Node t4 = paper["table4_imu_aided_tracker"];
  std::ostringstream md, js;
  md << "## Table 4: IMU-aided tracker (omni, before loop closure)\n\n"
     << "Machine: " << MachineLine() << ". Command: `" << Command(o)
     << "`. Frames per tracked feature from the frontend alone "
     << "(150 features per camera); ATE RMSE [m] (posyaw) from `config/omni.yaml` with the "
     << "IMU prediction off and on.\n\n"
     << "| scenario | frames off paper | off ours | frames on paper | on ours | ATE off paper | "
        "off "
        "ours | ATE on paper | on ours |\n|---|---|---|---|---|---|---|---|---|\n";
  std::vector<JobResult> jobs;
  js << "{\n  \"table\": 4,\n  \"machine\": \"" << MachineLine() << "\",\n  \"rows\": [";
  for (size_t i = 0; i < t4["scenarios"].size(); ++i) {
    const std::string base = t4["scenarios"][i].as<std::string>();
    if (!Selected(o.scenarios, base)) continue;
    const std::string scenario = o.quick ? base + "_smoke" : base;
    const std::string dataset = CachedDataset(o, scenario);
    const FrontendMetrics off = Track(dataset, DetectorType::kGridFast, false);
    const FrontendMetrics on = Track(dataset, DetectorType::kGridFast, true);
    jobs.push_back(RunJob(
        o, "table4", scenario, "omni", dataset,
        [](SystemConfig& c) { c.frontend.imu_prediction = false; }, "imu_off"));
    const JobResult& ate_off = jobs.back();
    jobs.push_back(RunJob(o, "table4", scenario, "omni", dataset, nullptr, "imu_on"));
    const JobResult& ate_on = jobs.back();
    char line[512];
    std::snprintf(line, sizeof(line), "| %s | %.2f | %.2f | %.2f | %.2f | %s | %s | %s | %s |\n",
                  scenario.c_str(), t4["avg_tracked_frames_off"][i].as<double>(),
                  off.AverageTrackedFrames(), t4["avg_tracked_frames_on"][i].as<double>(),
                  on.AverageTrackedFrames(), PaperCell(t4["ate_off"][i]).c_str(),
                  Cell(ate_off.run).c_str(), PaperCell(t4["ate_on"][i]).c_str(),
                  Cell(ate_on.run).c_str());
    md << line;
    std::snprintf(line, sizeof(line),
                  "%s\n    {\"scenario\": \"%s\", \"avg_tracked_frames_off\": %.4f, "
                  "\"avg_tracked_frames_on\": %.4f}",
                  i ? "," : "", scenario.c_str(), off.AverageTrackedFrames(),
                  on.AverageTrackedFrames());
    js << line;
  }
  js << "\n  ]\n}\n";
  md << "\n### The paper's ordering, as measured here\n\n" << Ordering(jobs, "imu_on", "imu_off");
  md << TimingTable(jobs);
  fs::create_directories(o.out);
  std::ofstream(fs::path(o.out) / "table4_runs.json") << JobsJson(4, jobs);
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
                  "2 (ATE per configuration), 3 (feature detection), 4 (IMU-aided tracker) or "
                  "5 (outlier filter)")
      ->check(CLI::IsMember({2, 3, 4, 5}))
      ->required();
  cmd->add_flag("--quick", o->quick, "Use the _smoke variants");
  cmd->add_option("--out", o->out, "Output folder (markdown and JSON)")->capture_default_str();
  cmd->add_option("--cache", o->cache, "Rendered datasets, reused across runs")
      ->capture_default_str();
  cmd->add_option("--root", o->root, "Repository root (scenarios/, bench/)")->capture_default_str();
  cmd->add_option("--scenarios", o->scenarios,
                  "Only these scenarios (base names, e.g. driving_case2,occlusion_case1)")
      ->delimiter(',');
  cmd->add_option("--configs", o->configs, "Table 2: only these configurations (e.g. front,omni)")
      ->delimiter(',');
  cmd->add_flag("--reuse", o->reuse,
                "Reuse a run's figures from an earlier bench into the same --out when the code, "
                "scenarios, configurations and models are unchanged (git listing and diff)");
  cmd->callback([o]() {
    if (o->table == 3) return Table3(*o);
    if (o->table == 4) return Table4(*o);
    if (o->table == 2) return Table2(*o);
    return Table5(*o);
  });
}

}  // namespace mfvins::app
