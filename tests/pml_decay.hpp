// The stability box of the PML tests and perf/pml_decay.cpp: layers on the
// faces of a small uniform box holding a smooth random pulse at rest, no
// source; the interior's kinetic energy (outside the layers) must fall away
// and stay down.
#pragma once

#include "pml_layer.hpp"

#include "dlm/engine/engine.hpp"
#include "dlm/lattice/certificate.hpp"
#include "dlm/lattice/site_medium.hpp"
#include "dlm/scene/absorbing.hpp"
#include "dlm/verify/initial_field.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

namespace dlm::test {

// One medium of the stability runs: its sites (n^3 points, a = 5 m), its
// fastest speed and the certified dt_max.
struct StabilityMedium {
  std::string label;
  SiteMedium sites;
  double vmax, dt_max;
};

// The interior energy's peak, its largest values in the second quarter, the
// second half, the third quarter and the last quarter of the run.
struct InteriorEnergy {
  double peak = 0, second = 0, late = 0, third = 0, last = 0;
};

// With `sponge`, the layers are the sponge (strength 15) instead of the PML
// `lay` (its CFS shift in units of pi f0, f0 the frequency at 10 points per
// wavelength of the fastest wave: 60 Hz here).
// `faces`, e.g. "110000": which faces take a layer (x-, x+, y-, y+, z-, z+;
// an axis without either is periodic), empty for all; `trace` prints the
// interior energy every 200 steps.
inline InteriorEnergy interior_energy_of(const StabilityMedium &M, int steps, int n, int T,
                                         bool surface, bool sponge = false,
                                         const Layer &lay = Layer{}, const std::string &faces = "",
                                         bool trace = false) {
  const double a = M.sites.spacing;
  EngineOptions opt;
  opt.dt = 0.5 * M.dt_max;
  opt.absorber.thickness = {T, T, T, T, surface ? 0 : T, T};
  if (!faces.empty())
    for (int f = 0; f < 6; ++f)
      if (faces[f] == '0') {
        opt.absorber.thickness[f] = 0;
        opt.grid.periodic[f / 2] = faces[2 * (f / 2)] == '0' && faces[2 * (f / 2) + 1] == '0';
      }
  opt.grid.free_surface = surface;
  set_pml(opt, lay, M.vmax, T, a, M.vmax / (10 * a)); // f0 at 10 points per wavelength
  if (sponge || !lay.pml) {
    opt.absorber.pml.on = false;
    opt.absorber.sponge_eta_max = absorbing_eta_max(kDefaultAbsorbingStrength, T, M.vmax, a);
  }
  Engine<double, Kokkos::DefaultExecutionSpace> eng(M.sites, opt);
  const FccLayout &L = eng.layout();
  start_from_bump(eng, n); // smooth random field in the interior, at rest
  auto interior_energy = [&] {
    // Kinetic energy of the sites outside the layers, from u - u(t - dt).
    auto u = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), eng.state().ux);
    auto p = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), eng.state().px);
    auto uy = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), eng.state().uy);
    auto py = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), eng.state().py);
    auto uz = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), eng.state().uz);
    auto pz = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), eng.state().pz);
    double e = 0;
    for (int i = T; i < n - T; ++i)
      for (int j = T; j < n - T; ++j)
        for (int m = 1; m <= n / 2; ++m) {
          const int k = FccLayout::k_of(i, j, m);
          if (k < (surface ? 0 : T) || k >= n - T)
            continue;
          const int s = L.index(i, j, m);
          e += std::pow(u(s) - p(s), 2) + std::pow(uy(s) - py(s), 2) + std::pow(uz(s) - pz(s), 2);
        }
    return e;
  };
  double peak = 0, late = 0, second = 0, third = 0, last = 0;
  for (int s = 1; s <= steps; ++s) {
    eng.step();
    if (s % 200 == 0) {
      const double e = interior_energy();
      if (trace)
        std::printf("%s step %d interior energy %.4e\n", M.label.c_str(), s, e);
      peak = std::max(peak, e);
      if (s > steps / 2)
        late = std::max(late, e);
      else if (s > steps / 4)
        second = std::max(second, e);
      if (s > 3 * steps / 4)
        last = std::max(last, e);
      else if (s > steps / 2)
        third = std::max(third, e);
    }
  }
  return {peak, second, late, third, last};
}

// A uniform medium on n^3 points, a = 5 m.
inline StabilityMedium stability_medium(const Medium &med, int n) {
  const double a = 5.0;
  const StiffnessInversion inv(a);
  const double vmax = std::sqrt(med.C.diagonal().head<3>().maxCoeff() / med.rho);
  return {med.label, uniform_site_medium(med, a, {n, n, n}), vmax,
          certify(med, inv, inv.solve(med)).dt_max};
}

} // namespace dlm::test
