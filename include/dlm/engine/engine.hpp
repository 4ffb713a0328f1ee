// The time-domain DLM solver: state, kernels, absorbing layers, free surface,
// sources and receivers, templated on the time-stepping scalar and the Kokkos
// execution space. Everything here is built from host data (SiteMedium) made
// once, in double precision, on the host.
//
// Declarations only: the members are defined in engine/engine.tpp and
// instantiated once per (Scalar, Space) (engine/backends.hpp).
#pragma once

#include "dlm/engine/backends.hpp"
#include "dlm/engine/halo_faces.hpp"
#include "dlm/engine/launch.hpp"
#include "dlm/engine/octahedral_pml.hpp"
#include "dlm/engine/perfectly_matched.hpp"
#include "dlm/engine/pml_memory.hpp"
#include "dlm/engine/pml_passes.hpp"
#include "dlm/engine/state.hpp"
#include "dlm/lattice/site_medium.hpp"
#include "dlm/parallel/decomposition.hpp"
#include "dlm/parallel/ranks.hpp"
#include "dlm/scene/source.hpp"

#include <Kokkos_Core.hpp>

#include <array>
#include <cmath>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace dlm {

struct EngineOptions {
  double dt = 0.0;
  std::array<bool, 3> periodic{false, false, false};
  bool free_surface = false;                      // truncated lattice at the top (k < 0)
  std::array<int, 6> absorbing{0, 0, 0, 0, 0, 0}; // thickness in sites: x-,x+,y-,y+,z-,z+
  double absorbing_eta_max = 0.0;                 // sponge: 1/s at the outer edge
  // The layers' kind: the sponge (damping eta) or a C-PML
  // (engine/perfectly_matched.hpp) of form pml_form, with damping
  // pml_d0 at the outer edge, CFS shift pml_alpha at the inner edge falling to
  // pml_alpha_floor x pml_alpha at the outer one, and the other axes damped
  // at pml_multiaxial of it (kMultiaxialFromMedium: the octahedral form
  // chooses it from the medium, engine/octahedral_pml.hpp). The defaults are the measured ones
  // (perf/RESULTS.md, "A positive per-site form"); the multi-axial damping
  // is what keeps a 12-site layer from growing, isotropic too, and 0.05 is
  // under 2.5x what grew: 0.02 at a 6 Hz shift ("The PML in the scene's setting").
  bool pml = false;
  PmlForm pml_form = PmlForm::PositiveSprings;
  double pml_multiaxial = 0.05;
  // Under a free surface, within a side layer's thickness of it, at least
  // this ratio (0: pml_multiaxial there too). Not set by scenes: it is for
  // the anisotropic layers they do not get yet (perf/RESULTS.md, "Echoes in
  // anisotropic media, and a weak sponge beside the PML").
  double pml_surface_multiaxial = 0.0;
  double pml_d0 = 0.0, pml_alpha = 0.0, pml_alpha_floor = 0.1;
  double pml_power = 2; // the damping profile's power (d0 depth^power)
  // Over an anisotropic medium in the layers the PML is refused (PmlUnavailable)
  // unless this is set: a scene's Igel (Voigt order) layer grew after 11 000
  // steps (perf/RESULTS.md, "The PML in a long scene"). The stability tests set it.
  bool pml_anisotropic = false;
  // PmlForm::Octahedral where it cannot run: the positive form (true), or
  // the fallback straight away (false: dlm's own default layers, whose
  // positive form would cost some 14-40 interior sites per layer site).
  bool pml_positive_fallback = true;
  // > 0: where the PML cannot run (PmlUnavailable: an anisotropic medium or
  // one that varies in the layers, boxes too thin) the layers are the
  // sponge at this eta_max instead, and absorber_note() says why. 0: throw.
  double pml_fallback_eta_max = 0.0;
  // The PML a scene asks for (boundary.absorber = "pml"): on every face with
  // a layer, a profile of theoretical reflection R over `thickness` sites at
  // the fastest speed v_max, and the CFS shift pi f0 at the inner edge (f0:
  // the source's dominant frequency). The rest are the defaults above.
  void use_pml(int thickness, double R, double v_max, double spacing, double f0);
  bool force_spring_kernel = false;         // use the spring gather even if uniform
  KernelFamily kernel = KernelFamily::Auto; // lattice.kernel (engine/kernel_family.hpp)
  // One box of a grid decomposed over MPI ranks (parallel/decomposition.hpp):
  // the medium given is that box's slice, halos on split axes come from the
  // neighbouring ranks, the layers' profiles and the reductions (energy,
  // largest displacement) are the whole grid's. Unset: one process.
  std::optional<Subdomain> subdomain;
  // A decomposed run's PML: the medium over the box widened by kPmlReach on
  // its split axes (PmlWindow::widen; the whole grid's values, as
  // slice_site_medium cuts them), which the layer's passes read. Unset there:
  // the layers fall back to the sponge. Dropped once the layers are built.
  std::shared_ptr<const SiteMedium> pml_window_medium;
};

template <class Scalar, class Space> class Engine {
public:
  using Mem = typename Space::memory_space;
  using Field = Kokkos::View<Scalar *, Kokkos::LayoutRight, Mem>;

  Engine(const SiteMedium &med, const EngineOptions &opt);

  const FccLayout &layout() const { return L_; }
  State<Scalar, Space> &state() { return state_; }
  const State<Scalar, Space> &state() const { return state_; }
  // A uniform medium runs the stencil; below a free surface only the top row
  // slots, whose springs the surface cuts, take the spring gather.
  bool uses_stencil() const { return use_stencil_; }
  // The family the kernels run: host or portable (auto resolved).
  KernelFamily kernel_family() const { return opt_.kernel; }
  // The layers this engine runs: "PML", "sponge" or "none", and, when it fell
  // back from a PML to the sponge, why (else empty).
  const char *absorber() const;
  const std::string &absorber_note() const { return absorber_note_; }
  // The PML's multi-axial ratio (the other axes' damping in a layer, over its
  // own; 0: none, or no PML), and the least one the medium needs (octahedral
  // form only: engine/octahedral_pml.hpp).
  double pml_multiaxial() const { return pml_multiaxial_; }
  double pml_multiaxial_need() const { return pml_multiaxial_need_; }
  // The PML's memory variables (empty without one), for checkpoints: the
  // whole grid's, in one process's order, whatever the number of ranks. In
  // a decomposed run absorber_memory() is collective and returns them on
  // rank 0 (empty elsewhere); set_absorber_memory takes them on every rank.
  std::vector<Scalar> absorber_memory() const;
  void set_absorber_memory(const std::vector<Scalar> &m);
  std::size_t absorber_memory_size() const; // the whole grid's count (not collective)
  // Sets the step counter (restart from a checkpoint: time() = n dt).
  void set_step(long n) { step_ = n; }
  double time() const { return step_ * opt_.dt; }
  double dt() const { return opt_.dt; }

  // Sources and receivers sit on sites: i + j + k even, inside the grid (or,
  // for receivers of a decomposed run, inside its two-row halo too).
  void require_site(const std::array<int, 3> &p, const char *who, bool halo = false) const;

  // --- sources -----------------------------------------------------------
  // Adds a source: site forces (N per unit of the time function). Returns its id.
  int add_source(const std::vector<SiteForce> &forces);

  // --- receivers ---------------------------------------------------------
  void set_receivers(const std::vector<std::vector<SiteWeight>> &weights, int samples);
  // Samples u(t) at every receiver into column `sample`. In a decomposed run
  // the halos are exchanged first when a receiver's weights reach into them.
  void record(int sample);
  // Host copy [3 * receiver + component][sample].
  auto recorded() const {
    return Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), record_);
  }
  // Uploads receiver samples (a host view shaped like recorded()), e.g. those
  // of a checkpoint.
  template <class HostView> void set_recorded(const HostView &h) {
    if (h.extent(0) != record_.extent(0) || h.extent(1) != record_.extent(1))
      throw std::invalid_argument("Engine::set_recorded: shape differs from set_receivers");
    Kokkos::deep_copy(record_, h);
  }

  // --- time stepping -----------------------------------------------------
  // One Verlet step from t_n to t_(n+1); `amplitudes[s]` is source s's time
  // function at t_n.
  void step(const std::vector<double> &amplitudes = {});

  // Discrete energy E_(n-1/2) = sum m |u_n - u_(n-1)|^2 / (2 dt^2) + 1/2 u_(n-1).K u_n,
  // exactly conserved by Verlet without sources and damping. Also gives kinetic
  // and potential parts.
  struct Energy {
    double kinetic = 0, potential = 0;
    double total() const { return kinetic + potential; }
  };
  Energy energy();

  // Largest |u| over the sites and its cubic index; non-finite values win.
  struct Extreme {
    double value = 0;
    std::array<int, 3> site{0, 0, 0};
    bool finite = true;
  };
  Extreme max_displacement() const;

  double mass_at(int s) const { return mass_host_(s); }

  // Wall time spent in halo exchanges with other ranks (packing, messages,
  // unpacking), seconds since construction.
  double halo_exchange_s() const { return halo_s_; }

  // Energy of the current displacements summed spring by spring through the
  // spring gather's own entries and coefficients (any representation).
  double spring_energy();

  // Accelerations f/m of the current state (halo filled first), host copies.
  std::array<std::vector<double>, 3> accelerations();

  // nvcc rejects an extended __host__ __device__ lambda (KOKKOS_LAMBDA) inside
  // a private or protected member function, or one whose signature names a
  // private type, so the members below that launch lambdas (and SourceDev)
  // are public. They are implementation details of step(), energy() and
  // friends, not part of the interface.
  struct SourceDev {
    Kokkos::View<int *, Mem> site;
    Kokkos::View<Scalar *[3], Mem> w;
  };
  void inject(const SourceDev &s, Scalar amp);
  double kinetic_sum(bool weighted) const;
  double potential_sum() const;
  // Periodic axes: copy the opposite side into the halo (z, then y, then x);
  // split axes of a decomposed run: the neighbouring ranks' faces.
  void fill_halo(Field f);
  void fill_halo(Field f, int axis); // one axis's part, as above
  void exchange_halo(Field f, int axis);
  PendingFaces begin_halo(Field f, int axis, int slot);
  void end_halo(Field f, int axis, int slot, PendingFaces &pending);
  void fill_halos();
  // One set of faces to and from the ranks across hf's axis, buffered at
  // `at` of b, on message channel `channel`.
  PendingFaces begin_faces(Field f, const HaloFace &hf, FaceBuffers<Field> &b, std::size_t at,
                           int channel);
  void end_faces(Field f, const HaloFace &hf, FaceBuffers<Field> &b, std::size_t at,
                 PendingFaces &pending);
  // A decomposed run's PML: u (halo filled) into the window the passes read,
  // its wider halo from the neighbouring ranks.
  void fill_pml_window(const Field u[3]);

private:
  void run_kernel(Pass pass, const RowWindow &w = {});
  // Calls f with the coefficient policy of this medium's representation.
  template <class F> void with_coef(F &&f) const;
  void ensure_scratch();
  void build_medium(const SiteMedium &in);
  void build_boundaries(const SiteMedium &med);

  FccLayout L_;
  State<Scalar, Space> state_;
  EngineOptions opt_;
  Representation rep_;
  Scalar dt2_ = 0;
  bool use_stencil_ = false;
  bool overlap_halo_ = false; // a decomposed step overlaps its halo exchange
  long step_ = 0;
  double uniform_mass_ = 0;
  // Every site has the same mass: a uniform medium without a free surface
  // (whose plane holds half-mass sites).
  bool one_mass() const { return rep_ == Representation::Uniform && !opt_.free_surface; }
  StencilKernel<Scalar, Mem> stencil_{};
  SpringStep<Scalar, Mem> springs_{};
  UniformCoef<Scalar, Mem> uniform_{};
  ScaledCoef<Scalar, Mem> scaled_{};
  Kokkos::View<const Scalar *, Mem> scaled_blocks_; // host row kernel, scaled medium
  IndexedCoef<Scalar, Mem> indexed_{};
  FullCoef<Scalar, Mem> full_{};
  Field ax_, ay_, az_;
  Kokkos::View<double *, Mem> mass_dev_;
  Kokkos::View<double *, Kokkos::HostSpace> mass_host_;
  std::vector<double> damping_host_;
  std::shared_ptr<LayerPasses<Scalar, Space>> pml_;
  std::optional<PmlMemoryMap> pml_memory_map_; // a decomposed run's PML
  std::string absorber_note_;
  double pml_multiaxial_ = 0, pml_multiaxial_need_ = 0;
  std::vector<SourceDev> sources_;
  int nrec_ = 0;
  Kokkos::View<int *, Mem> rec_ptr_, rec_site_;
  Kokkos::View<Scalar *, Mem> rec_w_;
  Kokkos::View<Scalar **, Kokkos::LayoutRight, Mem> record_;
  bool record_reads_halo_ = false;
  FaceBuffers<Field> faces_; // halo faces of a decomposed run: lo | hi, per field
  // A decomposed run's PML: the displacement over its window (layout
  // window_L_, the box at window_inset_ on x and y) and its faces.
  FccLayout window_L_;
  int window_inset_[2] = {0, 0};
  Field window_u_[3];
  FaceBuffers<Field> window_faces_;
  double halo_s_ = 0;
};

#define DLM_EXTERN_ENGINE(T, S) extern template class Engine<T, S>;
DLM_FOR_EACH_BACKEND(DLM_EXTERN_ENGINE)
#undef DLM_EXTERN_ENGINE

inline void EngineOptions::use_pml(int thickness, double R, double v_max, double spacing,
                                   double f0) {
  pml = true;
  pml_d0 = PmlProfile::damping_for(R, v_max, thickness, spacing);
  pml_alpha = M_PI * f0;
}

} // namespace dlm
