// Per-cell anisotropic models: each model point's medium, checked and
// certified once per group of media equal up to scale. Why that certifies
// every site: include/dlm/medium/cell_media.hpp.
#include "dlm/medium/cell_media.hpp"

#include "dlm/lattice/certificate.hpp"
#include "dlm/scene/scene.hpp"

#include <fmt/format.h>

#include <array>
#include <chrono>
#include <cmath>
#include <map>
#include <unordered_map>

namespace dlm {

const std::vector<std::string> &cij_names() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> v;
    for (int i = 1; i <= 6; ++i)
      for (int j = i; j <= 6; ++j)
        v.push_back("c" + std::to_string(i) + std::to_string(j));
    return v;
  }();
  return names;
}

namespace {

std::string c_text(const Mat6 &C) {
  std::vector<std::string> rows;
  for (int i = 0; i < 6; ++i) {
    std::vector<std::string> r;
    for (int j = 0; j < 6; ++j)
      r.push_back(fmt::format("{:.6g}", C(i, j) / 1e9));
    rows.push_back("[" + fmt::format("{}", fmt::join(r, ", ")) + "]");
  }
  return "C (GPa, Voigt xx yy zz yz xz xy) = [" + fmt::format("{}", fmt::join(rows, ", ")) + "]";
}

// Media equal up to a positive scale share a key: C / ||C|| rounded to 1e-6,
// coarser than float32 inputs' rounding (a ratio vs0 / vp0 of two rounded
// numbers varies by ~1e-7 from point to point), far finer than the
// certificate's dependence on C.
using Key = std::array<long long, 21>;
Key scale_free_key(const Mat6 &C) {
  const double norm = C.norm();
  Key k{};
  int q = 0;
  for (int i = 0; i < 6; ++i)
    for (int j = i; j < 6; ++j)
      k[q++] = std::llround(C(i, j) / norm * 1e6);
  return k;
}

// Media equal up to scale: the first one met and its point.
struct Group {
  Medium rep;
  std::size_t first = 0;
};
// The medium of an input tuple seen before.
struct Memo {
  Mat6 C;
  double rho;
  int group;
  double scale;
};
struct TupleHash {
  std::size_t operator()(const std::vector<double> &v) const {
    std::size_t h = 1469598103934665603ull;
    for (double x : v)
      h = (h ^ std::hash<double>()(x)) * 1099511628211ull;
    return h;
  }
};

// The quantities a mode reads, those of any sign, and those that may be absent.
struct CellInputs {
  std::vector<std::string> names, any_sign, optional;
};

CellInputs cell_inputs(bool thomsen) {
  CellInputs in;
  if (thomsen) {
    in.names = {"vp0", "vs0", "rho", "epsilon", "delta", "gamma"};
    in.any_sign = {"epsilon", "delta", "gamma", "tilt", "azimuth"};
    in.optional = {"tilt", "azimuth"};
  } else {
    in.names = cij_names();
    in.names.push_back("rho");
    in.any_sign = cij_names();
  }
  return in;
}

// The medium of model point q from its inputs (`in`, in CellInputs::names
// order), checked; `where` names the point in messages.
template <class Where>
Medium point_medium(bool thomsen, const std::vector<const std::vector<double> *> &in,
                    const std::vector<double> *tilt, const std::vector<double> *azimuth,
                    const std::array<std::pair<int, int>, 21> &voigt, std::size_t q,
                    const Where &where) {
  Medium m;
  // The point's parameters, for messages only.
  const auto params = [&]() -> std::string {
    if (!thomsen)
      return "";
    return fmt::format(" (vp0 = {}, vs0 = {}, rho = {}, epsilon = {}, delta = {}, gamma = {}, "
                       "tilt = {}, azimuth = {})",
                       (*in[0])[q], (*in[1])[q], (*in[2])[q], (*in[3])[q], (*in[4])[q], (*in[5])[q],
                       tilt ? (*tilt)[q] : 0.0, azimuth ? (*azimuth)[q] : 0.0);
  };
  if (thomsen) {
    try {
      m = vti_thomsen((*in[0])[q], (*in[1])[q], (*in[2])[q], (*in[3])[q], (*in[4])[q], (*in[5])[q],
                      tilt ? (*tilt)[q] : 0.0, azimuth ? (*azimuth)[q] : 0.0);
    } catch (const InputError &e) {
      throw InputError(fmt::format("{}{}: {}", where(), params(), e.what()));
    }
  } else {
    for (int c = 0; c < 21; ++c) {
      const auto [a, b] = voigt[c];
      m.C(a, b) = m.C(b, a) = (*in[c])[q];
    }
    m.rho = (*in[21])[q];
    m.label = "C_ij per cell";
  }
  try {
    validate(m, "C");
  } catch (const InputError &e) {
    // validate's message starts with the field name given: "C: " or "C.".
    const std::string w = e.what();
    const std::string what = w.rfind("C: ", 0) == 0  ? w.substr(3)
                             : w.rfind("C.", 0) == 0 ? w.substr(2)
                                                     : w;
    throw InputError(fmt::format("{}{}: {}; {}", where(), params(), what, c_text(m.C)));
  }
  return m;
}

// One certificate per group; each point's dt_max and qP speed follow by
// scale: D(k) scales with s / (rho / rho_group).
std::vector<Certificate> certify_groups(const std::vector<Group> &groups,
                                        const StiffnessInversion &inv, const GridModel &src,
                                        const GridModel &g) {
  std::vector<Certificate> certs;
  certs.reserve(groups.size());
  for (const Group &gr : groups) {
    const Certificate cert = certify(gr.rep, inv, inv.solve(gr.rep));
    if (!cert.stable) {
      const std::size_t q = gr.first;
      const std::size_t k = q % src.n[2], j = (q / src.n[2]) % src.n[1],
                        i = q / (src.n[1] * src.n[2]);
      require_stable(cert,
                     fmt::format("model: point [{}][{}][{}] at ({}, {}, {}) m ({}; {})", i, j, k,
                                 g.origin[0] + i * g.spacing[0], g.origin[1] + j * g.spacing[1],
                                 g.origin[2] + k * g.spacing[2], gr.rep.label, c_text(gr.rep.C)));
    }
    certs.push_back(cert);
  }
  return certs;
}

} // namespace

CellModel read_cell_model(const ModelSpec &ms, const StiffnessInversion &inv) {
  const bool thomsen = ms.mode == "thomsen";
  const CellInputs inputs = cell_inputs(thomsen);
  const std::vector<std::string> &names = inputs.names;
  const GridModel src = read_scene_model(ms, names, inputs.any_sign, inputs.optional);
  CellModel out;
  GridModel &g = out.grid;
  g.n = src.n;
  g.origin = src.origin;
  g.spacing = src.spacing;
  const std::size_t N = src.n[0] * src.n[1] * src.n[2];
  out.cells = N;
  for (const auto &c : cij_names())
    g.fields[c].resize(N);
  g.fields["rho"].resize(N);
  g.fields["vp"].resize(N);
  const auto field = [&](const std::string &n) -> const std::vector<double> * {
    auto it = src.fields.find(n);
    return it == src.fields.end() ? nullptr : &it->second;
  };
  const std::vector<double> *tilt = field("tilt"), *azimuth = field("azimuth");
  // The inputs in `names` order, and the Voigt index pairs of c11 .. c66.
  std::vector<const std::vector<double> *> in;
  for (const auto &n : names)
    in.push_back(field(n));
  std::array<std::pair<int, int>, 21> voigt;
  {
    int c = 0;
    for (int a = 0; a < 6; ++a)
      for (int b = a; b < 6; ++b)
        voigt[c++] = {a, b};
  }
  std::array<std::vector<double> *, 21> cout;
  for (int c = 0; c < 21; ++c)
    cout[c] = &g.fields[cij_names()[c]];
  std::vector<double> &rho_out = g.fields["rho"], &vp_out = g.fields["vp"];

  // Bounded: a model of all-distinct points gains nothing from it.
  constexpr std::size_t kMemoMax = 1 << 20;
  std::unordered_map<std::vector<double>, Memo, TupleHash> memo;
  std::map<Key, int> group_of;
  std::vector<Group> groups;
  std::vector<int> cell_group(N);
  std::vector<double> cell_scale(N);
  double slowest_vs = INFINITY;
  for (std::size_t q = 0; q < N; ++q) {
    const std::size_t k = q % src.n[2], j = (q / src.n[2]) % src.n[1],
                      i = q / (src.n[1] * src.n[2]);
    const auto where = [&] {
      return fmt::format("model: point [{}][{}][{}] at ({}, {}, {}) m", i, j, k,
                         g.origin[0] + i * g.spacing[0], g.origin[1] + j * g.spacing[1],
                         g.origin[2] + k * g.spacing[2]);
    };
    // Repeated inputs (layers, a tilt that varies along one axis): the medium
    // of an input tuple seen before is taken from the memo.
    std::vector<double> tuple(in.size() + 2);
    for (std::size_t f = 0; f < in.size(); ++f)
      tuple[f] = (*in[f])[q];
    tuple[in.size()] = tilt ? (*tilt)[q] : 0.0;
    tuple[in.size() + 1] = azimuth ? (*azimuth)[q] : 0.0;
    if (const auto hit = memo.find(tuple); hit != memo.end()) {
      const Memo &e = hit->second;
      for (int c = 0; c < 21; ++c)
        (*cout[c])[q] = e.C(voigt[c].first, voigt[c].second);
      rho_out[q] = e.rho;
      vp_out[q] = std::sqrt(e.C(2, 2) / e.rho);
      cell_group[q] = e.group;
      cell_scale[q] = e.scale;
      continue;
    }
    const Medium m = point_medium(thomsen, in, tilt, azimuth, voigt, q, where);
    for (int c = 0; c < 21; ++c)
      (*cout[c])[q] = m.C(voigt[c].first, voigt[c].second);
    rho_out[q] = m.rho;
    vp_out[q] = std::sqrt(m.C(2, 2) / m.rho);
    const double vs = std::sqrt(m.C(3, 3) / m.rho);
    if (vs < slowest_vs) {
      slowest_vs = vs;
      out.slowest = m;
    }
    const Key key = scale_free_key(m.C);
    auto it = group_of.find(key);
    if (it == group_of.end()) {
      it = group_of.emplace(key, int(groups.size())).first;
      groups.push_back({m, q});
    }
    cell_group[q] = it->second;
    cell_scale[q] = m.C.norm() / groups[it->second].rep.C.norm();
    if (memo.size() < kMemoMax)
      memo.emplace(std::move(tuple), Memo{m.C, m.rho, cell_group[q], cell_scale[q]});
  }

  const auto t0 = std::chrono::steady_clock::now();
  const std::vector<Certificate> certs = certify_groups(groups, inv, src, g);
  out.certify_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  out.groups = int(groups.size());
  out.dt_max = INFINITY;
  for (std::size_t q = 0; q < N; ++q) {
    const Group &gr = groups[cell_group[q]];
    const Certificate &cert = certs[cell_group[q]];
    const double r = rho_out[q] / gr.rep.rho, s = cell_scale[q];
    out.dt_max = std::min(out.dt_max, cert.dt_max * std::sqrt(r / s));
    out.vp_max = std::max(out.vp_max, cert.vp_max * std::sqrt(s / r));
  }
  return out;
}

} // namespace dlm
