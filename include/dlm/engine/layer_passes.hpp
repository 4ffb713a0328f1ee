// What the engine asks of an absorbing layer that corrects the interior
// kernel's update (the PMLs): a pass after the interior kernel each step,
// and its memory variables for checkpoints. The sponge needs none: it is a
// damping term of the Verlet update itself (engine/verlet.hpp).
#pragma once

#include <Kokkos_Core.hpp>

#include <cstddef>
#include <vector>

namespace dlm {

template <class Scalar, class Space> class LayerPasses {
public:
  using Field = Kokkos::View<Scalar *, Kokkos::LayoutRight, typename Space::memory_space>;
  virtual ~LayerPasses() = default;
  // Adds dt^2 (f~ - f)/m to next (u(t+dt), written by the interior kernel)
  // at the layer sites and advances the memory; u is u(t), halo filled.
  virtual void apply(const Field u[3], const Field next[3]) = 0;
  // The memory variables in a fixed order: what a checkpoint keeps to
  // continue bit for bit.
  virtual std::vector<Scalar> memory() const = 0;
  virtual std::size_t memory_size() const = 0;
  // std::invalid_argument if the size differs.
  virtual void set_memory(const std::vector<Scalar> &m) = 0;
};

} // namespace dlm
