// The medium on the sites, host side, in double precision and SI units: what
// the engine uploads once. No Kokkos here.
#pragma once

#include "dlm/core/medium.hpp"
#include "dlm/lattice/fcc_layout.hpp"
#include "dlm/lattice/stiffness.hpp"

#include <array>
#include <cstdint>
#include <vector>

namespace dlm {

// "Model no more than a scene needs": the medium representation follows it.
enum class Representation { Uniform, Scaled, Indexed, Full };
const char *to_string(Representation r);

// Padded FccLayout indexing (halo entries copy the nearest interior site).
struct SiteMedium {
  Representation rep = Representation::Uniform;
  double spacing = 0.0;
  FccLayout layout;
  std::vector<Coefficients> table; // Uniform: 1; Scaled: 1 (base); Indexed: n
  std::vector<double> table_mass;  // Uniform / Indexed: kg per table entry
  std::vector<double> scale;       // Scaled: per padded site
  std::vector<double> mass;        // Scaled / Full: kg per padded site
  std::vector<std::uint8_t> index; // Indexed: per padded site
  std::vector<Coefficients> full;  // Full: per padded site
  double mass_at(std::size_t s) const;
  Coefficients coefficients_at(std::size_t s) const;
  // Device bytes per particle for the state and medium at `scalar_bytes`
  // (device_bytes_per_slot over the padding).
  double bytes_per_particle(int scalar_bytes) const;
};

// The one memory estimate. Bytes per padded slot on the device: two time
// levels and the energy's acceleration scratch (9 scalars) and the medium.
double device_bytes_per_slot(Representation rep, int scalar_bytes);
// Bytes per padded slot the host holds, in double, while it builds the medium.
double host_bytes_per_slot(Representation rep);

// A uniform medium on a grid of `points` cubic index points (each even).
SiteMedium uniform_site_medium(const Medium &m, double spacing, const std::array<int, 3> &points);

} // namespace dlm
