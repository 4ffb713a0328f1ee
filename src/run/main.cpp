// dlm command line: `dlm info`, `dlm medium`, `dlm run`, `dlm plan`.
#include "dlm/core/medium.hpp"
#include "dlm/io/disk_space.hpp"
#include "dlm/parallel/ranks.hpp"
#include "dlm/run/cli.hpp"
#include "dlm/run/info.hpp"
#include "dlm/run/plan.hpp"
#include "dlm/run/run.hpp"
#include "dlm/scene/scene.hpp"

#include <CLI/CLI.hpp>
#include <Kokkos_Core.hpp>

#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <optional>

int main(int argc, char **argv) {
  // Kokkos warns on every start without it; unbound threads suit a laptop.
  // Set OMP_PROC_BIND=spread yourself on a many-core node.
  setenv("OMP_PROC_BIND", "false", /*overwrite=*/0);
  CLI::App app{"dlm: dynamic lattice method for elastic waves in anisotropic media"};
  app.require_subcommand(1);
  auto *info = app.add_subcommand("info", "version, Kokkos backends and concurrency");
  dlm::MediumOptions medium_opts;
  auto *medium = app.add_subcommand(
      "medium", "invert a medium into lattice coefficients and certify its stability");
  dlm::add_medium_options(*medium, medium_opts);

  std::string scene_path;
  std::vector<std::string> overrides;
  auto *run =
      app.add_subcommand("run", "run a scene (TOML); keys: README.md, Scene file reference");
  run->add_option("scene", scene_path, "scene file")->required();
  run->add_option("--set", overrides, "override a scene key: --set time.duration=0.1");
  std::string restart;
  run->add_option("--restart", restart,
                  "continue from a checkpoint (FOLDER/PREFIX.checkpoint.h5) of the same scene");

  dlm::PlanOptions plan_opts;
  auto *plan = app.add_subcommand(
      "plan", "predict a scene's accuracy and cost, recommend a spacing; runs nothing");
  plan->add_option("scene", plan_opts.scene, "scene file")->required();
  plan->add_option("--set", plan_opts.overrides, "override a scene key, as for dlm run");
  plan->add_flag("--json", plan_opts.json, "print one JSON object");
  plan->add_option("--plot", plan_opts.plot, "draw the speed-accuracy trade-off to FILE.png");

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError &e) {
    return app.exit(e);
  }

  // `mpirun -np N dlm run SCENE`: MPI lives until main returns, so every
  // rank still knows its number while it reports an error below.
  std::optional<dlm::MpiSession> mpi;
  if (*run)
    mpi.emplace(argc, argv);
  const bool root = dlm::world_rank() == 0, many = dlm::world_size() > 1;
  try {
    if (*medium)
      return dlm::run_medium(medium_opts, std::cout);
    if (*plan) {
      Kokkos::ScopeGuard guard(argc, argv);
      return dlm::run_plan(plan_opts, std::cout);
    }
    if (*run) {
      double chosen = 0;
      const dlm::Scene scene = dlm::load_planned_scene(scene_path, overrides, &chosen);
      if (chosen > 0 && root)
        std::cout << "grid.spacing = \"auto\": " << chosen
                  << " m, the coarsest spacing predicted to meet accuracy.target = "
                  << scene.accuracy.target << "\n";
      Kokkos::ScopeGuard guard(argc, argv);
      dlm::run_scene(scene, std::cout, restart);
      return 0;
    }
    if (*info) {
      Kokkos::ScopeGuard guard(argc, argv);
      std::cout << dlm::format_build_info(dlm::build_info());
      return 0;
    }
  } catch (const dlm::Interrupted &e) {
    // Input errors, blow-ups and interrupts reach every rank at once: rank 0
    // says it, every rank exits with the status.
    if (root)
      std::cerr << "dlm: " << e.what() << "\n";
    return e.status;
  } catch (const dlm::InputError &e) {
    if (root)
      std::cerr << "dlm: error: " << e.what() << "\n";
    return 2;
  } catch (const dlm::RunStopped &e) {
    if (root)
      std::cerr << "dlm: " << e.what() << "\n";
    return 3;
  } catch (const dlm::OutputError &e) {
    // A write that failed (a full disk): thrown on every rank (run.cpp,
    // on_root; parallel_volume.cpp), the output left as .partial.
    if (root)
      std::cerr << "dlm: error: " << e.what() << "\n";
    if (dlm::hdf5_unclosed()) {
      // HDF5 could not close a file and would crash closing it again when
      // MPI or the process ends: end without that.
      std::cerr.flush();
      if (many)
        dlm::abort_all_ranks(4);
      std::_Exit(4);
    }
    return 4;
  } catch (const std::exception &e) {
    // Seen by this rank alone: the others would wait for it forever.
    if (many) {
      std::cerr << "dlm: internal error on rank " << dlm::world_rank() << ": " << e.what() << "\n";
      dlm::abort_all_ranks(3);
    }
    std::cerr << "dlm: internal error: " << e.what() << "\n";
    return 3;
  }
  return 0;
}
