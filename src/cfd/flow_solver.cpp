#include "cfd/flow_solver.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <stdexcept>

#include "cfd/k_epsilon.hpp"
#include "cfd/momentum_kernels.hpp"
#include "cfd/vof_kernels.hpp"
#include "core/binary_io.hpp"
#include "core/threaded_copy.hpp"

namespace millsim {

namespace {

constexpr std::size_t no_face = std::numeric_limits<std::size_t>::max();

// Flat-index strides of the cell array and of the face array of direction d.
struct Strides {
  std::array<std::ptrdiff_t, 3> cell;
  std::array<std::array<std::ptrdiff_t, 3>, 3> face;
};

Strides strides_of(const FluidGrid& g) {
  Strides s;
  s.cell = {1, g.nx, static_cast<std::ptrdiff_t>(g.nx) * g.ny};
  for (int d = 0; d < 3; ++d) {
    const auto n = g.face_dims(d);
    s.face[d] = {1, n[0], static_cast<std::ptrdiff_t>(n[0]) * n[1]};
  }
  return s;
}

bool cell_in_margin(const FluidGrid& g, int a, int index) {
  return index < fluid_grid_margin || index >= g.cell_dims()[a] - fluid_grid_margin;
}

}  // namespace

FlowSolver::FlowSolver(const FluidGrid& grid, const WallShape& wall, const FluidProperties& fluid,
                       const FlowOptions& options)
    : grid_(grid), wall_(wall), fluid_(fluid), options_(options) {
  stage_vof_ = timers_.stage("advection");
  stage_properties_ = timers_.stage("properties");
  stage_momentum_ = timers_.stage("momentum");
  stage_pressure_ = timers_.stage("pressure");
  stage_turbulence_ = timers_.stage("turbulence");
  geometry_ = cut_geometry(grid_, wall_, 8, options_.min_open_fraction);
  wall_distance_ = cell_wall_distance(grid_, wall_);
  for (double o : geometry_.open) open_cells_ += o > 0.0 ? 1 : 0;
  const std::size_t n = grid_.cell_count();
  alpha_.assign(n, 0.0);
  density_.assign(n, fluid_.air_density);
  molecular_viscosity_.assign(n, fluid_.air_viscosity);
  viscosity_.assign(n, fluid_.air_viscosity);
  curvature_.assign(n, 0.0);
  pressure_rgh_.assign(n, 0.0);
  velocity_ = make_face_field(grid_);
  predicted_ = make_face_field(grid_);
  classify_faces();
  find_cut_cells();
  build_runs();
  build_extensions();
  vof_flux_ = make_face_field(grid_);
  coefficient_ = make_face_field(grid_);
  normal_ = make_face_field(grid_);
  for (auto* v : {&rhs_, &wall_source_, &smooth_, &smooth_next_}) v->assign(n, 0.0);
  for (auto& v : edge_viscosity_) v.assign(n, 0.0);
  inverse_viscosity_.assign(n, 1.0 / fluid_.air_viscosity);
  for (int d = 0; d < 3; ++d) {
    wall_values_saved_[d].assign(ghosts_[d].size() + mirrors_[d].size(), 0.0);
    wall_value_faces_[d].clear();
    for (const GhostFace& gf : ghosts_[d]) wall_value_faces_[d].push_back(gf.face);
    for (const MirrorFace& m : mirrors_[d]) wall_value_faces_[d].push_back(m.face);
  }
  pressure_solver_ = std::make_unique<PressureSolver>(grid_, options_.pressure);
  if (options_.turbulence) {
    RealizableKEpsilon::Options model;
    model.implicit_sweeps = options_.turbulence_implicit_sweeps;
    turbulence_ = std::make_unique<RealizableKEpsilon>(grid_, model);
  }
  update_properties();
  update_volume_flux();
}

// Runs along x of open cells, of active faces and of open faces (aperture > 0), and the open
// faces whose velocity is a wall value.
void FlowSolver::build_runs() {
  const FluidGrid& g = grid_;
  const auto runs_of = [&](std::array<int, 3> n, auto&& inside) {
    std::vector<RowRun> runs;
    for (int k = 0; k < n[2]; ++k)
      for (int j = 0; j < n[1]; ++j) {
        const std::size_t row = static_cast<std::size_t>(n[0]) *
                                (static_cast<std::size_t>(j) + static_cast<std::size_t>(n[1]) * k);
        for (int i = 0; i < n[0];) {
          if (!inside(row + i)) {
            ++i;
            continue;
          }
          RowRun run{row + i, 0, j, k};
          while (i < n[0] && inside(row + i)) ++i;
          run.end = row + i;
          runs.push_back(run);
        }
      }
    return runs;
  };
  open_rows_ = runs_of(g.cell_dims(), [&](std::size_t c) { return geometry_.open[c] > 0.0; });
  for (int d = 0; d < 3; ++d) {
    active_rows_[d] = runs_of(g.face_dims(d), [&](std::size_t f) { return active_[d][f] != 0; });
    open_face_rows_[d] =
        runs_of(g.face_dims(d), [&](std::size_t f) { return geometry_.aperture[d][f] > 0.0; });
    open_ghost_faces_[d].clear();
    for (std::size_t f = 0; f < g.face_count(d); ++f)
      if (geometry_.aperture[d][f] > 0.0 && !active_[d][f]) open_ghost_faces_[d].push_back(f);
  }
}

// The two layers of closed cells that take the mean of their known neighbours: the first from
// open cells, the second from open cells and the first layer (face neighbours, in the order
// -x, +x, -y, +y, -z, +z).
void FlowSolver::build_extensions() {
  const FluidGrid& g = grid_;
  const Strides st = strides_of(g);
  std::vector<unsigned char> known(g.cell_count());
  for (std::size_t c = 0; c < known.size(); ++c) known[c] = geometry_.open[c] > 0.0;
  for (int layer = 0; layer < 2; ++layer) {
    std::vector<Extension>& list = extensions_[layer];
    list.clear();
    for (int k = 1; k < g.nz - 1; ++k)
      for (int j = 1; j < g.ny - 1; ++j)
        for (int i = 1; i < g.nx - 1; ++i) {
          const std::size_t c = g.cell(i, j, k);
          if (known[c]) continue;
          Extension e;
          e.cell = c;
          for (int a = 0; a < 3; ++a)
            for (int side = -1; side <= 1; side += 2) {
              const std::size_t nb = c + side * st.cell[a];
              if (known[nb]) e.from[static_cast<std::size_t>(e.count++)] = nb;
            }
          if (e.count > 0) list.push_back(e);
        }
    for (const Extension& e : list) known[e.cell] = 1;
  }
}

FlowSolver::~FlowSolver() = default;

// Faces are active (momentum predicted), ghosts (wall values by extrapolation along the wall
// normal), mirrors (in the closed margin of a shape that extends past the grid: free slip) or
// far from any fluid (unused).
void FlowSolver::classify_faces() {
  const FluidGrid& g = grid_;
  const Strides st = strides_of(g);
  const double h = g.h, image_distance = 2.0 * h, reach = 3.0 * h;
  for (int d = 0; d < 3; ++d) {
    const auto n = g.face_dims(d);
    active_[d].assign(g.face_count(d), 0);
    ghosts_[d].clear();
    mirrors_[d].clear();
    for (int k = 0; k < n[2]; ++k)
      for (int j = 0; j < n[1]; ++j)
        for (int i = 0; i < n[0]; ++i) {
          const std::array<int, 3> idx{i, j, k};
          const std::size_t f = g.face(d, i, j, k);
          const Vec3 x = g.face_centre(d, i, j, k);
          const double sd = wall_.signed_distance(x);
          if (geometry_.aperture[d][f] > 0.0 && sd > 0.0) {
            active_[d][f] = 1;
            continue;
          }
          if (sd > 0.0) {
            // Inside the shape but closed: by the margin (free slip) or by a tiny cell.
            bool margin = false, normal_blocked = false;
            std::array<int, 3> src = idx;
            for (int a = 0; a < 3; ++a) {
              const int lo_cell = a == d ? idx[a] - 1 : idx[a];
              const int hi_cell = idx[a];
              if (a == d) {
                if (lo_cell < fluid_grid_margin || hi_cell >= g.cell_dims()[a] - fluid_grid_margin)
                  margin = normal_blocked = true;
              } else if (cell_in_margin(g, a, idx[a])) {
                margin = true;
                src[a] =
                    std::clamp(idx[a], fluid_grid_margin, g.cell_dims()[a] - fluid_grid_margin - 1);
              }
            }
            if (margin) {
              mirrors_[d].push_back(
                  {f, normal_blocked ? no_face : g.face(d, src[0], src[1], src[2])});
              continue;
            }
          }
          if (sd < -reach) continue;
          // Ghost: the wall point nearest the face and an image point two cells into the fluid.
          const Vec3 normal = wall_.normal(x, 1e-3 * h);
          GhostFace ghost;
          ghost.face = f;
          ghost.wall_point = x - sd * normal;
          ghost.factor = sd / image_distance;
          const Vec3 image = ghost.wall_point + image_distance * normal;
          std::array<int, 3> base{};
          std::array<double, 3> frac{};
          for (int a = 0; a < 3; ++a) {
            const double q = (image[a] - g.origin[a]) / h - 0.5 + (a == d ? 0.5 : 0.0);
            base[a] = std::clamp(static_cast<int>(std::floor(q)), 0, n[a] - 2);
            frac[a] = std::clamp(q - base[a], 0.0, 1.0);
          }
          for (int c = 0; c < 8; ++c) {
            double w = 1.0;
            std::ptrdiff_t index = 0;
            for (int a = 0; a < 3; ++a) {
              const int bit = (c >> a) & 1;
              w *= bit ? frac[a] : 1.0 - frac[a];
              index += (base[a] + bit) * st.face[d][a];
            }
            ghost.stencil[c] = static_cast<std::size_t>(index);
            ghost.weight[c] = w;
          }
          ghosts_[d].push_back(ghost);
        }
    // The ghosts whose image stencil reads a ghost face (their own included), in order.
    std::vector<unsigned char> is_ghost(g.face_count(d), 0);
    for (const GhostFace& gf : ghosts_[d]) is_ghost[gf.face] = 1;
    ghosts_again_[d].clear();
    for (std::size_t at = 0; at < ghosts_[d].size(); ++at) {
      const auto& stencil = ghosts_[d][at].stencil;
      if (std::any_of(stencil.begin(), stencil.end(), [&](std::size_t f) { return is_ghost[f]; }))
        ghosts_again_[d].push_back(at);
    }
    ghost_wall_velocity_[d].assign(ghosts_[d].size(), 0.0);
  }
}

void FlowSolver::fill_wall_values(FaceField& u) {
  for (int d = 0; d < 3; ++d) {
    std::vector<double>& ud = u[d];
    // Two Gauss-Seidel passes: an image stencil may touch other ghosts.
    // The second pass changes only the ghosts whose stencil reads a ghost face (ghosts_again_, in
    // the order of ghosts_): the others read the same values as in the first, so they are left.
    // The wall velocity of each ghost is evaluated once, in the first pass.
    std::vector<double>& wall = ghost_wall_velocity_[d];
    const auto set = [&](std::size_t g) {
      const GhostFace& gf = ghosts_[d][g];
      double image = 0.0;
      for (int c = 0; c < 8; ++c) image += gf.weight[c] * ud[gf.stencil[c]];
      ud[gf.face] = wall[g] + (image - wall[g]) * gf.factor;
    };
    // The wall velocities by the threads (each its own), the Gauss-Seidel pass in order.
    const auto count = static_cast<std::ptrdiff_t>(ghosts_[d].size());
    if (wall_.velocity_is_turn_about_z()) {
      // The wall's own products, without a virtual call per face.
      const double w = wall_.angular_velocity();
#pragma omp parallel for schedule(static)
      for (std::ptrdiff_t g = 0; g < count; ++g) {
        const Vec3& p = ghosts_[d][g].wall_point;
        wall[g] = d == 0 ? -w * p.y : d == 1 ? w * p.x : 0.0;
      }
    } else {
#pragma omp parallel for schedule(static)
      for (std::ptrdiff_t g = 0; g < count; ++g)
        wall[g] = wall_.velocity(ghosts_[d][g].wall_point)[d];
    }
    for (std::size_t g = 0; g < ghosts_[d].size(); ++g) set(g);
    for (std::size_t g : ghosts_again_[d]) set(g);
    for (const MirrorFace& m : mirrors_[d]) ud[m.face] = m.source == no_face ? 0.0 : ud[m.source];
  }
}

// Closed cells next to open ones take the mean of their open neighbours (two layers), so
// that face and edge stencils at the wall see a zero normal gradient of the property. Each layer
// reads only the layers before it, so the result does not depend on the threads.
void FlowSolver::extend_into_closed(std::vector<double>& field) const {
  for (const std::vector<Extension>& list : extensions_) {
    const auto n = static_cast<std::ptrdiff_t>(list.size());
#pragma omp parallel for schedule(static)
    for (std::ptrdiff_t x = 0; x < n; ++x) {
      const Extension& e = list[static_cast<std::size_t>(x)];
      double sum = 0.0;
      for (int m = 0; m < e.count; ++m) sum += field[e.from[static_cast<std::size_t>(m)]];
      field[e.cell] = sum / e.count;
    }
  }
}

void FlowSolver::update_properties() {
  ScopedStage timer(timers_, stage_properties_);
  extend_into_closed(alpha_);
  const std::vector<double>* eddy = turbulence_ ? &turbulence_->eddy_viscosity() : nullptr;
  // Open cells only: the stencils read closed cells' viscosity (extended below) and never their
  // density.
  const auto runs = static_cast<std::ptrdiff_t>(open_rows_.size());
  double nu_max = 0.0;
#pragma omp parallel for schedule(static) reduction(max : nu_max)
  for (std::ptrdiff_t r = 0; r < runs; ++r) {
    const RowRun& run = open_rows_[static_cast<std::size_t>(r)];
    for (std::size_t c = run.begin; c < run.end; ++c) {
      const double a = std::clamp(alpha_[c], 0.0, 1.0);
      density_[c] = mixture_value(a, fluid_.slurry_density, fluid_.air_density);
      molecular_viscosity_[c] = mixture_value(a, fluid_.slurry_viscosity, fluid_.air_viscosity);
      viscosity_[c] = molecular_viscosity_[c] + (eddy ? (*eddy)[c] : 0.0);
      inverse_viscosity_[c] = 1.0 / viscosity_[c];
      nu_max = std::max(nu_max, viscosity_[c] / density_[c]);
    }
  }
  nu_max_ = nu_max;
  extend_into_closed(viscosity_);
  for (const std::vector<Extension>& list : extensions_) {
    const auto n = static_cast<std::ptrdiff_t>(list.size());
#pragma omp parallel for schedule(static)
    for (std::ptrdiff_t x = 0; x < n; ++x) {
      const std::size_t c = list[static_cast<std::size_t>(x)].cell;
      inverse_viscosity_[c] = 1.0 / viscosity_[c];
    }
  }
  update_edge_viscosity();
  compute_curvature();
}

// The viscosity at the cell edges along each axis t, edge_viscosity_[t][c] for the edge at the
// low corner of cell c in the two other directions: the harmonic mean of its four cells
// (momentum_kernels.hpp, edge_viscosity), for the open cells and the first closed layer (the
// momentum stencils read no others).
void FlowSolver::update_edge_viscosity() {
  const FluidGrid& g = grid_;
  const Strides st = strides_of(g);
  const auto edges_of = [&](std::size_t c) {
    for (int t = 0; t < 3; ++t) {
      const std::ptrdiff_t a = st.cell[(t + 1) % 3], b = st.cell[(t + 2) % 3];
      edge_viscosity_[t][c] =
          edge_viscosity(viscosity_[c], viscosity_[c - a], viscosity_[c - b], viscosity_[c - a - b],
                         inverse_viscosity_[c], inverse_viscosity_[c - a],
                         inverse_viscosity_[c - b], inverse_viscosity_[c - a - b]);
    }
  };
  const auto runs = static_cast<std::ptrdiff_t>(open_rows_.size());
#pragma omp parallel for schedule(static)
  for (std::ptrdiff_t r = 0; r < runs; ++r) {
    const RowRun& run = open_rows_[static_cast<std::size_t>(r)];
    for (std::size_t c = run.begin; c < run.end; ++c) edges_of(c);
  }
  const auto n = static_cast<std::ptrdiff_t>(extensions_[0].size());
#pragma omp parallel for schedule(static)
  for (std::ptrdiff_t x = 0; x < n; ++x) edges_of(extensions_[0][static_cast<std::size_t>(x)].cell);
}

void FlowSolver::compute_curvature() {
  const FluidGrid& g = grid_;
  const Strides st = strides_of(g);
  if (fluid_.surface_tension <= 0.0) return;  // curvature_ stays 0
  const auto runs = static_cast<std::ptrdiff_t>(open_rows_.size());
  // Smoothed slurry fraction: cell-and-face-neighbours averages over the open cells, closed
  // cells extended from them.
  smooth_ = alpha_;
  for (int pass = 0; pass < options_.curvature_smoothing; ++pass) {
#pragma omp parallel for schedule(static)
    for (std::ptrdiff_t r = 0; r < runs; ++r) {
      const RowRun& run = open_rows_[static_cast<std::size_t>(r)];
      for (std::size_t c = run.begin; c < run.end; ++c) {
        double sum = smooth_[c] * 6.0;
        for (int a = 0; a < 3; ++a) sum += smooth_[c - st.cell[a]] + smooth_[c + st.cell[a]];
        smooth_next_[c] = sum / 12.0;
      }
    }
    std::swap(smooth_, smooth_next_);
    extend_into_closed(smooth_);
  }
  // Unit normals at the open faces, then kappa = -div(n) per open cell.
  for (int d = 0; d < 3; ++d) {
    const auto nd = g.face_dims(d);
    const auto face_runs = static_cast<std::ptrdiff_t>(open_face_rows_[d].size());
#pragma omp parallel for schedule(static)
    for (std::ptrdiff_t r = 0; r < face_runs; ++r) {
      const RowRun& run = open_face_rows_[d][static_cast<std::size_t>(r)];
      const std::size_t row_start =
          static_cast<std::size_t>(nd[0]) *
          (static_cast<std::size_t>(run.j) + static_cast<std::size_t>(nd[1]) * run.k);
      for (std::size_t f = run.begin; f < run.end; ++f) {
        const int i = static_cast<int>(f - row_start);
        const std::size_t hi = g.cell(i, run.j, run.k), lo = hi - st.cell[d];
        // Where the smoothed alpha is uniform around the face every difference below is 0 and so
        // is the normal: tested first, without the divisions.
        bool uniform = smooth_[hi] == smooth_[lo];
        for (int a = 0; a < 3 && uniform; ++a)
          if (a != d)
            uniform = smooth_[hi + st.cell[a]] == smooth_[hi - st.cell[a]] &&
                      smooth_[lo + st.cell[a]] == smooth_[lo - st.cell[a]];
        if (uniform) {
          normal_[d][f] = 0.0;
          continue;
        }
        Vec3 grad;
        for (int a = 0; a < 3; ++a) {
          if (a == d) {
            grad[a] = (smooth_[hi] - smooth_[lo]) / g.h;
          } else {
            const auto central = [&](std::size_t c) {
              return (smooth_[c + st.cell[a]] - smooth_[c - st.cell[a]]) / (2.0 * g.h);
            };
            grad[a] = 0.5 * (central(hi) + central(lo));
          }
        }
        // Where the smoothed alpha is uniform (away from the interface) the normal is 0.
        if (grad.x == 0.0 && grad.y == 0.0 && grad.z == 0.0) {
          normal_[d][f] = 0.0;
          continue;
        }
        const double magnitude = norm(grad);
        normal_[d][f] = magnitude > 1e-8 / g.h ? grad[d] / magnitude : 0.0;
      }
    }
  }
#pragma omp parallel for schedule(static)
  for (std::ptrdiff_t r = 0; r < runs; ++r) {
    const RowRun& run = open_rows_[static_cast<std::size_t>(r)];
    const std::size_t row_start = g.cell(0, run.j, run.k);
    const int j = run.j, k = run.k;
    for (std::size_t c = run.begin; c < run.end; ++c) {
      const int i = static_cast<int>(c - row_start);
      double divergence = 0.0;
      for (int d = 0; d < 3; ++d) {
        const std::size_t f_lo = g.face(d, i, j, k);
        divergence += normal_[d][f_lo + st.face[d][d]] - normal_[d][f_lo];
      }
      curvature_[c] = -divergence / g.h;
    }
  }
}

void FlowSolver::porous_aperture(const std::vector<double>& eps, FaceField& a) const {
  const FluidGrid& g = grid_;
  const Strides st = strides_of(g);
  for (int d = 0; d < 3; ++d) {
    const auto nd = g.face_dims(d);
    const std::vector<double>& whole = geometry_.aperture[d];
    std::vector<double>& out = a[d];
    out.resize(whole.size());
    // eps_f = (eps_lo + eps_hi) / 2 on the open inner faces; the others keep the aperture.
#pragma omp parallel for schedule(static)
    for (int k = 0; k < nd[2]; ++k)
      for (int j = 0; j < nd[1]; ++j)
        for (int i = 0; i < nd[0]; ++i) {
          const std::size_t f = g.face(d, i, j, k);
          const bool inner =
              i > 0 && i < nd[0] - 1 && j > 0 && j < nd[1] - 1 && k > 0 && k < nd[2] - 1;
          if (!inner || whole[f] == 0.0) {
            out[f] = whole[f];
            continue;
          }
          const std::size_t hi = g.cell(i, j, k), lo = hi - st.cell[d];
          out[f] = whole[f] * (0.5 * (eps[hi] + eps[lo]));
        }
  }
}

void FlowSolver::start_fluid_fraction(const std::vector<double>& eps) {
  set_fluid_fraction(eps);
  volume_rate_.assign(eps.size(), 0.0);
  flux_aperture_ = next_aperture_;
  vof_geometry_ = geometry_;
  for (std::size_t c = 0; c < eps.size(); ++c) vof_geometry_.open[c] = geometry_.open[c] * eps[c];
  update_volume_flux();
}

void FlowSolver::set_fluid_fraction(const std::vector<double>& eps) {
  if (eps.size() != grid_.cell_count())
    throw std::invalid_argument("set_fluid_fraction: one value per cell expected");
  const auto cells = static_cast<std::ptrdiff_t>(eps.size());
  bool bad = false;
#pragma omp parallel for schedule(static) reduction(|| : bad)
  for (std::ptrdiff_t c = 0; c < cells; ++c) bad = bad || !(eps[c] > 0.0 && eps[c] <= 1.0);
  if (bad) throw std::invalid_argument("set_fluid_fraction: eps must lie in (0, 1]");
  if (!porous_) {
    porous_ = true;
    volume_rate_.assign(eps.size(), 0.0);
    vof_geometry_ = geometry_;
    flux_aperture_ = geometry_.aperture;
  }
  copy_threaded(eps, fraction_next_);
  porous_aperture(eps, next_aperture_);
}

void FlowSolver::update_volume_flux() {
  const FluidGrid& g = grid_;
  const FaceField& aperture = flux_aperture();
  const double area = g.face_area();
  double u_max = 0.0;
  for (int d = 0; d < 3; ++d) {
    const auto runs = static_cast<std::ptrdiff_t>(open_face_rows_[d].size());
    const std::vector<double>& u = velocity_[d];
    std::vector<double>& flux = vof_flux_[d];
    const std::vector<double>& correction = wall_flux_correction_[d];
    const bool corrected = !wall_flux_correction_zero_;
#pragma omp parallel for schedule(static) reduction(max : u_max)
    for (std::ptrdiff_t r = 0; r < runs; ++r) {
      const RowRun& run = open_face_rows_[d][static_cast<std::size_t>(r)];
      for (std::size_t f = run.begin; f < run.end; ++f) {
        flux[f] = aperture[d][f] * u[f] * area;
        if (corrected) flux[f] += correction[f];
        u_max = std::max(u_max, std::abs(u[f]));
      }
    }
  }
  max_speed_ = u_max;
  // The VOF cell Courant rate: the largest outflow per unit of the VOF's cell volume (as
  // vof_outflow_rate computes it).
  const std::vector<double>& open = porous_ ? vof_geometry_.open : geometry_.open;
  const double h3 = g.cell_volume();
  const auto runs = static_cast<std::ptrdiff_t>(open_rows_.size());
  double rate = 0.0, residual = 0.0;
#pragma omp parallel for schedule(static) reduction(max : rate, residual)
  for (std::ptrdiff_t r = 0; r < runs; ++r) {
    const RowRun& run = open_rows_[static_cast<std::size_t>(r)];
    const std::size_t row_start = g.cell(0, run.j, run.k);
    const int j = run.j, k = run.k;
    for (std::size_t c = run.begin; c < run.end; ++c) {
      const int i = static_cast<int>(c - row_start);
      double outflow = 0.0, net = 0.0;
      for (int d = 0; d < 3; ++d) {
        const std::size_t low_face = g.face(d, i, j, k);
        const double low = vof_flux_[d][low_face],
                     high = vof_flux_[d][low_face + face_stride(g, d)];
        outflow += std::max(high, 0.0) + std::max(-low, 0.0);
        net += high - low;
      }
      rate = std::max(rate, cell_outflow_rate(outflow, open[c] * h3));
      // The continuity residual the projection left (docs/fluid.md, "The tolerance"), per unit
      // of the cell's fluid volume.
      residual =
          std::max(residual, std::abs(net + (porous_ ? volume_rate_[c] : 0.0)) / (open[c] * h3));
    }
  }
  vof_rate_ = rate;
  continuity_residual_rate_ = residual;
}

// Cut cells: open cells the wall passes through (within half a cell diagonal of the centre).
// The closed margin of a shape that extends beyond the grid (quasi-2-D cases) does not count.
void FlowSolver::find_cut_cells() {
  const FluidGrid& g = grid_;
  const double reach = 0.5 * std::sqrt(3.0) * g.h;
  cut_cells_.clear();
  for (std::size_t c = 0; c < g.cell_count(); ++c)
    if (geometry_.open[c] > 0.0 && wall_distance_[c] < reach) cut_cells_.push_back(c);
}

void FlowSolver::update_wall_source() {
  const FluidGrid& g = grid_;
  const Strides st = strides_of(g);
  const double area = g.face_area();
  const auto n = static_cast<std::ptrdiff_t>(cut_cells_.size());
#pragma omp parallel for schedule(static)
  for (std::ptrdiff_t x = 0; x < n; ++x) {
    const std::size_t c = cut_cells_[static_cast<std::size_t>(x)];
    const auto [i, j, k] = g.cell_indices(c);
    double outflow = 0.0;
    for (int d = 0; d < 3; ++d) {
      std::array<int, 3> hi{i, j, k};
      ++hi[d];
      const std::size_t f = g.face(d, i, j, k), f_hi = f + st.face[d][d];
      outflow +=
          geometry_.aperture[d][f_hi] * wall_.velocity(g.face_centre(d, hi[0], hi[1], hi[2]))[d] -
          geometry_.aperture[d][f] * wall_.velocity(g.face_centre(d, i, j, k))[d];
    }
    wall_source_[c] = outflow * area;
  }
}

void FlowSolver::update_wall_flux_correction() {
  const std::vector<double>& source = wall_source_;
  // A wall turning at a steady rate gives the same source every step: keep the correction.
  if (!wall_flux_correction_zero_ && source == correction_source_) return;
  correction_source_ = source;
  double largest = 0.0;
  for (double v : source) largest = std::max(largest, std::abs(v));
  if (largest == 0.0) {
    wall_flux_correction_zero_ = true;
    return;
  }
  const FluidGrid& g = grid_;
  const Strides st = strides_of(g);
  if (!correction_solver_) {
    // Conductances a_f h: the correction is the potential flux of least size that does it.
    FaceField coefficient = make_face_field(g);
    for (int d = 0; d < 3; ++d)
      for (std::size_t f = 0; f < coefficient[d].size(); ++f)
        coefficient[d][f] = geometry_.aperture[d][f] * g.h;
    PressureSolver::Options o = options_.pressure;
    correction_solver_ = std::make_unique<PressureSolver>(g, o);
    correction_solver_->set_coefficients(coefficient);
  }
  if (correction_potential_.size() != g.cell_count())
    correction_potential_.assign(g.cell_count(), 0.0);
  if (wall_flux_correction_[0].size() != g.face_count(0))
    wall_flux_correction_ = make_face_field(g);
  correction_solver_->solve(source, correction_potential_);
  for (int d = 0; d < 3; ++d) {
    const auto nd = g.face_dims(d);
    for (int k = 1; k < nd[2] - 1; ++k)
      for (int j = 1; j < nd[1] - 1; ++j)
        for (int i = 1; i < nd[0] - 1; ++i) {
          const std::size_t f = g.face(d, i, j, k);
          const double a = geometry_.aperture[d][f];
          if (a == 0.0) continue;
          const std::size_t hi = g.cell(i, j, k), lo = hi - st.cell[d];
          wall_flux_correction_[d][f] =
              -a * g.h * (correction_potential_[hi] - correction_potential_[lo]);
        }
  }
  wall_flux_correction_zero_ = false;
}

double FlowSolver::max_speed() const {
  return max_speed_;
}

double FlowSolver::stable_step() const {
  const double h = grid_.h;
  double dt = options_.max_step;
  step_limit_ = StepLimit::max_step;
  const auto limit = [&](double candidate, StepLimit which) {
    if (candidate < dt) {
      dt = candidate;
      step_limit_ = which;
    }
  };
  const double u_max = max_speed_;
  if (u_max > 0.0) limit(options_.courant * h / u_max, StepLimit::courant);
  // The VOF scheme's two stages are each bounded up to a cell Courant number of 1.
  if (vof_rate_ > 0.0) limit(options_.vof_courant / vof_rate_, StepLimit::vof_cell_courant);
  if (nu_max_ > 0.0) limit(0.8 * h * h / (6.0 * nu_max_), StepLimit::viscous);
  if (fluid_.surface_tension > 0.0)
    limit(capillary_time_step(fluid_.slurry_density, fluid_.air_density, fluid_.surface_tension, h),
          StepLimit::capillary);
  if (turbulence_) {
    const TurbulenceFields tf{&grid_,
                              &geometry_,
                              &velocity_,
                              &density_,
                              &molecular_viscosity_,
                              &wall_distance_,
                              wall_.angular_velocity(),
                              frame_rate_};
    if (options_.turbulence_implicit_sweeps == 0)
      limit(options_.turbulence_substeps * turbulence_->max_stable_dt(tf), StepLimit::turbulence);
  }
  return dt;
}

void FlowSolver::predict_momentum(double dt) {
  const FluidGrid& g = grid_;
  const Strides st = strides_of(g);
  const double h = g.h;
  // Body potential Phi = g' . x + omega^2 (x^2 + y^2) / 2 at the mid-step angle of the frame
  // (g' = g and omega = 0 in the lab frame), and the Coriolis factor 2 omega.
  body_angle_ = frame_angle_ + 0.5 * frame_rate_ * dt;
  const Vec3 gravity = frame_gravity_at(body_angle_);
  const double coriolis = 2.0 * frame_rate_;
  const double sigma = fluid_.surface_tension;
  const double inverse_h = 1.0 / h;
  fill_wall_values(velocity_);
  for (int d = 0; d < 3; ++d) {
    const auto nd = g.face_dims(d);
    const std::vector<double>& ud = velocity_[d];
    const auto runs = static_cast<std::ptrdiff_t>(active_rows_[d].size());
#pragma omp parallel for schedule(static)
    for (std::ptrdiff_t r = 0; r < runs; ++r) {
      const RowRun& run = active_rows_[d][static_cast<std::size_t>(r)];
      const int j = run.j, k = run.k;
      const std::size_t row_start =
          static_cast<std::size_t>(nd[0]) *
          (static_cast<std::size_t>(j) + static_cast<std::size_t>(nd[1]) * k);
      // Along a run the faces of direction d, the cells and the faces of the other directions
      // all advance by one per i: their index offsets from f are constants of the run.
      const int i0 = static_cast<int>(run.begin - row_start);
      const std::ptrdiff_t first = static_cast<std::ptrdiff_t>(run.begin);
      const std::ptrdiff_t cell_offset = static_cast<std::ptrdiff_t>(g.cell(i0, j, k)) - first;
      std::array<std::ptrdiff_t, 3> face_offset{};
      for (int e = 0; e < 3; ++e)
        face_offset[e] = static_cast<std::ptrdiff_t>(g.face(e, i0, j, k)) - first;
      bool have_carry = false;
      double carry_u = 0.0, carry_flux = 0.0, carry_stress = 0.0;
      for (std::size_t f = run.begin; f < run.end; ++f) {
        const int i = static_cast<int>(f - row_start);
        const std::size_t hi = static_cast<std::size_t>(static_cast<std::ptrdiff_t>(f) +
                                                        cell_offset),
                          lo = hi - st.cell[d];
        double advection = 0.0, stress = 0.0, transport_divergence = 0.0;
        for (int e = 0; e < 3; ++e) {
          const std::ptrdiff_t se = st.face[d][e];
          // Along x the -x side of this face's control volume is the +x side of the previous
          // face's in the run: its transport velocity, flux and stress are carried over (the same
          // values, bit for bit).
          const bool carried = e == 0 && have_carry;
          // Transport velocities on the two e-sides of the face's control volume.
          double u_plus, u_minus = carry_u;
          if (e == d) {
            u_plus = 0.5 * (ud[f] + ud[f + se]);
            if (!carried) u_minus = 0.5 * (ud[f - se] + ud[f]);
          } else {
            const std::vector<double>& ue = velocity_[e];
            const std::size_t fe_hi =  // +e face of cell hi
                static_cast<std::size_t>(static_cast<std::ptrdiff_t>(f) + face_offset[e]) +
                st.face[e][e];
            const std::size_t fe_lo_cell = fe_hi - st.face[e][d];  // of cell lo
            u_plus = 0.5 * (ue[fe_hi] + ue[fe_lo_cell]);
            if (!carried)
              u_minus = 0.5 * (ue[fe_hi - st.face[e][e]] + ue[fe_lo_cell - st.face[e][e]]);
          }
          const double flux_plus =
              u_plus * upwind_limited_value(u_plus, ud[f - se], ud[f], ud[f + se], ud[f + 2 * se]);
          const double flux_minus =
              carried ? carry_flux
                      : u_minus * upwind_limited_value(u_minus, ud[f - 2 * se], ud[f - se], ud[f],
                                                       ud[f + se]);
          advection += flux_plus - flux_minus;
          transport_divergence += u_plus - u_minus;

          // Viscous stress mu (du_d/dx_e + du_e/dx_d) on the two e-sides, times h.
          double stress_plus, stress_minus = carry_stress;
          if (e == d) {
            stress_plus = 2.0 * viscosity_[hi] * (ud[f + se] - ud[f]);
            if (!carried) stress_minus = 2.0 * viscosity_[lo] * (ud[f] - ud[f - se]);
          } else {
            const std::vector<double>& ue = velocity_[e];
            const std::ptrdiff_t ce = st.cell[e];
            const std::size_t fe_hi =
                static_cast<std::size_t>(static_cast<std::ptrdiff_t>(f) + face_offset[e]) +
                st.face[e][e];
            const std::size_t fe_lo_cell = fe_hi - st.face[e][d];
            // The edges along the third axis on the +e and -e sides of the face.
            const std::vector<double>& edge = edge_viscosity_[3 - d - e];
            stress_plus = edge[hi + ce] * ((ud[f + se] - ud[f]) + (ue[fe_hi] - ue[fe_lo_cell]));
            if (!carried)
              stress_minus = edge[hi] * ((ud[f] - ud[f - se]) + (ue[fe_hi - st.face[e][e]] -
                                                                 ue[fe_lo_cell - st.face[e][e]]));
          }
          stress += stress_plus - stress_minus;
          if (e == 0) {
            carry_u = u_plus;
            carry_flux = flux_plus;
            carry_stress = stress_plus;
          }
        }
        have_carry = true;
        advection = (advection - ud[f] * transport_divergence) * inverse_h;
        const double rho_face = 0.5 * (density_[hi] + density_[lo]);
        // Gravity and surface tension act only through the jumps of rho and alpha across the
        // face (balanced force): none between cells of one alpha.
        double body = 0.0;
        if (alpha_[hi] != alpha_[lo]) {
          const Vec3 x = g.face_centre(d, i, j, k);
          body = balanced_face_force(
                     body_potential(x, gravity), density_[hi], density_[lo], sigma,
                     face_curvature(curvature_[hi], alpha_[hi], curvature_[lo], alpha_[lo]),
                     alpha_[hi], alpha_[lo], h) /
                 rho_face;
        }
        double explicit_rate = -advection + stress * inverse_h * inverse_h / rho_face + body;
        if (coriolis != 0.0 && d < 2) {
          // -2 omega z x u, forward-backward (docs/fluid.md): the x faces with the old v,
          // the y faces with the new u, each the mean of the 4 nearest faces. The new u is
          // the predicted one less the last pressure's gradient: the predictor carries no
          // pressure, and at a density jump its body force alone is far from the new u.
          if (d == 0) {
            const std::vector<double>& v = velocity_[1];
            explicit_rate += coriolis * 0.25 *
                             (v[g.face(1, i - 1, j, k)] + v[g.face(1, i - 1, j + 1, k)] +
                              v[g.face(1, i, j, k)] + v[g.face(1, i, j + 1, k)]);
          } else {
            const auto new_u = [&](int a, int b) {
              const std::size_t fu = g.face(0, a, b, k);
              if (!active_[0][fu]) return velocity_[0][fu];
              const std::size_t c_hi = g.cell(a, b, k), c_lo = c_hi - 1;
              return predicted_[0][fu] - dt * (pressure_rgh_[c_hi] - pressure_rgh_[c_lo]) /
                                             (h * 0.5 * (density_[c_hi] + density_[c_lo]));
            };
            explicit_rate -=
                coriolis * 0.25 *
                (new_u(i, j - 1) + new_u(i + 1, j - 1) + new_u(i, j) + new_u(i + 1, j));
          }
        }
        if (exchange_) {
          // Implicit drag: (u* - u) / dt = rate + beta (v - u*) / rho.
          const double beta = exchange_coefficient_[d][f] / rho_face;
          predicted_[d][f] =
              (ud[f] + dt * (explicit_rate + beta * exchange_velocity_[d][f])) / (1.0 + dt * beta);
        } else {
          predicted_[d][f] = ud[f] + dt * explicit_rate;
        }
      }
    }
    // Open faces that hold wall values keep them as u*.
    for (const std::size_t f : open_ghost_faces_[d]) predicted_[d][f] = ud[f];
  }
}

PressureSolver::Stats FlowSolver::project(double dt) {
  const FluidGrid& g = grid_;
  const Strides st = strides_of(g);
  const double h = g.h;
  const FaceField& aperture = next_aperture();
  FaceField& coefficient = coefficient_;
  for (int d = 0; d < 3; ++d) {
    const auto nd = g.face_dims(d);
    const auto runs = static_cast<std::ptrdiff_t>(open_face_rows_[d].size());
#pragma omp parallel for schedule(static)
    for (std::ptrdiff_t r = 0; r < runs; ++r) {
      const RowRun& run = open_face_rows_[d][static_cast<std::size_t>(r)];
      const std::size_t row_start =
          static_cast<std::size_t>(nd[0]) *
          (static_cast<std::size_t>(run.j) + static_cast<std::size_t>(nd[1]) * run.k);
      for (std::size_t f = run.begin; f < run.end; ++f) {
        const double a = aperture[d][f];
        const std::size_t hi = g.cell(static_cast<int>(f - row_start), run.j, run.k),
                          lo = hi - st.cell[d];
        // With an implicit drag the pressure acts on u through dt / (rho + dt beta).
        const double beta = exchange_ ? exchange_coefficient_[d][f] : 0.0;
        coefficient[d][f] = a * h * dt / (0.5 * (density_[hi] + density_[lo]) + dt * beta);
      }
    }
  }
  const double area = g.face_area();
  update_wall_source();
  const std::vector<double>& source = wall_source_;
  std::vector<double>& rhs = rhs_;
  // Model A: the rate at which particles displace fluid, from the slurry fraction's present
  // cell volumes o_c eps_c h^3 to o_c eps^{n+1} h^3 over dt (docs/coupling.md section 5). Its
  // mean is removed: the closed mill keeps its fluid volume (the deposited total varies only
  // with the solid volume clipped at the smallest eps). The next VOF step moves its volumes
  // at this rate, whatever its dt.
  if (porous_) {
    const auto cells = static_cast<std::ptrdiff_t>(volume_rate_.size());
    const double* open = geometry_.open.data();
#pragma omp parallel for schedule(static)
    for (std::ptrdiff_t c = 0; c < cells; ++c)
      volume_rate_[c] = open[c] == 0.0 ? 0.0 : open[c] * fraction_next_[c] - vof_geometry_.open[c];
    // The sums in cell order (the same bits on any thread count).
    double sum = 0.0, volume = 0.0;
    for (std::ptrdiff_t c = 0; c < cells; ++c) {
      if (open[c] == 0.0) continue;
      sum += volume_rate_[c];
      volume += open[c];
    }
    const double mean = sum / volume, scale = g.cell_volume() / dt;
#pragma omp parallel for schedule(static)
    for (std::ptrdiff_t c = 0; c < cells; ++c)
      if (open[c] > 0.0) volume_rate_[c] = (volume_rate_[c] - mean * open[c]) * scale;
  }
  const auto cell_runs = static_cast<std::ptrdiff_t>(open_rows_.size());
#pragma omp parallel for schedule(static)
  for (std::ptrdiff_t r = 0; r < cell_runs; ++r) {
    const RowRun& run = open_rows_[static_cast<std::size_t>(r)];
    const std::size_t row_start = g.cell(0, run.j, run.k);
    const int j = run.j, k = run.k;
    for (std::size_t c = run.begin; c < run.end; ++c) {
      const int i = static_cast<int>(c - row_start);
      // The outflow of u* through the open face parts, a_f h^2 u*_f.
      double outflow = 0.0;
      for (int d = 0; d < 3; ++d) {
        const std::size_t f = g.face(d, i, j, k), f_hi = f + st.face[d][d];
        outflow += aperture[d][f_hi] * predicted_[d][f_hi] * area -
                   aperture[d][f] * predicted_[d][f] * area;
      }
      rhs[c] = outflow - source[c] + (porous_ ? volume_rate_[c] : 0.0);
    }
  }
  pressure_solver_->set_coefficients(coefficient);
  const PressureSolver::Stats stats = pressure_solver_->solve(rhs, pressure_rgh_);
  // The VOF step that follows needs fluxes without the cut cells' wall divergence.
  update_wall_flux_correction();
  // u = u* - (dt / rho_f) grad p_rgh on the open faces; the others keep their wall values.
  for (int d = 0; d < 3; ++d) {
    const auto nd = g.face_dims(d);
    const auto runs = static_cast<std::ptrdiff_t>(open_face_rows_[d].size());
#pragma omp parallel for schedule(static)
    for (std::ptrdiff_t r = 0; r < runs; ++r) {
      const RowRun& run = open_face_rows_[d][static_cast<std::size_t>(r)];
      const std::size_t row_start =
          static_cast<std::size_t>(nd[0]) *
          (static_cast<std::size_t>(run.j) + static_cast<std::size_t>(nd[1]) * run.k);
      for (std::size_t f = run.begin; f < run.end; ++f) {
        const std::size_t hi = g.cell(static_cast<int>(f - row_start), run.j, run.k),
                          lo = hi - st.cell[d];
        velocity_[d][f] = coefficient[d][f] == 0.0
                              ? predicted_[d][f]
                              : predicted_[d][f] - coefficient[d][f] / (aperture[d][f] * h) *
                                                       (pressure_rgh_[hi] - pressure_rgh_[lo]) / h;
      }
    }
  }
  if (porous_)
    for (int d = 0; d < 3; ++d) copy_threaded(next_aperture_[d], flux_aperture_[d]);
  update_volume_flux();
  return stats;
}

FlowStepInfo FlowSolver::step(double dt) {
  FlowStepInfo info;
  info.dt = dt;
  {
    // 2. Slurry fraction with the divergence-free fluxes of the last projection.
    ScopedStage timer(timers_, stage_vof_);
    // With particles the cells' fluid volume goes from the slurry fraction's eps to the eps
    // the fluxes lead to (docs/coupling.md section 5).
    if (porous_) {
      open_after_.resize(volume_rate_.size());
      const double step_share = dt / grid_.cell_volume();
      const auto cells = static_cast<std::ptrdiff_t>(open_after_.size());
#pragma omp parallel for schedule(static)
      for (std::ptrdiff_t c = 0; c < cells; ++c)
        open_after_[c] = vof_geometry_.open[c] + volume_rate_[c] * step_share;
    }
    const VofStepStats vof = advect_slurry_fraction(
        grid_, porous_ ? vof_geometry_ : geometry_, vof_flux_, dt, options_.vof, alpha_, nullptr,
        &vof_workspace_, porous_ ? &open_after_ : nullptr);
    if (porous_) vof_geometry_.open.swap(open_after_);
    info.max_courant = vof.max_courant;
    info.clipped_volume = vof.clipped_volume;
    info.volume_correction = vof.volume_correction;
    info.band_cells = vof.band_cells;
  }
  // 3. Mixture properties and curvature of the new interface.
  update_properties();
  {
    // 4-5. Wall values and the momentum predictor.
    ScopedStage timer(timers_, stage_momentum_);
    predict_momentum(dt);
  }
  {
    // 6. Projection onto the divergence-free fields of the open geometry.
    ScopedStage timer(timers_, stage_pressure_);
    const PressureSolver::Stats p = project(dt);
    info.pressure_iterations = p.iterations;
    info.pressure_residual = p.relative_residual;
    info.max_volume_residual = continuity_residual_rate_ * dt;
  }
  if (turbulence_) {
    // 7. Turbulence with the new velocity; mu_t enters the next step's viscosity.
    ScopedStage timer(timers_, stage_turbulence_);
    // The wall values go in for the model and the projected values come back after it: the
    // next step's momentum predictor starts from the projected field.
    for (int d = 0; d < 3; ++d) {
      const std::vector<std::size_t>& faces = wall_value_faces_[d];
      for (std::size_t at = 0; at < faces.size(); ++at)
        wall_values_saved_[d][at] = velocity_[d][faces[at]];
    }
    fill_wall_values(velocity_);
    const TurbulenceFields tf{&grid_,
                              &geometry_,
                              &velocity_,
                              &density_,
                              &molecular_viscosity_,
                              &wall_distance_,
                              wall_.angular_velocity(),
                              frame_rate_};
    // With sub-steps allowed, the step is cut into equal parts, each within the model's stable
    // step on the new velocity (recomputed after each part, since mu_t changes).
    if (options_.turbulence_substeps <= 1 || options_.turbulence_implicit_sweeps > 0) {
      turbulence_->advance(tf, dt);
      info.turbulence_substeps = 1;
    } else {
      for (double left = dt; left > 0.0;) {
        const double limit = turbulence_->max_stable_dt(tf);
        const double parts = left <= limit ? 1.0 : std::ceil(left / limit * (1.0 - 1e-12));
        const double sub = left / parts;
        if (info.turbulence_substeps == 0)
          turbulence_->advance(tf, sub);
        else
          turbulence_->advance_again(tf, sub);
        ++info.turbulence_substeps;
        left = parts <= 1.0 ? 0.0 : left - sub;
      }
    }
    // Saved in order, restored in reverse: a face both ghost and mirror gets its first value.
    for (int d = 0; d < 3; ++d) {
      const std::vector<std::size_t>& faces = wall_value_faces_[d];
      for (std::size_t at = faces.size(); at-- > 0;)
        velocity_[d][faces[at]] = wall_values_saved_[d][at];
    }
  }
  time_ += dt;
  frame_angle_ += frame_rate_ * dt;
  return info;
}

Vec3 FlowSolver::frame_gravity_at(double angle) const {
  if (angle == 0.0) return fluid_.gravity;
  const double c = std::cos(angle), s = std::sin(angle);
  const Vec3 g = fluid_.gravity;
  return {c * g.x + s * g.y, -s * g.x + c * g.y, g.z};  // R(-angle) g
}

FrameTurn FlowSolver::to_lab() const {
  if (frame_angle_ == 0.0) return {1.0, 0.0, frame_rate_};
  return {std::cos(frame_angle_), std::sin(frame_angle_), frame_rate_};
}

void FlowSolver::set_frame_rate(double omega) {
  if (!options_.rotating_frame)
    throw std::logic_error("set_frame_rate: the solver is in the lab frame");
  if (omega == frame_rate_) return;
  // With particles (docs/coupling.md section 9) eps is the frame's; the impulse below leaves the
  // drag no time to act, so its implicit exchange must not enter the projection.
  if (exchange_)
    throw std::logic_error("set_frame_rate: clear the momentum exchange before a change of rate");
  // The lab velocity is continuous: u_rel -= d(omega) z x q, i.e. u_x += d q_y, u_y -= d q_x.
  const double change = omega - frame_rate_;
  frame_rate_ = omega;
  add_rigid_rotation(grid_, -change, velocity_);
  // The walls' impulsive pressure: project once. The nominal step only scales the pressure,
  // which the next step solves afresh (from the kept one as its first guess).
  predicted_ = velocity_;
  const std::vector<double> kept = pressure_rgh_;
  project(1.0);
  pressure_rgh_ = kept;
}

void FlowSolver::fill_below(double level) {
  const FluidGrid& g = grid_;
  for (int k = 0; k < g.nz; ++k)
    for (int j = 0; j < g.ny; ++j)
      for (int i = 0; i < g.nx; ++i) {
        const std::size_t c = g.cell(i, j, k);
        const double bottom = g.cell_centre(i, j, k).y - 0.5 * g.h;
        alpha_[c] = geometry_.open[c] > 0.0 ? std::clamp((level - bottom) / g.h, 0.0, 1.0) : 0.0;
      }
  update_properties();
}

void FlowSolver::set_momentum_exchange(FaceField coefficient, FaceField velocity) {
  swap_momentum_exchange(coefficient, velocity);
}

void FlowSolver::swap_momentum_exchange(FaceField& coefficient, FaceField& velocity) {
  for (int d = 0; d < 3; ++d) {
    if (coefficient[d].size() != grid_.face_count(d) || velocity[d].size() != grid_.face_count(d))
      throw std::invalid_argument("set_momentum_exchange: one value per face expected");
    const double* b = coefficient[d].data();
    const auto faces = static_cast<std::ptrdiff_t>(coefficient[d].size());
    bool bad = false;
#pragma omp parallel for schedule(static) reduction(|| : bad)
    for (std::ptrdiff_t f = 0; f < faces; ++f) bad = bad || !(b[f] >= 0.0) || !std::isfinite(b[f]);
    if (bad)
      throw std::invalid_argument("set_momentum_exchange: coefficients must be finite and >= 0");
  }
  std::swap(exchange_coefficient_, coefficient);
  std::swap(exchange_velocity_, velocity);
  exchange_ = true;
}

void FlowSolver::set_slurry_fraction(std::vector<double> alpha) {
  if (alpha.size() != grid_.cell_count())
    throw std::invalid_argument("set_slurry_fraction: one value per cell expected");
  for (std::size_t c = 0; c < alpha.size(); ++c)
    alpha_[c] = geometry_.open[c] > 0.0 ? std::clamp(alpha[c], 0.0, 1.0) : 0.0;
  update_properties();
}

double FlowSolver::fill_volume(double volume) {
  double lo = grid_.origin.y, hi = grid_.origin.y + grid_.ny * grid_.h;
  for (int it = 0; it < 200; ++it) {
    const double mid = 0.5 * (lo + hi);
    fill_below(mid);
    (slurry_volume() < volume ? lo : hi) = mid;
  }
  const double level = 0.5 * (lo + hi);
  fill_below(level);
  return level;
}

double FlowSolver::slurry_volume() const {
  return millsim::slurry_volume(grid_, porous_ ? vof_geometry_ : geometry_, alpha_);
}

double FlowSolver::open_volume() const {
  double v = 0.0;
  for (double o : geometry_.open) v += o;
  return v * grid_.cell_volume();
}

Vec3 FlowSolver::cell_velocity(std::size_t c) const {
  const auto [i, j, k] = grid_.cell_indices(c);
  return cell_velocity(i, j, k);
}

double FlowSolver::fluid_mass() const {
  double m = 0.0;
  const std::vector<double>& open = fluid_open();
  for (std::size_t c = 0; c < density_.size(); ++c) m += density_[c] * open[c];
  return m * grid_.cell_volume();
}

double FlowSolver::angular_momentum_z() const {
  const std::vector<double>& open = fluid_open();
  double l = 0.0;
  for_each_open_cell([&](std::size_t c, int i, int j, int k, const Vec3& x) {
    const Vec3 v = cell_velocity(i, j, k);
    l += density_[c] * open[c] * (x.x * v.y - x.y * v.x + frame_rate_ * (x.x * x.x + x.y * x.y));
  });
  return l * grid_.cell_volume();
}

double FlowSolver::gravity_torque_z() const {
  const std::vector<double>& open = fluid_open();
  double t = 0.0;
  const Vec3 gravity = frame_gravity();
  for_each_open_cell([&](std::size_t c, int, int, int, const Vec3& x) {
    t += density_[c] * open[c] * cross(x, gravity).z;
  });
  return t * grid_.cell_volume();
}

std::vector<double> FlowSolver::pressure() const {
  std::vector<double> p;
  pressure(p);
  return p;
}

void FlowSolver::pressure(std::vector<double>& p) const {
  p.resize(grid_.cell_count());
  const Vec3 gravity = frame_gravity_at(body_angle_);
  const auto cells = static_cast<std::ptrdiff_t>(p.size());
  const double* open = geometry_.open.data();
#pragma omp parallel for schedule(static)
  for (std::ptrdiff_t c = 0; c < cells; ++c)
    p[c] = open[c] > 0.0
               ? pressure_rgh_[c] + density_[c] * body_potential(grid_.cell_centre(c), gravity)
               : 0.0;
}

void FlowSolver::save(std::ostream& out) const {
  write_value(out, time_);
  write_vector(out, alpha_);
  write_vector(out, pressure_rgh_);
  for (int d = 0; d < 3; ++d) write_vector(out, velocity_[d]);
  write_value<std::uint8_t>(out, wall_flux_correction_zero_ ? 1 : 0);
  if (!wall_flux_correction_zero_) {
    write_vector(out, correction_potential_);
    write_vector(out, correction_source_);
    for (int d = 0; d < 3; ++d) write_vector(out, wall_flux_correction_[d]);
  }
  write_value<std::uint8_t>(out, turbulence_ ? 1 : 0);
  if (turbulence_) turbulence_->save(out);
  write_value<std::uint8_t>(out, pressure_solver_->fallbacks() > 0 ? 1 : 0);
  write_value<std::uint8_t>(out, porous_ ? 1 : 0);
  if (porous_) {
    write_vector(out, volume_rate_);
    write_vector(out, fraction_next_);
    write_vector(out, vof_geometry_.open);
  }
  if (options_.rotating_frame)
    for (double v : {frame_rate_, frame_angle_, body_angle_}) write_value(out, v);
}

void FlowSolver::load(std::istream& in) {
  time_ = read_value<double>(in);
  read_vector(in, alpha_);
  read_vector(in, pressure_rgh_);
  for (int d = 0; d < 3; ++d) read_vector(in, velocity_[d]);
  wall_flux_correction_zero_ = read_value<std::uint8_t>(in) != 0;
  if (!wall_flux_correction_zero_) {
    read_vector(in, correction_potential_);
    read_vector(in, correction_source_);
    wall_flux_correction_ = make_face_field(grid_);
    for (int d = 0; d < 3; ++d) read_vector(in, wall_flux_correction_[d]);
  }
  if (alpha_.size() != grid_.cell_count()) throw std::runtime_error("checkpoint grid differs");
  const bool has_turbulence = read_value<std::uint8_t>(in) != 0;
  if (has_turbulence != static_cast<bool>(turbulence_))
    throw std::runtime_error("checkpoint turbulence model differs");
  if (turbulence_) turbulence_->load(in);
  if (read_value<std::uint8_t>(in) != 0) pressure_solver_->use_robust_options();
  porous_ = read_value<std::uint8_t>(in) != 0;
  if (porous_) {
    std::vector<double> rate, next, open;
    read_vector(in, rate);
    read_vector(in, next);
    read_vector(in, open);
    if (rate.size() != grid_.cell_count() || next.size() != rate.size() ||
        open.size() != rate.size())
      throw std::runtime_error("checkpoint fluid fraction differs from the grid");
    start_fluid_fraction(next);  // the last projection's eps: its apertures carry the fluxes
    vof_geometry_.open = std::move(open);
    volume_rate_ = std::move(rate);
  }
  if (options_.rotating_frame) {
    frame_rate_ = read_value<double>(in);
    frame_angle_ = read_value<double>(in);
    body_angle_ = read_value<double>(in);
  }
  update_properties();
  update_volume_flux();
}

}  // namespace millsim
