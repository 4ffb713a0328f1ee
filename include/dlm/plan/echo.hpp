// The echo of a scene's boundaries at a receiver, for the accuracy planner.
//
// Every face of the grid that is not periodic reflects: an absorbing layer by
// its reflection coefficient R(wave, angle, frequency), a rigid face (no
// layer) all of it, and the free surface all of it. The free surface's own
// reflection is physics, not error, so it counts only on the way to a layer
// (its corners with the layers). An echo's path is the straight line from the
// source to the receiver's image across the face, or across two faces in turn
// (the box's edges and corners, the free surface's corners with a layer): its
// length L', the angle at each face and the arrival time follow. Its far-field energy at the
// receiver, against the direct wave's, is
//   R^2 w(d') / L'^2  over  w(d) / r^2
// per wave type, with w the source's radiation toward the direction leaving it
// (the planner's (e.F)^2 / v^4, or (e.M.d)^2 / v^6) and only the part of the
// wavelet that arrives before time.duration counted. The echoes' energies add
// (their phases are unknown), and the echo misfit is the square root of their
// sum over the direct wave's: the relative L2 misfit of an added signal.
//
// The layers' R: the sponge's from a 1-D chain along the face normal, solved
// exactly in frequency (sponge_reflection); the PML's from its measured echoes
// (perf/RESULTS.md, "Echoes by angle, wave and points per wavelength"), whose
// 12-site rows serve thicker layers too (an over-estimate), or, below the
// table's longest waves (20 points per wavelength), from its CFS shift,
// whichever is larger at each frequency of the band. Not modelled: the
// near field, head and surface waves, mode conversion (a P wave's S echo and
// the reverse), echoes off more than two faces, and the lattice's own
// dispersion of the echo.
#pragma once

#include "dlm/plan/accuracy_plan.hpp"
#include "dlm/scene/scene.hpp"

#include <array>

namespace dlm {

enum class FaceReflector {
  Open,          // periodic: no face
  Rigid,         // no layer: the lattice held at zero
  FreeSurface,   // the top face of a scene with boundary.free_surface
  Sponge,        // boundary.absorber = "sponge", or a PML's fallback
  OctahedralPml, // over one uniform isotropic medium
  MultiaxialPml, // the octahedral form over one anisotropic medium
  PositivePml,   // the positive form (free surface, heterogeneous interior)
};
const char *reflector_name(FaceReflector r);

struct FaceLayer {
  FaceReflector kind = FaceReflector::Rigid;
  int thickness = 0;    // sites
  double eta_max = 0.0; // the sponge's damping at the grid's edge, 1/s
  // The PML's profile: its theoretical reflection at normal incidence and
  // high frequency (boundary.reflection), and its CFS shift alpha (rad/s).
  double reflection = 0.0, alpha = 0.0;
};

// What each face of the scene's grid (x-, x+, y-, y+, z-, z+) is, as dlm run
// builds it; vp_max: the fastest qP velocity, which sets the sponge's eta.
std::array<FaceLayer, 6> scene_face_layers(const Scene &scene, double vp_max);

// The sponge's reflection coefficient |B / A| for a plane wave of angular
// frequency omega (rad/s) and speed v (m/s) at angle theta (rad) from the face
// normal, over T sites of spacing a damped by eta_max (d / T)^2 at depth d
// (the engine's profile), rigid behind: a chain along the normal with the
// transverse wavenumber omega sin(theta) / v. NaN where the chain carries no
// such wave.
double sponge_reflection(double omega, double theta, double v, double a, int T, double eta_max);

// A PML's measured echo (fraction of the incident amplitude) for a P wave
// (p = true) or an S wave at angle theta (rad) and ppw points of its own
// wavelength; interpolated in angle and log ppw, held beyond 5-20 ppw.
double pml_reflection(FaceReflector kind, bool p, double theta, double ppw);
// The CFS-PML's own reflection at angular frequency omega: the stretch
// 1 + d / (alpha + i omega) damps a wave by omega^2 / (omega^2 + alpha^2) of
// what it damps at high frequency, so R0^(cos(theta) omega^2 / (omega^2 + alpha^2)):
// waves below the shift (omega < alpha) pass the layer almost undamped and
// come back off the rigid wall behind it.
double cfs_pml_reflection(double reflection, double alpha, double omega, double theta);

struct EchoPrediction {
  double misfit = 0.0;      // relative L2 misfit the echoes add at the receiver
  int face = -1;            // the face of the largest echo (x-, x+, ..., z+)
  bool via_surface = false; // that echo went by the free surface first
  int sheet = 0;            // its wave type (0 qS2, 1 qS1, 2 qP)
  double angle_deg = 0.0;   // its angle at the face
  double share = 0.0;       // its part of the echo energy
};

// The echoes at receiver xr of source src (band: its wavelet's spectrum)
// placed at xs, in `medium` (the source's), spacing a.
EchoPrediction predict_echo(const Scene &scene, const std::array<FaceLayer, 6> &faces,
                            const Medium &medium, const SourceSpec &src, const SourceBand &band,
                            const Vec3 &xs, const Vec3 &xr, double a);

} // namespace dlm
