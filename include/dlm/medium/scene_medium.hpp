// The medium of every site of a scene: regions, a model file or a generated
// model, inverted and certified once per distinct medium.
#pragma once

#include "dlm/lattice/site_medium.hpp"
#include "dlm/parallel/decomposition.hpp"
#include "dlm/parallel/ranks.hpp"
#include "dlm/scene/scene.hpp"

#include <optional>
#include <string>

namespace dlm {

// The medium of every site, the representation the scene needs, and the
// certified time-step limit over all distinct media.
struct SceneMedium {
  SiteMedium sites; // the whole grid, or with `subdomain` its box and halo
  FccLayout grid;   // the whole grid
  std::optional<Subdomain> subdomain;
  double dt_max = 0.0; // s, minimum over distinct media / sites
  double vp_max = 0.0; // fastest qP velocity anywhere, m/s
  int distinct = 0;    // distinct media certified
  std::string summary; // one line per distinct medium
};
// With a subdomain, only the slots of that rank's box and its two-row halo
// are built, with the values the whole grid's medium has there (what
// slice_site_medium would cut from it), so no rank ever holds the whole
// grid's medium. Everything global (the representation, the table of media,
// dt_max, vp_max, the summary) is agreed over the ranks and comes out the
// same as one process's: then the call is collective, and an input error
// that one rank finds is thrown on every rank.
// `ranks`: the members the subdomains belong to (a test's threads, or the run's ranks).
SceneMedium build_scene_medium(const Scene &scene,
                               const std::optional<Subdomain> &subdomain = std::nullopt,
                               const RankGroup &ranks = world_ranks());

// Whether region r holds the point x (m); the last region holding a site gives its medium.
bool region_contains(const RegionSpec &r, const std::array<double, 3> &x);

} // namespace dlm
