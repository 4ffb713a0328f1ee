#include "dlm/engine/owner_blocks.hpp"

#include "dlm/lattice/gather_table.hpp" // generated at build time (src/lattice/gather_table_gen.cpp)
#include "dlm/lattice/owner_terms.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <stdexcept>
#include <utility>

namespace dlm {

template <class Scalar>
std::vector<Scalar> build_owner_blocks(const SpringSet &set,
                                       const std::array<double, kCoefficientCount> &c) {
  std::map<std::pair<int, int>, Mat3> B;
  double big = 0;
  for_each_owner_term(set, [&](const Spring &sp, int role, int l, int o, int n, double share) {
    auto it = B.try_emplace({o, n}, Mat3::Zero()).first;
    it->second += share * c[sp.group] * sp.s[role] * sp.s[l].transpose();
    big = std::max(big, it->second.cwiseAbs().maxCoeff());
  });
  std::vector<Scalar> out(gather_table::kBlockNonzeros);
  std::size_t found = 0;
  for (const auto &T : gather_table::kBlock) {
    auto it = B.find({T.owner, T.site});
    if (it == B.end())
      continue; // a block of zeros
    ++found;
    int q = T.first;
    for (int bit = 0; bit < 9; ++bit) {
      const double v = it->second(bit / 3, bit % 3);
      if ((T.mask >> bit) & 1)
        out[q++] = Scalar(v);
      else if (std::abs(v) > 1e-12 * big)
        throw std::logic_error("build_owner_blocks: a nonzero outside the gather table's masks");
    }
  }
  if (found != B.size())
    throw std::logic_error("build_owner_blocks: a block missing from the gather table");
  return out;
}

template std::vector<float>
build_owner_blocks<float>(const SpringSet &, const std::array<double, kCoefficientCount> &);
template std::vector<double>
build_owner_blocks<double>(const SpringSet &, const std::array<double, kCoefficientCount> &);

} // namespace dlm
