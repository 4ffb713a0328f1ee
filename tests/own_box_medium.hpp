// A rank's own build of its box's medium (build_scene_medium with a
// subdomain) against the other code path: the whole grid's medium, built by
// one process and cut with slice_site_medium. Every slot of every box, its
// halo included, and everything global must agree exactly. The ranks are
// threads here (ThreadRanks), so the agreement between them is tested
// without MPI.
#pragma once

#include "dlm/medium/scene_medium.hpp"

#include <catch2/catch.hpp>

#include <chrono>
#include <condition_variable>
#include <exception>
#include <mutex>
#include <regex>
#include <stdexcept>
#include <string>
#include <thread>

namespace dlm::test {

// Threads standing in for the ranks of a run. One runs at a time (each holds
// the lock outside collectives, so HDF5 and the rest need no thread safety);
// share() is a barrier at which every member's bytes are swapped.
class ThreadRanks final : public RankGroup {
public:
  explicit ThreadRanks(int n) : n_(n), slots_(std::size_t(n)) {}
  // f(rank) on n threads; the first exception any thread threw is rethrown.
  template <class F> void run(F &&f) {
    std::vector<std::thread> threads;
    std::vector<std::exception_ptr> errors(static_cast<std::size_t>(n_));
    for (int r = 0; r < n_; ++r)
      threads.emplace_back([&, r] {
        std::unique_lock<std::mutex> turn(mu_);
        held() = &turn;
        rank() = r;
        try {
          f(r);
        } catch (...) {
          errors[std::size_t(r)] = std::current_exception();
        }
      });
    for (auto &t : threads)
      t.join();
    for (auto &e : errors)
      if (e)
        std::rethrow_exception(e);
  }
  std::vector<std::vector<unsigned char>>
  share(const std::vector<unsigned char> &bytes) const override {
    std::unique_lock<std::mutex> &lock = *held();
    slots_[std::size_t(rank())] = bytes;
    const long round = round_;
    if (++arrived_ == n_) {
      arrived_ = 0;
      result_ = slots_;
      ++round_;
      cv_.notify_all();
    } else if (!cv_.wait_for(lock, std::chrono::seconds(60), [&] { return round_ != round; })) {
      throw std::runtime_error("ThreadRanks: a member never reached the collective");
    }
    return result_;
  }

private:
  static std::unique_lock<std::mutex> *&held() {
    thread_local std::unique_lock<std::mutex> *h = nullptr;
    return h;
  }
  static int &rank() {
    thread_local int r = 0;
    return r;
  }
  int n_;
  mutable std::mutex mu_;
  mutable std::condition_variable cv_;
  mutable std::vector<std::vector<unsigned char>> slots_, result_;
  mutable int arrived_ = 0;
  mutable long round_ = 0;
};

inline void check_own_box_medium(const Scene &scene, const std::array<int, 3> &rank_grid,
                                 const std::string &what) {
  const SceneMedium whole = build_scene_medium(scene);
  const int n = rank_grid[0] * rank_grid[1];
  const Decomposition d = plan_decomposition(scene.grid.points, n, rank_grid);
  std::vector<SceneMedium> own(static_cast<std::size_t>(n));
  ThreadRanks ranks(n);
  ranks.run([&](int r) {
    own[std::size_t(r)] =
        build_scene_medium(scene, make_subdomain(d, r, scene.grid.periodic), ranks);
  });
  for (int r = 0; r < n; ++r) {
    INFO(what << ", rank " << r << " of " << n);
    const SceneMedium &o = own[std::size_t(r)];
    const SiteMedium cut = slice_site_medium(whole.sites, o.subdomain->box, scene.grid.periodic);
    REQUIRE(o.sites.rep == whole.sites.rep);
    CHECK(o.dt_max == whole.dt_max);
    CHECK(o.vp_max == whole.vp_max);
    CHECK(o.distinct == whole.distinct);
    // The summary, but for the time its certification took.
    const std::regex took("certified in [0-9.]+ s");
    CHECK(std::regex_replace(o.summary, took, "") == std::regex_replace(whole.summary, took, ""));
    CHECK(o.grid.nx == whole.sites.layout.nx);
    CHECK(o.sites.table == whole.sites.table);
    CHECK(o.sites.table_mass == whole.sites.table_mass);
    REQUIRE(o.sites.layout.padded_size() == cut.layout.padded_size());
    std::size_t differ = 0;
    for (std::size_t s = 0; s < cut.layout.padded_size(); ++s)
      if (o.sites.coefficients_at(s) != cut.coefficients_at(s) ||
          o.sites.mass_at(s) != cut.mass_at(s))
        ++differ;
    CHECK(differ == 0);
  }
}

} // namespace dlm::test
