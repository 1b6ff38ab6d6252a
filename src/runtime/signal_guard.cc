#include "asyncrl/runtime/signal_guard.h"

#include <atomic>

namespace asyncrl::runtime {
namespace {

// Set by the signal handler (atomic, lock-free: async-signal-safe).
std::atomic<int> g_signal{0};
extern "C" void OnStopSignal(int signum) { g_signal.store(signum, std::memory_order_relaxed); }

}  // namespace

SignalGuard::SignalGuard(bool active, bool usr1) : active_(active), usr1_(active && usr1) {
  if (!active_) return;
  g_signal.store(0);
  struct sigaction sa {};
  sa.sa_handler = OnStopSignal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, &old_int_);
  sigaction(SIGTERM, &sa, &old_term_);
  if (usr1_) sigaction(SIGUSR1, &sa, &old_usr1_);
}

SignalGuard::~SignalGuard() {
  if (!active_) return;
  sigaction(SIGINT, &old_int_, nullptr);
  sigaction(SIGTERM, &old_term_, nullptr);
  if (usr1_) sigaction(SIGUSR1, &old_usr1_, nullptr);
}

int SignalGuard::received() const { return active_ ? g_signal.load(std::memory_order_relaxed) : 0; }

}  // namespace asyncrl::runtime
