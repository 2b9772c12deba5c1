#include "apps/stop_signals.h"

#include <csignal>

namespace mfvins::app {
namespace {

// A signal handler can reach nothing but static storage: this flag is the one global state
// of the command line, written by the handler and read by the polling loops.
volatile std::sig_atomic_t g_received = 0;

struct sigaction g_previous_int, g_previous_term;

void OnStopSignal(int sig) { g_received = sig; }

}  // namespace

StopSignals::StopSignals() {
  g_received = 0;
  struct sigaction sa = {};
  sa.sa_handler = OnStopSignal;
  sigemptyset(&sa.sa_mask);
  // No SA_RESTART: a blocking waitpid() returns with EINTR, so a bench waiting on its jobs
  // sees the request at once. SA_RESETHAND: the second signal takes the default action.
  sa.sa_flags = SA_RESETHAND;
  sigaction(SIGINT, &sa, &g_previous_int);
  sigaction(SIGTERM, &sa, &g_previous_term);
}

StopSignals::~StopSignals() {
  sigaction(SIGINT, &g_previous_int, nullptr);
  sigaction(SIGTERM, &g_previous_term, nullptr);
}

int StopSignals::Received() { return g_received; }

std::string SignalName(int sig) {
  if (sig == SIGINT) return "SIGINT";
  if (sig == SIGTERM) return "SIGTERM";
  return "signal " + std::to_string(sig);
}

}  // namespace mfvins::app
