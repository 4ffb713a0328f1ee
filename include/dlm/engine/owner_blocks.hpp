// The scaled medium's owner blocks B_on for the host row kernel
// (engine/spring_rows.hpp): f = -sum_o scale(o) sum_n B_on u_n.
#pragma once

#include "dlm/lattice/springs.hpp"

#include <array>
#include <vector>

namespace dlm {

// The blocks for base coefficients c, in double on the host, packed in the
// order and by the masks of the generated gather_table::kBlock
// (src/lattice/gather_table_gen.cpp). Bonds put half their coefficient on each
// end. A block or component the table leaves out that is not zero (to
// rounding) means the table and SpringSet disagree: std::logic_error.
// Instantiated for float and double (src/engine/owner_blocks.cpp).
template <class Scalar>
std::vector<Scalar> build_owner_blocks(const SpringSet &set,
                                       const std::array<double, kCoefficientCount> &c);

} // namespace dlm
