// `[model] format = "segy"`: model volumes from SEG-Y files, read with
// segyio's C API into the same GridModel the HDF5 reader fills.
//
// Geometry: every trace's inline (bytes 189-192) and crossline (193-196)
// numbers place it on a regular inline x crossline grid (each pair exactly
// once, constant steps; any trace order). Spacings: inline and crossline from
// the CDP coordinates (181-188, scalar 71) of neighbouring traces; sample from
// the binary header's interval (3217, else trace header 117) read as
// thousandths of a metre, the microsecond field holding a depth step the way
// Seismic Unix and segyio's `dt` hold a time step. `model.spacing` replaces
// any of them, and must where the headers are silent (zero).
#include "dlm/io/segy.hpp"

#include "dlm/core/input_error.hpp"
#include "dlm/scene/scene.hpp"

#include <segyio/segy.h>

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <memory>

namespace dlm {

namespace {

const char *format_name(int f) {
  switch (f) {
  case SEGY_IBM_FLOAT_4_BYTE:
    return "4-byte IBM float";
  case SEGY_SIGNED_INTEGER_4_BYTE:
    return "4-byte integer";
  case SEGY_SIGNED_SHORT_2_BYTE:
    return "2-byte integer";
  case SEGY_FIXED_POINT_WITH_GAIN_4_BYTE:
    return "4-byte fixed point with gain";
  case SEGY_IEEE_FLOAT_4_BYTE:
    return "4-byte IEEE float";
  case SEGY_SIGNED_CHAR_1_BYTE:
    return "1-byte integer";
  default:
    return nullptr;
  }
}

struct Closer {
  void operator()(segy_file *f) const { segy_close(f); }
};

// One SEG-Y volume as [inline][crossline][sample].
struct Volume {
  std::vector<int> inlines, crosslines; // the line numbers, ascending
  int samples = 0;
  std::array<double, 3> spacing{0, 0, 0}; // inline, crossline, sample (m); 0: silent
  std::vector<double> values;
};

std::string field_of(const std::vector<int> &v) {
  if (v.size() < 2)
    return fmt::format("[{}]", fmt::join(v, ", "));
  return fmt::format("{} .. {} step {}", v.front(), v.back(), v[1] - v[0]);
}

// A trace's header: its line numbers and CDP coordinates (scaled).
struct Head {
  int il, xl;
  double x, y;
};

// Headers: line numbers, CDP coordinates, sample counts; `interval` the
// binary header's sample interval, else the first trace's.
std::vector<Head> read_heads(segy_file *fp, const char *bin, int ntr, int ns, long trace0,
                             int bsize, const std::string &where, const std::string &expect,
                             int &interval) {
  std::vector<Head> heads(ntr);
  segy_get_bfield(bin, SEGY_BIN_INTERVAL, &interval);
  for (int t = 0; t < ntr; ++t) {
    char th[SEGY_TRACE_HEADER_SIZE];
    if (segy_traceheader(fp, t, th, trace0, bsize) != SEGY_OK)
      throw InputError(fmt::format("{}: trace {} header cannot be read; {}", where, t, expect));
    int32_t il = 0, xl = 0, cx = 0, cy = 0, scalar = 0, count = 0, dt = 0;
    segy_get_field(th, SEGY_TR_INLINE, &il);
    segy_get_field(th, SEGY_TR_CROSSLINE, &xl);
    segy_get_field(th, SEGY_TR_CDP_X, &cx);
    segy_get_field(th, SEGY_TR_CDP_Y, &cy);
    segy_get_field(th, SEGY_TR_SOURCE_GROUP_SCALAR, &scalar);
    segy_get_field(th, SEGY_TR_SAMPLE_COUNT, &count);
    segy_get_field(th, SEGY_TR_SAMPLE_INTER, &dt);
    if (count != 0 && count != ns)
      throw InputError(fmt::format("{}: trace {} (inline {}, crossline {}) says {} samples "
                                   "(bytes 115-116); allowed: the binary header's {} for every "
                                   "trace (a regular volume)",
                                   where, t, il, xl, count, ns));
    if (t == 0 && interval <= 0)
      interval = dt;
    const double s = scalar < 0 ? -1.0 / scalar : scalar > 0 ? scalar : 1.0;
    heads[t] = {il, xl, cx * s, cy * s};
  }
  return heads;
}

// The volume's inlines and crosslines, checked regular, and its spacing
// from the CDP coordinates and the sample interval; returns the trace of
// each (inline, crossline) cell.
std::vector<int> lay_out_traces(Volume &v, const std::vector<Head> &heads, int interval,
                                const std::string &where) {
  const int ntr = int(heads.size());
  for (const auto &h : heads) {
    v.inlines.push_back(h.il);
    v.crosslines.push_back(h.xl);
  }
  for (auto *lines : {&v.inlines, &v.crosslines}) {
    std::sort(lines->begin(), lines->end());
    lines->erase(std::unique(lines->begin(), lines->end()), lines->end());
  }
  const int nil = int(v.inlines.size()), nxl = int(v.crosslines.size());
  auto regular_steps = [&](const std::vector<int> &lines, const char *what, const char *bytes) {
    for (std::size_t q = 2; q < lines.size(); ++q)
      if (lines[q] - lines[q - 1] != lines[1] - lines[0])
        throw InputError(fmt::format("{} has an irregular geometry: {} numbers (bytes {}) {} and "
                                     "{} after a step of {}; allowed: {} numbers at a constant "
                                     "step",
                                     where, what, bytes, lines[q - 1], lines[q],
                                     lines[1] - lines[0], what));
  };
  regular_steps(v.inlines, "inline", "189-192");
  regular_steps(v.crosslines, "crossline", "193-196");
  if (std::size_t(nil) * nxl != std::size_t(ntr))
    throw InputError(fmt::format("{} has an irregular geometry: {} traces for {} inlines x {} "
                                 "crosslines ({} inlines {}, crosslines {}); allowed: one trace "
                                 "per inline and crossline pair",
                                 where, ntr, nil, nxl, nil * nxl, field_of(v.inlines),
                                 field_of(v.crosslines)));
  // Trace of each (inline, crossline) cell; each exactly once.
  auto index_of = [](const std::vector<int> &lines, int n) {
    return int(std::lower_bound(lines.begin(), lines.end(), n) - lines.begin());
  };
  std::vector<int> trace_at(std::size_t(nil) * nxl, -1);
  for (int t = 0; t < ntr; ++t) {
    const std::size_t c =
        std::size_t(index_of(v.inlines, heads[t].il)) * nxl + index_of(v.crosslines, heads[t].xl);
    if (trace_at[c] >= 0)
      throw InputError(fmt::format("{} has an irregular geometry: trace {} repeats inline {}, "
                                   "crossline {} of trace {}; allowed: one trace per inline and "
                                   "crossline pair",
                                   where, t, heads[t].il, heads[t].xl, trace_at[c]));
    trace_at[c] = t;
  }
  auto distance = [&](int t0, int t1) {
    return std::hypot(heads[t1].x - heads[t0].x, heads[t1].y - heads[t0].y);
  };
  if (nil > 1)
    v.spacing[0] = distance(trace_at[0], trace_at[nxl]);
  if (nxl > 1)
    v.spacing[1] = distance(trace_at[0], trace_at[1]);
  v.spacing[2] = interval > 0 ? interval * 1e-3 : 0.0;
  return trace_at;
}

Volume read_volume(const std::string &key, const std::string &path, bool positive) {
  const std::string where = fmt::format("{}: '{}'", key, path);
  const std::string expect = "allowed: a SEG-Y rev 0/1 file (big-endian, 3600-byte headers, "
                             "4-byte IBM or IEEE float samples)";
  std::error_code ec;
  const auto size = std::filesystem::file_size(path, ec);
  if (ec || size < SEGY_TEXT_HEADER_SIZE + SEGY_BINARY_HEADER_SIZE + SEGY_TRACE_HEADER_SIZE)
    throw InputError(fmt::format("{} is not SEG-Y: {} bytes, shorter than the 3600-byte headers "
                                 "and one trace header; {}",
                                 where, ec ? 0 : size, expect));
  std::unique_ptr<segy_file, Closer> fp(segy_open(path.c_str(), "rb"));
  if (!fp)
    throw InputError(where + " cannot be opened; allowed: a readable SEG-Y file");
  char bin[SEGY_BINARY_HEADER_SIZE];
  if (segy_binheader(fp.get(), bin) != SEGY_OK)
    throw InputError(where + " is not SEG-Y: its binary header cannot be read; " + expect);
  const int format = segy_format(bin);
  const int ns = segy_samples(bin);
  if (!format_name(format))
    throw InputError(fmt::format("{} is not SEG-Y: the binary header's sample format code "
                                 "(bytes 3225-3226) is {}, no SEG-Y format; {}",
                                 where, format, expect));
  if (format != SEGY_IBM_FLOAT_4_BYTE && format != SEGY_IEEE_FLOAT_4_BYTE)
    throw InputError(fmt::format("{}: sample format {} ({}) is not read by dlm; allowed: format 1 "
                                 "(4-byte IBM float) or 5 (4-byte IEEE float)",
                                 where, format, format_name(format)));
  if (ns <= 0)
    throw InputError(fmt::format("{} is not SEG-Y: the binary header gives {} samples per trace "
                                 "(bytes 3221-3222); {}",
                                 where, ns, expect));
  const long trace0 = segy_trace0(bin);
  const int bsize = segy_trsize(format, ns);
  int ntr = 0;
  const int err = segy_traces(fp.get(), &ntr, trace0, bsize);
  if (err != SEGY_OK || ntr <= 0)
    throw InputError(fmt::format(
        "{} is not SEG-Y, or its traces are not all {} samples long: {} bytes after the {}-byte "
        "headers are not a whole number of {}-byte traces; allowed: traces of the binary "
        "header's sample count",
        where, ns, size - std::min<std::uintmax_t>(size, trace0), trace0,
        bsize + SEGY_TRACE_HEADER_SIZE));
  segy_set_format(fp.get(), format);

  int interval = 0;
  const std::vector<Head> heads =
      read_heads(fp.get(), bin, ntr, ns, trace0, bsize, where, expect, interval);
  Volume v;
  v.samples = ns;
  const std::vector<int> trace_at = lay_out_traces(v, heads, interval, where);
  const int nil = int(v.inlines.size()), nxl = int(v.crosslines.size());

  // Samples, checked: finite and > 0 (velocities and densities).
  v.values.resize(std::size_t(ntr) * ns);
  std::vector<float> buf(ns);
  for (int il = 0; il < nil; ++il)
    for (int xl = 0; xl < nxl; ++xl) {
      const int t = trace_at[std::size_t(il) * nxl + xl];
      if (segy_readtrace(fp.get(), t, buf.data(), trace0, bsize) != SEGY_OK)
        throw InputError(fmt::format("{}: trace {} cannot be read; {}", where, t, expect));
      segy_to_native(format, ns, buf.data());
      for (int s = 0; s < ns; ++s) {
        const double x = buf[s];
        if (!std::isfinite(x) || (positive && x <= 0))
          throw InputError(fmt::format("{}: trace {} (inline {}, crossline {}) sample {} = {}; "
                                       "allowed: finite{}",
                                       where, t, v.inlines[il], v.crosslines[xl], s, x,
                                       positive ? " and > 0" : ""));
        v.values[(std::size_t(il) * nxl + xl) * ns + s] = x;
      }
    }
  return v;
}

int axis_index(const std::string &name) {
  return name == "inline" ? 0 : name == "crossline" ? 1 : 2;
}

} // namespace

GridModel read_segy_model(const std::vector<std::pair<std::string, std::string>> &files,
                          const std::array<std::string, 3> &axes,
                          const std::array<double, 3> &spacing, const std::array<double, 3> &origin,
                          const std::vector<std::string> &any_sign) {
  GridModel gm;
  gm.origin = origin;
  const Volume *first = nullptr;
  std::string first_key;
  std::vector<Volume> volumes;
  volumes.reserve(files.size());
  static const char *axis_names[3] = {"inline", "crossline", "sample"};
  for (const auto &[name, path] : files) {
    const std::string key = "model." + name;
    volumes.push_back(read_volume(
        key, path, std::find(any_sign.begin(), any_sign.end(), name) == any_sign.end()));
    const Volume &v = volumes.back();
    if (!first) {
      first = &v;
      first_key = key;
      // SEG-Y axis a -> model axis c.
      const std::array<std::size_t, 3> len{v.inlines.size(), v.crosslines.size(),
                                           std::size_t(v.samples)};
      for (int c = 0; c < 3; ++c) {
        const int a = axis_index(axes[c]);
        gm.n[c] = len[a];
        gm.spacing[c] = spacing[c] > 0 ? spacing[c] : v.spacing[a];
        if (!(gm.spacing[c] > 0) && gm.n[c] > 1)
          throw InputError(fmt::format(
              "{}: '{}' gives no {} spacing ({}); allowed: model.spacing[{}] > 0 (m) for {}, "
              "which is the SEG-Y {} axis (model.axes)",
              key, path, axis_names[a],
              a == 2 ? "the sample interval, bytes 3217-3218 and 115-116, is 0"
                     : "the CDP coordinates, bytes 181-188, do not change along it",
              c, "xyz"[c], axis_names[a]));
        if (!(gm.spacing[c] > 0))
          gm.spacing[c] = 1.0; // a single point: any spacing
      }
    } else if (v.inlines != first->inlines || v.crosslines != first->crosslines ||
               v.samples != first->samples) {
      throw InputError(fmt::format(
          "{}: '{}' has inlines {}, crosslines {}, {} samples; allowed: the geometry of {} "
          "(inlines {}, crosslines {}, {} samples)",
          key, path, field_of(v.inlines), field_of(v.crosslines), v.samples, first_key,
          field_of(first->inlines), field_of(first->crosslines), first->samples));
    }
  }
  // [inline][crossline][sample] -> [x][y][z].
  const std::size_t nxl = first->crosslines.size(), ns = std::size_t(first->samples);
  const int ax[3] = {axis_index(axes[0]), axis_index(axes[1]), axis_index(axes[2])};
  for (std::size_t q = 0; q < files.size(); ++q) {
    const Volume &v = volumes[q];
    std::vector<double> out(gm.n[0] * gm.n[1] * gm.n[2]);
    for (std::size_t i = 0; i < gm.n[0]; ++i)
      for (std::size_t j = 0; j < gm.n[1]; ++j)
        for (std::size_t k = 0; k < gm.n[2]; ++k) {
          std::size_t s[3];
          s[ax[0]] = i;
          s[ax[1]] = j;
          s[ax[2]] = k;
          out[(i * gm.n[1] + j) * gm.n[2] + k] = v.values[(s[0] * nxl + s[1]) * ns + s[2]];
        }
    gm.fields[files[q].first] = std::move(out);
  }
  return gm;
}

GridModel read_scene_model(const ModelSpec &ms, const std::vector<std::string> &names,
                           const std::vector<std::string> &any_sign,
                           const std::vector<std::string> &optional) {
  if (ms.format != "segy")
    return read_model(ms.path, names, any_sign, optional);
  std::vector<std::pair<std::string, std::string>> files;
  for (const auto &n : names)
    files.emplace_back(n, ms.files.at(n));
  for (const auto &n : optional)
    if (ms.files.count(n))
      files.emplace_back(n, ms.files.at(n));
  return read_segy_model(files, ms.axes, ms.spacing, ms.origin, any_sign);
}

std::string model_description(const ModelSpec &ms) {
  if (ms.format != "segy")
    return ms.path;
  std::vector<std::string> parts;
  for (const auto &[q, p] : ms.files)
    parts.push_back(q + " = " + p);
  return fmt::format("SEG-Y ({})", fmt::join(parts, ", "));
}

} // namespace dlm
