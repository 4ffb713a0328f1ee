// Per-cell anisotropic models: `[model] mode = "thomsen"` (vp0, vs0, rho,
// epsilon, delta, gamma and optional tilt, azimuth per model point: TTI) and
// `mode = "cij"` (the 21 C_ij and rho per model point), from HDF5 or SEG-Y.
// Implemented in src/medium/cell_media.cpp.
//
// Every model point's C is built, checked (positive definite) and certified
// before any site is: the sites take C_ij and rho interpolated trilinearly
// between model points, so each site's C is a convex combination of model
// points' C. The lattice's D(k) is linear in C and the lattice-stable C form
// a convex cone (D(k) >= 0 for every k is preserved by sums and positive
// scaling), so certifying the model points certifies every site; and since
// stability is unchanged by scaling C, the points are certified once per
// group of media equal up to scale (the group's dt_max and fastest qP scale
// as sqrt(rho / s) and sqrt(s / rho) for C = s C_group). "Equal" is to 1e-6
// of ||C|| (C / ||C|| rounded): a tolerance, not a bound, chosen above the
// rounding of float32 inputs.
#pragma once

#include "dlm/core/medium.hpp"
#include "dlm/io/model_file.hpp"
#include "dlm/lattice/stiffness.hpp"

#include <string>
#include <vector>

namespace dlm {

struct ModelSpec;

struct CellModel {
  // Fields "c11", "c12", ..., "c66" (standard Voigt, Pa) and "rho" on the
  // model's grid, and "vp" = sqrt(C33 / rho) for the accuracy planner.
  GridModel grid;
  std::size_t cells = 0;
  int groups = 0;               // distinct media up to scale, each certified once
  double dt_max = 0.0;          // s, smallest over the model points
  double vp_max = 0.0;          // m/s, fastest qP over the model points
  double certify_seconds = 0.0; // wall time of the certification
  Medium slowest;               // the model point of the smallest sqrt(C44 / rho)
};

// The 21 field names c11, c12, ..., c66 (upper triangle, row by row) and the
// Voigt indices of each.
const std::vector<std::string> &cij_names();

// Reads the model (HDF5 or SEG-Y), builds each model point's medium and
// certifies the groups. InputError names the model point (index and position),
// its parameters and its C for a non-positive-definite or lattice-unstable
// medium, and the file for a bad file.
CellModel read_cell_model(const ModelSpec &ms, const StiffnessInversion &inv);

} // namespace dlm
