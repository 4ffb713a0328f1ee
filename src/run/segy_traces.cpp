#include "dlm/run/segy_traces.hpp"

#include "dlm/core/medium.hpp"
#include "dlm/io/segy.hpp"

#include <filesystem>

namespace dlm {

SegyTraces::SegyTraces(const Scene &scene, std::size_t receivers, double interval_s, int samples)
    : scene_(scene), wanted_(scene.output.segy) {
  if (!wanted_)
    return;
  if (receivers == 0)
    throw InputError("output.segy: true, but the scene has no receivers; allowed: true with at "
                     "least one [[receiver]] (or receiver line or grid)");
  segy_interval_us(interval_s, samples, "output.segy");
}

void SegyTraces::write(ReceiverTraces &tr) const {
  if (!wanted_)
    return;
  ShotGather sg;
  sg.names = tr.names;
  sg.positions = tr.positions;
  if (!scene_.sources.empty())
    sg.source = scene_.sources[0].position;
  sg.interval_s = tr.interval_s;
  sg.samples = tr.samples;
  const std::filesystem::path base =
      std::filesystem::path(scene_.output.folder) / scene_.output.prefix;
  sg.traces = std::move(tr.displacement);
  sg.units = "displacement, m";
  write_segy_gather(base.string() + ".sgy", sg);
  if (!tr.velocity.empty()) {
    sg.traces = std::move(tr.velocity);
    sg.units = "velocity, m/s";
    write_segy_gather(base.string() + "_velocity.sgy", sg);
  }
}

} // namespace dlm
