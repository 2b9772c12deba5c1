#pragma once
// Where `mfvins bench` runs its jobs. A job is one plain `mfvins` command (render a dataset,
// run a configuration on it) whose inputs and outputs are files, so that the same list of jobs
// runs on this machine or on a cluster, and the table is assembled from the files the same way
// afterwards (DESIGN.md section 7, "Sweeps").
//
//   local  a pool of `jobs` child processes on this machine (the default)
//   slurm  one `sbatch` array per stage, every later stage `--dependency=afterok` on the one
//          before; each array task runs one job and writes its exit status beside its log, in
//          the work folder, which must be on a filesystem the compute nodes share
//
// Jobs of stage s may read what jobs of stages < s wrote; jobs within a stage are independent.

#include <functional>
#include <string>
#include <vector>

namespace mfvins::app {

struct BenchJob {
  std::string name;               // one line, e.g. "render driving_case1_smoke (noise seed 1)"
  int stage = 0;                  // 0: render, 1: run
  std::vector<std::string> argv;  // argv[0]: the mfvins binary (an absolute path)
};

struct ExecutorOptions {
  std::string kind = "local";  // local | slurm
  int jobs = 1;                // local: processes at once
  std::string work;            // scripts, logs and exit statuses (shared, for slurm)
  // slurm: passed to sbatch as they are when not empty
  std::string partition, time, mem;
  int cpus_per_task = 1;
  double poll_s = 2.0;  // slurm: how often the queue and the status files are read
  // Polled while jobs run: a non-zero value (a signal the bench received) is passed on to the
  // running jobs (locally with kill(), on Slurm with scancel --signal), no new job starts, and
  // the jobs that never started come back as failures "not run". Null: never stops early.
  std::function<int()> stop_signal;
};

struct JobFailure {
  std::string name;
  std::string reason;  // one line: the exit status, or why it never ran
  std::string log;     // its log file
};

// Runs every job, stage after stage, and returns those that failed (a failed job's later
// stages still run where they do not depend on it: locally every run whose dataset exists;
// on Slurm a stage waits for the whole stage before it). Throws std::runtime_error with one
// line when the executor itself cannot work (no sbatch, a controller that does not answer).
std::vector<JobFailure> RunBenchJobs(const std::vector<BenchJob>& jobs, const ExecutorOptions& o);

// A command line as a POSIX shell reads it back (each argument single-quoted where needed).
std::string ShellQuote(const std::vector<std::string>& argv);

}  // namespace mfvins::app
