// Where each position's PML memory sits in the whole grid's: one process's
// order (by band, then i, j, k), whatever the number of ranks, so that a
// checkpoint written on some ranks restarts on any other number.
#pragma once

#include "dlm/parallel/ranks.hpp"

#include <array>
#include <cstddef>
#include <vector>

namespace dlm {

struct PmlMemoryMap {
  static constexpr int kArmValues = 36;   // per position with arms: 6 directions x 2 axes x 3
  static constexpr int kSiteValues = 9;   // per corrected site: 3 axes x 3
  std::vector<long long> arm_index;       // per local position: its place among the whole's
  std::vector<long long> corrected_index; // per local corrected site: likewise
  std::vector<char> arm_owned;            // this rank writes it
  long long arms = 0, corrected = 0;      // the whole grid's counts
  std::size_t size() const { return std::size_t(arms * kArmValues + corrected * kSiteValues); }

  // Collective over `ranks`: every member's owned keys, sorted.
  PmlMemoryMap(const std::vector<std::array<int, 4>> &arm_key, const std::vector<char> &arm_owned,
               const std::vector<int> &corrected, const RankGroup &ranks = world_ranks());

  // The whole grid's memory from this rank's (arms, then sites, as
  // PmlPasses::memory() holds them): on `root`, every rank's owned values in
  // place; elsewhere empty. Collective.
  template <class Scalar>
  std::vector<Scalar> gather(const std::vector<Scalar> &local, int root = 0) const;
  // This rank's memory (all its positions, the window's too) from the whole's.
  template <class Scalar> std::vector<Scalar> pick(const std::vector<Scalar> &whole) const;
};

extern template std::vector<float> PmlMemoryMap::gather(const std::vector<float> &, int) const;
extern template std::vector<double> PmlMemoryMap::gather(const std::vector<double> &, int) const;
extern template std::vector<float> PmlMemoryMap::pick(const std::vector<float> &) const;
extern template std::vector<double> PmlMemoryMap::pick(const std::vector<double> &) const;

} // namespace dlm
