// The foundation checks: every enabled backend reduces, dots and multiplies a
// sparse matrix to the same numbers as a plain double-precision host loop.
#include "execspaces.hpp"

#include <KokkosBlas1_dot.hpp>
#include <KokkosSparse_CrsMatrix.hpp>
#include <KokkosSparse_spmv.hpp>
#include <catch2/catch.hpp>

#include <cmath>
#include <random>
#include <vector>

namespace {

std::vector<double> random_vector(int n, unsigned seed) {
  std::mt19937 gen(seed);
  std::uniform_real_distribution<double> dist(-1.0, 1.0);
  std::vector<double> v(n);
  for (auto &x : v)
    x = dist(gen);
  return v;
}

template <class View> void copy_to(View &dev, const std::vector<double> &host) {
  auto mirror = Kokkos::create_mirror_view(dev);
  for (size_t i = 0; i < host.size(); ++i)
    mirror(i) = host[i];
  Kokkos::deep_copy(dev, mirror);
}

} // namespace

TEMPLATE_LIST_TEST_CASE("parallel_reduce matches a host double sum", "[kokkos]",
                        dlm::test::ExecSpaces) {
  using TEST_EXECSPACE = TestType;
  const int n = 100003;
  auto host = random_vector(n, 1);
  Kokkos::View<double *, typename TEST_EXECSPACE::memory_space> x("x", n);
  copy_to(x, host);

  double sum = 0.0;
  Kokkos::parallel_reduce(
      "sum", Kokkos::RangePolicy<TEST_EXECSPACE>(0, n),
      KOKKOS_LAMBDA(int i, double &acc) { acc += x(i); }, sum);

  double ref = 0.0, abs_sum = 0.0;
  for (double v : host) {
    ref += v;
    abs_sum += std::abs(v);
  }
  // Reassociation error is bounded by n * eps * sum|x|.
  REQUIRE(std::abs(sum - ref) <= n * 1.2e-16 * abs_sum);
  REQUIRE(std::abs(sum - ref) < 1e-9); // and is far below that in practice
}

TEMPLATE_LIST_TEST_CASE("KokkosBlas::dot matches a host double dot", "[kokkos][blas]",
                        dlm::test::ExecSpaces) {
  using TEST_EXECSPACE = TestType;
  using Device = Kokkos::Device<TEST_EXECSPACE, typename TEST_EXECSPACE::memory_space>;
  const int n = 65537;
  auto hx = random_vector(n, 2), hy = random_vector(n, 3);

  Kokkos::View<double *, Device> x("x", n), y("y", n);
  copy_to(x, hx);
  copy_to(y, hy);
  const double dot = KokkosBlas::dot(x, y);

  Kokkos::View<float *, Device> xf("xf", n), yf("yf", n);
  copy_to(xf, hx);
  copy_to(yf, hy);
  const float dotf = KokkosBlas::dot(xf, yf);

  double ref = 0.0, ref_abs = 0.0, ref_f = 0.0;
  for (int i = 0; i < n; ++i) {
    ref += hx[i] * hy[i];
    ref_abs += std::abs(hx[i] * hy[i]);
    ref_f += double(float(hx[i])) * double(float(hy[i]));
  }
  REQUIRE(std::abs(dot - ref) <= n * 1.2e-16 * ref_abs);
  // float: inputs rounded to float, accumulation bounded by n * eps_float.
  REQUIRE(std::abs(double(dotf) - ref_f) <= n * 6e-8 * ref_abs);
}

TEMPLATE_LIST_TEST_CASE("KokkosSparse::spmv matches a host CRS product", "[kokkos][sparse]",
                        dlm::test::ExecSpaces) {
  using TEST_EXECSPACE = TestType;
  using Device = Kokkos::Device<TEST_EXECSPACE, typename TEST_EXECSPACE::memory_space>;
  using Matrix = KokkosSparse::CrsMatrix<double, int, Device, void, int>;

  const int n = 500;
  std::mt19937 gen(4);
  std::uniform_int_distribution<int> col(0, n - 1), count(1, 9);
  std::uniform_real_distribution<double> val(-1.0, 1.0);
  std::vector<int> rowptr{0}, cols;
  std::vector<double> vals;
  for (int r = 0; r < n; ++r) {
    const int nnz = count(gen);
    for (int k = 0; k < nnz; ++k) {
      cols.push_back(col(gen));
      vals.push_back(val(gen));
    }
    rowptr.push_back(int(cols.size()));
  }
  auto hx = random_vector(n, 5);

  typename Matrix::row_map_type::non_const_type d_rowptr("rowptr", n + 1);
  typename Matrix::index_type::non_const_type d_cols("cols", cols.size());
  typename Matrix::values_type::non_const_type d_vals("vals", vals.size());
  {
    auto h_rowptr = Kokkos::create_mirror_view(d_rowptr);
    auto h_cols = Kokkos::create_mirror_view(d_cols);
    auto h_vals = Kokkos::create_mirror_view(d_vals);
    for (int i = 0; i <= n; ++i)
      h_rowptr(i) = rowptr[i];
    for (size_t i = 0; i < cols.size(); ++i) {
      h_cols(i) = cols[i];
      h_vals(i) = vals[i];
    }
    Kokkos::deep_copy(d_rowptr, h_rowptr);
    Kokkos::deep_copy(d_cols, h_cols);
    Kokkos::deep_copy(d_vals, h_vals);
  }
  Matrix A("A", n, n, int(vals.size()), d_vals, d_rowptr, d_cols);
  Kokkos::View<double *, Device> x("x", n), y("y", n);
  copy_to(x, hx);
  KokkosSparse::spmv("N", 1.0, A, x, 0.0, y);

  auto hy = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), y);
  for (int r = 0; r < n; ++r) {
    double ref = 0.0, scale = 0.0;
    for (int k = rowptr[r]; k < rowptr[r + 1]; ++k) {
      ref += vals[k] * hx[cols[k]];
      scale += std::abs(vals[k] * hx[cols[k]]);
    }
    REQUIRE(std::abs(hy(r) - ref) <= 1e-15 * (1.0 + scale) * 10);
  }
}
