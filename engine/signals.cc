#include "engine/signals.h"

#include <unistd.h>

#include <atomic>
#include <csignal>

namespace bsac::engine {
namespace {

std::atomic<int> g_signal{0};
std::atomic<int> g_count{0};

extern "C" void OnStopSignal(int sig) {
  if (g_count.fetch_add(1) >= 1) {
    constexpr char kMessage[] = "\nbsac: second signal, exiting now without a checkpoint\n";
    [[maybe_unused]] const ssize_t n = write(STDERR_FILENO, kMessage, sizeof kMessage - 1);
    _exit(128 + sig);
  }
  g_signal.store(sig);
}

}  // namespace

void InstallStopSignals() {
  struct sigaction action {};
  action.sa_handler = OnStopSignal;
  sigemptyset(&action.sa_mask);
  sigaction(SIGINT, &action, nullptr);
  sigaction(SIGTERM, &action, nullptr);
  // Past a file-size limit (RLIMIT_FSIZE) a write then fails with EFBIG, which the trainer
  // reports as for a full disk, instead of the process dying mid-write.
  std::signal(SIGXFSZ, SIG_IGN);
}

bool StopRequested() { return g_signal.load() != 0 || g_count.load() != 0; }
int StopSignal() { return g_signal.load(); }
void RequestStop() { g_count.fetch_add(1); }
void ResetStopRequest() {
  g_signal.store(0);
  g_count.store(0);
}

}  // namespace bsac::engine
