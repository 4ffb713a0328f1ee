#include "dlm/run/receivers.hpp"

#include "dlm/io/gather.hpp"
#include "dlm/run/in_precision.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>

namespace dlm {

template <class Scalar, class Space>
Receivers<Scalar, Space>::Receivers(const Scene &scene, const RankBox &box, long nsteps,
                                    Engine<Scalar, Space> &eng)
    : scene_(scene), box_(box), eng_(eng) {
  const GridSpec &g = scene.grid;
  const double a = g.spacing;
  every_ = std::max(1, scene.output.receiver_every);
  samples_ = int(nsteps / every_) + 1;
  for (const auto &r : scene.receivers)
    weights_.push_back(spread_weights(r.position, a, g.points, g.origin));
  // A receiver is sampled by the rank owning the grid point below it, whose
  // halo holds the rest of its weights; `owner_[r]` is that rank.
  owner_.assign(weights_.size(), 0);
  std::vector<std::vector<SiteWeight>> mine;
  for (std::size_t r = 0; r < weights_.size(); ++r) {
    if (box.sub) {
      std::array<int, 3> p;
      for (int c = 0; c < 3; ++c)
        p[c] = int(std::floor((scene.receivers[r].position[c] - g.origin[c]) / a));
      owner_[r] = owner_of(box.sub->decomposition, p);
    }
    if (owner_[r] != box.me)
      continue;
    mine.push_back(weights_[r]);
    for (auto &sw : mine.back())
      sw.site = box.local(sw.site);
  }
  if (!weights_.empty())
    eng.set_receivers(mine, samples_);
}

template <class Scalar, class Space>
typename Receivers<Scalar, Space>::Samples Receivers<Scalar, Space>::gathered() const {
  auto mine = eng_.recorded();
  if (!box_.sub)
    return mine;
  const auto *b = reinterpret_cast<const unsigned char *>(mine.data());
  const std::size_t row = 3 * std::size_t(samples_) * sizeof(Scalar); // one receiver's
  const auto all_bytes = gather_owned_items(
      std::vector<unsigned char>(b, b + mine.size() * sizeof(Scalar)), row, owner_, true);
  Samples all("recorded", box_.root ? 3 * weights_.size() : 0, samples_);
  if (box_.root && !all_bytes.empty())
    std::memcpy(all.data(), all_bytes.data(), all_bytes.size());
  return all;
}

template <class Scalar, class Space>
void Receivers<Scalar, Space>::restore(const std::vector<unsigned char> &all) {
  auto h = eng_.recorded();
  const std::size_t row = 3 * std::size_t(samples_) * sizeof(Scalar);
  const auto mine = owned_items(all, row, owner_, box_.me);
  if (!mine.empty())
    std::memcpy(h.data(), mine.data(), mine.size());
  eng_.set_recorded(h);
}

template <class Scalar, class Space>
ReceiverTraces Receivers<Scalar, Space>::traces(const Samples &rec, double dt) const {
  ReceiverTraces tr;
  const int samples = samples_, every = every_;
  const int nr = int(weights_.size());
  tr.interval_s = every * dt;
  tr.samples = samples;
  tr.time.resize(samples);
  for (int q = 0; q < samples; ++q)
    tr.time[q] = q * every * dt;
  std::vector<double> &disp = tr.displacement, &vel = tr.velocity;
  disp.resize(std::size_t(nr) * 3 * samples);
  for (int r = 0; r < nr; ++r)
    for (int c = 0; c < 3; ++c)
      for (int q = 0; q < samples; ++q)
        disp[(std::size_t(r) * 3 + c) * samples + q] = double(rec(3 * r + c, q));
  if (scene_.output.velocity && samples > 1) {
    vel.resize(disp.size());
    const double h = every * dt;
    for (std::size_t rc = 0; rc < std::size_t(nr) * 3; ++rc)
      for (int q = 0; q < samples; ++q) {
        const int lo = std::max(0, q - 1), hi = std::min(samples - 1, q + 1);
        // The difference in the run's precision, as the samples are.
        const Scalar du = Scalar(disp[rc * samples + hi]) - Scalar(disp[rc * samples + lo]);
        vel[rc * samples + q] = double(du) / ((hi - lo) * h);
      }
  }
  for (const auto &r : scene_.receivers) {
    tr.names.push_back(r.name);
    tr.positions.insert(tr.positions.end(), r.position.begin(), r.position.end());
  }
  return tr;
}

template <class Scalar, class Space>
void Receivers<Scalar, Space>::write(RunOutput &out, const ReceiverTraces &tr) const {
  out.receivers(tr.names, tr.positions, tr.time, in_precision<Scalar>(tr.displacement),
                in_precision<Scalar>(tr.velocity));
}

template class Receivers<float, Kokkos::DefaultExecutionSpace>;
template class Receivers<double, Kokkos::DefaultExecutionSpace>;

} // namespace dlm
