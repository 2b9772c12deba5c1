#include "apps/bench_command.h"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <sstream>
#include <thread>
#include <vector>

#include "apps/bench_executor.h"
#include "apps/frontend_run.h"
#include "apps/stop_signals.h"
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
  int seeds = 1;                                // noise seeds 0 .. seeds-1 per cell
  double duration = 0.0;  // > 0: every scenario cut to its first `duration` seconds
  ExecutorOptions exec;
};

bool Selected(const std::vector<std::string>& filter, const std::string& name) {
  return filter.empty() || std::find(filter.begin(), filter.end(), name) != filter.end();
}

// Keeps the names a filter selects (all of them when it is empty). A name in the filter that
// the table does not have is an error, not a silently empty table.
void Keep(const std::vector<std::string>& filter, std::vector<std::string>* names,
          const char* what) {
  for (const std::string& f : filter)
    if (std::find(names->begin(), names->end(), f) == names->end())
      throw std::runtime_error(std::string("no ") + what + " '" + f + "' in this table");
  names->erase(std::remove_if(names->begin(), names->end(),
                              [&](const std::string& n) { return !Selected(filter, n); }),
               names->end());
}

// A table's scenarios: all of them, or with --quick the smoke variants of two (driving_case1
// and occlusion_case1), unless --scenarios names others: their smoke variants are run then.
std::vector<std::string> Scenarios(const BenchOptions& o, std::vector<std::string> all) {
  if (o.quick && o.scenarios.empty()) return {"driving_case1", "occlusion_case1"};
  Keep(o.scenarios, &all, "scenario");
  return all;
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
  if (o.seeds > 1) c += " --seeds " + std::to_string(o.seeds);
  if (o.duration > 0) {
    char d[32];
    std::snprintf(d, sizeof(d), " --duration %g", o.duration);
    c += d;
  }
  if (o.reuse) c += " --reuse";
  if (o.exec.kind != "local") c += " --executor " + o.exec.kind;
  return c;
}

// What a run's result depends on: the code (the simulator's too, which rendered the cached
// dataset), the scenarios, the configurations and the trained models. The key hashes (FNV-1a)
// their git listing at HEAD, and, when the working tree differs there, the diff against HEAD
// and the untracked files too, so that uncommitted code is never mistaken for a commit. This
// file and the executor are left out: they only run jobs and assemble tables. Empty outside a git
// checkout (nothing reused).
constexpr const char* kKeyPaths = " -- mfvins apps sim renderer scenarios config models vocab";
const std::string kKeyExcludes =
    " ':(exclude)apps/bench_command.cc' ':(exclude)apps/bench_executor.cc'"
    " ':(exclude)apps/bench_executor.h'";
bool KeyExcluded(const std::string& listing_line) {
  for (const char* f :
       {"\tapps/bench_command.cc", "\tapps/bench_executor.cc", "\tapps/bench_executor.h"})
    if (listing_line.find(f) != std::string::npos) return true;
  return false;
}

bool TreeDiffers(const BenchOptions& o) {
  static const bool differs = !Shell(("git -C '" + o.root + "' status --porcelain" + kKeyPaths +
                                      kKeyExcludes + " 2>/dev/null")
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
      if (!KeyExcluded(line)) add(line + "\n");
    if (TreeDiffers(o)) {
      add(Shell((git + "diff HEAD" + kKeyPaths + kKeyExcludes).c_str()));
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

struct JobResult {
  std::string scenario, config;
  uint64_t seed = 0;
  VioRunOutput run;
  std::string reused_from;  // the machine line of the bench that ran it, when reused
  bool failed = false;
};

// The figures a table needs from a run, kept beside its result.json so that a later bench
// with the same code can reuse them (`--reuse`).
void SaveJob(const BenchOptions& o, const std::string& dir, const std::string& key, uint64_t seed,
             const VioRunOutput& r) {
  YAML::Emitter e;
  e << YAML::BeginMap << YAML::Key << "code" << YAML::Value << key << YAML::Key << "noise_seed"
    << YAML::Value << seed << YAML::Key << "machine" << YAML::Value
    << MachineLine() + (TreeDiffers(o) ? " with uncommitted changes" : "") << YAML::Key << "summary"
    << YAML::Value << r.summary << YAML::Key << "has_ground_truth" << YAML::Value
    << r.has_ground_truth << YAML::Key << "initialized" << YAML::Value << r.initialized << YAML::Key
    << "ate_rmse_m" << YAML::Value << r.eval.ate_rmse_m << YAML::Key << "path_length_m"
    << YAML::Value << r.eval.path_length_m << YAML::Key << "poses" << YAML::Value << r.eval.poses
    << YAML::Key << "init_after_s" << YAML::Value << r.init_after_s << YAML::Key << "resets"
    << YAML::Value << r.resets << YAML::Key << "frontend_ms" << YAML::Value << r.frontend_ms
    << YAML::Key << "estimator_ms" << YAML::Value << r.estimator_ms << YAML::Key << "solve_ms"
    << YAML::Value << r.solve_ms << YAML::Key << "depth_ms" << YAML::Value << r.depth_ms
    << YAML::Key << "depth_ms_per_camera" << YAML::Value << r.depth_ms_per_camera << YAML::Key
    << "realtime_factor" << YAML::Value << r.realtime_factor << YAML::EndMap;
  std::ofstream(fs::path(dir) / "bench_job.yaml") << e.c_str() << "\n";
}

bool LoadJob(const std::string& dir, const std::string& key, uint64_t seed, VioRunOutput* r,
             std::string* machine) {
  const fs::path p = fs::path(dir) / "bench_job.yaml";
  if (key.empty() || !fs::exists(p)) return false;
  try {
    const YAML::Node n = YAML::LoadFile(p.string());
    if (n["code"].as<std::string>() != key) return false;
    if (!n["noise_seed"] || n["noise_seed"].as<uint64_t>() != seed) return false;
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

// Whether a csv has a row under its header line.
bool HasRows(const fs::path& csv) {
  std::ifstream in(csv);
  std::string line;
  return std::getline(in, line) && std::getline(in, line) && !line.empty();
}

std::vector<uint64_t> Seeds(const BenchOptions& o) {
  std::vector<uint64_t> s;
  for (int k = 0; k < o.seeds; ++k) s.push_back(static_cast<uint64_t>(k));
  return s;
}

// The noise seed a dataset was rendered with (0 when its sim_info.yaml predates them), -1 when
// it has none.
int64_t DatasetNoiseSeed(const fs::path& dir) {
  try {
    const YAML::Node n = YAML::LoadFile((dir / "sim_info.yaml").string());
    return n["noise_seed"] ? n["noise_seed"].as<int64_t>() : 0;
  } catch (const YAML::Exception&) {
    return -1;
  }
}

std::string SeedLabel(uint64_t seed) { return "seed" + std::to_string(seed); }

// The bench's plan: the datasets it needs (cached, or rendered by a job of stage 0) and the
// runs (reused, or a job of stage 1, `mfvins run` on the dataset). Execute() hands the jobs to
// the executor, then reads every run's figures back from its result.json, as it would after
// any executor.
class Sweep {
 public:
  explicit Sweep(const BenchOptions& o) : o_(o), key_(CodeKey(o)) {}

  // The dataset of a scenario and noise seed: <cache>/<scenario> for seed 0 (the name datasets
  // had before seeds), <cache>/<scenario>_noise<K> otherwise; `_first<S>s` with --duration.
  std::string Dataset(const std::string& scenario, uint64_t seed, bool depth) {
    std::string name = scenario + (seed ? "_noise" + std::to_string(seed) : "");
    if (o_.duration > 0) name += "_first" + Trimmed(o_.duration) + "s";
    Planned& d = datasets_[name];
    if (d.dir.empty()) {
      d.dir = (fs::path(o_.cache) / name).string();
      d.scenario = scenario;
      d.seed = seed;
    }
    d.depth |= depth;
    return d.dir;
  }

  void Run(const std::string& table, const std::string& scenario, uint64_t seed,
           const std::string& config, const std::string& dataset,
           const std::vector<std::string>& overrides = {}, const std::string& label = "") {
    RunPlan r;
    r.result.scenario = scenario;
    r.result.config = label.empty() ? config : label;
    r.result.seed = seed;
    r.out = (fs::path(o_.out) / table / scenario / SeedLabel(seed) / r.result.config).string();
    r.argv = {Self(),  "run",      "--dataset",
              dataset, "--config", (fs::path(o_.root) / "config" / (config + ".yaml")).string(),
              "--out", r.out,      "--quiet"};
    for (const auto& s : overrides) {
      r.argv.push_back("--set");
      r.argv.push_back(s);
    }
    runs_.push_back(std::move(r));
  }

  // Renders what is missing, runs what cannot be reused, and returns every run in the order
  // it was planned (a run that failed is marked so, with its reason).
  std::vector<JobResult> Execute() {
    std::vector<BenchJob> jobs;
    for (auto& [name, d] : datasets_) {
      const fs::path dir(d.dir);
      const bool ready = fs::exists(dir / "sim_info.yaml") &&
                         HasRows(dir / "mav0" / "cam0" / "data.csv") &&
                         (!d.depth || HasRows(dir / "mav0" / "depth0" / "data.csv")) &&
                         DatasetNoiseSeed(dir) == static_cast<int64_t>(d.seed);
      if (ready) {
        std::printf("[bench] using cached %s\n", d.dir.c_str());
        continue;
      }
      BenchJob j;
      j.name = "render " + name;
      j.stage = 0;
      j.argv = {Self(),
                "sim",
                "--scenario",
                (fs::path(o_.root) / "scenarios" / (d.scenario + ".yaml")).string(),
                "--root",
                o_.root,
                "--out",
                d.dir,
                "--atomic",
                "--no-lidar",
                "--quiet",
                "--noise-seed",
                std::to_string(d.seed)};
      if (!d.depth) j.argv.push_back("--no-depth");
      if (o_.duration > 0) {
        j.argv.push_back("--duration");
        j.argv.push_back(Trimmed(o_.duration));
      }
      jobs.push_back(j);
    }
    for (auto& r : runs_) {
      if (o_.reuse && LoadJob(r.out, key_, r.result.seed, &r.result.run, &r.result.reused_from))
        continue;
      BenchJob j;
      j.name = "run " + r.result.config + " on " + r.result.scenario + " (noise seed " +
               std::to_string(r.result.seed) + ")";
      j.stage = 1;
      j.argv = r.argv;
      r.job = static_cast<int>(jobs.size());
      fs::remove(fs::path(r.out) / "result.json");  // what was there is not this run's
      jobs.push_back(j);
    }
    if (!jobs.empty())
      std::printf("[bench] %zu jobs on the %s executor\n", jobs.size(), o_.exec.kind.c_str());
    std::fflush(stdout);
    ExecutorOptions eo = o_.exec;
    if (eo.work.empty()) eo.work = (fs::path(o_.out) / "jobs").string();
    const std::vector<JobFailure> failures = RunBenchJobs(jobs, eo);
    for (const auto& f : failures) {
      const std::string line =
          f.name + ": " + f.reason + (f.log.empty() ? "" : " (log " + f.log + ")");
      std::printf("[bench] failed: %s\n", line.c_str());
      failed_.push_back(line);
    }
    std::vector<JobResult> out;
    for (auto& r : runs_) {
      if (r.job >= 0) {
        std::string why;
        if (ReadResult(r.out, &r.result.run, &why)) {
          if (!key_.empty()) SaveJob(o_, r.out, key_, r.result.seed, r.result.run);
        } else {
          r.result.failed = true;
          r.result.run.summary = "failed: " + why;
          for (const auto& f : failures)
            if (f.name == jobs[r.job].name)
              r.result.run.summary = "failed: " + f.reason + "; " + why;
        }
      }
      std::printf("[bench] %s %s seed %llu: %s\n", r.result.scenario.c_str(),
                  r.result.config.c_str(), static_cast<unsigned long long>(r.result.seed),
                  r.result.run.summary.c_str());
      out.push_back(r.result);
    }
    std::fflush(stdout);
    return out;
  }

  // One line per job that failed, for the table's foot and the exit status.
  const std::vector<std::string>& failed() const { return failed_; }

 private:
  struct Planned {
    std::string dir, scenario;
    uint64_t seed = 0;
    bool depth = false;
  };
  struct RunPlan {
    JobResult result;
    std::string out;
    std::vector<std::string> argv;
    int job = -1;  // index into the executed jobs, -1 when reused
  };

  static std::string Self() { return fs::read_symlink("/proc/self/exe").string(); }
  static std::string Trimmed(double v) {
    char b[32];
    std::snprintf(b, sizeof(b), "%g", v);
    return b;
  }

  // A run's figures from the result.json that `mfvins run` wrote.
  static bool ReadResult(const std::string& dir, VioRunOutput* r, std::string* why) {
    const fs::path p = fs::path(dir) / "result.json";
    if (!fs::exists(p)) {
      *why = p.string() + " was not written";
      return false;
    }
    try {
      const YAML::Node n = YAML::LoadFile(p.string());
      if (n["interrupted"] && n["interrupted"].as<bool>()) {
        *why = p.string() + ": the run was interrupted (" +
               n["interrupted_by"].as<std::string>("a signal") + ")";
        return false;
      }
      r->summary = n["summary"].as<std::string>();
      r->initialized = n["initialized"].as<bool>();
      r->init_after_s = n["initialized_after_s"].as<double>();
      r->resets = n["resets"].as<int>();
      r->realtime_factor = n["realtime_factor"].as<double>();
      r->noise_seed = n["noise_seed"].IsNull() ? -1 : n["noise_seed"].as<int64_t>();
      const YAML::Node t = n["timing_ms_per_frame"];
      r->frontend_ms = t["frontend"].as<double>();
      r->estimator_ms = t["estimator"].as<double>();
      r->solve_ms = t["solve"].as<double>();
      r->depth_ms = t["learned_depth"].as<double>();
      r->depth_ms_per_camera = t["learned_depth_per_camera"].as<double>();
      const YAML::Node e = n["evaluation"];
      r->has_ground_truth = e && !e.IsNull();
      if (r->has_ground_truth) {
        r->eval.ate_rmse_m = e["ate_rmse_m"].as<double>();
        r->eval.path_length_m = e["path_length_m"].as<double>();
        r->eval.poses = e["poses"].as<int>();
      }
      return true;
    } catch (const YAML::Exception& ex) {
      *why = p.string() + " is unreadable (" + ex.what() + ")";
      return false;
    }
  }

  const BenchOptions& o_;
  std::string key_;
  std::map<std::string, Planned> datasets_;
  std::vector<RunPlan> runs_;
  std::vector<std::string> failed_;
};

FrontendMetrics Track(const std::string& dataset, DetectorType detector, bool prediction) {
  EurocStream stream(LoadEurocDataset(dataset));
  FrontendOptions fo;
  fo.detector.type = detector;
  fo.imu_prediction = prediction;
  return RunFrontend(stream, fo, "", "bench").metrics;
}

// The tables end by naming the jobs that failed; the bench then exits non-zero.
std::string Failures(const Sweep& sweep) {
  if (sweep.failed().empty()) return "";
  std::string s =
      "\n### Jobs that failed (rerun the same command with --reuse: only what is missing runs)\n\n";
  for (const auto& f : sweep.failed()) s += "- " + f + "\n";
  return s;
}

void Finish(const Sweep& sweep) {
  if (const int sig = StopSignals::Received()) {
    // Stopped: every finished job is in the tables and kept for --reuse; the rest is named.
    std::fprintf(stderr,
                 "error: the bench was stopped by %s; %zu jobs did not finish (rerun with "
                 "--reuse: only they run)\n",
                 SignalName(sig).c_str(), sweep.failed().size());
    throw ExitStatus{128 + sig};
  }
  if (!sweep.failed().empty())
    throw std::runtime_error(std::to_string(sweep.failed().size()) +
                             " bench jobs failed; their logs are named above");
}

std::string PaperCell(const YAML::Node& v) {
  if (!v || v.IsNull()) return "-";
  char b[32];
  std::snprintf(b, sizeof(b), "%.3f", v.as<double>());
  return b;
}

double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

// ATE of the runs of one cell (scenario, configuration), over its seeds.
std::vector<double> CellAtes(const std::vector<JobResult>& jobs, const std::string& scenario,
                             const std::string& config, int* runs) {
  std::vector<double> v;
  *runs = 0;
  for (const auto& j : jobs) {
    if (j.scenario != scenario || j.config != config) continue;
    ++*runs;
    if (!j.failed && j.run.has_ground_truth) v.push_back(j.run.eval.ate_rmse_m);
  }
  return v;
}

// One seed: the ATE. Several: the median with [min, max], and how many runs gave no ATE.
std::string Cell(const std::vector<JobResult>& jobs, const std::string& scenario,
                 const std::string& config) {
  int runs = 0;
  const std::vector<double> v = CellAtes(jobs, scenario, config, &runs);
  if (runs == 0) return "-";
  bool failed = false;
  for (const auto& j : jobs)
    if (j.scenario == scenario && j.config == config) failed |= j.failed;
  if (v.empty()) return failed ? "failed" : "not initialized";
  char b[96];
  if (runs == 1) {
    std::snprintf(b, sizeof(b), "%.3f", v[0]);
  } else {
    std::snprintf(b, sizeof(b), "%.3f [%.3f, %.3f]", Median(v),
                  *std::min_element(v.begin(), v.end()), *std::max_element(v.begin(), v.end()));
  }
  std::string s = b;
  if (static_cast<int>(v.size()) < runs)
    s += " (" + std::to_string(runs - static_cast<int>(v.size())) + " of " + std::to_string(runs) +
         (failed ? " failed or not initialized)" : " not initialized)");
  return s;
}

// ATE of a run for the orderings: a run without one (not initialized, failed) is worse than
// any run with one.
double OrderingAte(const JobResult& j) {
  return !j.failed && j.run.has_ground_truth ? j.run.eval.ate_rmse_m
                                             : std::numeric_limits<double>::infinity();
}

// The paper's orderings, as measured: a < b on the medians of every scenario where both ran,
// and on every (scenario, seed) pair; a run that gives no ATE loses, two that give none tie.
std::string Ordering(const std::vector<JobResult>& jobs, const std::string& a,
                     const std::string& b) {
  int holds = 0, total = 0, pair_holds = 0, pairs = 0;
  std::vector<std::string> scenarios;
  for (const auto& j : jobs)
    if (std::find(scenarios.begin(), scenarios.end(), j.scenario) == scenarios.end())
      scenarios.push_back(j.scenario);
  for (const auto& s : scenarios) {
    std::vector<double> va, vb;
    for (const auto& j : jobs) {
      if (j.scenario != s) continue;
      if (j.config == a) va.push_back(OrderingAte(j));
      if (j.config == b) vb.push_back(OrderingAte(j));
    }
    if (va.empty() || vb.empty()) continue;
    const double ma = Median(va), mb = Median(vb);
    if (std::isinf(ma) && std::isinf(mb)) continue;  // neither row gives an ATE here
    ++total;
    holds += ma < mb;
  }
  for (const auto& ja : jobs) {
    if (ja.config != a) continue;
    for (const auto& jb : jobs) {
      if (jb.config != b || jb.scenario != ja.scenario || jb.seed != ja.seed) continue;
      const double ea = OrderingAte(ja), eb = OrderingAte(jb);
      if (std::isinf(ea) && std::isinf(eb)) continue;
      ++pairs;
      pair_holds += ea < eb;
    }
  }
  if (total == 0) return "- " + a + " < " + b + ": no scenario where either gives an ATE\n";
  std::string s = "- " + a + " < " + b + ": holds on " + std::to_string(holds) + " of " +
                  std::to_string(total) + " scenarios";
  if (pairs > total)
    s += " (medians); on " + std::to_string(pair_holds) + " of " + std::to_string(pairs) +
         " (scenario, seed) pairs";
  return s + (holds == total ? "" : " (does not hold everywhere)") + "\n";
}

// Per cell, the medians over its seeds.
std::string TimingTable(const std::vector<JobResult>& jobs) {
  std::ostringstream md;
  md << "\n### Timing (per frame, this machine; medians over the seeds)\n\n";
  int reused = 0;
  for (const auto& j : jobs) reused += !j.reused_from.empty();
  if (reused)
    md << reused << " of " << jobs.size()
       << " runs were reused from earlier benches of the same code (cells marked *): their "
          "figures were measured then, on the machine their `bench_job.yaml` names.\n\n";
  md << "| scenario | config | frontend ms | learned depth ms (per camera) | estimator ms | of "
        "which solve ms | real-time factor |\n|---|---|---|---|---|---|---|\n";
  std::vector<std::pair<std::string, std::string>> cells;
  for (const auto& j : jobs)
    if (!j.failed &&
        std::find(cells.begin(), cells.end(), std::make_pair(j.scenario, j.config)) == cells.end())
      cells.push_back({j.scenario, j.config});
  for (const auto& [scenario, config] : cells) {
    std::vector<double> fe, de, dc, es, so, rt;
    bool any_reused = false;
    for (const auto& j : jobs) {
      if (j.failed || j.scenario != scenario || j.config != config) continue;
      fe.push_back(j.run.frontend_ms);
      de.push_back(j.run.depth_ms);
      dc.push_back(j.run.depth_ms_per_camera);
      es.push_back(j.run.estimator_ms);
      so.push_back(j.run.solve_ms);
      rt.push_back(j.run.realtime_factor);
      any_reused |= !j.reused_from.empty();
    }
    char line[256], depth[64] = "-";
    if (Median(de) > 0) std::snprintf(depth, sizeof(depth), "%.1f (%.1f)", Median(de), Median(dc));
    std::snprintf(line, sizeof(line), "| %s | %s%s | %.1f | %s | %.1f | %.1f | %.2f |\n",
                  scenario.c_str(), config.c_str(), any_reused ? " *" : "", Median(fe), depth,
                  Median(es), Median(so), Median(rt));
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
       << j.config << "\", \"noise_seed\": " << j.seed
       << ", \"failed\": " << (j.failed ? "true" : "false")
       << ", \"initialized\": " << (j.run.initialized ? "true" : "false")
       << ", \"ate_rmse_m\": " << (j.run.has_ground_truth ? j.run.eval.ate_rmse_m : -1.0)
       << ", \"path_length_m\": " << j.run.eval.path_length_m
       << ", \"init_after_s\": " << j.run.init_after_s << ", \"resets\": " << j.run.resets
       << ", \"frontend_ms\": " << j.run.frontend_ms << ", \"estimator_ms\": " << j.run.estimator_ms
       << ", \"realtime_factor\": " << j.run.realtime_factor << "}";
  }
  js << "\n  ]\n}\n";
  return js.str();
}

std::string SeedsLine(const BenchOptions& o) {
  if (o.seeds <= 1) return "";
  return " Every cell: the median [min, max] over noise seeds 0-" + std::to_string(o.seeds - 1) +
         " (the same world and path, the sensor noise redrawn).";
}

void Table3(const BenchOptions& o) {
  const std::string scenario = o.quick ? "driving_case1_smoke" : "driving_case1";
  Sweep sweep(o);
  const std::string dataset = sweep.Dataset(scenario, 0, false);
  sweep.Execute();
  Finish(sweep);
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
        "mean cost per camera and frame in the running frontend (cameras in parallel on two "
        "cores), on noise seed 0. The paper's untracked figure counts one sequence of its rig; "
        "ours counts the whole simulated run.\n";
  fs::create_directories(o.out);
  std::ofstream(fs::path(o.out) / "table3.md") << md.str();
  std::ofstream(fs::path(o.out) / "table3.json") << js.str();
  std::printf("%s", md.str().c_str());
}

void Table2(const BenchOptions& o) {
  const YAML::Node paper =
      YAML::LoadFile((fs::path(o.root) / "bench" / "paper_figures.yaml").string());
  const YAML::Node t2 = paper["table2_localization"];
  std::vector<std::string> scenarios = {"driving_case1",  "driving_case2", "driving_case3",
                                        "driving_case4",  "driving_case5", "occlusion_case1",
                                        "occlusion_case2"};
  scenarios = Scenarios(o, scenarios);
  // The paper's six rows, then the RGB-D pinhole baseline (VINS-RGBD-like, not in the paper).
  // This project's row, omni with the overlaps (not in the paper), comes last.
  std::vector<std::string> configs = {
      "front_pinhole",    "front",      "front_rear",          "omni",
      "front_rear_depth", "omni_depth", "front_pinhole_depth", "omni_overlap"};
  Keep(o.configs, &configs, "configuration");
  // Range images are rendered only where a row reads the sensor's depth (the RGB-D baseline);
  // the learned depth rows need none.
  bool sensor_depth = false;
  for (const std::string& c : configs)
    sensor_depth |=
        LoadSystemConfig((fs::path(o.root) / "config" / (c + ".yaml")).string()).NeedsSensorDepth();
  Sweep sweep(o);
  for (const std::string& base : scenarios) {
    const std::string scenario = o.quick ? base + "_smoke" : base;
    const bool occlusion = base.rfind("occlusion", 0) == 0;
    for (const uint64_t seed : Seeds(o)) {
      const std::string dataset = sweep.Dataset(scenario, seed, sensor_depth && !occlusion);
      for (const std::string& c : configs) {
        // The paper runs no depth variant on the occlusion sequences.
        if (occlusion && c.find("_depth") != std::string::npos) continue;
        sweep.Run("table2", scenario, seed, c, dataset);
      }
    }
  }
  const std::vector<JobResult> jobs = sweep.Execute();
  std::ostringstream md;
  md << "## Table 2: ATE RMSE [m] (posyaw alignment, before loop closure)\n\n"
     << "Machine: " << MachineLine() << ". Command: `" << Command(o)
     << "`. Paper: real garage, Jetson; ours: the simulated "
     << "scenarios"
     << (o.quick ? " (30 s smoke variants, so the paper's column is not comparable in length)" : "")
     << "." << SeedsLine(o)
     << " In the orderings a run that gives no ATE (not initialized) loses to one that does."
     << "\n\n| config | paper method |";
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
    if (c == "omni_overlap")
      method = "this project's: omni + cross-camera landmarks (not in the paper)";
    md << "| " << c << " | " << method << " |";
    for (const auto& s : scenarios) {
      const auto col = std::find(cols.begin(), cols.end(), s) - cols.begin();
      md << " " << (paper_row ? PaperCell(paper_row["ate"][col]) : "-") << " | "
         << Cell(jobs, o.quick ? s + "_smoke" : s, c) << " |";
    }
    md << "\n";
  }
  md << "\n### The paper's orderings, as measured here\n\n"
     << Ordering(jobs, "omni", "front_rear") << Ordering(jobs, "front_rear", "front")
     << Ordering(jobs, "omni_depth", "omni") << Ordering(jobs, "front_rear_depth", "front_rear")
     << Ordering(jobs, "front_pinhole_depth", "front_pinhole")
     << Ordering(jobs, "omni_overlap", "omni");
  md << TimingTable(jobs) << Failures(sweep);
  fs::create_directories(o.out);
  std::ofstream(fs::path(o.out) / "table2.md") << md.str();
  std::ofstream(fs::path(o.out) / "table2.json") << JobsJson(2, jobs);
  std::printf("%s", md.str().c_str());
  Finish(sweep);
}

void Table5(const BenchOptions& o) {
  const YAML::Node paper =
      YAML::LoadFile((fs::path(o.root) / "bench" / "paper_figures.yaml").string());
  const YAML::Node t5 = paper["table5_outlier_filter"];
  const std::vector<std::string> cols = t5["columns"].as<std::vector<std::string>>();
  const std::vector<std::string> scenarios = Scenarios(o, cols);
  Sweep sweep(o);
  for (const std::string& base : scenarios) {
    const std::string scenario = o.quick ? base + "_smoke" : base;
    for (const uint64_t seed : Seeds(o)) {
      const std::string dataset = sweep.Dataset(scenario, seed, false);
      sweep.Run("table5", scenario, seed, "omni", dataset, {"frontend.outlier_filter=false"},
                "filter_off");
      // The filter on is the default omni: the same run as Table 2's (reused from it with
      // --reuse), labelled here by what it shows.
      sweep.Run("table2", scenario, seed, "omni", dataset);
    }
  }
  std::vector<JobResult> jobs = sweep.Execute();
  for (auto& j : jobs)
    if (j.config == "omni") j.config = "filter_on";
  std::ostringstream md;
  md << "## Table 5: the normalized-plane outlier filter (omni), ATE RMSE [m]\n\n"
     << "Machine: " << MachineLine() << ". Command: `" << Command(o) << "`." << SeedsLine(o)
     << "\n\n| scenario | off paper | off ours | on paper | on ours |\n|---|---|---|---|---|\n";
  for (const std::string& base : scenarios) {
    const auto col = std::find(cols.begin(), cols.end(), base) - cols.begin();
    const std::string scenario = o.quick ? base + "_smoke" : base;
    md << "| " << scenario << " | " << PaperCell(t5["ate_off"][col]) << " | "
       << Cell(jobs, scenario, "filter_off") << " | " << PaperCell(t5["ate_on"][col]) << " | "
       << Cell(jobs, scenario, "filter_on") << " |\n";
  }
  md << "\n### The paper's ordering, as measured here\n\n"
     << Ordering(jobs, "filter_on", "filter_off");
  md << TimingTable(jobs) << Failures(sweep);
  fs::create_directories(o.out);
  std::ofstream(fs::path(o.out) / "table5.md") << md.str();
  std::ofstream(fs::path(o.out) / "table5.json") << JobsJson(5, jobs);
  std::printf("%s", md.str().c_str());
  Finish(sweep);
}

void Table4(const BenchOptions& o) {
  const YAML::Node paper =
      YAML::LoadFile((fs::path(o.root) / "bench" / "paper_figures.yaml").string());
  const YAML::Node t4 = paper["table4_imu_aided_tracker"];
  Sweep sweep(o);
  std::vector<std::pair<size_t, std::string>> rows;  // paper index, scenario
  for (size_t i = 0; i < t4["scenarios"].size(); ++i) {
    const std::string base = t4["scenarios"][i].as<std::string>();
    if (!Selected(o.scenarios, base)) continue;
    const std::string scenario = o.quick ? base + "_smoke" : base;
    rows.push_back({i, scenario});
    for (const uint64_t seed : Seeds(o)) {
      const std::string dataset = sweep.Dataset(scenario, seed, false);
      sweep.Run("table4", scenario, seed, "omni", dataset, {"frontend.imu_prediction=false"},
                "imu_off");
      sweep.Run("table4", scenario, seed, "omni", dataset, {}, "imu_on");
    }
  }
  const std::vector<JobResult> jobs = sweep.Execute();
  std::ostringstream md, js;
  md << "## Table 4: IMU-aided tracker (omni, before loop closure)\n\n"
     << "Machine: " << MachineLine() << ". Command: `" << Command(o)
     << "`. Frames per tracked feature from the frontend alone "
     << "(150 features per camera, noise seed 0); ATE RMSE [m] (posyaw) from `config/omni.yaml` "
        "with the IMU prediction off and on."
     << SeedsLine(o) << "\n\n"
     << "| scenario | frames off paper | off ours | frames on paper | on ours | ATE off paper | "
        "off "
        "ours | ATE on paper | on ours |\n|---|---|---|---|---|---|---|---|---|\n";
  js << "{\n  \"table\": 4,\n  \"machine\": \"" << MachineLine() << "\",\n  \"rows\": [";
  for (size_t r = 0; r < rows.size(); ++r) {
    const auto& [i, scenario] = rows[r];
    const std::string dataset = sweep.Dataset(scenario, 0, false);
    const FrontendMetrics off = Track(dataset, DetectorType::kGridFast, false);
    const FrontendMetrics on = Track(dataset, DetectorType::kGridFast, true);
    char line[512];
    std::snprintf(line, sizeof(line), "| %s | %.2f | %.2f | %.2f | %.2f | %s | %s | %s | %s |\n",
                  scenario.c_str(), t4["avg_tracked_frames_off"][i].as<double>(),
                  off.AverageTrackedFrames(), t4["avg_tracked_frames_on"][i].as<double>(),
                  on.AverageTrackedFrames(), PaperCell(t4["ate_off"][i]).c_str(),
                  Cell(jobs, scenario, "imu_off").c_str(), PaperCell(t4["ate_on"][i]).c_str(),
                  Cell(jobs, scenario, "imu_on").c_str());
    md << line;
    std::snprintf(line, sizeof(line),
                  "%s\n    {\"scenario\": \"%s\", \"avg_tracked_frames_off\": %.4f, "
                  "\"avg_tracked_frames_on\": %.4f}",
                  r ? "," : "", scenario.c_str(), off.AverageTrackedFrames(),
                  on.AverageTrackedFrames());
    js << line;
  }
  js << "\n  ]\n}\n";
  md << "\n### The paper's ordering, as measured here\n\n" << Ordering(jobs, "imu_on", "imu_off");
  md << TimingTable(jobs) << Failures(sweep);
  fs::create_directories(o.out);
  std::ofstream(fs::path(o.out) / "table4_runs.json") << JobsJson(4, jobs);
  std::ofstream(fs::path(o.out) / "table4.md") << md.str();
  std::ofstream(fs::path(o.out) / "table4.json") << js.str();
  std::printf("%s", md.str().c_str());
  Finish(sweep);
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
  cmd->add_flag("--quick", o->quick,
                "Use the _smoke variants (of driving_case1 and occlusion_case1, unless --scenarios "
                "names others)");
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
  cmd->add_option("--seeds", o->seeds,
                  "Noise seeds per cell (0 .. N-1): tables give the median [min, max] and count "
                  "the orderings per seed")
      ->check(CLI::Range(1, 1000))
      ->capture_default_str();
  cmd->add_option("--duration", o->duration,
                  "Cut every scenario to its first S seconds (quick checks of the machinery)");
  cmd->add_option("--executor", o->exec.kind,
                  "Where jobs run: local (a pool of processes) or slurm")
      ->check(CLI::IsMember({"local", "slurm"}))
      ->capture_default_str();
  cmd->add_option("--jobs", o->exec.jobs, "local: jobs at once")
      ->check(CLI::Range(1, 256))
      ->capture_default_str();
  cmd->add_option("--work", o->exec.work,
                  "Job scripts, logs and exit statuses (default OUT/jobs; on a cluster a folder "
                  "the compute nodes share)");
  cmd->add_option("--partition", o->exec.partition, "slurm: sbatch --partition");
  cmd->add_option("--time", o->exec.time, "slurm: sbatch --time, per job (e.g. 01:00:00)");
  cmd->add_option("--mem", o->exec.mem, "slurm: sbatch --mem, per job (e.g. 4G)");
  cmd->add_option("--cpus-per-task", o->exec.cpus_per_task, "slurm: sbatch --cpus-per-task")
      ->check(CLI::Range(1, 256))
      ->capture_default_str();
  cmd->callback([o]() {
    StopSignals stop;  // SIGINT / SIGTERM: passed on to the jobs; finished ones are kept
    o->exec.stop_signal = [] { return StopSignals::Received(); };
    // Jobs may run anywhere (another node's working directory): every path they get is absolute.
    o->root = fs::absolute(o->root).lexically_normal().string();
    o->cache = fs::absolute(o->cache).lexically_normal().string();
    o->out = fs::absolute(o->out).lexically_normal().string();
    if (!o->exec.work.empty())
      o->exec.work = fs::absolute(o->exec.work).lexically_normal().string();
    if (o->table == 3) return Table3(*o);
    if (o->table == 4) return Table4(*o);
    if (o->table == 2) return Table2(*o);
    return Table5(*o);
  });
}

}  // namespace mfvins::app
