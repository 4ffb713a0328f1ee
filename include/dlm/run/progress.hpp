// The run's progress lines: every 5 s of wall time and at the last step,
// the step, the model time, the time elapsed and left, and the rate.
#pragma once

#include <chrono>
#include <iosfwd>
#include <string>

namespace dlm {

// A duration as "12m05s" or "1h02m"; "?" when not finite.
std::string eta(double s);

class Progress {
public:
  // Starts the clock. `sites`: the grid's particles, for the rate.
  Progress(long nsteps, double sites);
  // Seconds since the start.
  double elapsed() const;
  // After step `done`, at `el` s (elapsed()) and model time t, the run
  // having started at step `first`: logs a line when due.
  void report(long done, long first, double t, double el, std::ostream &log);
  // The line itself: the ETA from the steps done since `first` in `el` s.
  static std::string line(long done, long nsteps, long first, double t, double el, double sites);

private:
  std::chrono::steady_clock::time_point start_;
  long nsteps_;
  double sites_;
  double last_ = 0;
};

} // namespace dlm
