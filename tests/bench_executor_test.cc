// The bench's local executor and the quoting both executors rely on: jobs run stage after
// stage, at most `jobs` at once, and failures come back named with their logs.
#include "apps/bench_executor.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>

namespace mfvins::app {
namespace {
namespace fs = std::filesystem;

fs::path Fresh(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / (name + "_" + std::to_string(getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

BenchJob Sh(const std::string& name, int stage, const std::string& script) {
  return {name, stage, {"/bin/sh", "-c", script}};
}

TEST(BenchExecutor, ShellQuoteRoundTripsThroughTheShell) {
  const std::vector<std::string> args = {"plain", "with space", "it's",       "$HOME",
                                         "a\"b",  "",           "semi;colon", "back\\slash"};
  std::vector<std::string> cmd = {"printf", "%s\\n"};
  cmd.insert(cmd.end(), args.begin(), args.end());
  FILE* p = popen(("sh -c " + ShellQuote({ShellQuote(cmd)})).c_str(), "r");
  ASSERT_NE(p, nullptr);
  std::string out;
  char buf[256];
  while (std::fgets(buf, sizeof(buf), p)) out += buf;
  pclose(p);
  std::string expected;
  for (const auto& a : args) expected += a + "\n";
  EXPECT_EQ(out, expected);
}

TEST(BenchExecutor, LocalRunsStagesInOrderAndNamesFailures) {
  const fs::path d = Fresh("mfvins_exec");
  ExecutorOptions o;
  o.jobs = 2;
  o.work = (d / "work").string();
  std::vector<BenchJob> jobs;
  // Stage 0 writes two inputs (slowly: a stage-1 job started early would not find them).
  jobs.push_back(Sh("make a", 0, "sleep 0.2; echo 1 > " + (d / "a").string()));
  jobs.push_back(Sh("make b", 0, "sleep 0.2; echo 2 > " + (d / "b").string()));
  jobs.push_back(Sh("broken render", 0, "echo 'no such scenario' >&2; exit 4"));
  jobs.push_back(Sh("use a", 1, "cat " + (d / "a").string() + " > " + (d / "a.out").string()));
  jobs.push_back(Sh("use b", 1, "cat " + (d / "b").string() + " > " + (d / "b.out").string()));
  jobs.push_back(Sh("use missing", 1, "cat " + (d / "missing").string()));
  const std::vector<JobFailure> failed = RunBenchJobs(jobs, o);
  EXPECT_TRUE(fs::exists(d / "a.out"));
  EXPECT_TRUE(fs::exists(d / "b.out"));
  ASSERT_EQ(failed.size(), 2u);
  EXPECT_EQ(failed[0].name, "broken render");
  EXPECT_EQ(failed[0].reason, "exit status 4");
  std::ifstream log(failed[0].log);
  std::string line;
  std::getline(log, line);
  EXPECT_EQ(line, "no such scenario");
  EXPECT_EQ(failed[1].name, "use missing");
}

TEST(BenchExecutor, AnUnknownExecutorOrAMissingSlurmIsOneLine) {
  ExecutorOptions o;
  o.work = Fresh("mfvins_exec_kind").string();
  o.kind = "condor";
  const std::vector<BenchJob> one = {Sh("x", 0, "true")};
  try {
    RunBenchJobs(one, o);
    FAIL() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("unknown executor 'condor'"), std::string::npos);
  }
  // Slurm's commands off PATH: the executor says so instead of waiting on nothing.
  o.kind = "slurm";
  const std::string path = getenv("PATH") ? getenv("PATH") : "";
  setenv("PATH", "/nonexistent", 1);
  std::string message;
  try {
    RunBenchJobs(one, o);
  } catch (const std::runtime_error& e) {
    message = e.what();
  }
  setenv("PATH", path.c_str(), 1);
  EXPECT_NE(message.find("sbatch is not on PATH"), std::string::npos) << message;
  EXPECT_EQ(message.find('\n'), std::string::npos);
}

}  // namespace
}  // namespace mfvins::app
