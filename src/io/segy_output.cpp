// Receiver traces as a SEG-Y shot gather, written with segyio's C API.
// Layout and header fields: include/dlm/io/segy.hpp and README.md ("SEG-Y
// shot gathers").
#include "dlm/io/segy.hpp"

#include "dlm/core/input_error.hpp"
#include "dlm/io/disk_space.hpp"

#include <segyio/segy.h>

#include <fmt/format.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <stdexcept>

namespace dlm {

namespace {

// A failed write: an OutputError naming the file, the bytes and the free
// space (io/disk_space.hpp).
[[noreturn]] void segy_fail(const std::string &what, const std::string &file, int code,
                            double bytes = 0) {
  throw OutputError(
      write_failure(file, fmt::format("SEG-Y {}, segyio error {}", what, code), bytes, errno));
}

// The SEG-Y coordinate scalar (bytes 69-70, 71-72) that keeps the most
// decimals of the largest value: -1000 stores millimetres, down to 1 (whole
// metres) when the coordinates are too large for a 4-byte integer otherwise.
int coordinate_scalar(double max_abs) {
  for (int k : {1000, 100, 10})
    if (max_abs * k < 2.0e9)
      return -k;
  return 1;
}

int32_t scaled(double v, int scalar) {
  const double s = scalar < 0 ? -scalar : 1.0 / scalar;
  return int32_t(std::lround(v * s));
}

// Trace identification codes of SEG-Y rev 1 (bytes 29-30): 14 in-line, 13
// cross-line, 12 vertical component; dlm's x, y, z (z is depth, down).
constexpr int kComponentCode[3] = {14, 13, 12};

} // namespace

int segy_interval_us(double interval_s, int samples, const std::string &key) {
  const double us = interval_s * 1e6;
  if (!(us >= 0.5 && us < 65535.5))
    throw InputError(fmt::format("{}: the recording step {:.6g} s is {:.6g} us; allowed: 1 .. "
                                 "65535 us, SEG-Y's 2-byte sample interval (change "
                                 "output.receiver_every or time.dt)",
                                 key, interval_s, us));
  if (samples < 1 || samples > 65535)
    throw InputError(fmt::format("{}: {} samples per trace; allowed: 1 .. 65535, SEG-Y's 2-byte "
                                 "sample count (change output.receiver_every or time.duration)",
                                 key, samples));
  return int(std::lround(us));
}

void write_segy_gather(const std::string &path, const ShotGather &g) {
  const int nr = int(g.names.size()), ns = g.samples;
  if (g.positions.size() != std::size_t(3) * nr ||
      g.traces.size() != std::size_t(3) * nr * std::size_t(ns))
    throw std::invalid_argument("write_segy_gather: positions or traces of the wrong size");
  const int dt_us = segy_interval_us(g.interval_s, ns, "output.segy");

  double max_abs = 0, max_depth = 0;
  for (int c = 0; c < 2; ++c)
    max_abs = std::max(max_abs, std::abs(g.source[c]));
  max_depth = std::abs(g.source[2]);
  for (int r = 0; r < nr; ++r) {
    max_abs = std::max({max_abs, std::abs(g.positions[3 * r]), std::abs(g.positions[3 * r + 1])});
    max_depth = std::max(max_depth, std::abs(g.positions[3 * r + 2]));
  }
  const int xy_scalar = coordinate_scalar(max_abs), z_scalar = coordinate_scalar(max_depth);

  const std::string partial = path + ".partial";
  segy_file *fp = segy_open(partial.c_str(), "w+b");
  if (!fp)
    throw OutputError(write_failure(partial, "creating the SEG-Y file", 0, errno));
  try {
    int err = segy_set_format(fp, SEGY_IEEE_FLOAT_4_BYTE);
    if (err != SEGY_OK)
      segy_fail("segy_set_format", partial, err);

    // Textual header: 40 cards of 80 characters; segyio stores it as EBCDIC.
    std::string text(SEGY_TEXT_HEADER_SIZE, ' ');
    const std::vector<std::string> cards = {
        "dlm shot gather (dynamic lattice method, elastic waves)",
        fmt::format("{} receivers x 3 components = {} traces, {} samples of {} us", nr, 3 * nr, ns,
                    dt_us),
        fmt::format("samples: {} as IEEE float32; t = 0 at the first sample", g.units),
        "trace order: receiver by receiver, components x, y, z (ids 14, 13, 12)",
        "ensemble (21) = receiver number from 1; number in ensemble (25) = 1 x, 2 y, 3 z",
        "coordinates in m: source x/y 73/77, group x/y 81/85, scalar 71",
        "depth (z down, m): source depth 49, group elevation 41 = -z, scalar 69",
        "offset (37): horizontal source-receiver distance, whole m",
    };
    for (std::size_t q = 0; q < cards.size() && q < 39; ++q) {
      std::string card = fmt::format("C{:2d} {}", q + 1, cards[q]);
      card.resize(80, ' ');
      text.replace(q * 80, 80, card);
    }
    text.replace(39 * 80, 80, std::string("C40 END TEXTUAL HEADER").append(58, ' '));
    err = segy_write_textheader(fp, 0, text.c_str());
    if (err != SEGY_OK)
      segy_fail("segy_write_textheader", partial, err);

    char bin[SEGY_BINARY_HEADER_SIZE] = {};
    const std::pair<int, int> bfields[] = {
        {SEGY_BIN_JOB_ID, 1},
        {SEGY_BIN_LINE_NUMBER, 1},
        {SEGY_BIN_REEL_NUMBER, 1},
        {SEGY_BIN_TRACES, std::min(3 * nr, 32767)},
        {SEGY_BIN_INTERVAL, dt_us},
        {SEGY_BIN_SAMPLES, ns},
        {SEGY_BIN_FORMAT, SEGY_IEEE_FLOAT_4_BYTE},
        {SEGY_BIN_ENSEMBLE_FOLD, 3},
        {SEGY_BIN_SORTING_CODE, 1},       // as recorded
        {SEGY_BIN_MEASUREMENT_SYSTEM, 1}, // metres
        {SEGY_BIN_SEGY_REVISION, 0x0100}, // rev 1.0
        {SEGY_BIN_TRACE_FLAG, 1},         // every trace has `ns` samples
        {SEGY_BIN_EXT_HEADERS, 0},
    };
    for (auto [field, value] : bfields)
      if ((err = segy_set_bfield(bin, field, value)) != SEGY_OK)
        segy_fail(fmt::format("segy_set_bfield({})", field), partial, err);
    if ((err = segy_write_binheader(fp, bin)) != SEGY_OK)
      segy_fail("segy_write_binheader", partial, err);

    const long trace0 = segy_trace0(bin);
    const int trace_bsize = segy_trsize(SEGY_IEEE_FLOAT_4_BYTE, ns);
    std::vector<float> samples(ns);
    for (int r = 0; r < nr; ++r) {
      const double *p = &g.positions[3 * r];
      const double offset = std::hypot(p[0] - g.source[0], p[1] - g.source[1]);
      for (int c = 0; c < 3; ++c) {
        const int t = 3 * r + c;
        char th[SEGY_TRACE_HEADER_SIZE] = {};
        const std::pair<int, int32_t> tfields[] = {
            {SEGY_TR_SEQ_LINE, t + 1},
            {SEGY_TR_SEQ_FILE, t + 1},
            {SEGY_TR_FIELD_RECORD, 1},
            {SEGY_TR_NUMBER_ORIG_FIELD, t + 1},
            {SEGY_TR_ENERGY_SOURCE_POINT, 1},
            {SEGY_TR_ENSEMBLE, r + 1},
            {SEGY_TR_NUM_IN_ENSEMBLE, c + 1},
            {SEGY_TR_TRACE_ID, kComponentCode[c]},
            {SEGY_TR_DATA_USE, 1}, // production
            {SEGY_TR_OFFSET, int32_t(std::lround(offset))},
            {SEGY_TR_RECV_GROUP_ELEV, scaled(-p[2], z_scalar)},
            {SEGY_TR_SOURCE_DEPTH, scaled(g.source[2], z_scalar)},
            {SEGY_TR_ELEV_SCALAR, z_scalar},
            {SEGY_TR_SOURCE_GROUP_SCALAR, xy_scalar},
            {SEGY_TR_SOURCE_X, scaled(g.source[0], xy_scalar)},
            {SEGY_TR_SOURCE_Y, scaled(g.source[1], xy_scalar)},
            {SEGY_TR_GROUP_X, scaled(p[0], xy_scalar)},
            {SEGY_TR_GROUP_Y, scaled(p[1], xy_scalar)},
            {SEGY_TR_COORD_UNITS, 1}, // length (m)
            {SEGY_TR_SAMPLE_COUNT, ns},
            {SEGY_TR_SAMPLE_INTER, dt_us},
        };
        for (auto [field, value] : tfields)
          if ((err = segy_set_field(th, field, value)) != SEGY_OK)
            segy_fail(fmt::format("segy_set_field({})", field), partial, err);
        if ((err = segy_write_traceheader(fp, t, th, trace0, trace_bsize)) != SEGY_OK)
          segy_fail("segy_write_traceheader", partial, err);
        for (int q = 0; q < ns; ++q)
          samples[q] = float(g.traces[std::size_t(t) * ns + q]);
        // To the file's big-endian IEEE representation.
        if ((err = segy_from_native(SEGY_IEEE_FLOAT_4_BYTE, ns, samples.data())) != SEGY_OK)
          segy_fail("segy_from_native", partial, err);
        if ((err = segy_writetrace(fp, t, samples.data(), trace0, trace_bsize)) != SEGY_OK)
          segy_fail("segy_writetrace", partial, err);
      }
    }
    if ((err = segy_flush(fp, false)) != SEGY_OK)
      segy_fail("segy_flush", partial, err);
  } catch (...) {
    segy_close(fp);
    throw;
  }
  errno = 0;
  if (segy_close(fp) != SEGY_OK)
    throw OutputError(write_failure(partial, "closing the SEG-Y file", 0, errno));
  std::error_code ec;
  std::filesystem::rename(partial, path, ec);
  if (ec)
    throw OutputError("SEG-Y output: cannot rename '" + partial + "' to '" + path + "' (" +
                      ec.message() + ")");
}

} // namespace dlm
