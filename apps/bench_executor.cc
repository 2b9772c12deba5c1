#include "apps/bench_executor.h"

#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <stdexcept>
#include <thread>

namespace mfvins::app {
namespace fs = std::filesystem;
namespace {

std::string FirstLine(const std::string& text) {
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line))
    if (!line.empty()) return line;
  return "(no output)";
}

struct Captured {
  int status = -1;  // exit status, -1 when it could not be started
  std::string out;  // stdout and stderr
};

// Runs a command through the shell and captures what it prints.
Captured Capture(const std::string& command) {
  Captured c;
  FILE* p = popen((command + " 2>&1").c_str(), "r");
  if (!p) return c;
  char buf[512];
  while (std::fgets(buf, sizeof(buf), p)) c.out += buf;
  const int st = pclose(p);
  c.status = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  return c;
}

std::string LogName(const BenchJob& j, size_t index) {
  std::string n = std::to_string(j.stage) + "_" + std::to_string(index) + "_";
  for (char ch : j.name) n += std::isalnum(static_cast<unsigned char>(ch)) ? ch : '_';
  return n + ".log";
}

// ---- local: a pool of child processes --------------------------------------------------------

pid_t Spawn(const BenchJob& j, const std::string& log) {
  const pid_t pid = fork();
  if (pid != 0) return pid;  // the parent (or -1)
  const int fd = open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  if (fd >= 0) {
    dup2(fd, 1);
    dup2(fd, 2);
    close(fd);
  }
  std::vector<char*> args;
  for (const auto& a : j.argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  execv(args[0], args.data());
  std::fprintf(stderr, "cannot start %s\n", args[0]);
  _exit(127);
}

std::string NotRun(int sig) {
  return "not run: the bench was stopped (" + std::string(sig == SIGINT ? "SIGINT" : "SIGTERM") +
         ")";
}

std::vector<JobFailure> RunLocal(const std::vector<BenchJob>& jobs, const ExecutorOptions& o) {
  std::vector<JobFailure> failed;
  const fs::path logs = fs::path(o.work) / "logs";
  fs::create_directories(logs);
  int last_stage = 0;
  for (const auto& j : jobs) last_stage = std::max(last_stage, j.stage);
  size_t done = 0;
  int stopping = 0;  // the signal passed on to the jobs
  for (int stage = 0; stage <= last_stage; ++stage) {
    std::vector<size_t> todo;
    for (size_t i = 0; i < jobs.size(); ++i)
      if (jobs[i].stage == stage) todo.push_back(i);
    std::map<pid_t, size_t> running;
    size_t next = 0;
    while (next < todo.size() || !running.empty()) {
      const int sig = o.stop_signal ? o.stop_signal() : 0;
      if (sig && !stopping) {
        stopping = sig;
        std::printf("[bench] %s: passed on to the %zu running jobs; no new job starts\n",
                    sig == SIGINT ? "SIGINT" : "SIGTERM", running.size());
        std::fflush(stdout);
        for (const auto& [pid, i] : running) kill(pid, sig);
      }
      if (stopping) {
        for (; next < todo.size(); ++next)
          failed.push_back({jobs[todo[next]].name, NotRun(stopping), ""});
      }
      while (next < todo.size() && static_cast<int>(running.size()) < std::max(1, o.jobs)) {
        const size_t i = todo[next++];
        const std::string log = (logs / LogName(jobs[i], i)).string();
        const pid_t pid = Spawn(jobs[i], log);
        if (pid < 0) {
          failed.push_back({jobs[i].name, "could not fork", log});
          continue;
        }
        std::printf("[bench] start %s\n", jobs[i].name.c_str());
        std::fflush(stdout);
        running[pid] = i;
      }
      if (running.empty()) continue;
      // Polled, not blocking: a stop request is seen within 0.1 s, whatever the jobs do.
      int st = 0;
      const pid_t pid = waitpid(-1, &st, WNOHANG);
      if (pid == 0 || (pid < 0 && errno == EINTR)) {
        std::this_thread::sleep_for(std::chrono::milliseconds(100));
        continue;
      }
      if (pid < 0) break;  // no children left to wait for (cannot happen while running)
      auto it = running.find(pid);
      if (it == running.end()) continue;
      const size_t i = it->second;
      running.erase(it);
      ++done;
      const std::string log = (logs / LogName(jobs[i], i)).string();
      if (!WIFEXITED(st) || WEXITSTATUS(st) != 0) {
        std::string why = WIFEXITED(st) ? "exit status " + std::to_string(WEXITSTATUS(st))
                                        : "killed by signal " + std::to_string(WTERMSIG(st));
        // The signal the bench passed on: a job still starting up dies of it before its own
        // handler is in place, and is as interrupted as one that stopped cleanly.
        if (stopping && WIFSIGNALED(st) && WTERMSIG(st) == stopping)
          why = std::string("interrupted (") + (stopping == SIGINT ? "SIGINT" : "SIGTERM") +
                ") before it could stop cleanly";
        failed.push_back({jobs[i].name, why, log});
        std::printf("[bench] FAILED %s (%s, log %s)\n", jobs[i].name.c_str(), why.c_str(),
                    log.c_str());
      }
      std::printf("[bench] %zu of %zu jobs done (%zu running)\n", done, jobs.size(),
                  running.size());
      std::fflush(stdout);
    }
  }
  return failed;
}

// ---- slurm: one array per stage --------------------------------------------------------------

// The array task: line SLURM_ARRAY_TASK_ID + 1 of the stage's command file. The probe file,
// written by the bench before it submits, must be visible on the node: if it is not, the
// work folder is not shared, and the task says so instead of computing into a folder nobody
// reads. The exit status goes beside the log, where the bench polls for it.
constexpr const char* kTaskScript = R"(#!/bin/bash
# Written by mfvins bench: runs one bench job as a Slurm array task.
cmds="$1"; status="$2"; probe="$3"
i="${SLURM_ARRAY_TASK_ID:?not run as an array task}"
if [ ! -f "$probe" ]; then
  echo "mfvins bench: $probe is not visible on $(hostname): the work folder must be on a filesystem shared with the compute nodes" >&2
  exit 3
fi
line=$(sed -n "$((i + 1))p" "$cmds")
bash -c "$line"
rc=$?
echo "$rc" > "$status/$i.rc.tmp" && mv "$status/$i.rc.tmp" "$status/$i.rc"
exit "$rc"
)";

std::string Sbatch(const ExecutorOptions& o, const fs::path& dir, int stage, size_t n,
                   const std::string& after) {
  std::vector<std::string> a = {"sbatch",
                                "--parsable",
                                "--job-name=mfvins-bench-" + std::to_string(stage),
                                "--array=0-" + std::to_string(n - 1),
                                "--output=" + (dir / "logs" / "%a.log").string(),
                                "--cpus-per-task=" + std::to_string(o.cpus_per_task)};
  if (!o.partition.empty()) a.push_back("--partition=" + o.partition);
  if (!o.time.empty()) a.push_back("--time=" + o.time);
  if (!o.mem.empty()) a.push_back("--mem=" + o.mem);
  if (!after.empty()) {
    a.push_back("--dependency=afterok:" + after);
    a.push_back("--kill-on-invalid-dep=yes");
  }
  a.push_back((fs::path(o.work) / "task.sh").string());
  a.push_back((dir / "commands.txt").string());
  a.push_back((dir / "status").string());
  a.push_back((fs::path(o.work) / "shared.probe").string());
  const Captured c = Capture(ShellQuote(a));
  if (c.status != 0)
    throw std::runtime_error("slurm: sbatch failed for stage " + std::to_string(stage) + ": " +
                             FirstLine(c.out));
  std::string id = FirstLine(c.out);
  id = id.substr(0, id.find(';'));  // --parsable: "id" or "id;cluster"
  if (id.empty() || !std::all_of(id.begin(), id.end(), ::isdigit))
    throw std::runtime_error("slurm: sbatch answered '" + id + "', not a job id");
  return id;
}

// Array task ids still in the queue (pending or running) for a job id.
std::vector<int> Queued(const std::string& id) {
  const Captured c = Capture("squeue --noheader --array --format=%K --jobs=" + id);
  if (c.status != 0) {
    // A job that left the queue can make squeue say "Invalid job id": that is an empty queue.
    if (c.out.find("Invalid job id") != std::string::npos) return {};
    throw std::runtime_error("slurm: squeue failed: " + FirstLine(c.out));
  }
  std::vector<int> ids;
  std::istringstream in(c.out);
  for (std::string tok; in >> tok;) {
    if (tok.find_first_not_of("0123456789") == std::string::npos) ids.push_back(std::stoi(tok));
    // A pending array can be listed as a range ("0-7" or "[0-7%2]"): all of it is queued.
    else {
      const size_t dash = tok.find('-');
      if (dash == std::string::npos) continue;
      std::string lo = tok.substr(0, dash), hi = tok.substr(dash + 1);
      lo.erase(std::remove(lo.begin(), lo.end(), '['), lo.end());
      hi = hi.substr(0, hi.find_first_not_of("0123456789"));
      if (lo.empty() || hi.empty()) continue;
      for (int k = std::stoi(lo); k <= std::stoi(hi); ++k) ids.push_back(k);
    }
  }
  return ids;
}

std::vector<JobFailure> RunSlurm(const std::vector<BenchJob>& jobs, const ExecutorOptions& o) {
  if (Capture("command -v sbatch").status != 0)
    throw std::runtime_error(
        "slurm: sbatch is not on PATH (install slurm-client, or use --executor local)");
  const Captured info = Capture("sinfo --noheader --format=%P");
  if (info.status != 0)
    throw std::runtime_error(
        "slurm: the controller does not answer (sinfo: " + FirstLine(info.out) + ")");
  const fs::path work = fs::absolute(o.work);
  fs::create_directories(work);
  std::ofstream(work / "task.sh") << kTaskScript;
  fs::permissions(work / "task.sh", fs::perms::owner_all | fs::perms::group_read |
                                        fs::perms::group_exec | fs::perms::others_read |
                                        fs::perms::others_exec);
  std::ofstream(work / "shared.probe") << "written by mfvins bench\n";

  // One array per stage, each after the one before.
  struct Stage {
    fs::path dir;
    std::vector<size_t> jobs;
    std::string id;
  };
  std::map<int, Stage> stages;
  for (size_t i = 0; i < jobs.size(); ++i) stages[jobs[i].stage].jobs.push_back(i);
  std::string after;
  for (auto& [s, st] : stages) {
    st.dir = work / ("stage" + std::to_string(s));
    fs::remove_all(st.dir);
    fs::create_directories(st.dir / "logs");
    fs::create_directories(st.dir / "status");
    std::ofstream cmds(st.dir / "commands.txt");
    for (size_t i : st.jobs) cmds << ShellQuote(jobs[i].argv) << "\n";
    cmds.close();
    st.id = Sbatch(o, st.dir, s, st.jobs.size(), after);
    after = st.id;
    std::printf("[bench] slurm: stage %d, %zu tasks, job %s\n", s, st.jobs.size(), st.id.c_str());
  }
  std::fflush(stdout);

  // Wait: a task is over when its status file exists, or when it left the queue without one.
  std::vector<JobFailure> failed;
  size_t last_done = static_cast<size_t>(-1);
  int stopping = 0;
  for (;;) {
    size_t done = 0, total = 0;
    bool queued_any = false;
    std::vector<std::pair<int, size_t>> vanished;  // stage, task
    for (auto& [s, st] : stages) {
      const std::vector<int> queued = Queued(st.id);
      queued_any |= !queued.empty();
      for (size_t k = 0; k < st.jobs.size(); ++k) {
        ++total;
        if (fs::exists(st.dir / "status" / (std::to_string(k) + ".rc")))
          ++done;
        else if (std::find(queued.begin(), queued.end(), static_cast<int>(k)) == queued.end())
          vanished.push_back({s, k});
      }
    }
    const int sig = o.stop_signal ? o.stop_signal() : 0;
    if (sig && !stopping) {
      // Passed on to every running task and all its processes (--full: the batch shell's
      // children too); pending tasks are cancelled. Finished tasks keep their results.
      stopping = sig;
      std::string ids;
      for (auto& [s, st] : stages) ids += " " + st.id;
      const std::string name = sig == SIGINT ? "INT" : "TERM";
      const Captured c = Capture("scancel --full --signal=" + name + ids);
      Capture("scancel --state=PENDING" + ids);
      std::printf(
          "[bench] slurm: SIG%s passed on to the running tasks (scancel%s); pending "
          "tasks cancelled%s\n",
          name.c_str(), ids.c_str(),
          c.status == 0 ? ""
          : c.out.find_first_not_of(" \n") == std::string::npos
              ? (": scancel exited with status " + std::to_string(c.status) + ", saying nothing")
                    .c_str()
              : (": scancel said " + FirstLine(c.out)).c_str());
      std::fflush(stdout);
    }
    if (done != last_done) {
      std::printf("[bench] slurm: %zu of %zu tasks done\n", done, total);
      std::fflush(stdout);
      last_done = done;
    }
    if (!queued_any) {
      // Nothing left in the queue: what has no status never ran to its end. Statuses are
      // written before a task leaves the queue, so one more look settles a race.
      std::set<int> failed_stages;
      for (auto& [s, st] : stages)
        for (size_t k = 0; k < st.jobs.size(); ++k) {
          std::ifstream in(st.dir / "status" / (std::to_string(k) + ".rc"));
          int rc = 0;
          if (!(in >> rc) || rc != 0) failed_stages.insert(s);
        }
      for (auto& [s, k] : vanished) {
        const Stage& st = stages[s];
        const fs::path rc = st.dir / "status" / (std::to_string(k) + ".rc");
        if (fs::exists(rc)) continue;
        const fs::path log = st.dir / "logs" / (std::to_string(k) + ".log");
        // Its dependency broke: a job of an earlier stage failed.
        const bool earlier_failed = !failed_stages.empty() && *failed_stages.begin() < s;
        std::string why;
        if (stopping && !fs::exists(log))
          why = NotRun(stopping);
        else if (fs::exists(log))
          why = "ended without an exit status (cancelled, or over its time or memory limit)";
        else if (earlier_failed)
          why = "not run: a job of an earlier stage failed (Slurm cancelled the dependent array)";
        else
          why = "left no log: the work folder " + work.string() +
                " is probably not shared with the compute nodes";
        failed.push_back({jobs[st.jobs[k]].name, why, log.string()});
      }
      break;
    }
    std::this_thread::sleep_for(std::chrono::duration<double>(o.poll_s));
  }
  for (auto& [s, st] : stages) {
    for (size_t k = 0; k < st.jobs.size(); ++k) {
      std::ifstream in(st.dir / "status" / (std::to_string(k) + ".rc"));
      int rc = 0;
      if (in >> rc && rc != 0) {
        const fs::path log = st.dir / "logs" / (std::to_string(k) + ".log");
        std::ifstream l(log);
        const std::string text((std::istreambuf_iterator<char>(l)), {});
        std::string last;
        std::istringstream lines(text);
        for (std::string line; std::getline(lines, line);)
          if (!line.empty()) last = line;
        failed.push_back({jobs[st.jobs[k]].name,
                          "exit status " + std::to_string(rc) + (last.empty() ? "" : ": " + last),
                          log.string()});
      }
    }
  }
  return failed;
}

}  // namespace

std::string ShellQuote(const std::vector<std::string>& argv) {
  std::string line;
  for (const auto& a : argv) {
    if (!line.empty()) line += ' ';
    const bool plain = !a.empty() && a.find_first_not_of(
                                         "abcdefghijklmnopqrstuvwxyz"
                                         "ABCDEFGHIJKLMNOPQRSTUVWXYZ"
                                         "0123456789_-+=/.,:@%") == std::string::npos;
    if (plain) {
      line += a;
      continue;
    }
    line += '\'';
    for (char c : a) line += c == '\'' ? std::string("'\\''") : std::string(1, c);
    line += '\'';
  }
  return line;
}

std::vector<JobFailure> RunBenchJobs(const std::vector<BenchJob>& jobs, const ExecutorOptions& o) {
  if (jobs.empty()) return {};
  if (o.kind == "local") return RunLocal(jobs, o);
  if (o.kind == "slurm") return RunSlurm(jobs, o);
  throw std::runtime_error("unknown executor '" + o.kind + "' (local or slurm)");
}

}  // namespace mfvins::app
