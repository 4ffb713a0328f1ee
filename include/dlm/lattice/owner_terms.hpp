// The spring operator seen from a receiving site and split by owner: the
// scaled medium's force is linear in the scales of the springs' owners, so
// both the build-time table of its 3x3 blocks (src/lattice/gather_table_gen.cpp) and
// their values (build_owner_blocks, engine/owner_blocks.hpp) walk these terms.
#pragma once

#include "dlm/lattice/heterogeneity.hpp"
#include "dlm/lattice/springs.hpp"

namespace dlm {

// Calls f(sp, role, l, o, n, share) for every spring sp, role of the receiver
// in it, owner and site l of the spring: o and n are the owner's and site l's
// site_index from the receiver (-1 off the stencil), share the owner's part of
// the spring's coefficient (an angle's pivot takes all, a bond's ends half).
template <class F> void for_each_owner_term(const SpringSet &set, F &&f) {
  for (const auto &sp : set.springs())
    for (int role = 0; role < sp.sites; ++role)
      for (int w = 0; w < (sp.sites == 2 ? 2 : 1); ++w)
        for (int l = 0; l < sp.sites; ++l)
          f(sp, role, l, site_index(sp.site[w] - sp.site[role]),
            site_index(sp.site[l] - sp.site[role]), sp.sites == 2 ? kBondEndShare : 1.0);
}

} // namespace dlm
