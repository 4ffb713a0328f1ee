// A run's receiver traces as written at its end (HDF5 and SEG-Y).
#pragma once

#include <string>
#include <vector>

namespace dlm {

struct ReceiverTraces {
  std::vector<std::string> names;
  std::vector<double> positions;    // [nr][3], m
  std::vector<double> time;         // [samples], s
  std::vector<double> displacement; // [nr][3][samples], m
  std::vector<double> velocity;     // the same shape, m/s; empty when not asked for
  double interval_s = 0;
  int samples = 0;
};

} // namespace dlm
