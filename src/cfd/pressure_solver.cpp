#include "cfd/pressure_solver.hpp"

#include <dlfcn.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>

#include "cfd/hypre_backend.hpp"

namespace millsim {

namespace {

constexpr std::array<int, 3> unit_offset(int d) {
  return {d == 0, d == 1, d == 2};
}

double seconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

// The directory of the running executable (an installed millsim keeps the plug-in beside it).
std::string executable_directory() {
  char path[4096];
  const ssize_t n = ::readlink("/proc/self/exe", path, sizeof path - 1);
  if (n <= 0) return ".";
  std::string p(path, static_cast<std::size_t>(n));
  const auto slash = p.rfind('/');
  return slash == std::string::npos ? "." : p.substr(0, slash);
}

struct HyprePlugin {
  HypreStartFunction start = nullptr;
  HypreCreateFunction create = nullptr;
};

// Loaded once, on first need, with its symbols global: Open MPI's own components, which it
// loads in turn, look up libmpi's symbols there.
const HyprePlugin& hypre_plugin() {
  static const HyprePlugin plugin = [] {
    const std::string beside = executable_directory() + "/libmillsim_hypre.so";
    void* handle = nullptr;
    std::string why;
    for (const std::string& path : {std::string(MILLSIM_HYPRE_PLUGIN), beside}) {
      handle = ::dlopen(path.c_str(), RTLD_NOW | RTLD_GLOBAL);
      if (handle) break;
      why = ::dlerror();
    }
    if (!handle)
      throw std::runtime_error("the hypre pressure solver (pressure.solver = \"hypre\") needs " +
                               std::string(MILLSIM_HYPRE_PLUGIN) + " or " + beside + ": " + why);
    HyprePlugin p;
    p.start = reinterpret_cast<HypreStartFunction>(::dlsym(handle, hypre_start_symbol));
    p.create = reinterpret_cast<HypreCreateFunction>(::dlsym(handle, hypre_create_symbol));
    if (!p.start || !p.create)
      throw std::runtime_error("the hypre plug-in lacks its entry points (a stale build?)");
    return p;
  }();
  return plugin;
}

}  // namespace

void ensure_mpi_initialized() {
  hypre_plugin().start();
}

std::unique_ptr<HypreBackend> make_hypre_backend(int nx, int ny, int nz) {
  return std::unique_ptr<HypreBackend>(hypre_plugin().create(nx, ny, nz));
}

struct PressureSolver::Hypre {
  std::unique_ptr<HypreBackend> backend;
  // Staging arrays kept between calls, because fresh memory costs page faults: on the
  // seed-mill grid the first set_coefficients takes 0.16 s, later ones 0.014 s.
  std::vector<double> matrix_values, rhs_values, solution_values;
  std::vector<std::size_t> parent;
  std::vector<std::uint8_t> pattern;  // open low faces per cell, 3 bits
};

PressureSolver::PressureSolver(const FluidGrid& grid, Options options)
    : grid_(grid), options_(options), hypre_(std::make_unique<Hypre>()) {
  if (grid.nx < 1 || grid.ny < 1 || grid.nz < 1)
    throw std::invalid_argument("PressureSolver: the grid has no cells");
  if (!(options.tolerance > 0.0) || options.max_iterations < 1)
    throw std::invalid_argument("PressureSolver: tolerance must be > 0 and max_iterations >= 1");
  if (options.relax_type < 0 || options.relax_type > 2)
    throw std::invalid_argument(
        "PressureSolver: relax_type must be 0, 1 or 2 (3 is not symmetric, PCG needs it to be)");
  if (options.rap_type < 0 || options.rap_type > 1)
    throw std::invalid_argument("PressureSolver: rap_type must be 0 or 1");
  if (options.pre_relaxations < 0 || options.post_relaxations < 0 ||
      options.pre_relaxations + options.post_relaxations == 0)
    throw std::invalid_argument("PressureSolver: PFMG needs at least one relaxation");
  if (options.method == Method::multigrid) {
    multigrid_ = std::make_unique<MultigridPoisson>(
        grid, MultigridPoisson::Options{.tolerance = options.tolerance,
                                        .max_iterations = options.max_iterations,
                                        .pre_sweeps = options.multigrid_sweeps,
                                        .post_sweeps = options.multigrid_sweeps});
    return;
  }
  const auto n = grid.cell_dims();
  hypre_->backend = make_hypre_backend(n[0], n[1], n[2]);
}

PressureSolver::~PressureSolver() = default;

int PressureSolver::active_cells() const {
  return multigrid_ ? multigrid_->active_cells() : active_cells_;
}
int PressureSolver::components() const {
  return multigrid_ ? multigrid_->components() : static_cast<int>(pinned_cell_.size());
}

void PressureSolver::set_coefficients(const FaceField& coefficient) {
  const auto start = std::chrono::steady_clock::now();
  for (int d = 0; d < 3; ++d) {
    if (coefficient[d].size() != grid_.face_count(d))
      throw std::invalid_argument("PressureSolver: coefficient[" + std::to_string(d) + "] has " +
                                  std::to_string(coefficient[d].size()) + " faces, the grid " +
                                  std::to_string(grid_.face_count(d)));
    // A branch-free pass first (it vectorises); the face is looked for only if one is bad.
    bool bad = false;
    for (const double c : coefficient[d])
      bad |= !(c >= 0.0 && c <= std::numeric_limits<double>::max());
    if (!bad) continue;
    for (std::size_t f = 0; f < coefficient[d].size(); ++f) {
      const double c = coefficient[d][f];
      if (!(c >= 0.0) || !std::isfinite(c))
        throw std::invalid_argument("PressureSolver: coefficient[" + std::to_string(d) + "][" +
                                    std::to_string(f) + "] = " + std::to_string(c) +
                                    " (must be finite and >= 0)");
    }
  }

  if (multigrid_) {
    multigrid_->set_coefficients(coefficient);
    labellings_ = multigrid_->labellings();
    setups_ = labellings_;
    has_coefficients_ = true;
    setup_seconds_ = seconds_since(start);
    return;
  }

  // Rows of the negated operator: diagonal sum_f g_f, off-diagonal -g_f. Faces on the outer
  // boundary are closed, which also keeps every stencil entry that would point outside the
  // box at zero, as PFMG needs (left non-zero, PCG+PFMG stalls).
  Hypre& h = *hypre_;
  const auto n = grid_.cell_dims();
  const std::size_t cells = grid_.cell_count();
  std::vector<double>& values = h.matrix_values;
  values.resize(cells * stencil_size);  // every entry is written below
  for (int k = 0; k < n[2]; ++k)
    for (int j = 0; j < n[1]; ++j)
      for (int i = 0; i < n[0]; ++i) {
        double* row = &values[grid_.cell(i, j, k) * stencil_size];
        const std::array<int, 3> index = {i, j, k};
        row[centre_entry] = 0.0;
        for (int d = 0; d < 3; ++d) {
          const auto e = unit_offset(d);
          const double low = index[d] > 0 ? coefficient[d][grid_.face(d, i, j, k)] : 0.0;
          const double high = index[d] < n[d] - 1
                                  ? coefficient[d][grid_.face(d, i + e[0], j + e[1], k + e[2])]
                                  : 0.0;
          row[centre_entry] += low + high;
          row[low_entry(d)] = -low;
          row[high_entry(d)] = -high;
        }
      }

  // Connected regions through open faces, by union-find in cell order (a sweep through
  // memory, unlike a breadth-first search); each region's root is its lowest cell, which is
  // the one pinned. Only when the pattern of open faces has changed (once per geometry).
  const std::ptrdiff_t row_stride = n[0], plane_stride = std::ptrdiff_t(n[0]) * n[1];
  const std::array<std::ptrdiff_t, stencil_size> offset = {
      0, -1, 1, -row_stride, row_stride, -plane_stride, plane_stride};
  auto neighbour = [&](std::size_t c, int entry) {
    return static_cast<std::size_t>(static_cast<std::ptrdiff_t>(c) + offset[entry]);
  };
  bool pattern_changed = h.pattern.size() != cells;
  h.pattern.resize(cells);
  for (std::size_t c = 0; c < cells; ++c) {
    std::uint8_t bits = 0;
    for (int d = 0; d < 3; ++d)
      bits |= static_cast<std::uint8_t>((values[c * stencil_size + low_entry(d)] != 0.0) << d);
    if (bits != h.pattern[c]) {
      h.pattern[c] = bits;
      pattern_changed = true;
    }
  }
  if (pattern_changed) {
    ++labellings_;
    std::vector<std::size_t>& parent = h.parent;
    parent.resize(cells);
    auto root = [&](std::size_t c) {
      while (parent[c] != c) c = parent[c] = parent[parent[c]];  // path halving
      return c;
    };
    for (std::size_t c = 0; c < cells; ++c) {
      parent[c] = c;
      for (int d = 0; d < 3; ++d) {
        if (values[c * stencil_size + low_entry(d)] == 0.0) continue;
        const std::size_t a = root(c), b = root(neighbour(c, low_entry(d)));
        parent[std::max(a, b)] = std::min(a, b);
      }
    }
    component_.assign(cells, -1);
    pinned_cell_.clear();
    component_size_.clear();
    active_cells_ = 0;
    for (std::size_t c = 0; c < cells; ++c) {
      if (!(values[c * stencil_size + centre_entry] > 0.0)) continue;
      const std::size_t r = root(c);
      if (r == c) {
        component_[c] = static_cast<int>(pinned_cell_.size());
        pinned_cell_.push_back(c);
        component_size_.push_back(0);
      } else {
        component_[c] = component_[r];
      }
      ++component_size_[component_[c]];
      ++active_cells_;
    }
  }

  // Inactive and pinned cells get identity rows, and the neighbours of a pinned cell drop
  // their coupling to it (their diagonal keeps it): Dirichlet elimination with x_pinned = 0,
  // which keeps the matrix symmetric for PCG.
  for (const std::size_t p : pinned_cell_) {
    double* row = &values[p * stencil_size];
    for (int d = 0; d < 3; ++d) {
      if (row[low_entry(d)] != 0.0)
        values[neighbour(p, low_entry(d)) * stencil_size + high_entry(d)] = 0.0;
      if (row[high_entry(d)] != 0.0)
        values[neighbour(p, high_entry(d)) * stencil_size + low_entry(d)] = 0.0;
    }
  }
  for (std::size_t c = 0; c < cells; ++c) {
    const int r = component_[c];
    if (r >= 0 && pinned_cell_[r] != c) continue;
    double* row = &values[c * stencil_size];
    std::fill(row, row + stencil_size, 0.0);
    row[centre_entry] = 1.0;
  }

  h.backend->set_matrix(values.data());

  // A fresh PFMG per matrix: its setup run again on the same object leaks the previous
  // hierarchy and starts from the grid spacings it estimated, then scaled, the first time
  // (measured on the seed-mill grid: 32 MB more per call, PCG iterations 16 -> 71 after four
  // changes). PCG itself could be set up again, but a new one costs nothing. With set-up reuse
  // the matrix's values change in place: PCG multiplies by the new matrix and PFMG smooths with
  // it on the finest level, its coarse operators those of the last set-up (a fixed symmetric
  // preconditioner, which keeps PCG exact; only its quality decays).
  if (options_.reuse_setup_slack < 0 || !h.backend->has_solvers() || pattern_changed) {
    build_solvers();
  } else {
    setup_stale_ = true;
  }

  has_coefficients_ = true;
  setup_seconds_ = seconds_since(start);
}

void PressureSolver::use_robust_options() {
  if (multigrid_ || (options_.relax_type == 1 && options_.rap_type == 0)) return;
  options_.relax_type = 1;
  options_.rap_type = 0;
  ++fallbacks_;
  if (has_coefficients_) build_solvers();
}

void PressureSolver::build_solvers() {
  ++setups_;
  iterations_after_setup_ = -1;
  setup_stale_ = false;
  hypre_->backend->set_up({.tolerance = options_.tolerance,
                           .max_iterations = options_.max_iterations,
                           .relax_type = options_.relax_type,
                           .rap_type = options_.rap_type,
                           .pre_relaxations = options_.pre_relaxations,
                           .post_relaxations = options_.post_relaxations,
                           .skip_relax = options_.skip_relax});
}

PressureSolver::Stats PressureSolver::solve(const std::vector<double>& rhs,
                                            std::vector<double>& x) {
  const auto start = std::chrono::steady_clock::now();
  const std::size_t cells = grid_.cell_count();
  if (!has_coefficients_)
    throw std::logic_error("PressureSolver::solve called before set_coefficients");
  if (rhs.size() != cells)
    throw std::invalid_argument("PressureSolver: rhs has " + std::to_string(rhs.size()) +
                                " values, the grid " + std::to_string(cells) + " cells");
  if (x.empty()) x.assign(cells, 0.0);
  if (x.size() != cells)
    throw std::invalid_argument("PressureSolver: x has " + std::to_string(x.size()) +
                                " values, the grid " + std::to_string(cells) + " cells");

  Stats stats;
  stats.setup_seconds = setup_seconds_;
  if (multigrid_) {
    const MultigridPoisson::Stats m = multigrid_->solve(rhs, x);
    stats.iterations = m.iterations;
    stats.relative_residual = m.relative_residual;
    stats.incompatibility = m.incompatibility;
    stats.solve_seconds = seconds_since(start);
    return stats;
  }

  // Compatibility: each region's rows of the singular operator sum to zero, so only an rhs
  // with zero sum over the region has a solution; the mean is removed and reported.
  const std::size_t regions = pinned_cell_.size();
  std::vector<double> region_sum(regions, 0.0);
  double rhs_norm2 = 0.0;
  for (std::size_t c = 0; c < cells; ++c)
    if (component_[c] >= 0) {
      region_sum[component_[c]] += rhs[c];
      rhs_norm2 += rhs[c] * rhs[c];
    }
  std::vector<double> region_mean(regions, 0.0);
  for (std::size_t r = 0; r < regions; ++r) {
    region_mean[r] = region_sum[r] / static_cast<double>(component_size_[r]);
    // ||mean 1_region||_2 = |sum| / sqrt(size)
    const double removed =
        std::abs(region_sum[r]) / std::sqrt(static_cast<double>(component_size_[r]));
    if (rhs_norm2 > 0.0)
      stats.incompatibility = std::max(stats.incompatibility, removed / std::sqrt(rhs_norm2));
  }

  // Pinned system: b = -(rhs - mean), 0 on pinned and inactive rows; the guess is shifted to
  // the pinned gauge so a previous step's pressure stays a good start.
  Hypre& h = *hypre_;
  std::vector<double>& b = h.rhs_values;
  std::vector<double>& guess = h.solution_values;
  b.assign(cells, 0.0);
  guess.assign(cells, 0.0);
  double b_norm2 = 0.0;
  for (std::size_t c = 0; c < cells; ++c) {
    const int r = component_[c];
    if (r < 0 || pinned_cell_[r] == c) continue;
    b[c] = region_mean[r] - rhs[c];
    b_norm2 += b[c] * b[c];
    guess[c] = x[c] - x[pinned_cell_[r]];
  }
  if (b_norm2 == 0.0) {
    x.assign(cells, 0.0);
    stats.solve_seconds = seconds_since(start);
    return stats;
  }

  HypreSolveResult result = h.backend->solve(b.data(), guess.data());
  int error = result.error, iterations = result.iterations;
  stats.relative_residual = result.relative_residual;
  if (!(stats.relative_residual <= options_.tolerance) &&
      (options_.rap_type != 0 || options_.relax_type != 1)) {
    // The fast non-Galerkin coarse operators are not positive definite for every geometry (an
    // annulus with a closed core broke PCG down at its first step): fall back, for good, to
    // weighted Jacobi with Galerkin coarse operators, hypre's robust default.
    options_.relax_type = 1;
    options_.rap_type = 0;
    ++fallbacks_;
    build_solvers();
  }
  if (!(stats.relative_residual <= options_.tolerance)) {
    // A start that already solves the system to round-off (a flow at steady state) can make
    // PCG break down on its first step (p.Ap = 0); start again from zero.
    std::fill(guess.begin(), guess.end(), 0.0);
    result = h.backend->solve(b.data(), guess.data());
    error = result.error;
    iterations += result.iterations;
    stats.relative_residual = result.relative_residual;
  }
  stats.iterations = iterations;
  // Set-up reuse: a new set-up for the next solve once this one needed more than the slack
  // above the first solve after the last set-up.
  if (iterations_after_setup_ < 0)
    iterations_after_setup_ = iterations;
  else if (setup_stale_ && iterations > iterations_after_setup_ + options_.reuse_setup_slack)
    build_solvers();
  h.backend->solution(x.data());
  for (std::size_t c = 0; c < cells; ++c) {
    const int r = component_[c];
    if (r < 0 || pinned_cell_[r] == c) x[c] = 0.0;
  }
  stats.solve_seconds = seconds_since(start);

  if (!(stats.relative_residual <= options_.tolerance)) {
    std::ostringstream message;
    message << "PressureSolver: PCG+PFMG did not converge: relative residual "
            << stats.relative_residual << " after " << stats.iterations << " iterations (tolerance "
            << options_.tolerance << ", max_iterations " << options_.max_iterations
            << ", hypre error " << error << ")";
    throw std::runtime_error(message.str());
  }
  return stats;
}

}  // namespace millsim
