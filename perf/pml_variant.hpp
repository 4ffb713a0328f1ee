// A PML variant as perf/pml_echo.cpp and perf/pml_decay.cpp read it from
// their --variant argument, e.g. "alpha=0.5,floor=0.5,sponge=2" or
// "positive=0,mpml=0" (the lattice's own springs, no multi-axial damping):
// the keys below over the default test::Layer.
#pragma once

#include "pml_layer.hpp"

#include <algorithm>
#include <stdexcept>
#include <string>

namespace dlm::perf {

inline test::Layer parse_variant(const std::string &v) {
  test::Layer lay;
  for (std::size_t p = 0; p < v.size();) {
    const std::size_t q = std::min(v.find(',', p), v.size()), e = v.find('=', p);
    if (e == std::string::npos || e > q)
      throw std::invalid_argument("variant item \"" + v.substr(p, q - p) + "\" is not key=value");
    const std::string key = v.substr(p, e - p);
    const double x = std::stod(v.substr(e + 1, q - e - 1));
    if (key == "alpha") // the CFS shift at the inner edge, in units of pi f0
      lay.alpha = x;
    else if (key == "floor") // the shift at the outer edge, over the inner one
      lay.alpha_floor = x;
    else if (key == "R") // the profile's theoretical reflection
      lay.R = x;
    else if (key == "T") // the layer's sites
      lay.thickness = int(x);
    else if (key == "positive") // 0: the lattice's own springs
      lay.form = x != 0 ? PmlForm::PositiveSprings : PmlForm::Springs;
    else if (key == "octahedral") // 1: the octahedral form (engine/octahedral_pml.hpp)
      lay.form = x != 0 ? PmlForm::Octahedral : lay.form;
    else if (key == "n") // the damping profile's power
      lay.power = x;
    else if (key == "mpml") // the multi-axial ratio
      lay.multiaxial = x;
    else if (key == "sponge") // a sponge of this strength in the PML's layers
      lay.pml_sponge = x;
    else if (key == "smpml") // the least ratio near a free surface
      lay.surface_multiaxial = x;
    else if (key == "pml") // 0: the sponge alone (strength 15), for comparison
      lay.pml = x != 0;
    else
      throw std::invalid_argument("unknown variant key \"" + key +
                                  "\" (alpha, floor, R, T, positive, octahedral, n, mpml, "
                                  "sponge, smpml, pml)");
    p = q + 1;
  }
  return lay;
}

} // namespace dlm::perf
