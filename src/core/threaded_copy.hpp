// A copy of a large array by the calling team's threads (OpenMP), for the passes of a step
// that would otherwise leave a thread idle.
#pragma once

#include <cstddef>
#include <vector>

namespace millsim {

// to = from (resized), each thread copying its own block.
inline void copy_threaded(const std::vector<double>& from, std::vector<double>& to) {
  to.resize(from.size());
  const auto n = static_cast<std::ptrdiff_t>(from.size());
  const double* in = from.data();
  double* out = to.data();
#pragma omp parallel for schedule(static)
  for (std::ptrdiff_t i = 0; i < n; ++i) out[i] = in[i];
}

}  // namespace millsim
