// The rank grid and the boxes of an MPI run (parallel/decomposition.hpp):
// boxes tile the grid with even origins, the chosen grid exchanges the fewest
// halo points, bad rank grids are refused, and a box's medium slice holds
// the whole grid's values in its halo (neighbours, periodic images, walls).
#include "dlm/parallel/decomposition.hpp"
#include "own_box_medium.hpp"

#include <catch2/catch.hpp>

#include <algorithm>

using namespace dlm;
using Catch::Contains;
using dlm::test::check_own_box_medium;

TEST_CASE("boxes tile the grid in whole point pairs", "[parallel]") {
  for (int n : {1, 2, 3, 4, 5, 6, 7}) {
    const Decomposition d = plan_decomposition({40, 24, 16}, n);
    REQUIRE(d.ranks() == n);
    CHECK(d.dims[2] == 1);
    std::vector<int> covered(40 * 24, 0);
    for (int r = 0; r < n; ++r) {
      REQUIRE(d.rank_of(d.coords_of(r)) == r);
      const Box b = box_of(d, d.coords_of(r));
      CHECK(b.points[2] == 16);
      for (int a = 0; a < 3; ++a) {
        CHECK(b.origin[a] % 2 == 0);
        CHECK(b.points[a] % 2 == 0);
        CHECK(b.points[a] >= 2);
      }
      for (int i = 0; i < b.points[0]; ++i)
        for (int j = 0; j < b.points[1]; ++j) {
          const int gi = b.origin[0] + i, gj = b.origin[1] + j;
          ++covered[gi * 24 + gj];
          CHECK(owner_of(d, {gi, gj, 5}) == r);
        }
    }
    CHECK(std::all_of(covered.begin(), covered.end(), [](int c) { return c == 1; }));
  }
}

TEST_CASE("the chosen rank grid exchanges the fewest halo points", "[parallel]") {
  // 4 ranks on a 40 x 24 x 16 grid: [2, 2] (faces 24*16 + 40*16 = 1024) beats
  // [4, 1] (3 * 384 = 1152) and [1, 4] (3 * 640 = 1920).
  CHECK(plan_decomposition({40, 24, 16}, 4).dims == std::array<int, 3>{2, 2, 1});
  // A long x axis: cut across it only.
  CHECK(plan_decomposition({400, 24, 16}, 4).dims == std::array<int, 3>{4, 1, 1});
  // 7 ranks (prime): one axis; along y it would cut longer faces.
  CHECK(plan_decomposition({40, 24, 16}, 7).dims == std::array<int, 3>{7, 1, 1});
  // A given grid is taken as it is.
  CHECK(plan_decomposition({40, 24, 16}, 4, {1, 4, 1}).dims == std::array<int, 3>{1, 4, 1});
}

TEST_CASE("rank grids that do not fit are refused with the allowed range", "[parallel]") {
  CHECK_THROWS_WITH(plan_decomposition({40, 24, 16}, 2, {3, 1, 1}),
                    Contains("parallel.ranks") && Contains("allowed"));
  CHECK_THROWS_WITH(plan_decomposition({40, 24, 16}, 2, {1, 1, 2}),
                    Contains("parallel.ranks") && Contains("along z") && Contains("allowed: 1"));
  CHECK_THROWS_WITH(plan_decomposition({40, 24, 16}, 24, {24, 1, 1}),
                    Contains("24 ranks along x") && Contains("at most 20"));
  CHECK_THROWS_WITH(plan_decomposition({4, 4, 16}, 5),
                    Contains("5 ranks do not fit") && Contains("at most") && Contains("4 ranks"));
}

TEST_CASE("a box's medium slice holds the whole grid's values, halo included", "[parallel]") {
  // A scaled medium whose scale names its slot: 1000 i + 10 j + k + 1.
  const FccLayout G(12, 8, 6);
  SiteMedium whole;
  whole.rep = Representation::Scaled;
  whole.spacing = 5;
  whole.layout = G;
  whole.table.resize(1);
  whole.table_mass = {1.0};
  whole.scale.assign(G.padded_size(), 0.0);
  whole.mass.assign(G.padded_size(), 0.0);
  for (const std::array<bool, 3> periodic :
       {std::array<bool, 3>{false, false, false}, std::array<bool, 3>{true, true, false}}) {
    for (int i = 0; i < G.nx; ++i)
      for (int j = 0; j < G.ny; ++j)
        for (int m = 1; m <= G.nz / 2; ++m) {
          const int k = FccLayout::k_of(i, j, m);
          whole.scale[G.index(i, j, m)] = 1000.0 * i + 10.0 * j + k + 1;
          whole.mass[G.index(i, j, m)] = 2.0 * (1000.0 * i + 10.0 * j + k + 1);
        }
    const Decomposition d = plan_decomposition({12, 8, 6}, 4, {2, 2, 1});
    for (int r = 0; r < 4; ++r) {
      const Box b = box_of(d, d.coords_of(r));
      const SiteMedium s = slice_site_medium(whole, b, periodic);
      REQUIRE(s.layout.nx == b.points[0]);
      for (int i = -2; i < b.points[0] + 2; ++i)
        for (int j = -2; j < b.points[1] + 2; ++j)
          for (int m = 0; m < s.layout.nzh; ++m) {
            const std::size_t want = halo_source(G, periodic, b.origin[0] + i, b.origin[1] + j, m);
            CHECK(s.scale[s.layout.index(i, j, m)] == whole.scale[want]);
            CHECK(s.mass[s.layout.index(i, j, m)] == whole.mass[want]);
          }
      // An interior neighbour across a box face is the neighbour itself.
      if (b.origin[0] > 0) {
        const int gi = b.origin[0] - 1, gj = b.origin[1], m = 2;
        const int k = FccLayout::k_of(gi, gj, m);
        CHECK(s.scale[s.layout.index(-1, 0, m)] == 1000.0 * gi + 10.0 * gj + k + 1);
      }
    }
  }
}

TEST_CASE("each rank builds its own box's medium, equal to the whole grid's slice", "[parallel]") {
  const std::string grid = "[grid]\nspacing = 10.0\npoints = [12, 10, 8]\n";
  const std::string rest = "[time]\nduration = 0.01\n[[source]]\nposition = [40.0, 40.0, "
                           "40.0]\nf0 = 20.0\n[boundary]\nthickness = 0\n";
  const std::string iso = "[[medium]]\ntype = \"isotropic\"\nvp = 3000.0\nvs = 1700.0\nrho = "
                          "2400.0\n";
  // A second medium in a box that only the ranks at x < 40 m and y < 40 m
  // hold: every rank must still table it.
  const std::string corner = iso + "[[medium]]\ntype = \"igel1995\"\nvp = 3500.0\nrho = "
                                   "2000.0\nregion = \"box\"\nmin = [0.0, 0.0, 0.0]\nmax = "
                                   "[30.0, 30.0, 1.0e9]\n";
  const std::string fold = "[model]\ngenerate = \"thrust_fold\"\nvp_range = [2100.0, 6000.0]\n";
  for (const auto &[name, body] : std::vector<std::pair<std::string, std::string>>{
           {"uniform", iso},
           {"indexed, one rank's corner", corner},
           {"full", corner + "[lattice]\nrepresentation = \"full\"\n"},
           {"scaled thrust fold",
            fold + "mode = \"scale\"\nbase = { type = \"igel1995\", vp = 3000.0, rho = "
                   "2000.0, order = \"paper\" }\n"},
           {"isotropic thrust fold", fold + "mode = \"isotropic\"\n"}})
    for (const std::string periodic : {"", "periodic = [true, true, false]\n"})
      for (const std::array<int, 3> ranks : {std::array<int, 3>{2, 2, 1}, {3, 1, 1}, {1, 5, 1}})
        check_own_box_medium(parse_scene(grid + periodic + rest + body, "t.toml"), ranks,
                             name + (periodic.empty() ? "" : ", periodic"));
}

TEST_CASE("a subdomain's neighbours wrap only on periodic axes", "[parallel]") {
  const Decomposition d = plan_decomposition({40, 24, 16}, 4, {2, 2, 1});
  const Subdomain s = make_subdomain(d, 0, {false, true, false});
  CHECK(s.neighbour[0] == -1); // x-: the grid's edge
  CHECK(s.neighbour[1] == d.rank_of({1, 0, 0}));
  CHECK(s.neighbour[2] == d.rank_of({0, 1, 0})); // y- wraps
  CHECK(s.neighbour[3] == d.rank_of({0, 1, 0}));
  CHECK(s.neighbour[4] == -1);
  CHECK(s.neighbour[5] == -1);
}
