#include "dlm/run/stop_signals.hpp"

#include "dlm/parallel/ranks.hpp"
#include "dlm/run/run.hpp"

#include <fmt/format.h>

#include <csignal>
#include <ostream>

namespace dlm {

namespace {

volatile std::sig_atomic_t g_signal = 0;
extern "C" void on_stop_signal(int sig) { g_signal = sig; }

} // namespace

StopSignals::StopSignals(long stop_after_step, bool decomposed)
    : stop_after_(stop_after_step), decomposed_(decomposed) {
  g_signal = 0;
  old_int_ = std::signal(SIGINT, on_stop_signal);
  old_term_ = std::signal(SIGTERM, on_stop_signal);
}

StopSignals::~StopSignals() {
  std::signal(SIGINT, old_int_ == SIG_ERR ? SIG_DFL : old_int_);
  std::signal(SIGTERM, old_term_ == SIG_ERR ? SIG_DFL : old_term_);
}

int StopSignals::pending(long done) const {
  int sig = g_signal;
  if (sig == 0 && stop_after_ >= 0 && done >= stop_after_)
    sig = SIGTERM;
  if (decomposed_)
    sig = max_over_ranks(sig);
  return sig;
}

void StopSignals::stop(int sig, long done, const std::string &checkpoint, std::ostream &log) {
  const std::string msg =
      fmt::format("interrupted at step {}: checkpoint written to {}", done, checkpoint);
  log << msg << "\n";
  log.flush();
  throw Interrupted(msg, sig == SIGINT ? 130 : 143, done, checkpoint);
}

} // namespace dlm
