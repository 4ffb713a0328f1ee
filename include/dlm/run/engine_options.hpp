// The engine options a scene asks for: shared by dlm run and the planner's
// kernel timing, so the timed kernel is the one the run will use.
#pragma once

#include "dlm/engine/engine.hpp"
#include "dlm/scene/scene.hpp"

namespace dlm {

// vp_max: the fastest qP velocity anywhere (m/s), for the absorbing layers' damping.
EngineOptions scene_engine_options(const Scene &scene, double vp_max, double dt);

// Bytes dlm run's memory check counts for the scene (device and the host's
// build): for the whole grid, or for one rank's box of `points`.
double estimated_bytes(const Scene &scene);
double estimated_bytes(const Scene &scene, const std::array<int, 3> &points);

// The kernel's MemAvailable in bytes (infinite when unknown: nothing refused).
double available_memory_bytes();

} // namespace dlm
