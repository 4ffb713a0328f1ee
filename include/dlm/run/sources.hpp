// A run's sources: the site forces each rank injects, their time functions,
// and the refusal of amplitudes the run's arithmetic cannot hold.
#pragma once

#include "dlm/run/rank_box.hpp"
#include "dlm/scene/scene.hpp"
#include "dlm/scene/source.hpp"

#include <array>
#include <vector>

namespace dlm {

struct SceneMedium;

class Sources {
public:
  Sources(const Scene &scene, const RankBox &box);
  // Per source, the forces on the sites this rank owns (box indices); the
  // engine takes them in this order (Engine::add_source).
  const std::vector<std::vector<SiteForce>> &mine() const { return mine_; }
  // Each source's site of largest force (grid indices).
  const std::vector<std::array<int, 3>> &main_sites() const { return main_; }
  // When the last source stops (s): the blow-up check's reference is taken until then.
  double end() const { return end_; }
  // Each source's time function at t.
  std::vector<double> amplitudes(double t) const;

private:
  const Scene &scene_;
  std::vector<std::vector<SiteForce>> mine_;
  std::vector<std::array<int, 3>> main_;
  double end_ = 0;
};

// The sources' near-source displacement, and the |u| above which the run's
// arithmetic overflows (src/run/sources.cpp says how).
struct SourceDisplacement {
  std::vector<double> u;        // per source, m
  std::vector<double> mu;       // Pa
  double total = 0, over = 0.0; // m
};
// `site[q]`: source q's main site (grid indices); collective with a subdomain.
SourceDisplacement source_displacement(const Scene &scene, const SceneMedium &sm,
                                       const std::vector<std::array<int, 3>> &site,
                                       int scalar_bytes);
// InputError naming the source and the allowed amplitude when the estimate
// exceeds a quarter of the overflow's |u|.
void refuse_overflowing_sources(const Scene &scene, const SourceDisplacement &d, int scalar_bytes);

} // namespace dlm
