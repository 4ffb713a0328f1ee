// Definitions of engine/absorbing_layers.hpp; included only by the generated
// instantiation units (CMakeLists.txt, DLM_INSTANTIATIONS), through
// engine/engine.tpp.
#pragma once

#include "dlm/engine/absorbing_layers.hpp"
#include "dlm/engine/device_copy.hpp"
#include "dlm/parallel/ranks.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace dlm {

template <class Scalar, class Space>
AbsorbingLayers<Scalar, Space>::AbsorbingLayers(const SiteMedium &med, const AbsorberOptions &opt,
                                                const GridOptions &grid, double dt,
                                                KernelFamily kernel, GridHalo<Scalar, Space> &halo)
    : opt_(opt) {
  bool any = false;
  for (int f = 0; f < 6; ++f)
    any = any || opt_.thickness[f] > 0;
  std::optional<PmlTables<Scalar>> pml_tables;
  std::optional<OctahedralPmlTables<Scalar>> octahedral;
  double pml_tables_multiaxial = 0;
  if (any && opt_.pml.on) {
    // Each rank builds the positions of its window (PmlWindow).
    std::optional<PmlWindow> window;
    if (grid.subdomain) {
      const Subdomain &sub = *grid.subdomain;
      window = PmlWindow{sub.decomposition.global, sub.box,
                         PmlWindow::widen(sub.box, sub.decomposition.global)};
    }
    std::string unavailable =
        try_pml(med, grid, dt, window, pml_tables, octahedral, pml_tables_multiaxial);
    if (grid.subdomain)
      unavailable = vote(unavailable, pml_tables);
    if (!unavailable.empty()) {
      if (!(opt_.pml.fallback_eta_max > 0))
        throw std::invalid_argument(std::string("boundary.absorber: \"pml\" is not available: ") +
                                    unavailable + "; allowed there: \"sponge\"");
      pml_tables.reset();
      octahedral.reset();
      note_ = unavailable;
      opt_.pml.on = false;
      opt_.sponge_eta_max = opt_.pml.fallback_eta_max;
    } else if (window) {
      halo.open_window(*window);
    }
  }
  opt_.pml.window_medium.reset(); // built for the layers only
  // With a PML as well, the sponge damps what the PML's stretching leaves bare
  // (perf/RESULTS.md, "Absorbing layers").
  if (any && opt_.sponge_eta_max > 0) {
    build_sponge(med.layout, grid, dt);
    damping_ = detail::to_device<Field>("damping", damping_host_);
    // The damped update divides the force by 1 + g; the PML's force
    // difference must be divided too, or the layer's operator is the
    // stretched one plus g (f~ - f), no longer matched (test_pml "a sponge
    // in the PML's layers divides ...").
    if (pml_tables)
      for (std::size_t t = 0; t < pml_tables->corrected_slot.size(); ++t)
        pml_tables->dt2_over_m[t] /=
            1.0 + damping_host_[std::size_t(pml_tables->corrected_slot[t])];
    if (octahedral) // its profiles are per axis, its dt^2 / m one number
      throw std::invalid_argument("the octahedral PML takes no sponge in its layers");
  }
  if (octahedral) {
    pml_ = std::make_shared<OctahedralPml<Scalar, Space>>(*octahedral, kernel);
    multiaxial_ = octahedral->multiaxial;
    multiaxial_need_ = octahedral->need;
  }
  if (pml_tables) {
    multiaxial_ = pml_tables_multiaxial;
    if (grid.subdomain) // collective, as the decision above
      pml_memory_map_.emplace(pml_tables->arm_key, pml_tables->arm_owned, pml_tables->corrected);
    pml_ = std::make_shared<PmlPasses<Scalar, Space>>(std::move(*pml_tables));
  }
}

template <class Scalar, class Space>
std::string AbsorbingLayers<Scalar, Space>::try_pml(
    const SiteMedium &med, const GridOptions &grid, double dt,
    const std::optional<PmlWindow> &window, std::optional<PmlTables<Scalar>> &tables,
    std::optional<OctahedralPmlTables<Scalar>> &octahedral, double &tables_multiaxial) const {
  std::string unavailable, octahedral_reason;
  try {
    const SiteMedium *layer_med = &med;
    PmlProfile prof;
    if (window) {
      if (!opt_.pml.window_medium)
        throw PmlUnavailable("this run gave no medium for the PML's window");
      prof.window = window;
      layer_med = opt_.pml.window_medium.get();
    }
    prof.thickness = opt_.thickness;
    prof.d0 = opt_.pml.d0;
    prof.alpha_max = opt_.pml.alpha;
    prof.alpha_floor = opt_.pml.alpha_floor;
    prof.power = opt_.pml.power;
    prof.anisotropic = opt_.pml.anisotropic;
    prof.form = opt_.pml.form;
    prof.multiaxial = opt_.pml.multiaxial;
    prof.surface_multiaxial = opt_.pml.surface_multiaxial;
    prof.periodic = grid.periodic;
    prof.free_surface = grid.free_surface;
    if (prof.form == PmlForm::Octahedral) {
      // Where the octahedral form cannot run, the positive form may.
      try {
        octahedral = build_octahedral_pml<Scalar>(*layer_med, dt, prof);
      } catch (const PmlUnavailable &e) {
        if (!opt_.pml.positive_fallback)
          throw;
        octahedral_reason = e.what();
        prof.form = PmlForm::PositiveSprings;
        prof.multiaxial = PmlOptions{}.multiaxial;
      }
    }
    if (!octahedral) {
      tables = build_pml<Scalar>(*layer_med, dt, prof);
      tables_multiaxial = prof.multiaxial;
    }
  } catch (const PmlUnavailable &e) {
    // Neither form: both reasons (the octahedral one says what holds).
    unavailable = e.what();
    if (!octahedral_reason.empty())
      unavailable += "; and the octahedral form: " + octahedral_reason;
  }
  return unavailable;
}

template <class Scalar, class Space>
std::string AbsorbingLayers<Scalar, Space>::vote(std::string unavailable,
                                                 const std::optional<PmlTables<Scalar>> &tables) {
  // The ranks fall back together, and only if they all saw the same one
  // medium in their layers is it the whole grid's one.
  const auto media = share_doubles(tables ? tables->layer_medium : std::vector<double>{});
  const std::vector<double> *first = nullptr;
  double norm = 0; // of the first rank's medium, the others' reference
  for (const auto &x : media) {
    if (x.empty())
      continue; // no position with springs in this rank's window
    if (!first) {
      first = &x;
      for (double c : x)
        norm = std::max(norm, std::abs(c));
    }
    bool same = x.size() == first->size();
    for (std::size_t g = 0; same && g < x.size(); ++g)
      same = std::abs(x[g] - (*first)[g]) <= 1e-9 * norm;
    if (!same)
      unavailable = "the PML needs one uniform medium in its layers and the 3 sites inside "
                    "them, and the ranks' layers hold more than one";
  }
  return first_message(unavailable);
}

template <class Scalar, class Space>
void AbsorbingLayers<Scalar, Space>::build_sponge(const FccLayout &L, const GridOptions &grid,
                                                  double dt) {
  damping_host_.assign(L.padded_size(), 0.0);
  // The whole grid's profile (a decomposed run's box sits at its origin).
  std::array<int, 3> np{L.nx, L.ny, L.nz}, o{0, 0, 0};
  if (grid.subdomain) {
    np = grid.subdomain->decomposition.global;
    o = grid.subdomain->box.origin;
  }
  for (int i = 0; i < L.nx; ++i)
    for (int j = 0; j < L.ny; ++j)
      for (int m = 1; m <= L.nz / 2; ++m) {
        const int k = FccLayout::k_of(i, j, m);
        const int c[3] = {o[0] + i, o[1] + j, o[2] + k};
        double eta = 0.0;
        for (int ax = 0; ax < 3; ++ax) {
          // quadratic profile, 0 at the inner edge, eta_max at the grid edge
          const int tlo = opt_.thickness[2 * ax], thi = opt_.thickness[2 * ax + 1];
          if (tlo > 0 && c[ax] < tlo) {
            const double d = double(tlo - c[ax]) / tlo;
            eta = std::max(eta, opt_.sponge_eta_max * d * d);
          }
          if (thi > 0 && c[ax] > np[ax] - 1 - thi) {
            const double d = double(c[ax] - (np[ax] - 1 - thi)) / thi;
            eta = std::max(eta, opt_.sponge_eta_max * d * d);
          }
        }
        damping_host_[L.index(i, j, m)] = 0.5 * eta * dt;
      }
}

template <class Scalar, class Space> const char *AbsorbingLayers<Scalar, Space>::kind() const {
  if (pml_)
    return "PML";
  for (int f = 0; f < 6; ++f)
    if (opt_.thickness[f] > 0 && opt_.sponge_eta_max > 0)
      return "sponge";
  return "none";
}

template <class Scalar, class Space>
void AbsorbingLayers<Scalar, Space>::apply(GridHalo<Scalar, Space> &halo, const Field u[3],
                                           const Field next[3]) {
  if (!pml_)
    return;
  if (halo.has_window())
    pml_->apply(halo.fill_window(u), next);
  else
    pml_->apply(u, next);
}

template <class Scalar, class Space>
std::vector<Scalar> AbsorbingLayers<Scalar, Space>::memory() const {
  if (!pml_)
    return {};
  return pml_memory_map_ ? pml_memory_map_->gather(pml_->memory()) : pml_->memory();
}

template <class Scalar, class Space>
std::size_t AbsorbingLayers<Scalar, Space>::memory_size() const {
  if (!pml_)
    return 0;
  return pml_memory_map_ ? pml_memory_map_->size() : pml_->memory_size();
}

template <class Scalar, class Space>
void AbsorbingLayers<Scalar, Space>::set_memory(const std::vector<Scalar> &m) {
  if (!pml_) {
    if (!m.empty())
      throw std::invalid_argument("Engine::set_absorber_memory: this engine has no PML");
    return;
  }
  pml_->set_memory(pml_memory_map_ ? pml_memory_map_->pick(m) : m);
}

} // namespace dlm
