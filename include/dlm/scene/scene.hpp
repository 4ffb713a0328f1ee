// A scene: everything a run needs, parsed and validated from a TOML file.
//
// Plain host data in SI units; no Kokkos. Parsing (src/scene/scene.cpp) checks
// every key and value and throws InputError with one message naming the key,
// the value and the allowed range. Every key is documented in README.md ("Scene file reference").
// Coordinates: x, y, z in metres from the grid origin; z is depth (positive
// down), so the "top" face is z = origin_z.
#pragma once

#include "dlm/core/medium.hpp"
#include "dlm/scene/absorbing.hpp"

#include <array>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace dlm {

struct GridSpec {
  double spacing = 0.0; // a, m
  // grid.spacing = "auto": the accuracy planner picks it (dlm run / dlm plan
  // re-read the scene with it); until then `spacing` is a provisional fine one.
  bool spacing_auto = false;
  std::array<int, 3> points{0, 0, 0}; // cubic index points per axis (even)
  std::array<double, 3> origin{0.0, 0.0, 0.0};
  std::array<bool, 3> periodic{false, false, false};
  double extent(int axis) const { return spacing * (points[axis] - 1); }
};

// Without dt or dt_fraction the time step is planned (plan_time_step,
// include/dlm/plan/accuracy_plan.hpp); either one overrides the plan.
struct TimeSpec {
  std::optional<double> dt;          // s
  std::optional<double> dt_fraction; // of the stability limit, used when dt is not given
  double duration = 0.0;             // s
};

// One medium applied to a region. Later regions override earlier ones.
struct RegionSpec {
  enum class Shape { Everywhere, Box, Layer } shape = Shape::Everywhere;
  std::array<double, 3> min{0, 0, 0}, max{0, 0, 0}; // Box, metres
  double z_top = 0.0, z_bottom = 0.0;               // Layer: depth range, metres
  Medium medium;
  std::string name;
};

// Model on a regular grid (HDF5 datasets of shape [nx][ny][nz]).
struct ModelSpec {
  std::string path;
  // "scale": C(x) = vp^2 rho C_base / C33_base (paper eq. 33), needs vp, rho;
  // "isotropic": needs vp, vs, rho.
  std::string mode = "scale";
  Medium base; // for "scale"
  // Generated instead of read: "thrust_fold" (deterministic overthrust-like)
  std::string generate;
  std::array<double, 2> vp_range{2100.0, 6000.0}; // for generate
  // "hdf5": one file (`path`) with every quantity; "segy": one SEG-Y file per
  // quantity (`files`: "vp", "vs", "rho" -> resolved path), read by
  // src/io/segy_model.cpp.
  std::string format = "hdf5";
  std::map<std::string, std::string> files;
  // SEG-Y only: the SEG-Y axis ("inline", "crossline", "sample") that gives
  // x, y, z; the spacing (m) per x, y, z where > 0, else from the headers;
  // the model's origin (m).
  std::array<std::string, 3> axes{"inline", "crossline", "sample"};
  std::array<double, 3> spacing{0, 0, 0};
  std::array<double, 3> origin{0, 0, 0};
};

struct SourceSpec {
  enum class Kind { PointForce, MomentTensor } kind = Kind::PointForce;
  std::array<double, 3> position{0, 0, 0};        // m
  std::array<double, 3> direction{0, 0, 1};       // point force, normalised
  double amplitude = 1.0;                         // N (force) or N m (moment scale)
  std::array<double, 6> moment{0, 0, 0, 0, 0, 0}; // Mxx Myy Mzz Myz Mxz Mxy
  enum class Wavelet { Ricker, File } wavelet = Wavelet::Ricker;
  double f0 = 20.0;                   // Hz
  std::optional<double> t0;           // s; default 1.2 / f0
  std::string file;                   // two columns: t (s), value
  std::vector<double> file_t, file_v; // loaded by the parser
};

struct AbsorbingSpec {
  // faces in the order x-, x+, y-, y+, z- (top), z+ (bottom)
  std::array<bool, 6> faces{true, true, true, true, true, true};
  Absorber absorber = Absorber::Sponge;
  int thickness = kDefaultAbsorbingThickness; // sites (the PML's default: kDefaultPmlThickness)
  double strength = 0.0; // the sponge's (and the PML's fallback): 0 default; eta_max * L / v_max
  double reflection = kDefaultPmlReflection; // the PML's profile
  // Chosen by dlm: neither boundary.absorber nor boundary.thickness given,
  // so over one uniform isotropic medium the octahedral PML sized in
  // wavelengths (scene.cpp, size_default_layers), and where that form cannot
  // run the sponge over the same sites (not the positive form).
  bool sized = false;
};

struct ReceiverSpec {
  std::string name;
  std::array<double, 3> position{0, 0, 0};
};

struct SnapshotSpec {
  std::vector<double> times;       // s
  std::vector<std::string> planes; // "xy", "xz", "yz" through `through`
  std::array<double, 3> through{0, 0, 0};
  bool volume = false;
  std::vector<std::string> fields{"ux", "uy", "uz"};
};

struct OutputSpec {
  std::string folder = "out";
  std::string prefix = "run";
  bool velocity = true;            // receiver velocity series too
  int receiver_every = 1;          // record every N steps
  int energy_every = 100;          // energy check every N steps
  int checkpoint_every = 0;        // write a checkpoint every N steps (0: never)
  double checkpoint_minutes = 0.0; // and every this many minutes of wall time (0: never)
  bool segy = false;               // receivers also as a SEG-Y shot gather (PREFIX.sgy)
};

// [accuracy]: what the accuracy planner (dlm/plan/accuracy_plan.hpp) warns
// about, refuses and aims for; relative L2 misfits in (0, 1].
struct AccuracySpec {
  double warn = 0.1;             // warning above this predicted misfit
  std::optional<double> require; // refusal (exit 2) above this
  double target = 0.05;          // grid.spacing = "auto" and the recommended spacing
};

// [parallel]: the rank grid of an MPI run; zeros: dlm chooses.
struct ParallelSpec {
  std::array<int, 3> ranks{0, 0, 0};
};

struct Scene {
  std::string path; // of the TOML file, for messages
  GridSpec grid;
  TimeSpec time;
  std::vector<RegionSpec> regions;
  std::optional<ModelSpec> model;
  std::string representation = "auto"; // auto|uniform|scaled|indexed|full
  std::string precision = "float";     // float|double
  std::string kernel = "auto";         // auto|portable|host (engine/kernel_family.hpp)
  std::vector<SourceSpec> sources;
  AbsorbingSpec absorbing;
  bool free_surface = false; // truncated lattice on the top face (z min)
  std::vector<ReceiverSpec> receivers;
  SnapshotSpec snapshots;
  OutputSpec output;
  AccuracySpec accuracy;
  ParallelSpec parallel;
};

// The scene fills its grid with one isotropic medium (one region, no
// [model]) and has no free surface: where the octahedral PML can run
// (engine/octahedral_pml.hpp), in one process.
bool octahedral_pml_fits(const Scene &s);

// The frequency (Hz) a PML's CFS shift follows (alpha = pi f): the lowest
// source's Ricker f0, a wavelet from a file counting as 10 points per
// wavelength of vp_max (m/s) at the scene's spacing.
double pml_shift_frequency(const Scene &s, double vp_max);

// Parses a TOML file; `overrides` are "dotted.key=value" strings applied
// before validation (dlm run --set). Throws InputError.
Scene load_scene(const std::string &path, const std::vector<std::string> &overrides = {});
Scene parse_scene(const std::string &toml_text, const std::string &origin,
                  const std::vector<std::string> &overrides = {});

} // namespace dlm
