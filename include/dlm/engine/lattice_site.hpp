// Sources and receivers sit on sites: i + j + k even, inside the grid (or,
// for receivers of a decomposed run, inside its two-row halo too).
#pragma once

#include "dlm/lattice/fcc_layout.hpp"

#include <array>
#include <stdexcept>
#include <string>

namespace dlm {

// std::invalid_argument naming `who` (Engine::who) unless p is such a site.
inline void require_site(const FccLayout &L, const std::array<int, 3> &p, const char *who,
                         bool halo = false) {
  const int h = halo ? 2 : 0;
  const bool inside =
      p[0] >= -h && p[0] < L.nx + h && p[1] >= -h && p[1] < L.ny + h && p[2] >= 0 && p[2] < L.nz;
  if (!inside || ((p[0] + p[1] + p[2]) & 1) != 0)
    throw std::invalid_argument(std::string("Engine::") + who + ": (" + std::to_string(p[0]) + "," +
                                std::to_string(p[1]) + "," + std::to_string(p[2]) +
                                ") is not a lattice site (needs i + j + k even, inside the grid)");
}

} // namespace dlm
