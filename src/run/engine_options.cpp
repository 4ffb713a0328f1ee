#include "dlm/run/engine_options.hpp"

#include "dlm/engine/octahedral_pml.hpp"
#include "dlm/lattice/stiffness.hpp"
#include "dlm/scene/absorbing.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <string>

namespace dlm {

namespace {

// The representation build_scene_medium will choose, at its largest
// (Indexed for regions: Uniform needs less), for the memory check before it.
Representation expected_representation(const Scene &scene) {
  if (scene.model)
    return scene.model->mode == "scale" ? Representation::Scaled : Representation::Full;
  return scene.representation == "full" ? Representation::Full : Representation::Indexed;
}

// The PML's memory (engine/perfectly_matched.cpp, StretchedSprings): per
// position within 4 sites of a layer (3 beyond a rigid face too) about 1.1 KB
// in float and 1.85 KB in double (arm memory and differences, the dense
// form's products, cotangents, neighbour tables), and an int per point of the
// extended box. With several ranks each box counts as a grid of its own
// (layers where the grid has them, a margin on every face: an over-count),
// plus the PML's window, a copy of the displacement over the box widened by
// kPmlReach on each side of the split axes, and that window's medium while the
// layers are built.
double pml_bytes(const Scene &scene, const std::array<int, 3> &points) {
  const AbsorbingSpec &A = scene.absorbing;
  if (A.absorber != Absorber::Pml || A.thickness == 0)
    return 0;
  constexpr int kMargin = 3, kReach = 4;
  double all = 1, core = 1;
  bool any = false;
  for (int ax = 0; ax < 3; ++ax) {
    const bool lo = A.faces[2 * ax] && !scene.grid.periodic[ax],
               hi = A.faces[2 * ax + 1] && !scene.grid.periodic[ax];
    any = any || lo || hi;
    const int n = points[ax], ext = scene.grid.periodic[ax] ? n : n + 2 * kMargin;
    all *= ext;
    const int cut_lo = lo ? A.thickness + kReach : -kMargin,
              cut_hi = hi ? A.thickness + kReach : -kMargin;
    core *= std::max(0, std::min(ext, n - cut_lo - cut_hi));
  }
  if (!any)
    return 0;
  if (points == scene.grid.points && octahedral_pml_fits(scene)) {
    // The octahedral form (engine/octahedral_pml.hpp): per site within
    // thickness + 1 of a face, memory, W and Z of 42 (face) to 90 (corner)
    // scalars and the boxes' shared holes; 72 counted, which holds a small
    // grid of mostly edges and corners (test_octahedral_pml).
    const double layer = 0.5 * (all - core); // all - core counted the margins and reach
    return layer * 72.0 * (scene.precision == "double" ? 8 : 4);
  }
  if (scene.absorbing.sized)
    return 0; // not the octahedral form: the sponge instead
  const double per_position = scene.precision == "double" ? 1850.0 : 1100.0;
  double window = 0;
  if (points != scene.grid.points) {
    const FccLayout W(points[0] + 2 * kPmlReach, points[1] + 2 * kPmlReach, points[2]);
    window = double(W.padded_size()) * (3.0 * (scene.precision == "double" ? 8 : 4) +
                                        host_bytes_per_slot(expected_representation(scene)));
  }
  return 0.5 * (all - core) * per_position + 4.0 * all + window;
}

} // namespace

EngineOptions scene_engine_options(const Scene &scene, double vp_max, double dt) {
  EngineOptions opt;
  opt.dt = dt;
  opt.grid.periodic = scene.grid.periodic;
  opt.grid.free_surface = scene.free_surface;
  opt.kernel = parse_kernel_family(scene.kernel, "lattice.kernel");
  for (int f = 0; f < 6; ++f)
    opt.absorber.thickness[f] = scene.absorbing.faces[f] ? scene.absorbing.thickness : 0;
  const double strength =
      scene.absorbing.strength > 0 ? scene.absorbing.strength : kDefaultAbsorbingStrength;
  if (scene.absorbing.thickness == 0)
    return opt;
  const double a = scene.grid.spacing;
  const double eta = absorbing_eta_max(strength, scene.absorbing.thickness, vp_max, a);
  if (scene.absorbing.absorber == Absorber::Sponge) {
    opt.absorber.sponge_eta_max = eta;
    return opt;
  }
  const double f0 = pml_shift_frequency(scene, vp_max);
  opt.absorber.use_pml(scene.absorbing.thickness, scene.absorbing.reflection, vp_max, a, f0);
  // The octahedral form where it runs (engine/octahedral_pml.hpp), else the
  // positive one, else the sponge.
  // Over an anisotropic medium it damps the other axes too, at the ratio
  // the lattice's growth terms ask for (kMultiaxialFromMedium), where one
  // holds; elsewhere the sponge: its 12-site layer echoes 5-20x more (VTI 60,
  // 10 ppw: perf/RESULTS.md, "Anisotropic media").
  opt.absorber.pml.form = PmlForm::Octahedral;
  opt.absorber.pml.multiaxial = kMultiaxialFromMedium;
  opt.absorber.pml.positive_fallback = !scene.absorbing.sized;
  opt.absorber.pml.fallback_eta_max = eta;
  return opt;
}

double available_memory_bytes() {
  std::ifstream in("/proc/meminfo");
  std::string key;
  double kb = 0;
  while (in >> key >> kb) {
    if (key == "MemAvailable:")
      return kb * 1024.0;
    in.ignore(256, '\n');
  }
  return INFINITY; // unknown: do not refuse
}

double estimated_bytes(const Scene &scene) { return estimated_bytes(scene, scene.grid.points); }

double estimated_bytes(const Scene &scene, const std::array<int, 3> &points) {
  const FccLayout L(points[0], points[1], points[2]);
  const Representation rep = expected_representation(scene);
  const int scalar = scene.precision == "double" ? 8 : 4;
  return double(L.padded_size()) * (device_bytes_per_slot(rep, scalar) + host_bytes_per_slot(rep)) +
         pml_bytes(scene, points);
}

} // namespace dlm
