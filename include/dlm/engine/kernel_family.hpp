// Which kernel family runs the lattice (scene key lattice.kernel, dlm_bench
// --kernel). No Kokkos here: the scene reads it too.
//   portable: one thread per site (engine/spring_gather.hpp, engine/stencil.hpp),
//             on any execution space; what a GPU runs.
//   host:     the row kernels (engine/spring_rows.hpp, engine/stencil_rows.hpp),
//             host execution spaces only.
//   auto:     host on host spaces, portable elsewhere.
#pragma once

#include <stdexcept>
#include <string>

namespace dlm {

enum class KernelFamily { Auto, Portable, Host };

inline const char *to_string(KernelFamily f) {
  switch (f) {
  case KernelFamily::Auto:
    return "auto";
  case KernelFamily::Portable:
    return "portable";
  case KernelFamily::Host:
    return "host";
  }
  return "?";
}

// Throws std::invalid_argument naming `who`, the value and the choices.
inline KernelFamily parse_kernel_family(const std::string &s, const char *who) {
  if (s == "auto")
    return KernelFamily::Auto;
  if (s == "portable")
    return KernelFamily::Portable;
  if (s == "host")
    return KernelFamily::Host;
  throw std::invalid_argument(std::string(who) + ": \"" + s +
                              "\"; allowed: \"auto\", \"portable\", \"host\"");
}

} // namespace dlm
