#include "dlm/io/model_file.hpp"

#include "dlm/core/input_error.hpp"
#include "dlm/io/hdf5_handle.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <type_traits>

namespace dlm {

static_assert(std::is_same<hsize_t, unsigned long long>::value,
              "GridModel::n holds HDF5 dimensions");

double GridModel::at(const std::string &f, const std::array<double, 3> &x) const {
  const auto &v = fields.at(f);
  hsize_t i0[3];
  double w[3];
  for (int c = 0; c < 3; ++c) {
    double q = (x[c] - origin[c]) / spacing[c];
    q = std::min(std::max(q, 0.0), double(n[c] - 1));
    i0[c] = std::min(hsize_t(q), n[c] > 1 ? n[c] - 2 : 0);
    w[c] = n[c] > 1 ? q - double(i0[c]) : 0.0;
  }
  double sum = 0;
  for (int corner = 0; corner < 8; ++corner) {
    hsize_t id[3];
    double wt = 1;
    for (int c = 0; c < 3; ++c) {
      const int b = (corner >> c) & 1;
      if (b && n[c] == 1) {
        wt = 0;
        break;
      }
      id[c] = i0[c] + b;
      wt *= b ? w[c] : 1 - w[c];
    }
    if (wt != 0)
      sum += wt * v[(id[0] * n[1] + id[1]) * n[2] + id[2]];
  }
  return sum;
}

GridModel read_model(const std::string &path, const std::vector<std::string> &names_required,
                     const std::vector<std::string> &any_sign,
                     const std::vector<std::string> &optional) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  const Hdf5Handle handle(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose);
  const hid_t file = handle.get();
  if (file < 0)
    throw InputError("model.file: '" + path +
                     "' is not an HDF5 file; allowed: HDF5 with datasets " +
                     "vp, rho (and vs) of shape [nx][ny][nz]");
  GridModel gm;
  auto read_attr = [&](hid_t obj, const char *name, std::array<double, 3> &out) {
    if (H5Aexists(obj, name) <= 0)
      return false;
    bool ok = false;
    {
      const Hdf5Handle at(H5Aopen(obj, name, H5P_DEFAULT), H5Aclose);
      const Hdf5Handle sp(H5Aget_space(at.get()), H5Sclose);
      const hssize_t count = H5Sget_simple_extent_npoints(sp.get());
      ok = count == 3 && H5Aread(at.get(), H5T_NATIVE_DOUBLE, out.data()) >= 0;
    }
    if (!ok)
      throw InputError("model.file: '" + path + "' attribute " + name +
                       " must hold 3 numbers (x, y, z)");
    return true;
  };
  read_attr(file, "origin", gm.origin);
  read_attr(file, "spacing", gm.spacing);
  std::vector<std::string> names = names_required;
  for (const auto &o : optional)
    if (H5Lexists(file, o.c_str(), H5P_DEFAULT) > 0)
      names.push_back(o);
  bool first = true;
  for (const auto &name : names) {
    if (H5Lexists(file, name.c_str(), H5P_DEFAULT) <= 0)
      throw InputError(
          "model.file: '" + path + "' has no dataset '" + name +
          "'; required datasets: " + fmt::format("{}", fmt::join(names_required, ", ")));
    Hdf5Handle ds(H5Dopen2(file, name.c_str(), H5P_DEFAULT), H5Dclose);
    std::array<hsize_t, 3> dims{0, 0, 0};
    int rank = 0;
    {
      const Hdf5Handle sp(H5Dget_space(ds.get()), H5Sclose);
      rank = H5Sget_simple_extent_ndims(sp.get());
      if (rank == 3)
        H5Sget_simple_extent_dims(sp.get(), dims.data(), nullptr);
    }
    if (rank != 3 || (!first && dims != gm.n))
      throw InputError(fmt::format(
          "model.file: '{}' dataset '{}' has rank {} shape [{}]; allowed: "
          "rank 3, [nx][ny][nz]{}",
          path, name, rank, fmt::join(dims, ", "),
          first ? "" : fmt::format(" = [{}] like the first dataset", fmt::join(gm.n, ", "))));
    gm.n = dims;
    first = false;
    read_attr(ds.get(), "origin", gm.origin);
    read_attr(ds.get(), "spacing", gm.spacing);
    std::vector<double> v(dims[0] * dims[1] * dims[2]);
    const herr_t rc = H5Dread(ds.get(), H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data());
    ds.reset();
    if (rc < 0)
      throw InputError("model.file: '" + path + "' dataset '" + name + "' is not numeric");
    const bool positive = std::find(any_sign.begin(), any_sign.end(), name) == any_sign.end();
    for (std::size_t q = 0; q < v.size(); ++q)
      if (!std::isfinite(v[q]) || (positive && v[q] <= 0)) {
        const hsize_t k = q % dims[2], j = (q / dims[2]) % dims[1], i = q / (dims[1] * dims[2]);
        throw InputError(fmt::format("model.file: '{}' dataset '{}' [{}][{}][{}] = {}; allowed: "
                                     "finite{}",
                                     path, name, i, j, k, v[q], positive ? " and > 0" : ""));
      }
    gm.fields[name] = std::move(v);
  }
  for (int c = 0; c < 3; ++c)
    if (!(gm.spacing[c] > 0))
      throw InputError(
          fmt::format("model.file: '{}' spacing[{}] = {}; allowed: > 0", path, c, gm.spacing[c]));
  return gm;
}

} // namespace dlm
