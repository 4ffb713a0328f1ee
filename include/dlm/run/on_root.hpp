// Work that rank 0 alone does (it writes every output), with its errors
// raised on every rank.
#pragma once

#include "dlm/core/medium.hpp"
#include "dlm/io/disk_space.hpp"
#include "dlm/parallel/ranks.hpp"

#include <stdexcept>
#include <string>

namespace dlm {

// Runs f on rank 0 alone (`root`); what it throws is thrown on every rank,
// so none is left waiting in the collective that follows (collective). An
// output that cannot be written stays an OutputError, a refusal an
// InputError.
template <class F> void on_root(bool root, F &&f) {
  std::string error;
  if (root) {
    try {
      f();
    } catch (const OutputError &e) {
      error = std::string("O") + e.what();
    } catch (const InputError &e) {
      error = std::string("I") + e.what();
    } catch (const std::exception &e) {
      error = std::string("E") + e.what();
    }
  }
  error = first_message(error);
  if (error.empty())
    return;
  if (error[0] == 'O')
    throw OutputError(error.substr(1));
  if (error[0] == 'I')
    throw InputError(error.substr(1));
  throw std::runtime_error(error.substr(1));
}

} // namespace dlm
