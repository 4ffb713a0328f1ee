// The absorbing layers at the grid's faces, behind one interface: none, the
// sponge (a damping term of the Verlet update itself, engine/verlet.hpp) or
// a C-PML (engine/perfectly_matched.hpp, engine/octahedral_pml.hpp), whose
// passes (engine/layer_passes.hpp) correct the interior kernel's update; with
// the sponge's fallback where the PML cannot run.
//
// Declarations only: the members are defined in engine/absorbing_layers.tpp
// and instantiated once per (Scalar, Space) (engine/backends.hpp).
#pragma once

#include "dlm/engine/backends.hpp"
#include "dlm/engine/grid_halo.hpp"
#include "dlm/engine/kernel_family.hpp"
#include "dlm/engine/layer_passes.hpp"
#include "dlm/engine/octahedral_pml.hpp"
#include "dlm/engine/perfectly_matched.hpp"
#include "dlm/engine/pml_memory.hpp"
#include "dlm/engine/pml_passes.hpp"
#include "dlm/lattice/site_medium.hpp"

#include <Kokkos_Core.hpp>

#include <array>
#include <cmath>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace dlm {

// The layers' C-PML (engine/perfectly_matched.hpp) of form `form`, with
// damping d0 at the outer edge, CFS shift alpha at the inner edge falling to
// alpha_floor x alpha at the outer one, and the other axes damped at
// multiaxial of it (kMultiaxialFromMedium: the octahedral form chooses it
// from the medium, engine/octahedral_pml.hpp). The defaults are the measured
// ones (perf/RESULTS.md, "A positive per-site form"); the multi-axial damping
// is what keeps a 12-site layer from growing, isotropic too, and 0.05 is
// under 2.5x what grew: 0.02 at a 6 Hz shift ("The PML in the scene's setting").
struct PmlOptions {
  bool on = false; // the layers are a PML (else the sponge, or none)
  PmlForm form = PmlForm::PositiveSprings;
  double multiaxial = 0.05;
  // Under a free surface, within a side layer's thickness of it, at least
  // this ratio (0: multiaxial there too). Not set by scenes: it is for
  // the anisotropic layers they do not get yet (perf/RESULTS.md, "Echoes in
  // anisotropic media, and a weak sponge beside the PML").
  double surface_multiaxial = 0.0;
  double d0 = 0.0, alpha = 0.0, alpha_floor = 0.1;
  double power = 2; // the damping profile's power (d0 depth^power)
  // Over an anisotropic medium in the layers the PML is refused (PmlUnavailable)
  // unless this is set: a scene's Igel (Voigt order) layer grew after 11 000
  // steps (perf/RESULTS.md, "The PML in a long scene"). The stability tests set it.
  bool anisotropic = false;
  // PmlForm::Octahedral where it cannot run: the positive form (true), or
  // the fallback straight away (false: dlm's own default layers, whose
  // positive form would cost some 14-40 interior sites per layer site).
  bool positive_fallback = true;
  // > 0: where the PML cannot run (PmlUnavailable: an anisotropic medium or
  // one that varies in the layers, boxes too thin) the layers are the
  // sponge at this eta_max instead, and the absorber's note says why. 0: throw.
  double fallback_eta_max = 0.0;
  // A decomposed run's PML: the medium over the box widened by kPmlReach on
  // its split axes (PmlWindow::widen; the whole grid's values, as
  // slice_site_medium cuts them), which the layer's passes read. Unset there:
  // the layers fall back to the sponge. Dropped once the layers are built.
  std::shared_ptr<const SiteMedium> window_medium;
};

struct AbsorberOptions {
  std::array<int, 6> thickness{0, 0, 0, 0, 0, 0}; // in sites: x-,x+,y-,y+,z-,z+
  double sponge_eta_max = 0.0;                    // sponge: 1/s at the outer edge
  PmlOptions pml;
  // The PML a scene asks for (boundary.absorber = "pml"): on every face with
  // a layer, a profile of theoretical reflection R over `thickness` sites at
  // the fastest speed v_max, and the CFS shift pi f0 at the inner edge (f0:
  // the source's dominant frequency). The rest are the defaults above.
  void use_pml(int thickness, double R, double v_max, double spacing, double f0) {
    pml.on = true;
    pml.d0 = PmlProfile::damping_for(R, v_max, thickness, spacing);
    pml.alpha = M_PI * f0;
  }
};

template <class Scalar, class Space> class AbsorbingLayers {
public:
  using Mem = typename Space::memory_space;
  using Field = Kokkos::View<Scalar *, Kokkos::LayoutRight, Mem>;

  AbsorbingLayers() = default;
  // The layers of `opt` over med (the engine's box) on the grid `grid`. In a
  // decomposed run collective (the ranks fall back together), and a PML
  // opens its window on `halo`.
  AbsorbingLayers(const SiteMedium &med, const AbsorberOptions &opt, const GridOptions &grid,
                  double dt, KernelFamily kernel, GridHalo<Scalar, Space> &halo);

  // "PML", "sponge" or "none", and, when it fell back from a PML to the
  // sponge, why (else empty).
  const char *kind() const;
  const std::string &note() const { return note_; }
  // The PML's multi-axial ratio (the other axes' damping in a layer, over its
  // own; 0: none, or no PML), and the least one the medium needs (octahedral
  // form only: engine/octahedral_pml.hpp).
  double multiaxial() const { return multiaxial_; }
  double multiaxial_need() const { return multiaxial_need_; }
  // The sponge's g = eta dt / 2 per slot (empty: no sponge), and on the device.
  const std::vector<double> &damping() const { return damping_host_; }
  const Field &damping_field() const { return damping_; }

  // After the interior kernel wrote next (u(t+dt)): the PML's passes, over
  // u (halo filled) or, in a decomposed run, over halo's window of it.
  void apply(GridHalo<Scalar, Space> &halo, const Field u[3], const Field next[3]);

  // The PML's memory variables (empty without one), for checkpoints: the
  // whole grid's, in one process's order, whatever the number of ranks. In
  // a decomposed run memory() is collective and returns them on rank 0
  // (empty elsewhere); set_memory takes them on every rank.
  std::vector<Scalar> memory() const;
  void set_memory(const std::vector<Scalar> &m);
  std::size_t memory_size() const; // the whole grid's count (not collective)

private:
  // Either PML form's tables over med, or why neither can run.
  std::string try_pml(const SiteMedium &med, const GridOptions &grid, double dt,
                      const std::optional<PmlWindow> &window,
                      std::optional<PmlTables<Scalar>> &tables,
                      std::optional<OctahedralPmlTables<Scalar>> &octahedral,
                      double &tables_multiaxial) const;
  // Collective: the first rank's reason, or one if the ranks' layers hold
  // more than one medium.
  static std::string vote(std::string unavailable, const std::optional<PmlTables<Scalar>> &tables);
  // The sponge's profile over L (the box at the grid's origin), in damping_host_.
  void build_sponge(const FccLayout &L, const GridOptions &grid, double dt);

  AbsorberOptions opt_; // as built: a fallback's sponge in place of the PML
  std::vector<double> damping_host_;
  Field damping_;
  std::shared_ptr<LayerPasses<Scalar, Space>> pml_;
  std::optional<PmlMemoryMap> pml_memory_map_; // a decomposed run's PML
  std::string note_;
  double multiaxial_ = 0, multiaxial_need_ = 0;
};

#define DLM_EXTERN_ABSORBING_LAYERS(T, S) extern template class AbsorbingLayers<T, S>;
DLM_FOR_EACH_BACKEND(DLM_EXTERN_ABSORBING_LAYERS)
#undef DLM_EXTERN_ABSORBING_LAYERS

} // namespace dlm
