#include "dlm/core/medium.hpp"

#include <cmath>
#include <fstream>
#include <sstream>

namespace dlm {
namespace {

// Standard Voigt index of the tensor pair (i, j).
int voigt_index(int i, int j) {
  static const int v[3][3] = {{0, 5, 4}, {5, 1, 3}, {4, 3, 2}};
  return v[i][j];
}

// Paper order xx,yy,zz,xy,xz,yz -> standard positions.
const int kPaperToStandard[6] = {0, 1, 2, 5, 4, 3};

std::string num(double v) {
  std::ostringstream s;
  s.precision(6);
  s << v;
  return s.str();
}

} // namespace

VoigtOrder parse_voigt_order(const std::string &s) {
  if (s == "voigt" || s == "standard")
    return VoigtOrder::Standard;
  if (s == "paper")
    return VoigtOrder::Paper;
  throw InputError("order: '" + s +
                   "' is not a Voigt order; allowed: \"voigt\" (xx,yy,zz,yz,xz,xy) or "
                   "\"paper\" (xx,yy,zz,xy,xz,yz)");
}

Mat6 to_standard_voigt(const Mat6 &c, VoigtOrder from) {
  if (from == VoigtOrder::Standard)
    return c;
  Mat6 out;
  for (int i = 0; i < 6; ++i)
    for (int j = 0; j < 6; ++j)
      out(kPaperToStandard[i], kPaperToStandard[j]) = c(i, j);
  return out;
}

Mat6 from_standard_voigt(const Mat6 &c, VoigtOrder to) {
  if (to == VoigtOrder::Standard)
    return c;
  Mat6 out;
  for (int i = 0; i < 6; ++i)
    for (int j = 0; j < 6; ++j)
      out(i, j) = c(kPaperToStandard[i], kPaperToStandard[j]);
  return out;
}

bool is_isotropic(const Mat6 &c, double rel_tol) {
  const double mu = c(3, 3), lam = c(0, 1);
  Mat6 iso = Mat6::Zero();
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      iso(i, j) = lam + (i == j ? 2 * mu : 0.0);
  for (int i = 3; i < 6; ++i)
    iso(i, i) = mu;
  return (c - iso).cwiseAbs().maxCoeff() <= rel_tol * c.cwiseAbs().maxCoeff();
}

Medium isotropic(double vp, double vs, double rho) {
  if (!(vp > 0) || !std::isfinite(vp))
    throw InputError("vp: " + num(vp) + " m/s; allowed: finite and > 0");
  if (!(vs > 0) || !std::isfinite(vs))
    throw InputError("vs: " + num(vs) + " m/s; allowed: finite and > 0");
  if (!(rho > 0) || !std::isfinite(rho))
    throw InputError("rho: " + num(rho) + " kg/m^3; allowed: finite and > 0");
  if (!(vs * std::sqrt(4.0 / 3.0) < vp))
    throw InputError("vs: " + num(vs) + " m/s with vp = " + num(vp) +
                     " m/s; allowed: 0 < vs < vp*sqrt(3/4) = " + num(vp * std::sqrt(0.75)) +
                     " m/s (positive bulk modulus)");
  const double mu = rho * vs * vs, lambda = rho * vp * vp - 2.0 * mu;
  Medium m;
  m.rho = rho;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j)
      m.C(i, j) = lambda;
    m.C(i, i) = lambda + 2.0 * mu;
    m.C(i + 3, i + 3) = mu;
  }
  m.label = "isotropic vp=" + num(vp) + " vs=" + num(vs) + " rho=" + num(rho);
  return m;
}

Medium vti_thomsen(double vp0, double vs0, double rho, double epsilon, double delta, double gamma,
                   double tilt_deg, double azimuth_deg) {
  if (!(vp0 > 0) || !std::isfinite(vp0))
    throw InputError("vp0: " + num(vp0) + " m/s; allowed: finite and > 0");
  if (!(vs0 > 0) || !std::isfinite(vs0) || !(vs0 < vp0))
    throw InputError("vs0: " + num(vs0) + " m/s; allowed: 0 < vs0 < vp0 = " + num(vp0));
  if (!(rho > 0) || !std::isfinite(rho))
    throw InputError("rho: " + num(rho) + " kg/m^3; allowed: finite and > 0");
  for (auto [name, v] : {std::pair{"epsilon", epsilon}, {"delta", delta}, {"gamma", gamma}})
    if (!std::isfinite(v) || v <= -0.5)
      throw InputError(std::string(name) + ": " + num(v) + "; allowed: finite and > -0.5");
  const double c33 = rho * vp0 * vp0, c44 = rho * vs0 * vs0;
  const double c11 = c33 * (1.0 + 2.0 * epsilon), c66 = c44 * (1.0 + 2.0 * gamma);
  const double arg = 2.0 * delta * c33 * (c33 - c44) + (c33 - c44) * (c33 - c44);
  if (arg < 0)
    throw InputError("delta: " + num(delta) + "; allowed: > " + num(-(c33 - c44) / (2.0 * c33)) +
                     " for these vp0, vs0");
  const double c13 = std::sqrt(arg) - c44;
  Mat6 c = Mat6::Zero();
  c(0, 0) = c(1, 1) = c11;
  c(2, 2) = c33;
  c(0, 1) = c(1, 0) = c11 - 2.0 * c66;
  c(0, 2) = c(2, 0) = c(1, 2) = c(2, 1) = c13;
  c(3, 3) = c(4, 4) = c44;
  c(5, 5) = c66;
  const double t = tilt_deg * M_PI / 180.0, az = azimuth_deg * M_PI / 180.0;
  const Mat3 R = (Eigen::AngleAxisd(az, Vec3::UnitZ()) * Eigen::AngleAxisd(t, Vec3::UnitY()))
                     .toRotationMatrix();
  Medium m;
  m.C = rotate(c, R);
  m.rho = rho;
  m.label =
      "VTI vp0=" + num(vp0) + " vs0=" + num(vs0) + " rho=" + num(rho) + " eps=" + num(epsilon) +
      " delta=" + num(delta) + " gamma=" + num(gamma) +
      (tilt_deg != 0 || azimuth_deg != 0 ? " tilt=" + num(tilt_deg) + " azimuth=" + num(azimuth_deg)
                                         : "");
  return m;
}

const Mat6 &igel1995_base() {
  static const Mat6 c = [] {
    Mat6 m;
    m << 10.0, 3.5, 2.5, -5.0, 0.1, 0.3,  //
        3.5, 8.0, 1.5, 0.2, -0.1, -0.15,  //
        2.5, 1.5, 6.0, 1.0, 0.4, 0.24,    //
        -5.0, 0.2, 1.0, 5.0, 0.35, 0.525, //
        0.1, -0.1, 0.4, 0.35, 4.0, -1.0,  //
        0.3, -0.15, 0.24, 0.525, -1.0, 3.0;
    return m;
  }();
  return c;
}

Medium igel1995(double vp, double rho, VoigtOrder order) {
  if (!(vp > 0) || !std::isfinite(vp))
    throw InputError("vp: " + num(vp) + " m/s; allowed: finite and > 0");
  if (!(rho > 0) || !std::isfinite(rho))
    throw InputError("rho: " + num(rho) + " kg/m^3; allowed: finite and > 0");
  const Mat6 &base = igel1995_base();
  Medium m;
  m.C = to_standard_voigt(base * (rho * vp * vp / base(2, 2)), order);
  m.rho = rho;
  m.label = std::string("igel1995 (") + (order == VoigtOrder::Paper ? "paper" : "voigt") +
            " order) vp=" + num(vp) + " rho=" + num(rho);
  return m;
}

Medium from_voigt_file(const std::string &path, double rho, VoigtOrder order, double unit_scale) {
  std::ifstream in(path);
  if (!in)
    throw InputError("voigt file: cannot open '" + path + "'");
  std::vector<double> values;
  std::string line;
  int lineno = 0;
  while (std::getline(in, line)) {
    ++lineno;
    if (auto hash = line.find('#'); hash != std::string::npos)
      line.erase(hash);
    std::istringstream ls(line);
    std::string tok;
    while (ls >> tok) {
      try {
        size_t used = 0;
        double v = std::stod(tok, &used);
        if (used != tok.size())
          throw std::invalid_argument(tok);
        values.push_back(v);
      } catch (const std::exception &) {
        throw InputError("voigt file '" + path + "' line " + std::to_string(lineno) + ": '" + tok +
                         "' is not a number");
      }
    }
  }
  if (values.size() != 36)
    throw InputError("voigt file '" + path + "': " + std::to_string(values.size()) +
                     " numbers; allowed: exactly 36 (a 6x6 matrix)");
  Mat6 c;
  for (int i = 0; i < 36; ++i)
    c(i / 6, i % 6) = values[i] * unit_scale;
  Medium m;
  m.C = to_standard_voigt(c, order);
  m.rho = rho;
  m.label = "voigt file " + path;
  return m;
}

Mat6 rotate(const Mat6 &c, const Mat3 &R) {
  // Bond (1958) 6x6 transformation for stiffness in engineering Voigt form.
  Mat6 M;
  const int pair[6][2] = {{0, 0}, {1, 1}, {2, 2}, {1, 2}, {0, 2}, {0, 1}};
  for (int I = 0; I < 6; ++I) {
    const int i = pair[I][0], j = pair[I][1];
    for (int J = 0; J < 6; ++J) {
      const int k = pair[J][0], l = pair[J][1];
      if (J < 3)
        M(I, J) = R(i, k) * R(j, l);
      else
        M(I, J) = R(i, k) * R(j, l) + R(i, l) * R(j, k);
    }
  }
  return M * c * M.transpose();
}

void validate(const Medium &m, const std::string &field) {
  if (!(m.rho > 0) || !std::isfinite(m.rho))
    throw InputError(field + ".rho: " + num(m.rho) + " kg/m^3; allowed: finite and > 0");
  for (int i = 0; i < 6; ++i)
    for (int j = 0; j < 6; ++j)
      if (!std::isfinite(m.C(i, j)))
        throw InputError(field + ".C" + std::to_string(i + 1) + std::to_string(j + 1) + ": " +
                         num(m.C(i, j)) + "; allowed: finite");
  const double scale = m.C.cwiseAbs().maxCoeff();
  for (int i = 0; i < 6; ++i)
    for (int j = i + 1; j < 6; ++j)
      if (std::abs(m.C(i, j) - m.C(j, i)) > 1e-12 * scale)
        throw InputError(field + ": C is not symmetric: C" + std::to_string(i + 1) +
                         std::to_string(j + 1) + " = " + num(m.C(i, j)) + " but C" +
                         std::to_string(j + 1) + std::to_string(i + 1) + " = " + num(m.C(j, i)) +
                         " Pa; allowed: Cij = Cji");
  Eigen::SelfAdjointEigenSolver<Mat6> eig(m.C);
  const double lmin = eig.eigenvalues()[0];
  if (!(lmin > 1e-12 * scale)) {
    std::ostringstream vec;
    vec << eig.eigenvectors().col(0).transpose();
    throw InputError(field + ": C is not positive definite: smallest eigenvalue " + num(lmin) +
                     " Pa (eigenvector in Voigt order: " + vec.str() +
                     "); allowed: every eigenvalue > 0");
  }
}

Mat3 christoffel(const Mat6 &c, const Vec3 &n) {
  Mat3 g = Mat3::Zero();
  for (int i = 0; i < 3; ++i)
    for (int k = 0; k < 3; ++k)
      for (int j = 0; j < 3; ++j)
        for (int l = 0; l < 3; ++l)
          g(i, k) += c(voigt_index(i, j), voigt_index(k, l)) * n[j] * n[l];
  return g;
}

Vec3 christoffel_velocities(const Medium &m, const Vec3 &n) {
  Eigen::SelfAdjointEigenSolver<Mat3> eig(christoffel(m.C, n.normalized()) / m.rho);
  Vec3 v;
  for (int i = 0; i < 3; ++i)
    v[i] = std::sqrt(std::max(0.0, eig.eigenvalues()[i]));
  return v;
}

std::vector<Vec3> sphere_directions(int count) {
  std::vector<Vec3> dirs;
  dirs.reserve(count);
  const double golden = M_PI * (3.0 - std::sqrt(5.0));
  for (int i = 0; i < count; ++i) {
    const double z = 1.0 - (2.0 * i + 1.0) / count;
    const double r = std::sqrt(1.0 - z * z);
    dirs.emplace_back(r * std::cos(golden * i), r * std::sin(golden * i), z);
  }
  return dirs;
}

double max_qp_velocity(const Medium &m) {
  Vec3 best = Vec3::UnitZ();
  double vbest = 0.0;
  for (const auto &n : sphere_directions(4000)) {
    const double v = christoffel_velocities(m, n)[2];
    if (v > vbest) {
      vbest = v;
      best = n;
    }
  }
  // Local refinement: random-free pattern search on the sphere.
  double step = 0.05;
  while (step > 1e-9) {
    bool improved = false;
    for (int axis = 0; axis < 3; ++axis)
      for (double sgn : {-1.0, 1.0}) {
        Vec3 trial = best;
        trial[axis] += sgn * step;
        trial.normalize();
        const double v = christoffel_velocities(m, trial)[2];
        if (v > vbest) {
          vbest = v;
          best = trial;
          improved = true;
        }
      }
    if (!improved)
      step *= 0.5;
  }
  return vbest;
}

} // namespace dlm
