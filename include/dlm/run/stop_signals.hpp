// SIGINT / SIGTERM during a run: the handler only records the signal; the
// time loop asks after each step, writes a checkpoint and stops
// (Interrupted, run/run.hpp).
#pragma once

#include <iosfwd>
#include <string>

namespace dlm {

class StopSignals {
public:
  // Installs the handlers (the earlier ones come back when it goes).
  // `stop_after_step` (tests): SIGTERM as if it came once the step counter
  // reaches it (negative: never). `decomposed`: pending() is collective.
  StopSignals(long stop_after_step, bool decomposed);
  ~StopSignals();
  StopSignals(const StopSignals &) = delete;
  StopSignals &operator=(const StopSignals &) = delete;
  // The signal to stop on after step `done` (0: none); ranks decide
  // together, a signal on any rank stopping all.
  int pending(long done) const;
  // Logs and throws Interrupted: exit status 130 (SIGINT), 143 (SIGTERM).
  [[noreturn]] static void stop(int sig, long done, const std::string &checkpoint,
                                std::ostream &log);

private:
  using Handler = void (*)(int);
  Handler old_int_, old_term_;
  long stop_after_;
  bool decomposed_;
};

} // namespace dlm
