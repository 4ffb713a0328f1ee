// The accuracy planner: how accurate a scene's run will be, before it runs,
// from the lattice's exactly known dispersion D(k).
//
// For each source-receiver path and wave type the lattice (D(k) of the media
// along the path, and the Verlet step) delays every frequency of the wavelet
// by a phase phi(omega) = omega * integral ds (1 / v_lattice - 1 / v). The
// predicted relative L2 misfit of that wave is then
//   m^2 = int |W(omega)|^2 |exp(i phi) - 1|^2 domega / int |W(omega)|^2 domega,
// exact for a plane wave in a homogeneous medium; for a dispersion that only
// shifts the arrival by tau (phi = omega tau) it is ||w(t - tau) - w(t)|| / ||w||.
// The wave types are combined with their far-field energies at the receiver
// (point force: (e.F)^2 / v^4; moment tensor: (e.M.d)^2 / v^6). The
// boundaries' echoes (plan/echo.hpp) add as an independent error. Not
// modelled: the near field, the source's and receivers' spreading over sites,
// and float round-off. Host only, double precision, no Kokkos.
#pragma once

#include "dlm/core/medium.hpp"
#include "dlm/scene/scene.hpp"

#include <array>
#include <cmath>
#include <map>
#include <memory>
#include <string>
#include <vector>

namespace dlm {

// A Ricker's highest significant frequency is where its amplitude spectrum,
// above the peak f0, has fallen to this fraction of the peak (-40 dB:
// 2.77 f0); a file wavelet's, where its spectrum last exceeds it.
inline constexpr double kBandFraction = 0.01;

// x > 1 with x^2 exp(1 - x^2) = fraction: the band edge of a Ricker in units of f0.
double ricker_band_edge(double fraction);
// ||w(t - tau) - w(t)|| / ||w|| for a Ricker of peak frequency f0 (closed
// form: its autocorrelation is (1 - 2u + u^2/3) exp(-u/2), u = (pi f0 tau)^2).
double ricker_shift_misfit(double f0, double tau);

// The frequency content of one source's wavelet.
struct SourceBand {
  std::string wavelet;              // "ricker" or "file"
  double f_peak = 0.0;              // Hz, peak of the amplitude spectrum
  double f_max = 0.0;               // Hz, highest significant frequency
  double fraction = kBandFraction;  // of the peak amplitude, that defines f_max
  std::vector<double> omega, power; // rad/s and |W|^2 (arbitrary units), uniform grid
};
SourceBand source_band(const SourceSpec &src, double fraction = kBandFraction);
// The power-weighted misfit integral above for a phase phi(omega) given on the band's grid
// (NaN: the lattice carries no wave of that frequency, the whole component is missed).
double spectral_misfit(const std::vector<double> &power, const std::vector<double> &phase);

// The lattice's plane waves along one direction n of a medium, tabulated once
// against the dimensionless wavenumber k a. The relative errors depend on the
// medium only through C / rho's shape, not on the spacing or on a scale of
// C / rho: tables serve every spacing and every site of a scaled model.
class DirectionalDispersion {
public:
  DirectionalDispersion(const Medium &m, const Vec3 &n, int samples = 96);
  const Vec3 &direction() const { return n_; }
  // Continuum (Christoffel) phase velocity of sheet q (0 qS2, 1 qS1, 2 qP), m/s.
  double velocity(int sheet) const { return v_[sheet]; }
  const Vec3 &polarisation(int sheet) const { return e_[sheet]; }
  // The lattice's own polarisation of the sheet at k a = pi / 6 (it splits
  // the degenerate S waves of an isotropic medium).
  const Vec3 &lattice_polarisation(int sheet) const { return lattice_e_[sheet]; }
  // Relative phase- and group-velocity errors of the semi-discrete lattice
  // (v_lattice / v - 1) at dimensionless frequency x = Omega a / v (= 2 pi /
  // points per wavelength); NaN above the highest frequency the lattice
  // carries along n on that sheet. The group velocity is d Omega / dk along
  // n, against the continuum's n . v_g = v.
  double phase_error(int sheet, double x) const;
  double group_error(int sheet, double x) const;

private:
  Vec3 n_;
  Vec3 v_;
  std::array<Vec3, 3> e_, lattice_e_;
  std::array<std::vector<double>, 3> x_, err_; // x rising, err at each
};

// Relative phase-velocity error of Verlet alone at frequency f and step dt:
// a wave of frequency omega has lattice frequency 2/dt sin(omega dt/2), so it
// runs fast by omega dt / (2 sin(omega dt / 2)) - 1 (about (omega dt)^2 / 24).
double verlet_phase_error(double f, double dt);

// The slowest phase velocity of a medium over directions and wave types.
struct SlowestWave {
  double velocity = 0.0; // m/s
  int sheet = 0;         // 0 qS2 (the slowest sheet, always)
  Vec3 direction = Vec3::UnitZ();
};
SlowestWave slowest_wave(const Medium &m);
const char *wave_name(int sheet); // "qS2", "qS1", "qP"

struct MediumAccuracy {
  std::string name;
  SlowestWave slowest; // velocity scaled to the slowest site for a [model]
  double ppw = 0.0;    // points per slowest wavelength at the highest f_max of the sources
  double phase_error = 0.0, group_error = 0.0; // semi-discrete lattice, there
};

struct SourceAccuracy {
  SourceBand band;
  double samples_per_period = 0.0; // 1 / (f_max dt)
  bool dt_samples = false;         // at least 2 (Nyquist) and below Verlet's cut-off 1/(pi dt)
  double time_step_error = 0.0;    // verlet_phase_error(f_max, dt)
};

struct ReceiverAccuracy {
  std::string name;
  int source = 0; // the source whose prediction is the worst here
  double distance_m = 0.0;
  double wavelengths = 0.0;           // path length in slowest wavelengths at f_max
  double points_per_wavelength = 0.0; // spacings per slowest wavelength on the path at f_max
  double arrival_shift_s = 0.0;       // of the slowest wave at f_peak, from its group error
  std::array<double, 3> misfit_by_wave{0, 0, 0};
  double dispersion_misfit = 0.0; // the lattice's and Verlet's (the waves' combined)
  // The boundaries' echoes (plan/echo.hpp): their misfit, and the largest
  // one's face (x-, x+, y-, y+, z-, z+; -1: none), wave, angle and share.
  double echo_misfit = 0.0;
  int echo_face = -1;
  bool echo_via_surface = false;
  int echo_sheet = 0;
  double echo_angle_deg = 0.0, echo_share = 0.0;
  // Both: sqrt(dispersion^2 + echo^2), the errors being independent.
  double predicted_misfit = 0.0;
};

struct AccuracyPlan {
  double spacing = 0.0, dt = 0.0;
  std::vector<MediumAccuracy> media;
  std::vector<SourceAccuracy> sources;
  std::vector<ReceiverAccuracy> receivers; // the scene's, or the farthest interior corner
  bool receivers_given = true;
  int worst = -1;                // receiver with the largest predicted misfit
  double predicted_misfit = 0.0; // there
};

// The run's stability limit at the scene's spacing (scene_dt_limit, run.hpp).
struct StabilityLimit {
  double dt = 0.0;        // s; 0: not known, PlanMedia's certified dt_max
  bool assembled = false; // the assembled heterogeneous operator's, below the certified dt_max
};

// The scene's media reduced to what the planner needs, built once: distinct
// media (regions: each region's; [model]: the base, scaled per site) and the
// certified Courant number vp_max dt_max / a of the scene.
class PlanMedia {
public:
  // limit: the run's own (the time step is planned under it); by default the
  // certified dt_max.
  explicit PlanMedia(const Scene &scene, const StabilityLimit &limit = {});
  // The time-step limit at spacing a (s): the certificate's dt_max scales with a.
  double dt_max(double spacing) const { return dt_max_per_m_ * spacing; }
  // The stability limit the time step is planned under at spacing a (s):
  // the run's, scaled with a like dt_max.
  double dt_limit(double spacing) const { return limit_per_m_ * spacing; }
  bool assembled_limit() const { return assembled_limit_; }
  const Scene &scene() const { return scene_; }
  // The fastest qP velocity over the sites and directions (m/s): it sets the
  // sponge's damping, as in dlm run.
  double vp_max() const { return vp_max_; }
  // The medium at x, scaled to its site (velocities times sigma).
  Medium scaled_medium_at(const Vec3 &x) const;

  struct Piece {
    int medium = 0;     // index into media()
    double sigma = 1.0; // velocity scale of the site against media()[medium]
    double length = 0.0;
  };
  // The straight path from x to y cut into pieces of (scaled) media.
  std::vector<Piece> path(const Vec3 &x, const Vec3 &y) const;
  const std::vector<Medium> &media() const { return media_; }
  const std::vector<std::string> &names() const { return names_; }
  // Slowest velocity scale over the sites, per medium (1 for regions).
  const std::vector<double> &sigma_min() const { return sigma_min_; }
  bool is_isotropic(int medium) const;

  // Anisotropic media: the waves that reach a ray direction d come from the
  // phase directions whose group velocity points along d. The planner takes
  // them from a fixed set of phase directions (sphere_directions(kPhaseSamples)):
  // every sample whose group direction lies within kRayCone of d.
  static constexpr int kPhaseSamples = 4000;
  static constexpr double kRayCone = 0.12; // rad
  const std::vector<Vec3> &phase_samples() const;
  // Unit group direction of sheet q at phase sample i of a medium.
  const Vec3 &group_direction(int medium, int sample, int sheet) const;
  const DirectionalDispersion &sample_table(int medium, int sample) const;

private:
  void init();
  int medium_at(const Vec3 &x, double *sigma) const;
  int isotropic_medium(double vs_over_vp) const; // [model] mode isotropic: one per ratio
  Scene scene_;
  mutable std::vector<Medium> media_;
  mutable std::vector<std::string> names_;
  mutable std::vector<double> sigma_min_;
  std::vector<int> region_medium_; // region -> media_ index
  double vp_base_ = 1.0;           // [model] scale: sqrt(C33 / rho) of the base
  double dt_max_per_m_ = 0.0;
  double limit_per_m_ = 0.0;
  double vp_max_ = 0.0;
  bool assembled_limit_ = false;
  struct ModelSampler;
  std::shared_ptr<const ModelSampler> model_;
  mutable std::vector<Vec3> samples_;
  mutable std::map<int, std::vector<std::array<Vec3, 3>>> group_; // per medium
  mutable std::map<std::pair<int, int>, DirectionalDispersion> tables_;
};

// The prediction for the scene at spacing a and time step dt.
// receivers: indices of the receivers to predict (empty: all).
// source_width (m): a source spread by a Gaussian exp(-r^2 / (2 w^2)) (the
// verification runs' sources; scenes have point sources, 0) filters each
// wave's spectrum by exp(-(k w)^2 / 2), k = omega / v.
// terms: Dispersion leaves the boundaries' echoes out (what the spacing and
// the time step control; the layers control the echo).
enum class PlanTerms { All, Dispersion };
AccuracyPlan plan_accuracy(const PlanMedia &media, double spacing, double dt,
                           const std::vector<int> &receivers = {}, double source_width = 0.0,
                           PlanTerms terms = PlanTerms::All);
// The planned time step never exceeds this fraction of the stability limit.
// Verlet's phase error (waves too fast) partly cancels the lattice's (too
// slow), so the largest stable dt is usually both the cheapest and the most
// accurate (issue 34: misfit 0.0891 at 0.5, 0.0698 at 0.9). 0.9 keeps 10 %
// below the limit for what the certificate and the assembled operator's
// Lanczos estimate do not see; every stability case (fragile VTI, Igel in both
// orders, TTI, density contrasts of 30 and 100 under the assembled limit,
// float and double) stayed bounded over 100 000 steps at 0.9 and at 0.95
// (perf/run_stability.sh --groups margin; perf/RESULTS.md, "The planned time
// step's margin").
inline constexpr double kDtMargin = 0.9;
// The candidates the plan scans: kDtMargin down to kDtFractionLowest of the
// limit in steps of kDtFractionStep.
inline constexpr double kDtFractionLowest = 0.30;
inline constexpr double kDtFractionStep = 0.05;
// Where no candidate meets the target, predictions within this relative
// difference of the smallest count as equal and the largest such candidate
// (the cheapest) is taken: the planner's tables resolve the misfit to about
// 0.5 % (tests/test_plan.cpp), and a scene far from its target (the
// thrust-fold test model: 1.38 at 0.3, 1.39 at 0.9) would otherwise run 3x
// the steps for nothing.
inline constexpr double kDtMisfitTie = 0.01;

struct TimeStep {
  enum class Rule {
    Given,    // time.dt
    Fraction, // time.dt_fraction
    Planned,  // the largest candidate predicted to meet the target
    Closest,  // no candidate meets it: the smallest prediction (kDtMisfitTie)
  } rule = Rule::Planned;
  double dt = 0.0;               // s
  double limit = 0.0;            // s, PlanMedia::dt_limit at the spacing
  double fraction = 0.0;         // dt / limit
  double target = 0.0;           // the misfit it was planned for
  double predicted_misfit = NAN; // at dt (over the receivers asked for)
  bool assembled_limit = false;  // the limit is the assembled operator's
};
// The time step at spacing a: time.dt if given and within dt_limit(a), else
// time.dt_fraction * dt_limit(a) if given; else the largest candidate
// fraction (kDtMargin down to kDtFractionLowest) whose predicted misfit at
// spacing a is at most target, else the largest candidate whose prediction
// is within kDtMisfitTie of the smallest. dlm run, dlm plan and
// grid.spacing = "auto" all take it.
// receivers: as for plan_accuracy (empty: all).
TimeStep plan_time_step(const PlanMedia &media, double spacing, double target,
                        const std::vector<int> &receivers = {}, PlanTerms terms = PlanTerms::All);
// One line: the dt, its fraction of the limit and why it was chosen.
std::string describe_time_step(const TimeStep &t);
// "time.dt", "time.dt_fraction", "planned", "closest" (dlm plan --json).
const char *rule_name(TimeStep::Rule rule);
// The coarsest spacing (m) whose predicted dispersion misfit is at most
// target, with the time step plan_time_step gives there for that target
// (bisection in log a; 1 % resolution). The echo is left out: a finer
// spacing does not lower it (thicker layers do), and layers of a fixed
// number of sites echo more the finer the spacing.
double recommended_spacing(const PlanMedia &media, double target);

} // namespace dlm
