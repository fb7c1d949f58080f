// The projection's variable-coefficient Poisson equation on the FluidGrid's cells,
//
//   sum over the six faces f of cell c:  coefficient_f (x_neighbour - x_c) = rhs_c,
//
// where coefficient_f >= 0 is the conductance of face f (aperture dt / rho_face for the
// projection; 0 closes the face). Negated, the matrix is symmetric positive semi-definite and
// each connected region of open cells has the constants as null space, so solve() makes the
// rhs compatible region by region and fixes each region's gauge by pinning one cell to 0
// (symmetric Dirichlet elimination), which leaves a symmetric positive definite system.
//
// That system is solved with conjugate gradients preconditioned by one V-cycle of PFMG, the
// semicoarsening multigrid of hypre's structured-grid interface: CG because the system is SPD,
// PFMG because it builds its coarse operators from the matrix itself, so they follow the
// coefficient jumps, and the iteration count stays flat (measured: 14-16 from 16^3 to 128^3,
// 17-20 with a 1000:1 jump, 16 on the seed-mill cylinder with a free surface).
// R. D. Falgout & U. M. Yang 2002, "hypre: a library of high performance preconditioners",
// LNCS 2331, 632-641, doi:10.1007/3-540-47789-6_66; S. F. Ashby & R. D. Falgout 1996,
// "A parallel multigrid preconditioned conjugate gradient algorithm for groundwater flow
// simulations", Nucl. Sci. Eng. 124, 145-159, doi:10.13182/NSE96-A24230.
#pragma once

#include <cstddef>
#include <memory>
#include <vector>

#include "cfd/fluid_grid.hpp"
#include "cfd/multigrid_poisson.hpp"

namespace millsim {

// hypre needs MPI; a millsim run is one process started without mpirun (an MPI singleton).
// Loads the hypre plug-in (cfd/hypre_backend.hpp), calls MPI_Init unless MPI is already
// initialised, then HYPRE_Init, and registers their finalisation at exit (MPI_Finalize only if
// MPI was initialised here). Safe to call often. Only the hypre path needs it: a solver of
// that method calls it itself; a driver calls it first only to start MPI before OpenMP's
// threads.
void ensure_mpi_initialized();

class PressureSolver {
 public:
  // hypre: PCG + PFMG (below). multigrid: CG + the geometric multigrid of
  // multigrid_poisson.hpp, threaded with OpenMP (docs/performance.md compares the two).
  enum class Method { hypre, multigrid };

  struct Options {
    Method method = Method::hypre;
    double tolerance = 1e-10;  // PCG stops at ||r||_2 <= tolerance ||b||_2
    int max_iterations = 200;
    // hypre: keep PFMG's set-up (its coarse operators) while the coefficients change, and set
    // it up again only when PCG needs more than this many iterations above the count of the
    // first solve after the last set-up; < 0: a fresh set-up for every set_coefficients.
    int reuse_setup_slack = -1;
    // multigrid: red-black sweeps before and after the coarse correction (each way). Seed mill
    // at t = 2 s to 1e-7: 1, 2, 3 sweeps took 14, 6, 4.3 CG iterations and 1.68, 1.00, 0.92
    // times the instructions of 2.
    int multigrid_sweeps = 3;
    // PFMG, as measured fastest on the 64^3 box and the seed-mill cylinder. relax_type:
    // 0 Jacobi (did not converge), 1 weighted Jacobi, 2 symmetric red-black Gauss-Seidel; 3
    // (non-symmetric red-black) would break the symmetry PCG needs and is refused. rap_type:
    // 0 Galerkin, 1 non-Galerkin 7-point; hypre uses 1 whenever relax_type is 2.
    int relax_type = 2;
    int rap_type = 1;
    int pre_relaxations = 2;  // 2/2 vs 1/1: 11 vs 16 iterations, about 5 % faster
    int post_relaxations = 2;
    int skip_relax = 0;  // 1 skips relaxation on some levels (meant for isotropic problems)
  };

  struct Stats {
    int iterations = 0;
    double relative_residual = 0.0;  // ||b - A x||_2 / ||b||_2 of the pinned system
    // Largest, over connected regions, of the rhs part removed as incompatible (the region's
    // mean times the indicator of the region), in 2-norm relative to ||rhs||_2 on active
    // cells; between 0 and 1.
    double incompatibility = 0.0;
    double setup_seconds = 0.0;  // the last set_coefficients (matrix and PFMG setup)
    double solve_seconds = 0.0;
  };

  PressureSolver(const FluidGrid& grid, Options options);
  ~PressureSolver();
  PressureSolver(const PressureSolver&) = delete;
  PressureSolver& operator=(const PressureSolver&) = delete;

  // Builds the matrix and runs the PFMG setup; repeat whenever the coefficients change.
  // Faces on the outer boundary of the box count as closed whatever their value.
  // Throws std::invalid_argument for a wrong size or a negative or non-finite coefficient.
  void set_coefficients(const FaceField& coefficient);

  // x: initial guess in (or empty for zero), solution out, 0 on inactive cells and on each
  // region's pinned cell. Throws std::runtime_error if PCG does not reach the tolerance.
  Stats solve(const std::vector<double>& rhs, std::vector<double>& x);

  int active_cells() const;  // cells with at least one open face
  int components() const;    // connected regions of active cells
  // Times the connected regions were labelled (only when the pattern of open faces changes)
  // and times the preconditioner was set up.
  int labellings() const { return labellings_; }
  int setups() const { return setups_; }
  // Times the solver fell back to the robust preconditioner options (see solve()).
  int fallbacks() const { return fallbacks_; }
  // The robust options from the start (a restart of a run whose solver had fallen back).
  void use_robust_options();

 private:
  struct Hypre;
  FluidGrid grid_;
  Options options_;
  std::unique_ptr<Hypre> hypre_;
  std::unique_ptr<MultigridPoisson> multigrid_;
  int labellings_ = 0, setups_ = 0;
  int iterations_after_setup_ = -1;       // PCG iterations of the first solve after a set-up
  bool setup_stale_ = false;              // the matrix changed since PFMG's set-up
  std::vector<int> component_;            // per cell: region index, -1 if inactive
  std::vector<std::size_t> pinned_cell_;  // per region
  std::vector<std::size_t> component_size_;
  int active_cells_ = 0;
  double setup_seconds_ = 0.0;
  bool has_coefficients_ = false;
  int fallbacks_ = 0;
  void build_solvers();  // PFMG and PCG for the assembled matrix
};

}  // namespace millsim
