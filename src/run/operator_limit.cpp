#include "dlm/run/operator_limit.hpp"

#include "dlm/core/lanczos.hpp"
#include "dlm/engine/backends.hpp"
#include "dlm/parallel/ranks.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace dlm {

namespace {

// A standard normal value that depends only on (seed, i, j, m, c): two
// splitmix64 draws through Box-Muller.
double start_value(unsigned seed, int i, int j, int m, int c) {
  auto mix = [](std::uint64_t z) {
    z += 0x9e3779b97f4a7c15ULL;
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
  };
  std::uint64_t key = seed;
  for (const int v : {i, j, m, c})
    key = mix(key ^ std::uint64_t(std::uint32_t(v + (1 << 20))));
  const double u1 = double((mix(key) >> 11) + 1) * 0x1.0p-53; // (0, 1]
  const double u2 = double(mix(key + 1) >> 11) * 0x1.0p-53;   // [0, 1)
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(6.283185307179586 * u2);
}

__extension__ typedef __int128 Wide;

// sum_e w_e x_e y_e over every rank's sites, in fixed point: each term is
// rounded to a multiple of 2^-62 of the largest |term| anywhere, and the
// integers add exactly, in any order. The absolute error is below
// n 2^-63 max|term|.
double exact_dot(const std::vector<double> &w, const std::vector<double> &x,
                 const std::vector<double> &y) {
  const std::size_t n = x.size();
  std::vector<double> t(n);
  double top = 0;
  for (std::size_t e = 0; e < n; ++e) {
    t[e] = w[e / 3] * x[e] * y[e];
    top = std::max(top, std::abs(t[e]));
  }
  for (const double v : gather_all({top}))
    top = std::max(top, v);
  if (!(top > 0))
    return 0.0;
  int ex = 0;
  std::frexp(top, &ex); // top < 2^ex
  Wide sum = 0;
  for (const double v : t)
    sum += Wide(std::llround(std::ldexp(v, 62 - ex)));
  if (world_size() > 1) {
    const auto *b = reinterpret_cast<const unsigned char *>(&sum);
    const std::vector<unsigned char> mine(b, b + sizeof(Wide));
    sum = 0;
    for (const auto &part : share_bytes(mine)) {
      Wide p = 0;
      std::memcpy(&p, part.data(), sizeof p);
      sum += p;
    }
  }
  return std::ldexp(double(sum), ex - 62);
}

} // namespace

template <class Scalar, class Space>
OperatorLimit operator_limit(Engine<Scalar, Space> &eng, int iterations, unsigned seed,
                             const std::array<int, 3> &origin) {
  const FccLayout &L = eng.layout();
  std::vector<int> site;
  std::vector<double> mass;
  std::vector<double> v;
  for (int i = 0; i < L.nx; ++i)
    for (int j = 0; j < L.ny; ++j)
      for (int m = 1; m <= L.nz / 2; ++m) {
        site.push_back(int(L.index(i, j, m)));
        mass.push_back(eng.mass_at(site.back()));
        for (int c = 0; c < 3; ++c)
          v.push_back(start_value(seed, origin[0] + i, origin[1] + j, m, c));
      }
  const std::size_t ns = site.size();
  auto dot = [&](const std::vector<double> &x, const std::vector<double> &y) {
    return exact_dot(mass, x, y);
  };
  auto &st = eng.state();
  auto hx = Kokkos::create_mirror_view(st.ux), hy = Kokkos::create_mirror_view(st.uy),
       hz = Kokkos::create_mirror_view(st.uz);
  Kokkos::deep_copy(hx, Scalar(0));
  Kokkos::deep_copy(hy, Scalar(0));
  Kokkos::deep_copy(hz, Scalar(0));
  // y = M^-1 K x = -accelerations(x).
  auto apply = [&](const std::vector<double> &x, std::vector<double> &y) {
    for (std::size_t e = 0; e < ns; ++e) {
      hx(site[e]) = Scalar(x[3 * e]);
      hy(site[e]) = Scalar(x[3 * e + 1]);
      hz(site[e]) = Scalar(x[3 * e + 2]);
    }
    Kokkos::deep_copy(st.ux, hx);
    Kokkos::deep_copy(st.uy, hy);
    Kokkos::deep_copy(st.uz, hz);
    const auto acc = eng.accelerations();
    for (std::size_t e = 0; e < ns; ++e)
      for (int c = 0; c < 3; ++c)
        y[3 * e + c] = -acc[c][site[e]];
  };
  LanczosOperator op;
  op.apply = apply;
  op.dot = dot;
  const RitzValues ritz = lanczos(op, std::move(v), iterations);
  const int k = ritz.iterations;
  OperatorLimit r;
  r.iterations = k;
  r.lambda_max = ritz.lambda_max;
  if (!(r.lambda_max > 0) || !std::isfinite(r.lambda_max))
    throw std::logic_error("operator_limit: top Ritz value " + std::to_string(r.lambda_max) +
                           " of a lattice whose masses and springs are positive");
  r.dt_limit = 2.0 / std::sqrt(kOperatorMargin * r.lambda_max);
  Kokkos::deep_copy(st.ux, Scalar(0));
  Kokkos::deep_copy(st.uy, Scalar(0));
  Kokkos::deep_copy(st.uz, Scalar(0));
  return r;
}

#define DLM_OPERATOR_LIMIT(S, X)                                                                   \
  template OperatorLimit operator_limit(Engine<S, X> &, int, unsigned, const std::array<int, 3> &);
DLM_FOR_EACH_BACKEND(DLM_OPERATOR_LIMIT)
#undef DLM_OPERATOR_LIMIT

} // namespace dlm
