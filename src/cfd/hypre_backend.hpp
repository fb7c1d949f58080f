// The calls of the pressure solve into hypre and MPI, behind a small interface, built as the
// plug-in libmillsim_hypre.so (src/cfd/hypre/) and loaded when a solver first needs it. A run on
// the default multigrid pressure path never loads hypre and Open MPI, whose libraries alone
// were 4.4 MB of every run's resident memory (docs/performance.md, issue 12's memory target),
// and starts no MPI.
#pragma once

#include <memory>

namespace millsim {

// 7-point stencil: entry 0 is the cell itself, entries 1 + 2d and 2 + 2d the low and high
// neighbours along axis d.
inline constexpr int stencil_size = 7;
inline constexpr int centre_entry = 0;
constexpr int low_entry(int d) {
  return 1 + 2 * d;
}
constexpr int high_entry(int d) {
  return 2 + 2 * d;
}

// PCG preconditioned by one V-cycle of PFMG (pressure_solver.hpp describes the options).
struct HypreSolverSettings {
  double tolerance = 1e-10;
  int max_iterations = 200;
  int relax_type = 2, rap_type = 1, pre_relaxations = 2, post_relaxations = 2, skip_relax = 0;
};

struct HypreSolveResult {
  int error = 0;  // hypre's error code of the solve (0: none)
  int iterations = 0;
  double relative_residual = 0.0;
};

// One structured grid of nx x ny x nz cells with its matrix, vectors and solvers.
class HypreBackend {
 public:
  virtual ~HypreBackend() = default;
  // The matrix's rows, stencil_size values per cell, cells x fastest; throws on hypre's error.
  virtual void set_matrix(const double* values) = 0;
  // A fresh PFMG and PCG for the assembled matrix.
  virtual void set_up(const HypreSolverSettings& settings) = 0;
  virtual bool has_solvers() const = 0;
  // Solves from `guess`; the solution stays inside until solution() copies it out.
  virtual HypreSolveResult solve(const double* rhs, const double* guess) = 0;
  virtual void solution(double* x) const = 0;
};

// The plug-in's entry points, looked up by these names.
extern "C" {
using HypreStartFunction = void (*)();
using HypreCreateFunction = HypreBackend* (*)(int nx, int ny, int nz);
}
inline constexpr const char* hypre_start_symbol = "millsim_hypre_start";
inline constexpr const char* hypre_create_symbol = "millsim_hypre_create";

// Loads the plug-in (once; a one-line std::runtime_error naming the file if it cannot), starts
// MPI and hypre, and makes a backend for the grid.
std::unique_ptr<HypreBackend> make_hypre_backend(int nx, int ny, int nz);

}  // namespace millsim
