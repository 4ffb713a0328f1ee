// The error a bad input raises: scene files, model files, checkpoints, the
// command line. At the bottom of the layers (core/), so that every folder can
// throw it without including what the others hold.
#pragma once

#include <stdexcept>

namespace dlm {

// One clear message naming the field, the value and the allowed range.
class InputError : public std::runtime_error {
public:
  using std::runtime_error::runtime_error;
};

} // namespace dlm
