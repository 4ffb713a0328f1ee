// `[model] file`: a model on a regular grid from HDF5, datasets of shape
// [nx][ny][nz] and attributes origin[3], spacing[3] (m) on each dataset or on
// the file root.
#pragma once

#include <array>
#include <map>
#include <string>
#include <vector>

namespace dlm {

struct GridModel {
  std::array<unsigned long long, 3> n{0, 0, 0};
  std::array<double, 3> origin{0, 0, 0}, spacing{1, 1, 1};
  std::map<std::string, std::vector<double>> fields;

  // Trilinear interpolation of field f at x (m), clamped to the model's extent.
  double at(const std::string &f, const std::array<double, 3> &x) const;
};

// Reads the datasets `names` (and those of `optional` that the file has);
// InputError names the file, the dataset and the allowed shape or range of
// what is wrong: finite, and > 0 unless the name is in `any_sign`.
GridModel read_model(const std::string &path, const std::vector<std::string> &names,
                     const std::vector<std::string> &any_sign = {},
                     const std::vector<std::string> &optional = {});

struct ModelSpec;
// The scene's model: read_model for format = "hdf5", read_segy_model
// (dlm/io/segy.hpp) for "segy". Implemented in src/io/segy_model.cpp.
GridModel read_scene_model(const ModelSpec &ms, const std::vector<std::string> &names,
                           const std::vector<std::string> &any_sign = {},
                           const std::vector<std::string> &optional = {});
// The model's file(s), for summaries: "PATH" or "SEG-Y (rho = PATH, vp = PATH)".
std::string model_description(const ModelSpec &ms);

} // namespace dlm
