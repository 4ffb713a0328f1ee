#include "dlm/lattice/site_medium.hpp"

namespace dlm {

const char *to_string(Representation r) {
  switch (r) {
  case Representation::Uniform:
    return "uniform";
  case Representation::Scaled:
    return "scaled";
  case Representation::Indexed:
    return "indexed";
  case Representation::Full:
    return "full";
  }
  return "?";
}

SiteMedium uniform_site_medium(const Medium &m, double spacing, const std::array<int, 3> &points) {
  SiteMedium med;
  med.rep = Representation::Uniform;
  med.spacing = spacing;
  med.layout = FccLayout(points[0], points[1], points[2]);
  const StiffnessInversion inv(spacing);
  med.table = {inv.solve(m)};
  med.table_mass = {m.rho * inv.springs().volume_per_particle()};
  return med;
}

double SiteMedium::mass_at(std::size_t s) const {
  switch (rep) {
  case Representation::Uniform:
    return table_mass[0];
  case Representation::Indexed:
    return table_mass[index[s]];
  default:
    return mass[s];
  }
}

Coefficients SiteMedium::coefficients_at(std::size_t s) const {
  switch (rep) {
  case Representation::Uniform:
    return table[0];
  case Representation::Indexed:
    return table[index[s]];
  case Representation::Scaled: {
    Coefficients c = table[0];
    for (auto &x : c)
      x *= scale[s];
    return c;
  }
  case Representation::Full:
    return full[s];
  }
  return table[0];
}

double device_bytes_per_slot(Representation rep, int scalar_bytes) {
  double b = 9.0 * scalar_bytes; // u(t), u(t - dt), the energy's accelerations
  switch (rep) {
  case Representation::Uniform:
    break;
  case Representation::Scaled:
    b += 2.0 * scalar_bytes + 8.0; // scale, 1/m; double mass for the energy
    break;
  case Representation::Indexed:
    b += 1.0 + 8.0; // uint8 index; double mass for the energy
    break;
  case Representation::Full:
    b += 22.0 * scalar_bytes + 8.0; // 21 coefficients, 1/m, mass
    break;
  }
  return b;
}

double host_bytes_per_slot(Representation rep) {
  switch (rep) {
  case Representation::Uniform:
    return 0.0;
  case Representation::Scaled:
    return 8.0 * 2; // scale, mass
  case Representation::Indexed:
    return 1.0 + 4.0; // uint8 index, and the int region of each slot while it is built
  case Representation::Full:
    return 8.0 * (kCoefficientCount + 1); // coefficients, mass
  }
  return 0.0;
}

double SiteMedium::bytes_per_particle(int scalar_bytes) const {
  const double pad = double(layout.padded_size()) / double(layout.sites());
  return device_bytes_per_slot(rep, scalar_bytes) * pad;
}

} // namespace dlm
