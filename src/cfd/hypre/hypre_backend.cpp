// The hypre plug-in (libmillsim_hypre.so): hypre's structured-grid PCG + PFMG and the MPI it
// needs, behind HypreBackend (cfd/hypre_backend.hpp). Loaded by cfd/pressure_solver.cpp.

// Open MPI's mpi.h pulls in the C++ bindings (libmpi_cxx) unless told not to; millsim links
// only the C library.
#define OMPI_SKIP_MPICXX 1
#define MPICH_SKIP_MPICXX 1
#include "cfd/hypre_backend.hpp"

#include <HYPRE_struct_ls.h>
#include <HYPRE_utilities.h>
#include <mpi.h>

#include <array>
#include <cstdlib>
#include <stdexcept>
#include <string>

#if defined(__SANITIZE_ADDRESS__)
#define MILLSIM_LEAK_SANITIZER 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define MILLSIM_LEAK_SANITIZER 1
#endif
#endif
#ifdef MILLSIM_LEAK_SANITIZER
#include <sanitizer/lsan_interface.h>
#endif

namespace millsim {
namespace {

// Open MPI allocates during MPI_Init memory that it never frees, and unloads the plug-ins
// that own it at MPI_Finalize (about 120 kB in 3400 blocks, unattributable), so
// LeakSanitizer would fail every sanitizer run. Allocations made while MPI starts or stops
// are not counted as leaks; all others still are.
class LeakCheckPause {
 public:
  LeakCheckPause() {
#ifdef MILLSIM_LEAK_SANITIZER
    __lsan_disable();
#endif
  }
  ~LeakCheckPause() {
#ifdef MILLSIM_LEAK_SANITIZER
    __lsan_enable();
#endif
  }
  LeakCheckPause(const LeakCheckPause&) = delete;
  LeakCheckPause& operator=(const LeakCheckPause&) = delete;
};

bool mpi_initialised_here = false;

// MPI_Finalize matters even for one process: without it Open MPI leaves a session directory
// in /tmp for every run.
void finalize_mpi_at_exit() {
  int finalised = 0;
  MPI_Finalized(&finalised);
  if (finalised) return;
  const LeakCheckPause pause;
  HYPRE_Finalize();
  if (mpi_initialised_here) MPI_Finalize();
}

constexpr std::array<int, 3> unit_offset(int d) {
  return {d == 0, d == 1, d == 2};
}

void check_hypre(HYPRE_Int error, const char* call) {
  if (error == 0) return;
  HYPRE_ClearAllErrors();
  throw std::runtime_error(std::string("PressureSolver: ") + call + " failed (hypre error " +
                           std::to_string(error) + ")");
}

class Backend final : public HypreBackend {
 public:
  Backend(int nx, int ny, int nz) {
    upper_[0] = nx - 1;
    upper_[1] = ny - 1;
    upper_[2] = nz - 1;
    HYPRE_StructGridCreate(MPI_COMM_WORLD, 3, &grid_);
    HYPRE_StructGridSetExtents(grid_, lower_, upper_);
    HYPRE_StructGridAssemble(grid_);

    HYPRE_StructStencilCreate(3, stencil_size, &stencil_);
    HYPRE_Int centre[3] = {0, 0, 0};
    HYPRE_StructStencilSetElement(stencil_, centre_entry, centre);
    for (int d = 0; d < 3; ++d) {
      const auto e = unit_offset(d);
      HYPRE_Int low[3] = {-e[0], -e[1], -e[2]};
      HYPRE_Int high[3] = {e[0], e[1], e[2]};
      HYPRE_StructStencilSetElement(stencil_, low_entry(d), low);
      HYPRE_StructStencilSetElement(stencil_, high_entry(d), high);
    }
    HYPRE_StructMatrixCreate(MPI_COMM_WORLD, grid_, stencil_, &matrix_);
    HYPRE_StructMatrixInitialize(matrix_);
    HYPRE_StructVectorCreate(MPI_COMM_WORLD, grid_, &rhs_);
    HYPRE_StructVectorInitialize(rhs_);
    HYPRE_StructVectorCreate(MPI_COMM_WORLD, grid_, &solution_);
    HYPRE_StructVectorInitialize(solution_);
  }

  ~Backend() override {
    // Objects that outlive MPI (a solver held in a static) are left to the process exit.
    int finalised = 0;
    MPI_Finalized(&finalised);
    if (finalised) return;
    destroy_solvers();
    if (solution_) HYPRE_StructVectorDestroy(solution_);
    if (rhs_) HYPRE_StructVectorDestroy(rhs_);
    if (matrix_) HYPRE_StructMatrixDestroy(matrix_);
    if (stencil_) HYPRE_StructStencilDestroy(stencil_);
    if (grid_) HYPRE_StructGridDestroy(grid_);
  }

  void set_matrix(const double* values) override {
    HYPRE_Int entries[stencil_size];
    for (int e = 0; e < stencil_size; ++e) entries[e] = e;
    check_hypre(HYPRE_StructMatrixSetBoxValues(matrix_, lower_, upper_, stencil_size, entries,
                                               const_cast<double*>(values)),
                "HYPRE_StructMatrixSetBoxValues");
    check_hypre(HYPRE_StructMatrixAssemble(matrix_), "HYPRE_StructMatrixAssemble");
  }

  void set_up(const HypreSolverSettings& s) override {
    destroy_solvers();
    HYPRE_StructPFMGCreate(MPI_COMM_WORLD, &pfmg_);
    HYPRE_StructPFMGSetMaxIter(pfmg_, 1);
    HYPRE_StructPFMGSetTol(pfmg_, 0.0);
    HYPRE_StructPFMGSetZeroGuess(pfmg_);
    HYPRE_StructPFMGSetRelaxType(pfmg_, s.relax_type);
    HYPRE_StructPFMGSetRAPType(pfmg_, s.rap_type);
    HYPRE_StructPFMGSetNumPreRelax(pfmg_, s.pre_relaxations);
    HYPRE_StructPFMGSetNumPostRelax(pfmg_, s.post_relaxations);
    HYPRE_StructPFMGSetSkipRelax(pfmg_, s.skip_relax);

    HYPRE_StructPCGCreate(MPI_COMM_WORLD, &pcg_);
    HYPRE_StructPCGSetTol(pcg_, s.tolerance);
    HYPRE_StructPCGSetMaxIter(pcg_, s.max_iterations);
    HYPRE_StructPCGSetTwoNorm(pcg_, 1);
    HYPRE_StructPCGSetRelChange(pcg_, 0);
    HYPRE_StructPCGSetLogging(pcg_, 1);
    HYPRE_StructPCGSetPrecond(pcg_, HYPRE_StructPFMGSolve, HYPRE_StructPFMGSetup, pfmg_);
    check_hypre(HYPRE_StructPCGSetup(pcg_, matrix_, rhs_, solution_), "HYPRE_StructPCGSetup");
  }

  bool has_solvers() const override { return pcg_ != nullptr; }

  HypreSolveResult solve(const double* rhs, const double* guess) override {
    HYPRE_StructVectorSetBoxValues(rhs_, lower_, upper_, const_cast<double*>(rhs));
    HYPRE_StructVectorAssemble(rhs_);
    HYPRE_StructVectorSetBoxValues(solution_, lower_, upper_, const_cast<double*>(guess));
    HYPRE_StructVectorAssemble(solution_);
    HypreSolveResult r;
    r.error = HYPRE_StructPCGSolve(pcg_, matrix_, rhs_, solution_);
    HYPRE_ClearAllErrors();  // non-convergence is judged from the residual
    HYPRE_Int iterations = 0;
    HYPRE_StructPCGGetNumIterations(pcg_, &iterations);
    r.iterations = iterations;
    HYPRE_StructPCGGetFinalRelativeResidualNorm(pcg_, &r.relative_residual);
    return r;
  }

  void solution(double* x) const override {
    HYPRE_StructVectorGetBoxValues(solution_, const_cast<HYPRE_Int*>(lower_),
                                   const_cast<HYPRE_Int*>(upper_), x);
  }

 private:
  void destroy_solvers() {
    if (pcg_) HYPRE_StructPCGDestroy(pcg_);
    if (pfmg_) HYPRE_StructPFMGDestroy(pfmg_);
    pcg_ = nullptr;
    pfmg_ = nullptr;
  }

  HYPRE_StructGrid grid_ = nullptr;
  HYPRE_StructStencil stencil_ = nullptr;
  HYPRE_StructMatrix matrix_ = nullptr;
  HYPRE_StructVector rhs_ = nullptr;
  HYPRE_StructVector solution_ = nullptr;
  HYPRE_StructSolver pcg_ = nullptr;
  HYPRE_StructSolver pfmg_ = nullptr;
  HYPRE_Int lower_[3] = {0, 0, 0};
  HYPRE_Int upper_[3] = {0, 0, 0};
};

}  // namespace
}  // namespace millsim

// hypre needs MPI; a millsim run is one process started without mpirun (an MPI singleton).
// Calls MPI_Init unless MPI is already initialised, then HYPRE_Init, and registers their
// finalisation at exit (MPI_Finalize only if MPI was initialised here). Safe to call often.
extern "C" void millsim_hypre_start() {
  using namespace millsim;
  static const bool ready = [] {
    const LeakCheckPause pause;
    int initialised = 0;
    MPI_Initialized(&initialised);
    if (!initialised) {
      MPI_Init(nullptr, nullptr);
      mpi_initialised_here = true;
    }
    HYPRE_Init();
    std::atexit(finalize_mpi_at_exit);
    return true;
  }();
  static_cast<void>(ready);
}

extern "C" millsim::HypreBackend* millsim_hypre_create(int nx, int ny, int nz) {
  millsim_hypre_start();
  return new millsim::Backend(nx, ny, nz);
}
