// Group (energy) velocity of plane waves in an anisotropic medium, the phase
// directions that radiate along a given ray, and the far-field arrivals of a
// point force: what a lattice seismogram's travel times are checked against.
//
// Far field of a point force F f(t) at distance R along the ray direction d
// (stationary phase of the plane-wave integral over the unit sphere of phase
// directions; Burridge 1967, Vavrycuk 2007): every phase direction n whose
// group velocity is parallel to d contributes
//   u = e (e.F) / (4 pi rho v^3 sqrt|det H| R) f_q(t - R h(n)),
// with h(n) = n.d / v(n) = 1 / |v_g| (the slowness along the ray), H the
// Hessian of h over the sphere at n and f_q the pulse turned by q quarter
// periods: q = 0 where h is a maximum (convex slowness surface: f itself),
// q = 1 at a saddle (its Hilbert transform), q = 2 at a minimum (-f).
#pragma once

#include "dlm/core/medium.hpp"
#include "dlm/lattice/springs.hpp"

#include <array>
#include <cmath>
#include <string>
#include <vector>

namespace dlm {

// Wave sheets in the order of christoffel_velocities.
inline constexpr int kQS2 = 0, kQS1 = 1, kQP = 2;
const char *sheet_name(int sheet); // "qS2", "qS1", "qP"

// C_ijkl of a standard-Voigt 6x6 stiffness.
double stiffness_tensor(const Mat6 &c, int i, int j, int k, int l);

struct PlaneWave {
  Vec3 n = Vec3::UnitZ(); // unit phase direction
  double v = 0.0;         // phase velocity, m/s
  Vec3 e = Vec3::UnitZ(); // unit polarisation (its sign is arbitrary)
  Vec3 vg = Vec3::Zero(); // group velocity C_ijkl e_j e_l n_k / (rho v), m/s
  double gap = 0.0;       // relative phase-velocity gap to the nearest other sheet
                          // (qS2-qS1 for qS2; the smaller of both for qS1; qS1-qP for qP)
};
PlaneWave plane_wave(const Medium &m, const Vec3 &n, int sheet);

struct RayOptions {
  int samples = 20000;        // phase directions on the sphere that seed the search
  double seed_angle = 0.25;   // rad: samples whose group direction is this close to d
  double seed_radius = 0.08;  // rad: a seed is the best sample within this of itself
  double singular_gap = 0.03; // sheets closer than this (relative): near-singular
};

// A phase direction whose group velocity points along the ray direction d.
struct RayArrival {
  PlaneWave wave;
  double slowness = 0.0;    // s/m: n.d / v = 1 / |v_g|
  double hessian_det = 0.0; // det H of h over the sphere, s^2/m^2 (isotropic: 1/v^2)
  int quarter_turns = 0;    // 0: f, 1: Hilbert transform of f, 2: -f
  double amplitude = 0.0;   // 1 / (4 pi rho v^3 sqrt|det H|), m^2/N: u = amplitude e (e.F) f / R
};

// A local minimum of the angle between the group direction and d that is
// not a solution: the sheet's wave surface folds (a caustic) or has a
// singular point close to d, so finite-frequency energy of this sheet
// reaches d at about R * slowness although no ray does.
struct NearMiss {
  PlaneWave wave;
  double angle = 0.0;    // rad between v_g and d
  double slowness = 0.0; // s/m, n.d / v
};

struct RaySheet {
  Vec3 d = Vec3::UnitZ();
  int sheet = 0;
  std::vector<RayArrival> arrivals; // distinct solutions, earliest first
  bool near_singular = false;       // a solution with gap < singular_gap
  double min_gap = 1.0;
  std::vector<NearMiss> misses; // caustics and singular points within seed_angle
};

// Solves the inverse problem (ray direction -> phase directions) by dense
// sampling of the sphere (one seed per basin of the angle between v_g and d)
// and Levenberg-Marquardt in the tangent plane. The samples are computed once
// per medium.
class RaySolver {
public:
  explicit RaySolver(const Medium &m, const RayOptions &opt = {});
  RaySheet solve(const Vec3 &d, int sheet) const;
  const Medium &medium() const { return m_; }
  const RayOptions &options() const { return opt_; }
  // Slowest qS2 and fastest qP phase velocity over the samples, m/s.
  double min_velocity() const { return vmin_; }
  double max_velocity() const { return vmax_; }

private:
  Medium m_;
  RayOptions opt_;
  std::vector<Vec3> n_;
  std::array<std::vector<Vec3>, 3> g_; // unit group direction per sample and sheet
  double vmin_ = 0.0, vmax_ = 0.0;
};

// h(n) = n.d / v(n) and its Hessian over the sphere (tangent coordinates).
double ray_slowness(const Medium &m, const Vec3 &n, const Vec3 &d, int sheet);
Eigen::Matrix2d ray_slowness_hessian(const Medium &m, const Vec3 &n, const Vec3 &d, int sheet);

// The lattice's own plane waves: the phase velocity of sheet `sheet` along n
// at angular frequency omega, from the dynamical matrix D(k) of the medium's
// stencil and the Verlet time step dt (a wave of frequency omega has
// D(k) e = m (2/dt sin(omega dt/2))^2 e). Returns 0 where no lattice wave of
// that frequency propagates along n.
class LatticeDispersion {
public:
  LatticeDispersion(const Medium &m, double spacing, double dt);
  double phase_velocity(const Vec3 &n, int sheet, double omega) const;
  double spacing() const { return a_; }
  double dt() const { return dt_; }

private:
  Medium m_;
  double a_, dt_, mass_ = 0.0;
  Stencil stencil_;
};

// The exact whole-space response of a homogeneous anisotropic medium to a
// point force F ricker(t) (near field, caustics and all), by the plane-wave
// (Herglotz-Petrovskii) representation of the Green's tensor (Burridge 1967;
// Wang & Achenbach 1994):
//   G(x, t) = -1/(8 pi^2 rho) sum_m int_{|n|=1} e_m e_m^T / v_m delta'(v_m t - n.x) dS,
// so for t > 0, p.u(t) = -1/(8 pi^2 rho) sum_m int_{n.x>0} (p.e_m)(e_m.F) / v_m^3
// f'(t - n.x / v_m) dS + f(t) / (8 pi^2 |x|) oint_{n.x=0} p.Gamma(n)^-1.F dphi:
// a quadrature over `directions` Fibonacci phase directions, the delays
// binned at dt/8 (linear deposit) before the sum over f'. With 10^6
// directions it matches Stokes to 1e-4 of the peak once the source has
// stopped (t > t0 + 1.2/f0); while it acts, the n.x = 0 edge leaves ~3e-3.
class PlaneWaveGreen {
public:
  PlaneWaveGreen(const Medium &m, int directions);
  // p.u(s dt) for s in [first, last) (zero elsewhere), displacement in m per N.
  std::vector<double> response(const Vec3 &x, const Vec3 &p, const Vec3 &F, double f0, double t0,
                               double dt, int first, int last) const;

private:
  double rho_ = 0.0;
  Mat6 C_;
  std::vector<Vec3> n_;
  std::vector<float> v_; // 3 per direction, ascending
  std::vector<float> e_; // 9 per direction: e_m components, m-major
};

// --- pulses and the picker ---------------------------------------------------

// |Fourier transform| of ricker(t, f0, t0): sqrt(pi) w^2 / (2 b^3) exp(-w^2 / (4 b^2)), b = pi f0.
double ricker_spectrum(double omega, double f0);
// ricker(t, f0, t0) turned by q quarter periods (q = 1: Hilbert transform),
// by quadrature over its spectrum.
double turned_ricker(double t, double f0, double t0, int quarter_turns);

struct Pick {
  bool ok = false;   // an interior maximum of the correlation in the window
  double lag = 0.0;  // s: delay of the wavelet that fits best
  double peak = 0.0; // correlation at the maximum
};
// Cross-correlates trace (sample s at t = s dt) with the turned Ricker
// (template half-length 1/f0) over lags in lag_guess +- half_window, and
// refines the maximum by a parabola through the best three lags.
Pick pick_arrival(const std::vector<double> &trace, double dt, double f0, double t0,
                  int quarter_turns, double lag_guess, double half_window);

// --- far-field model of a projected seismogram -------------------------------

// One wave in a projected trace p.u(t) for a force F f(t).
struct ModelArrival {
  double weight = 0.0; // (p.e)(e.F) amplitude / R, m per unit of f
  int quarter_turns = 0;
  std::vector<double> delay; // s, at each frequency of the model's grid; NaN: not carried
};
struct TraceModel {
  double f0 = 0.0, t0 = 0.0;
  std::vector<double> omega; // rad/s, quadrature grid over the Ricker's band
  std::vector<ModelArrival> arrivals;
};
TraceModel trace_model(double f0, double t0, int frequencies = 240);
// The model trace at t = s dt for s in [first, last).
std::vector<double> synthesise(const TraceModel &model, double dt, int samples, int first,
                               int last);

// --- the arrival study: receivers, predictions, picks -----------------------

// The site (even i + j + k) nearest to distance r (in spacings) along d.
std::array<int, 3> receiver_offset(const Vec3 &d, double r);

struct SheetPrediction {
  int sheet = 0;
  std::string excluded; // empty if the direction is accepted for this sheet
  RaySheet rays;
  Vec3 e = Vec3::UnitZ();          // polarisation of the (first) arrival
  Vec3 projection = Vec3::UnitZ(); // the trace is projection . u ...
  Vec3 force = Vec3::UnitZ();      // ... for a unit force along this (e, or the run's)
  int quarter_turns = 0;
  double t_continuum = 0.0;  // s: R / |v_g|
  double t_lattice = 0.0;    // s: the pick the lattice's dispersion predicts
  double interference = 0.0; // relative pick bias the other waves cause (continuum model)
  double window_end = 0.0;   // s: the last sample the pick reads (source time included)
  // Nearest caustic or singular point (of any sheet) arriving within the
  // window, as its angle from d over the Airy width (k R)^(-2/3); INFINITY: none.
  double caustic_ratio = INFINITY;
  std::string caustic;   // which: "qS2 caustic 2.7 deg away"
  Vec3 x = Vec3::Zero(); // receiver offset from the source, m
  int model_first = 0;   // the far-field model traces from this sample on:
  std::vector<double> model_continuum, model_lattice;
};

struct ArrivalOptions {
  double f0 = 0.0, t0 = 0.0, dt = 0.0;
  double half_window = 0.0;           // s, lag search about the prediction (0: 0.3/f0)
  double max_interference = 5e-4;     // relative pick bias tolerated from the other waves
  double min_excitation = 0.0;        // |e.F| below this (single force): excluded
  double min_correlation = 0.98;      // waveform check of a measured trace (measure_arrival)
  bool isolated_branches = false;     // accept the earliest branch of a cusp if nothing
                                      // else biases its pick (else every cusp is excluded)
  std::array<double, 3> box{0, 0, 0}; // periodic box lengths, m (0: unbounded)
  double v_max = 0.0;                 // m/s, fastest wave (for the images' arrival)
};

// Predictions for the three sheets at one receiver offset x (m) from the
// source. force: unit force of the run, or empty (zero) for the synthesised
// Green's-tensor response to a force along each sheet's own polarisation.
std::array<SheetPrediction, 3> predict_arrivals(const RaySolver &rays,
                                                const LatticeDispersion &lattice, const Vec3 &x,
                                                const Vec3 &force, const ArrivalOptions &opt);

// Picks a measured projected trace for a prediction: the travel time (s, the
// source's t0 removed), or NaN if the correlation has no interior maximum.
double picked_travel_time(const std::vector<double> &trace, const SheetPrediction &p,
                          const ArrivalOptions &opt);

// How well a far-field model explains a trace about a pick (the template's
// tapered window): their normalised correlation, and the least-squares
// amplitude of the trace in units of the model's.
struct WaveformMatch {
  double correlation = NAN;
  double amplitude = NAN;
};

// A measured projected trace judged against its prediction, and against the
// exact continuum response (if given) at the same receiver, projected alike.
// Excluded (after the prediction's own reasons) where
//   "finite frequency: ..." the exact continuum waveform departs from the
//     far-field (ray) model in the window: energy no ray carries there, e.g.
//     a caustic or singular point nearby, or the near field;
//   "lattice waveform: ..." the lattice trace departs from the far-field
//     model with the lattice's dispersion: e.g. a caustic the lattice's
//     dispersion moves into the window.
struct ArrivalMeasurement {
  double t_measured = NAN;   // s, lattice pick (t0 removed)
  double t_exact = NAN;      // s, pick of the exact continuum response
  WaveformMatch match;       // lattice trace against the lattice far-field model
  WaveformMatch exact_match; // exact continuum against the continuum far-field model
  std::string excluded;
};
ArrivalMeasurement measure_arrival(const std::vector<double> &trace, const SheetPrediction &p,
                                   const ArrivalOptions &opt,
                                   const PlaneWaveGreen *exact = nullptr);

// The picker on the exact isotropic whole-space solution (Stokes, near field
// included) at receiver offsets x (m): the relative error of the pick of d.u
// for a force along d against R/vp (P), and of f.u for a force along f normal
// to d against R/vs (S), sampled like the lattice (t = s dt). These are the
// same projections the Green's-tensor synthesis makes for qP and qS.
struct StokesPickErrors {
  std::vector<double> p, s; // NaN where the correlation has no interior maximum
};
StokesPickErrors stokes_pick_errors(double vp, double vs, double rho, const std::vector<Vec3> &x,
                                    double f0, double t0, double dt, double half_window);

// Time by which every periodic image of the source (box lengths L, m) has
// not yet reached x: min over images of distance / v_max.
double image_arrival(const Vec3 &x, const std::array<double, 3> &L, double v_max);

} // namespace dlm
