// The time-domain DLM solver, templated on the time-stepping scalar and the
// Kokkos execution space: the state and the kernels over the medium, free
// surface included, composed with the grid's halo (engine/grid_halo.hpp),
// the absorbing layers (engine/absorbing_layers.hpp), the sources
// (engine/site_sources.hpp) and the receivers (engine/site_receivers.hpp).
// Everything here is built from host data (SiteMedium) made once, in double
// precision, on the host.
//
// Declarations only: the members are defined in engine/engine.tpp and
// instantiated once per (Scalar, Space) (engine/backends.hpp).
#pragma once

#include "dlm/engine/absorbing_layers.hpp"
#include "dlm/engine/backends.hpp"
#include "dlm/engine/grid_halo.hpp"
#include "dlm/engine/launch.hpp"
#include "dlm/engine/site_receivers.hpp"
#include "dlm/engine/site_sources.hpp"
#include "dlm/engine/state.hpp"
#include "dlm/lattice/site_medium.hpp"
#include "dlm/lattice/springs.hpp"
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

// Each component's options: the grid's edges (engine/grid_halo.hpp) and the
// absorbing layers (engine/absorbing_layers.hpp); the rest is the kernels'.
struct EngineOptions {
  double dt = 0.0;
  KernelFamily kernel = KernelFamily::Auto; // lattice.kernel (engine/kernel_family.hpp)
  bool force_spring_kernel = false;         // use the spring gather even if uniform
  GridOptions grid;
  AbsorberOptions absorber;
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
  const char *absorber() const { return layers_.kind(); }
  const std::string &absorber_note() const { return layers_.note(); }
  // The PML's multi-axial ratio (the other axes' damping in a layer, over its
  // own; 0: none, or no PML), and the least one the medium needs (octahedral
  // form only: engine/octahedral_pml.hpp).
  double pml_multiaxial() const { return layers_.multiaxial(); }
  double pml_multiaxial_need() const { return layers_.multiaxial_need(); }
  // The PML's memory variables (empty without one), for checkpoints: the
  // whole grid's, in one process's order, whatever the number of ranks. In
  // a decomposed run absorber_memory() is collective and returns them on
  // rank 0 (empty elsewhere); set_absorber_memory takes them on every rank.
  std::vector<Scalar> absorber_memory() const { return layers_.memory(); }
  void set_absorber_memory(const std::vector<Scalar> &m) { layers_.set_memory(m); }
  // The whole grid's count (not collective).
  std::size_t absorber_memory_size() const { return layers_.memory_size(); }
  // Sets the step counter (restart from a checkpoint: time() = n dt).
  void set_step(long n) { step_ = n; }
  double time() const { return step_ * opt_.dt; }
  double dt() const { return opt_.dt; }

  // Sources and receivers sit on sites (engine/lattice_site.hpp).

  // --- sources -----------------------------------------------------------
  // Adds a source: site forces (N per unit of the time function). Returns its id.
  int add_source(const std::vector<SiteForce> &forces) {
    return sources_.add(forces, L_, opt_.dt, mass_host_, layers_.damping());
  }

  // --- receivers ---------------------------------------------------------
  void set_receivers(const std::vector<std::vector<SiteWeight>> &weights, int samples) {
    receivers_.set(weights, samples, L_, opt_.grid.subdomain.has_value());
  }
  // Samples u(t) at every receiver into column `sample`. In a decomposed run
  // the halos are exchanged first when a receiver's weights reach into them.
  void record(int sample);
  // Host copy [3 * receiver + component][sample].
  auto recorded() const { return receivers_.recorded(); }
  // Uploads receiver samples (a host view shaped like recorded()), e.g. those
  // of a checkpoint.
  template <class HostView> void set_recorded(const HostView &h) { receivers_.set_recorded(h); }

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
  double halo_exchange_s() const { return halo_.exchange_s(); }

  // Energy of the current displacements summed spring by spring through the
  // spring gather's own entries and coefficients (any representation).
  double spring_energy();

  // Accelerations f/m of the current state (halo filled first), host copies.
  std::array<std::vector<double>, 3> accelerations();

  // The displacement's halo (engine/grid_halo.hpp).
  void fill_halos();

  // nvcc rejects an extended __host__ __device__ lambda (KOKKOS_LAMBDA) inside
  // a private or protected member function, so the members below that launch
  // lambdas are public. They are implementation details of energy(), not
  // part of the interface.
  double kinetic_sum(bool weighted) const;
  double potential_sum() const;

private:
  void run_kernel(Pass pass, const RowWindow &w = {});
  // Calls f with the coefficient policy of this medium's representation.
  template <class F> void with_coef(F &&f) const;
  void ensure_scratch();
  void build_medium(const SiteMedium &in);
  // The coefficients of med's representation, on the device.
  void upload_coefficients(const SiteMedium &med, const SpringSet &set,
                           const std::vector<double> &inv_mass);
  void build_surface();

  FccLayout L_;
  State<Scalar, Space> state_;
  EngineOptions opt_; // opt_.absorber as asked: layers_ holds what runs
  Representation rep_;
  Scalar dt2_ = 0;
  bool use_stencil_ = false;
  long step_ = 0;
  double uniform_mass_ = 0;
  // Every site has the same mass: a uniform medium without a free surface
  // (whose plane holds half-mass sites).
  bool one_mass() const { return rep_ == Representation::Uniform && !opt_.grid.free_surface; }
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
  GridHalo<Scalar, Space> halo_;
  AbsorbingLayers<Scalar, Space> layers_;
  SiteSources<Scalar, Space> sources_;
  SiteReceivers<Scalar, Space> receivers_;
};

#define DLM_EXTERN_ENGINE(T, S) extern template class Engine<T, S>;
DLM_FOR_EACH_BACKEND(DLM_EXTERN_ENGINE)
#undef DLM_EXTERN_ENGINE

} // namespace dlm
