// Command-line subcommands that need no scene file.
#pragma once

#include <iosfwd>
#include <string>
#include <vector>

namespace CLI {
class App;
}

namespace dlm {

struct MediumOptions {
  std::vector<double> iso;    // VP,VS,RHO
  std::vector<double> vti;    // VP0,VS0,RHO,EPS,DELTA,GAMMA[,TILT_DEG]
  std::string tensor;         // igel1995
  std::string voigt_file;     // 6x6 text file, Pa
  double vp = 0.0, rho = 0.0; // for --tensor / --voigt
  std::string order = "voigt";
  double spacing = 5.0;
  std::vector<double> ppw{5, 10, 20};
  int grid = 16;
  bool json = false;
};

void add_medium_options(CLI::App &app, MediumOptions &opt);
// Prints the report; returns the process exit code (0 stable, 1 unstable).
int run_medium(const MediumOptions &opt, std::ostream &out);

} // namespace dlm
