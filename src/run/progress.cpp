#include "dlm/run/progress.hpp"

#include <fmt/format.h>

#include <cmath>
#include <ostream>

namespace dlm {

std::string eta(double s) {
  if (!std::isfinite(s))
    return "?";
  const int t = int(s + 0.5);
  return t >= 3600 ? fmt::format("{}h{:02d}m", t / 3600, (t / 60) % 60)
                   : fmt::format("{}m{:02d}s", t / 60, t % 60);
}

Progress::Progress(long nsteps, double sites)
    : start_(std::chrono::steady_clock::now()), nsteps_(nsteps), sites_(sites) {}

double Progress::elapsed() const {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
}

std::string Progress::line(long done, long nsteps, long first, double t, double el, double sites) {
  const double rate = (done - first) / el;
  return fmt::format("  step {}/{}  t = {:.4f} s  elapsed {}  ETA {}  ({:.2f} M particle "
                     "updates/s)\n",
                     done, nsteps, t, eta(el), eta((nsteps - done) / rate), rate * sites / 1e6);
}

void Progress::report(long done, long first, double t, double el, std::ostream &log) {
  if (el - last_ > 5.0 || done == nsteps_) {
    last_ = el;
    log << line(done, nsteps_, first, t, el, sites_);
    log.flush();
  }
}

} // namespace dlm
