// SIGINT and SIGTERM for the length of a session: while a guard lives, either signal only
// sets a flag (async-signal-safe) that the session's main loop reads; the guard's
// destructor puts the previous handlers back, on every path out of the session.
#pragma once

#include <csignal>

namespace asyncrl::runtime {

class SignalGuard {
 public:
  // active = false: a guard that does nothing (TrainOptions::handle_signals off)
  // usr1: SIGUSR1 stops the session too (a job of several MPI ranks: mpirun forwards
  // SIGUSR1 to every rank, while a SIGTERM or SIGINT to mpirun makes it end the job itself;
  // docs/DISTRIBUTED.md, scripts/mpirun.sh)
  explicit SignalGuard(bool active, bool usr1 = false);
  ~SignalGuard();
  SignalGuard(const SignalGuard&) = delete;
  SignalGuard& operator=(const SignalGuard&) = delete;

  // the signal received since the guard was made (0: none)
  int received() const;

 private:
  bool active_;
  struct sigaction old_int_ {};
  struct sigaction old_term_ {};
  bool usr1_ = false;
  struct sigaction old_usr1_ {};
};

}  // namespace asyncrl::runtime
