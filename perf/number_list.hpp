// The perf drivers' comma-separated number arguments ("5,10,20").
#pragma once

#include <sstream>
#include <string>
#include <vector>

inline std::vector<double> number_list(const std::string &list) {
  std::vector<double> out;
  std::stringstream ss(list);
  for (std::string t; std::getline(ss, t, ',');)
    out.push_back(std::stod(t));
  return out;
}
