// SEG-Y through segyio's C API (Debian's libsegyio-dev): receiver traces out
// as a shot gather (src/io/segy_output.cpp) and model volumes in
// (src/io/segy_model.cpp).
#pragma once

#include "dlm/io/model_file.hpp"

#include <array>
#include <string>
#include <vector>

namespace dlm {

// A shot gather: one trace per receiver and component (x, y, z), receiver by
// receiver, samples every `interval_s` from t = 0.
struct ShotGather {
  std::vector<std::string> names;
  std::vector<double> positions;  // [nr][3], m
  std::array<double, 3> source{}; // m
  double interval_s = 0;
  int samples = 0;
  std::vector<double> traces; // [nr][3][samples]
  std::string units;          // "m" or "m/s", for the text header
};

// The sample interval in whole microseconds as SEG-Y stores it; throws
// InputError naming `key` when it is not in 1 .. 65535 us or `samples` not in
// 1 .. 65535 (the binary header's 2-byte fields).
int segy_interval_us(double interval_s, int samples, const std::string &key);

// Writes `path` as SEG-Y rev 1, big-endian, IEEE float32 samples (format 5:
// segyio 1.8 writes no 8-byte format, so a double run's SEG-Y is rounded to
// float; its HDF5 keeps the doubles). Written as PATH.partial and renamed, as
// the HDF5 output is. Throws std::runtime_error naming the file on failure.
void write_segy_gather(const std::string &path, const ShotGather &g);

// `[model] format = "segy"`: one SEG-Y file per quantity (files: name ->
// path), each a regular inline x crossline x sample volume with the same
// geometry. `axes[c]` names the SEG-Y axis ("inline", "crossline", "sample")
// that becomes x, y, z for c = 0, 1, 2; `spacing[c] > 0` overrides the
// headers' spacing along that model axis. Samples must be finite, and > 0
// unless the quantity is in `any_sign`. Every failure is one InputError
// naming the key, the file, the trace or sample and the allowed range.
GridModel read_segy_model(const std::vector<std::pair<std::string, std::string>> &files,
                          const std::array<std::string, 3> &axes,
                          const std::array<double, 3> &spacing, const std::array<double, 3> &origin,
                          const std::vector<std::string> &any_sign = {});

} // namespace dlm
