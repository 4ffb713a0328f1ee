// The PML's four passes per step (engine/perfectly_matched.hpp says what
// they compute) as Kokkos kernels over the tables build_pml made on the
// host: one implementation for every backend (Serial, OpenMP, CUDA).
//   1. arms: each arm's difference Delta and its stretched part E;
//   2. forms: W = Q (Delta + E) and Zw = Q E over a position's 36 arm
//      components (Q: its springs' quadratic form);
//   3. cotangents: each arm's part of W and Zw at its two ends, Y and Z;
//   4. sites: the force difference f~ - f, with the outer stretch's memory.
// The memory variables live in the space's memory, in the layers only.
#pragma once

#include "dlm/engine/backends.hpp"
#include "dlm/engine/layer_passes.hpp"
#include "dlm/engine/perfectly_matched.hpp"

#include <Kokkos_Core.hpp>

#include <cstddef>
#include <vector>

namespace dlm {

// The tables and per-step scratch of a PML, as Views of one memory space
// (what the kernels of engine/pml_passes.tpp read).
template <class Scalar, class Mem> struct PmlData {
  template <class T> using Array = Kokkos::View<T *, Mem>;
  using Points = Kokkos::View<int **, Kokkos::LayoutRight, Mem>; // [position][kPmlPoints]
  PmlGeometry geometry{};
  int n_arms = 0, n_springs = 0, n_cotangents = 0, n_corrected = 0;
  Points near_slot, near_id;
  Array<char> arms_stretched;
  Array<float> arm_b, arm_c, site_b, site_c;
  Array<Scalar> shared, form_scale_of;
  Array<int> form_of, own_ptr, own_spring, corrected, corrected_slot;
  Array<double> own_c, dt2_over_m;
  Array<PmlSpring> springs;
  Array<PmlArmTerm> arm_terms;
  // Memory: per arm direction and axis (p or q) 3 components; per corrected
  // position 3 axes x 3 components.
  Array<Scalar> arm_psi, site_psi;
  // Scratch per step: Delta, E (per arm), W, Zw (per position), Y, Z (per arm).
  Array<Scalar> delta, extra, W, Zw, Y, Z;
};

template <class Scalar, class Space> class PmlPasses : public LayerPasses<Scalar, Space> {
public:
  using Mem = typename Space::memory_space;
  using Field = typename LayerPasses<Scalar, Space>::Field;

  explicit PmlPasses(PmlTables<Scalar> t); // its vectors are freed as they are copied
  void apply(const Field u[3], const Field next[3]) override;
  // The memory: arms, then sites.
  std::vector<Scalar> memory() const override;
  std::size_t memory_size() const override { return d_.arm_psi.extent(0) + d_.site_psi.extent(0); }
  void set_memory(const std::vector<Scalar> &m) override;

private:
  PmlData<Scalar, Mem> d_;
};

#define DLM_EXTERN_PML(T, S) extern template class PmlPasses<T, S>;
DLM_FOR_EACH_BACKEND(DLM_EXTERN_PML)
#undef DLM_EXTERN_PML

} // namespace dlm
