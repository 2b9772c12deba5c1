#pragma once
// SIGINT and SIGTERM as a request to stop, for the commands that run long (`mfvins run`,
// `mfvins bench`): a cluster's time limit, a CI timeout or Ctrl-C must not throw away what a
// run has computed. While a StopSignals lives, the first such signal only sets a flag that the
// command polls between frames (or jobs); the command then finishes cleanly, writes what it
// has, and exits with 128 + the signal's number, as a shell reports a process it killed. The
// first signal also restores the default action, so a second one ends the process at once.

#include <string>

namespace mfvins::app {

class StopSignals {
 public:
  StopSignals();   // installs the handlers (SIGINT, SIGTERM)
  ~StopSignals();  // puts back the ones there were before
  StopSignals(const StopSignals&) = delete;
  StopSignals& operator=(const StopSignals&) = delete;

  // The signal received since construction (SIGINT or SIGTERM), 0 when none.
  static int Received();
};

// "SIGINT", "SIGTERM", or "signal N".
std::string SignalName(int sig);

// Thrown by a subcommand to leave the program with this exit status after it has written
// its output (main() catches it; destructors run, unlike std::exit).
struct ExitStatus {
  int code = 1;
};

}  // namespace mfvins::app
