// One absorbing layer as the PML tests and the perf/ PML drivers set it up
// (tests/test_pml.cpp, perf/pml_echo.cpp, perf/pml_decay.cpp): the layer's
// knobs, the five media issue 14 asks the layers to hold, and the engine
// options a layer gives.
#pragma once

#include "dlm/core/medium.hpp"
#include "dlm/engine/engine.hpp"
#include "dlm/scene/absorbing.hpp"

#include <cmath>
#include <vector>

namespace dlm::test {

enum class Wave { P, SH, PSV };

struct Layer {
  bool pml = true;
  int thickness = 12;
  double R = 1e-3;                         // PML: theoretical reflection of the profile
  double alpha = 1;                        // PML: CFS shift at the inner edge, in units of pi f0
  double alpha_floor = 0.1;                // PML: the shift at the outer edge, over the inner one
  PmlForm form = PmlForm::PositiveSprings; // PML: stretched positive springs or the lattice's
  double power = 2;                        // PML: the damping profile's power
  double multiaxial = PmlOptions{}.multiaxial; // PML: the other axes' damping, over the own
  double strength = 0;                         // sponge: 0 takes the default
  double pml_sponge = 0;         // PML: strength of a sponge in the same layer (0: none)
  double surface_multiaxial = 0; // PML: the least ratio near a free surface (0: none)
};

// The five media issue 14 asks the layers to hold: isotropic, Igel (both
// Voigt orders), VTI tilted by 30 and 60 degrees (the drivers pick them by
// index).
inline std::vector<Medium> layer_media() {
  return {isotropic(3000, 1730, 2000), igel1995(3000, 2000, VoigtOrder::Standard),
          igel1995(3000, 2000, VoigtOrder::Paper),
          vti_thomsen(3000, 1500, 2200, 0.2, 0.1, 0.15, 30, 20),
          vti_thomsen(3000, 1500, 2200, 0.2, 0.1, 0.15, 60, 20)};
}

// A wave's name in messages, and its tag in a scan's cell names ("P10s").
inline const char *wave_name(Wave w) { return w == Wave::P ? "P" : w == Wave::SH ? "SH" : "P-SV"; }
inline const char *wave_tag(Wave w) { return w == Wave::P ? "P" : w == Wave::SH ? "SH" : "PSV"; }

// The PML of `lay` over T-site layers (fastest speed vmax, spacing a, CFS
// shift lay.alpha x pi f0), with its sponge if it asks for one: what the
// reflection scan and the stability box both set.
inline void set_pml(EngineOptions &opt, const Layer &lay, double vmax, int T, double a, double f0) {
  opt.absorber.pml.on = true;
  opt.absorber.pml.d0 = PmlProfile::damping_for(lay.R, vmax, T, a, lay.power);
  opt.absorber.pml.power = lay.power;
  opt.absorber.pml.anisotropic = true;
  opt.absorber.pml.alpha = lay.alpha * M_PI * f0;
  opt.absorber.pml.alpha_floor = lay.alpha_floor;
  opt.absorber.pml.form = lay.form;
  opt.absorber.pml.multiaxial = lay.multiaxial;
  opt.absorber.pml.surface_multiaxial = lay.surface_multiaxial;
  if (lay.pml_sponge > 0)
    opt.absorber.sponge_eta_max = absorbing_eta_max(lay.pml_sponge, T, vmax, a);
}

} // namespace dlm::test
