#include "dlm/engine/pml_memory.hpp"

#include <algorithm>
#include <cstring>
#include <stdexcept>

namespace dlm {

namespace {
using Key = std::array<int, 4>;

std::vector<unsigned char> bytes_of(const std::vector<Key> &keys) {
  const auto *b = reinterpret_cast<const unsigned char *>(keys.data());
  return {b, b + keys.size() * sizeof(Key)};
}

// Every member's keys, merged and sorted: one process's order.
std::vector<Key> all_sorted(const std::vector<Key> &mine, const RankGroup &ranks) {
  std::vector<Key> all;
  for (const auto &part : ranks.share(bytes_of(mine))) {
    const std::size_t n = part.size() / sizeof(Key);
    const std::size_t at = all.size();
    all.resize(at + n);
    std::memcpy(all.data() + at, part.data(), part.size());
  }
  std::sort(all.begin(), all.end());
  return all;
}

long long place(const std::vector<Key> &all, const Key &k) {
  const auto it = std::lower_bound(all.begin(), all.end(), k);
  if (it == all.end() || *it != k)
    throw std::logic_error("PML memory: a position no rank holds");
  return it - all.begin();
}
} // namespace

PmlMemoryMap::PmlMemoryMap(const std::vector<Key> &arm_key, const std::vector<char> &owned,
                           const std::vector<int> &corrected_positions, const RankGroup &ranks)
    : arm_owned(owned) {
  std::vector<Key> mine, mine_corrected;
  for (std::size_t r = 0; r < arm_key.size(); ++r)
    if (owned[r])
      mine.push_back(arm_key[r]);
  for (int r : corrected_positions)
    mine_corrected.push_back(arm_key[std::size_t(r)]);
  const std::vector<Key> all = all_sorted(mine, ranks),
                         all_corrected = all_sorted(mine_corrected, ranks);
  arms = (long long)all.size();
  corrected = (long long)all_corrected.size();
  for (const Key &k : arm_key)
    arm_index.push_back(place(all, k));
  for (const Key &k : mine_corrected)
    corrected_index.push_back(place(all_corrected, k));
}

template <class Scalar>
std::vector<Scalar> PmlMemoryMap::gather(const std::vector<Scalar> &local, int root) const {
  // Each owned entry as (its place in the whole, then its values).
  const std::size_t na = arm_index.size(), nc = corrected_index.size();
  if (local.size() != na * kArmValues + nc * kSiteValues)
    throw std::invalid_argument("PmlMemoryMap::gather: the memory is not this map's size");
  std::vector<unsigned char> out;
  auto put = [&](long long at, const Scalar *v, int n) {
    const std::size_t o = out.size();
    out.resize(o + sizeof(long long) + n * sizeof(Scalar));
    std::memcpy(out.data() + o, &at, sizeof(long long));
    std::memcpy(out.data() + o + sizeof(long long), v, n * sizeof(Scalar));
  };
  for (std::size_t r = 0; r < na; ++r)
    if (arm_owned[r])
      put(arm_index[r] * kArmValues, &local[r * kArmValues], kArmValues);
  for (std::size_t t = 0; t < nc; ++t)
    put(arms * kArmValues + corrected_index[t] * kSiteValues,
        &local[na * kArmValues + t * kSiteValues], kSiteValues);
  const auto parts = gather_bytes(out, root);
  if (parts.empty())
    return {};
  std::vector<Scalar> whole(size());
  for (const auto &part : parts)
    for (std::size_t o = 0; o < part.size();) {
      long long at = 0;
      std::memcpy(&at, part.data() + o, sizeof(long long));
      const int n = at < arms * kArmValues ? kArmValues : kSiteValues;
      std::memcpy(whole.data() + at, part.data() + o + sizeof(long long), n * sizeof(Scalar));
      o += sizeof(long long) + n * sizeof(Scalar);
    }
  return whole;
}

template <class Scalar>
std::vector<Scalar> PmlMemoryMap::pick(const std::vector<Scalar> &whole) const {
  if (whole.size() != size())
    throw std::invalid_argument("PmlMemoryMap::pick: the memory is not the whole grid's size");
  const std::size_t na = arm_index.size(), nc = corrected_index.size();
  std::vector<Scalar> local(na * kArmValues + nc * kSiteValues);
  for (std::size_t r = 0; r < na; ++r)
    std::copy_n(&whole[arm_index[r] * kArmValues], kArmValues, &local[r * kArmValues]);
  for (std::size_t t = 0; t < nc; ++t)
    std::copy_n(&whole[arms * kArmValues + corrected_index[t] * kSiteValues], kSiteValues,
                &local[na * kArmValues + t * kSiteValues]);
  return local;
}

template std::vector<float> PmlMemoryMap::gather(const std::vector<float> &, int) const;
template std::vector<double> PmlMemoryMap::gather(const std::vector<double> &, int) const;
template std::vector<float> PmlMemoryMap::pick(const std::vector<float> &) const;
template std::vector<double> PmlMemoryMap::pick(const std::vector<double> &) const;

} // namespace dlm
