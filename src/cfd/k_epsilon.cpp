#include "cfd/k_epsilon.hpp"

#include <omp.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <istream>
#include <limits>
#include <ostream>
#include <stdexcept>
#include <string>
#include <utility>

#include "cfd/turbulence_kernels.hpp"
#include "core/binary_io.hpp"
#include "core/vec3.hpp"

namespace millsim {
namespace {

using Index3 = std::array<int, 3>;

constexpr std::uint32_t checkpoint_magic = 0x5350454Bu;  // "KEPS"
constexpr std::uint32_t checkpoint_version = 1;
// Grids smaller than this run each loop on one thread: the fork and join would cost more than
// the loop (the unit tests' boxes). Results do not depend on it.
constexpr std::size_t min_cells_for_threads = std::size_t{1} << 14;

Index3 shifted(Index3 c, int d, int by) {
  c[d] += by;
  return c;
}
std::size_t cell_at(const FluidGrid& g, const Index3& c) {
  return g.cell(c[0], c[1], c[2]);
}
// The low-side face of cell c along d.
std::size_t face_at(const FluidGrid& g, int d, const Index3& c) {
  return g.face(d, c[0], c[1], c[2]);
}

// Velocity component a at the centre of cell c: the mean of its two a-faces.
double centre_velocity(const FluidGrid& g, const FaceField& u, int a, const Index3& c) {
  return 0.5 * (u[a][face_at(g, a, c)] + u[a][face_at(g, a, shifted(c, a, 1))]);
}

bool finite_positive(double v) {
  return std::isfinite(v) && v > 0.0;
}

// v, or the floor where v is below it or not a number.
double floored(double v, double floor) {
  return v >= floor ? v : floor;
}

void require(bool ok, const std::string& what) {
  if (!ok) throw std::invalid_argument("realizable k-epsilon: " + what);
}

}  // namespace

RealizableKEpsilon::RealizableKEpsilon(const FluidGrid& grid, Options options)
    : grid_(grid), options_(options) {
  require(grid.nx > 0 && grid.ny > 0 && grid.nz > 0 && finite_positive(grid.h),
          "the grid is empty");
  require(finite_positive(options.initial_k), "initial_k must be positive");
  require(finite_positive(options.initial_epsilon), "initial_epsilon must be positive");
  require(finite_positive(options.minimum_k), "minimum_k must be positive");
  require(finite_positive(options.minimum_epsilon), "minimum_epsilon must be positive");
  require(finite_positive(options.maximum_viscosity_ratio),
          "maximum_viscosity_ratio must be positive");
  require(std::isfinite(options.wall_function_distance) && options.wall_function_distance >= 0.0,
          "wall_function_distance must be >= 0");
  require(options.implicit_sweeps >= 0 && options.implicit_sweeps <= 100,
          "implicit_sweeps must lie in [0, 100]");
  const std::size_t n = grid.cell_count();
  k_.assign(n, std::max(options.initial_k, options.minimum_k));
  epsilon_.assign(n, std::max(options.initial_epsilon, options.minimum_epsilon));
  for (auto* v : {&eddy_viscosity_, &model_viscosity_, &friction_velocity_, &wall_y_,
                  &wall_viscosity_, &strain_modulus_, &a_s_, &u_star_})
    v->assign(n, 0.0);
  k_next_ = k_;
  epsilon_next_ = epsilon_;
}

void RealizableKEpsilon::check(const TurbulenceFields& f) const {
  require(f.grid && f.geometry && f.velocity && f.density && f.viscosity && f.wall_distance,
          "a field is missing");
  require(f.grid->nx == grid_.nx && f.grid->ny == grid_.ny && f.grid->nz == grid_.nz &&
              f.grid->h == grid_.h,
          "the fields belong to another grid");
  const std::size_t n = grid_.cell_count();
  require(f.density->size() == n && f.viscosity->size() == n && f.wall_distance->size() == n &&
              f.geometry->open.size() == n,
          "a cell field has the wrong size");
  for (int d = 0; d < 3; ++d)
    require((*f.velocity)[d].size() == grid_.face_count(d) &&
                f.geometry->aperture[d].size() == grid_.face_count(d),
            "a face field has the wrong size");
  require(std::isfinite(f.wall_angular_velocity), "wall_angular_velocity is not finite");
  require(std::isfinite(f.frame_angular_velocity), "frame_angular_velocity is not finite");
}

// Stage 1: the invariants of the mean velocity gradient that the model needs at cell centres:
// S = sqrt(2 S_ij S_ij), A_s (from W) and U*. The cells' centre velocities first (the mean of
// their two faces along each axis), then g_ab = d u_a / d x_b: across the cell for a = b, the
// central difference of the neighbours' centre velocities otherwise (velocity_gradient's
// formula, on the stored centre values).
void RealizableKEpsilon::compute_mean_flow(const TurbulenceFields& f) {
  const auto& open = f.geometry->open;
  const FaceField& u = *f.velocity;
  const int m = fluid_grid_margin;
  const bool threaded = grid_.cell_count() >= min_cells_for_threads;
  for (auto& v : centre_velocity_) v.resize(grid_.cell_count());
  const std::array<std::size_t, 3> face_step{face_stride(grid_, 0), face_stride(grid_, 1),
                                             face_stride(grid_, 2)};
#pragma omp parallel for collapse(2) schedule(static) if (threaded)
  for (int kk = 0; kk < grid_.nz; ++kk)
    for (int jj = 0; jj < grid_.ny; ++jj)
      for (int ii = 0; ii < grid_.nx; ++ii) {
        const std::size_t i = grid_.cell(ii, jj, kk);
        for (int a = 0; a < 3; ++a) {
          const std::size_t low = grid_.face(a, ii, jj, kk);
          centre_velocity_[a][i] = 0.5 * (u[a][low] + u[a][low + face_step[a]]);
        }
      }
  const std::array<std::ptrdiff_t, 3> step{1, grid_.nx,
                                           static_cast<std::ptrdiff_t>(grid_.nx) * grid_.ny};
#pragma omp parallel for collapse(2) schedule(static) if (threaded)
  for (int kk = 0; kk < grid_.nz; ++kk)
    for (int jj = 0; jj < grid_.ny; ++jj)
      for (int ii = 0; ii < grid_.nx; ++ii) {
        const std::size_t i = grid_.cell(ii, jj, kk);
        const bool interior = ii >= m && ii < grid_.nx - m && jj >= m && jj < grid_.ny - m &&
                              kk >= m && kk < grid_.nz - m;
        if (!interior || !(open[i] > 0.0)) {
          strain_modulus_[i] = a_s_[i] = u_star_[i] = 0.0;
          continue;
        }
        Tensor3 grad{};
        for (int a = 0; a < 3; ++a)
          for (int b = 0; b < 3; ++b) {
            if (a == b) {
              const std::size_t low = grid_.face(a, ii, jj, kk);
              grad[a][a] = (u[a][low + face_step[a]] - u[a][low]) / grid_.h;
            } else {
              const std::vector<double>& centre = centre_velocity_[a];
              grad[a][b] =
                  (centre[static_cast<std::size_t>(static_cast<std::ptrdiff_t>(i) + step[b])] -
                   centre[static_cast<std::size_t>(static_cast<std::ptrdiff_t>(i) - step[b])]) /
                  (2.0 * grid_.h);
            }
          }
        // The frame's rigid rotation omega z x q has d(u_x)/dy = -omega, d(u_y)/dx = omega.
        grad[0][1] -= f.frame_angular_velocity;
        grad[1][0] += f.frame_angular_velocity;
        const Tensor3 s = strain_rate(grad);
        strain_modulus_[i] = strain_rate_modulus(s);
        a_s_[i] = realizable_a_s(strain_invariant_w(s));
        u_star_[i] = realizable_u_star(s, rotation_rate(grad));
      }
}

// Stage 2: the realizable mu_t = rho C_mu k^2 / eps of the current k and eps, capped.
void RealizableKEpsilon::compute_model_viscosity(const TurbulenceFields& f) {
  const auto& open = f.geometry->open;
  const auto& rho = *f.density;
  const auto& mu = *f.viscosity;
  const auto n = static_cast<std::ptrdiff_t>(grid_.cell_count());
  const bool threaded = grid_.cell_count() >= min_cells_for_threads;
#pragma omp parallel for schedule(static) if (threaded)
  for (std::ptrdiff_t c = 0; c < n; ++c) {
    const auto i = static_cast<std::size_t>(c);
    model_viscosity_[i] =
        open[i] > 0.0
            ? std::min(realizable_eddy_viscosity(rho[i], k_[i], epsilon_[i], a_s_[i], u_star_[i]),
                       options_.maximum_viscosity_ratio * mu[i])
            : 0.0;
  }
}

// Stage 3: the wall functions. In each open cell whose centre is within wall_function_distance
// cells of the wall: the distance y, u_tau from the tangential velocity relative to the wall's
// rigid motion by the log (or linear) law, and the wall-function viscosity.
void RealizableKEpsilon::compute_wall_functions(const TurbulenceFields& f) {
  const auto& open = f.geometry->open;
  const auto& distance = *f.wall_distance;
  const auto& rho = *f.density;
  const auto& mu = *f.viscosity;
  const double omega = f.wall_angular_velocity;
  const double h = grid_.h;
  const double reach = options_.wall_function_distance * h;
  const int m = fluid_grid_margin;
  const bool threaded = grid_.cell_count() >= min_cells_for_threads;
#pragma omp parallel for collapse(2) schedule(static) if (threaded)
  for (int kk = 0; kk < grid_.nz; ++kk)
    for (int jj = 0; jj < grid_.ny; ++jj)
      for (int ii = 0; ii < grid_.nx; ++ii) {
        const Index3 c{ii, jj, kk};
        const std::size_t i = cell_at(grid_, c);
        wall_y_[i] = friction_velocity_[i] = wall_viscosity_[i] = 0.0;
        const bool interior = ii >= m && ii < grid_.nx - m && jj >= m && jj < grid_.ny - m &&
                              kk >= m && kk < grid_.nz - m;
        if (!interior || !(open[i] > 0.0) || !(distance[i] < reach)) continue;
        const double y = std::max(distance[i], 0.5 * open[i] * h);

        // Velocity relative to the wall's rigid motion at the centre, omega z x x_c.
        const Vec3 x = grid_.cell_centre(ii, jj, kk);
        const Vec3 wall_velocity{-omega * x.y, omega * x.x, 0.0};
        Vec3 slip;
        Vec3 normal;  // along grad(wall_distance), into the fluid
        for (int d = 0; d < 3; ++d) {
          slip[d] = centre_velocity(grid_, *f.velocity, d, c) - wall_velocity[d];
          normal[d] = (distance[cell_at(grid_, shifted(c, d, 1))] -
                       distance[cell_at(grid_, shifted(c, d, -1))]) /
                      (2.0 * h);
        }
        const double normal_length = norm(normal);
        if (normal_length > 0.0) {
          normal = normal / normal_length;
          slip -= dot(slip, normal) * normal;
        }
        const double speed = norm(slip);
        const double u_tau = log_law_friction_velocity(speed, y, mu[i] / rho[i]);
        wall_y_[i] = y;
        friction_velocity_[i] = u_tau;
        wall_viscosity_[i] = wall_function_eddy_viscosity(rho[i], mu[i], u_tau, speed, y);
      }
}

// Stage 4: one explicit step of advection and diffusion, then the sources, production
// explicit and destruction implicit; in wall cells the log-law production and eps.
void RealizableKEpsilon::transport_and_sources(const TurbulenceFields& f, double dt) {
  const auto& open = f.geometry->open;
  const auto& aperture = f.geometry->aperture;
  const auto& u = *f.velocity;
  const auto& rho = *f.density;
  const auto& mu = *f.viscosity;
  const double h = grid_.h;
  const bool second_order = options_.advection == Advection::van_leer;
  const int m = fluid_grid_margin;
  const bool threaded = grid_.cell_count() >= min_cells_for_threads;
  std::size_t clipped = 0;
#pragma omp parallel for collapse(2) schedule(static) reduction(+ : clipped) if (threaded)
  for (int kk = 0; kk < grid_.nz; ++kk)
    for (int jj = 0; jj < grid_.ny; ++jj)
      for (int ii = 0; ii < grid_.nx; ++ii) {
        const Index3 c{ii, jj, kk};
        const std::size_t i = cell_at(grid_, c);
        k_next_[i] = k_[i];
        epsilon_next_[i] = epsilon_[i];
        const bool interior = ii >= m && ii < grid_.nx - m && jj >= m && jj < grid_.ny - m &&
                              kk >= m && kk < grid_.nz - m;
        if (!interior || !(open[i] > 0.0)) continue;

        // Transport: V dphi/dt = -sum_f F_f (phi_f - phi_c) + (1/rho) sum_f Gamma_f A_f dphi/h
        // over the open faces, F_f the outward volume flux.
        const double volume = open[i] * grid_.cell_volume();
        const double k_c = k_[i], eps_c = epsilon_[i];
        const double gamma_k = mu[i] + model_viscosity_[i] / realizable_ke::sigma_k;
        const double gamma_eps = mu[i] + model_viscosity_[i] / realizable_ke::sigma_epsilon;
        double k_rate = 0.0, eps_rate = 0.0;
        for (int d = 0; d < 3; ++d)
          for (int side : {-1, 1}) {
            const std::size_t face = face_at(grid_, d, side < 0 ? c : shifted(c, d, 1));
            const double area = aperture[d][face] * grid_.face_area();
            const Index3 nb = shifted(c, d, side);
            const std::size_t n = cell_at(grid_, nb);
            if (!(area > 0.0) || !(open[n] > 0.0)) continue;
            const double outflux = side * u[d][face] * area;

            // Upwind cell U, downwind D, and the cell UU behind U, if it is open and joined.
            const bool outflow = outflux >= 0.0;
            const Index3 upwind = outflow ? c : nb;
            const Index3 behind = shifted(upwind, d, outflow ? -side : side);
            const std::size_t uw = cell_at(grid_, upwind), dw = outflow ? n : i;
            const std::size_t uu = cell_at(grid_, behind);
            const std::size_t behind_face =
                face_at(grid_, d, (outflow ? -side : side) < 0 ? upwind : behind);
            double k_face = k_[uw], eps_face = epsilon_[uw];
            if (second_order && open[uu] > 0.0 && aperture[d][behind_face] > 0.0) {
              k_face = van_leer_face_value(k_[uu], k_[uw], k_[dw]);
              eps_face = van_leer_face_value(epsilon_[uu], epsilon_[uw], epsilon_[dw]);
            }
            k_rate -= outflux * (k_face - k_c) / volume;
            eps_rate -= outflux * (eps_face - eps_c) / volume;

            const double conductance = area / (h * rho[i] * volume);
            const double gamma_k_nb = mu[n] + model_viscosity_[n] / realizable_ke::sigma_k;
            const double gamma_eps_nb = mu[n] + model_viscosity_[n] / realizable_ke::sigma_epsilon;
            k_rate += harmonic_mean(gamma_k, gamma_k_nb) * conductance * (k_[n] - k_c);
            eps_rate +=
                harmonic_mean(gamma_eps, gamma_eps_nb) * conductance * (epsilon_[n] - eps_c);
          }
        const double k_star = k_c + dt * k_rate;
        const double eps_star = eps_c + dt * eps_rate;

        // Sources. phi^{n+1} (1 + dt D) = phi* + dt P with P >= 0 and D >= 0 from the old state.
        const double nu = mu[i] / rho[i];
        double k_raw = 0.0, eps_raw = 0.0;
        if (wall_y_[i] > 0.0) {
          // Wall functions: eps follows from the new k, its equation is not solved here.
          const double y = wall_y_[i];
          const double u_tau = friction_velocity_[i];
          const bool viscous_sublayer = wall_y_plus(u_tau, y, nu) < wall_law::laminar_y_plus;
          const double production =
              viscous_sublayer ? 0.0 : log_law_production(rho[i], u_tau, y) / rho[i];
          const double rate = viscous_sublayer ? viscous_sublayer_dissipation_rate(nu, y)
                                               : log_layer_dissipation_rate(k_c, y);
          k_raw = (k_star + dt * production) / (1.0 + dt * rate);
          const double k_new = floored(k_raw, options_.minimum_k);
          eps_raw = (viscous_sublayer ? viscous_sublayer_dissipation_rate(nu, y)
                                      : log_layer_dissipation_rate(k_new, y)) *
                    k_new;
        } else {
          const double s = strain_modulus_[i];
          const double production = model_viscosity_[i] * s * s / rho[i];
          k_raw = (k_star + dt * production) / (1.0 + dt * eps_c / k_c);
          const double c1 = realizable_c1(s * k_c / eps_c);
          eps_raw = (eps_star + dt * c1 * s * eps_c) /
                    (1.0 + dt * epsilon_destruction_rate(k_c, eps_c, nu));
        }
        if (!(k_raw >= options_.minimum_k) || !(eps_raw >= options_.minimum_epsilon)) ++clipped;
        k_next_[i] = floored(k_raw, options_.minimum_k);
        epsilon_next_[i] = floored(eps_raw, options_.minimum_epsilon);
      }
  std::swap(k_, k_next_);
  std::swap(epsilon_, epsilon_next_);
  clipped_cells_ = clipped;
}

// Stage 4, semi-implicit: per unit mass and open cell of volume V, for phi = k and eps,
//   (V/dt)(phi^{n+1} - phi^n) = sum_f a_f (phi_nb^{n+1} - phi_c^{n+1}) + V (P - R phi_c^{n+1}) + C,
// a_f = G_f + |F_f| on inflow faces (upwind, implicit) or G_f (diffusion, harmonic-mean Gamma
// as in the explicit stage), P and R the linearised sources of the explicit stage, and C the
// van Leer correction of the advective face values at time n (deferred), whose negative part
// goes onto the diagonal as (C / phi^n) phi^{n+1} (Patankar's rule), so that every coefficient
// is positive. The system is solved by Jacobi sweeps from phi^n: each sweep is a weighted mean
// of positive values and sources, so phi stays positive and bounded for any dt; one sweep is
// the point-implicit scheme. k first; then eps, with wall-function cells set from the new k and
// held.
void RealizableKEpsilon::implicit_transport_and_sources(const TurbulenceFields& f, double dt) {
  const auto& open = f.geometry->open;
  const auto& aperture = f.geometry->aperture;
  const auto& u = *f.velocity;
  const auto& rho = *f.density;
  const auto& mu = *f.viscosity;
  const double h = grid_.h;
  const bool second_order = options_.advection == Advection::van_leer;
  const int m = fluid_grid_margin;
  const bool threaded = grid_.cell_count() >= min_cells_for_threads;
  const std::size_t n_cells = grid_.cell_count();
  if (k_rhs_.size() != n_cells) {
    for (int s = 0; s < 6; ++s) {
      k_coefficient_[static_cast<std::size_t>(s)].assign(n_cells, 0.0);
      eps_coefficient_[static_cast<std::size_t>(s)].assign(n_cells, 0.0);
    }
    for (auto* v : {&k_rhs_, &k_diagonal_, &eps_rhs_, &eps_diagonal_}) v->assign(n_cells, 0.0);
  }
  const std::array<std::ptrdiff_t, 6> offset{-1,
                                             1,
                                             -static_cast<std::ptrdiff_t>(grid_.nx),
                                             static_cast<std::ptrdiff_t>(grid_.nx),
                                             -static_cast<std::ptrdiff_t>(grid_.nx) * grid_.ny,
                                             static_cast<std::ptrdiff_t>(grid_.nx) * grid_.ny};
  const auto unknown = [&](int ii, int jj, int kk, std::size_t i) {
    return ii >= m && ii < grid_.nx - m && jj >= m && jj < grid_.ny - m && kk >= m &&
           kk < grid_.nz - m && open[i] > 0.0;
  };

  // Assembly. The diffusivities mu + mu_t / sigma of every open cell first.
  gamma_k_.resize(n_cells);
  gamma_eps_.resize(n_cells);
#pragma omp parallel for schedule(static) if (threaded)
  for (std::ptrdiff_t c = 0; c < static_cast<std::ptrdiff_t>(n_cells); ++c) {
    const auto i = static_cast<std::size_t>(c);
    gamma_k_[i] = mu[i] + model_viscosity_[i] / realizable_ke::sigma_k;
    gamma_eps_[i] = mu[i] + model_viscosity_[i] / realizable_ke::sigma_epsilon;
  }
  const std::array<std::size_t, 3> cell_step{1, static_cast<std::size_t>(grid_.nx),
                                             static_cast<std::size_t>(grid_.nx) * grid_.ny};
  const std::array<std::size_t, 3> face_step{face_stride(grid_, 0), face_stride(grid_, 1),
                                             face_stride(grid_, 2)};
  const double face_area = grid_.face_area();
  // The terms of one face that joins two open cells, once per face, as its low cell sees them
  // (area 0 for any other face): the flux F = u a h^2 out of the low cell, the harmonic-mean
  // diffusivities, and the deferred corrections F (phi_VL - phi_U). The high cell sees -F and
  // the negated corrections, which are the values it would compute itself, bit for bit (the
  // harmonic mean is symmetric in its arguments, and the upwind cell, the cell behind it and
  // the van Leer value depend only on the sign of F; at F = 0 the corrections are zero either
  // way).
  const auto face_terms = [&](int d, std::size_t face, std::size_t lo, std::size_t hi,
                              FaceTerms& t) {
    const double area = aperture[d][face] * face_area;
    if (!(area > 0.0) || !(open[lo] > 0.0) || !(open[hi] > 0.0)) {
      t.area = 0.0;
      return;
    }
    t.area = area;
    t.flux = u[d][face] * area;
    t.k_gamma = harmonic_mean(gamma_k_[lo], gamma_k_[hi]);
    t.eps_gamma = harmonic_mean(gamma_eps_[lo], gamma_eps_[hi]);
    t.k_correction = t.eps_correction = 0.0;
    if (!second_order) return;
    // The cell behind the upwind one and the face between them.
    const bool forward = t.flux >= 0.0;
    const std::size_t uw = forward ? lo : hi, dw = forward ? hi : lo;
    const std::size_t uu = forward ? lo - cell_step[d] : hi + cell_step[d];
    const std::size_t behind_face = forward ? face - face_step[d] : face + face_step[d];
    if (open[uu] > 0.0 && aperture[d][behind_face] > 0.0) {
      t.k_correction = t.flux * (van_leer_face_value(k_[uu], k_[uw], k_[dw]) - k_[uw]);
      t.eps_correction =
          t.flux * (van_leer_face_value(epsilon_[uu], epsilon_[uw], epsilon_[dw]) - epsilon_[uw]);
    }
  };
  // Threads take contiguous slabs of planes; each keeps the terms of the z faces below and above
  // its plane, of the y faces below and above its row, and of the x face below its cell (a slab's
  // first plane computes its low z faces itself).
  const std::size_t plane = static_cast<std::size_t>(grid_.nx) * grid_.ny;
  const std::size_t row_length = static_cast<std::size_t>(grid_.nx);
  const std::size_t per_thread = 2 * plane + 2 * row_length;
  const int threads = threaded ? omp_get_max_threads() : 1;
  if (face_terms_.size() < per_thread * static_cast<std::size_t>(threads))
    face_terms_.resize(per_thread * static_cast<std::size_t>(threads));
#pragma omp parallel if (threaded)
  {
    FaceTerms* buffer = face_terms_.data() +
                        per_thread * static_cast<std::size_t>(threaded ? omp_get_thread_num() : 0);
    FaceTerms* z_low = buffer;
    FaceTerms* z_high = buffer + plane;
    FaceTerms* y_low = buffer + 2 * plane;
    FaceTerms* y_high = y_low + row_length;
    int previous_k = -2;
#pragma omp for schedule(static)
    for (int kk = m; kk < grid_.nz - m; ++kk) {
      if (kk != previous_k + 1)
        for (int jj = m; jj < grid_.ny - m; ++jj)
          for (int ii = m; ii < grid_.nx - m; ++ii) {
            const std::size_t i = grid_.cell(ii, jj, kk);
            face_terms(2, grid_.face(2, ii, jj, kk), i - cell_step[2], i,
                       z_low[i - static_cast<std::size_t>(kk) * plane]);
          }
      previous_k = kk;
      for (int jj = m; jj < grid_.ny - m; ++jj) {
        if (jj == m)
          for (int ii = m; ii < grid_.nx - m; ++ii) {
            const std::size_t i = grid_.cell(ii, jj, kk);
            face_terms(1, grid_.face(1, ii, jj, kk), i - cell_step[1], i,
                       y_low[static_cast<std::size_t>(ii)]);
          }
        FaceTerms x_low, x_high;
        {
          const std::size_t i = grid_.cell(m, jj, kk);
          face_terms(0, grid_.face(0, m, jj, kk), i - 1, i, x_low);
        }
        for (int ii = m; ii < grid_.nx - m; ++ii) {
          const std::size_t i = grid_.cell(ii, jj, kk);
          const std::size_t in_plane = i - static_cast<std::size_t>(kk) * plane;
          std::array<std::size_t, 3> low_face{grid_.face(0, ii, jj, kk), grid_.face(1, ii, jj, kk),
                                              grid_.face(2, ii, jj, kk)};
          face_terms(0, low_face[0] + face_step[0], i, i + 1, x_high);
          face_terms(1, low_face[1] + face_step[1], i, i + cell_step[1],
                     y_high[static_cast<std::size_t>(ii)]);
          face_terms(2, low_face[2] + face_step[2], i, i + cell_step[2], z_high[in_plane]);
          const FaceTerms* side_terms[6] = {&x_low,
                                            &x_high,
                                            &y_low[static_cast<std::size_t>(ii)],
                                            &y_high[static_cast<std::size_t>(ii)],
                                            &z_low[in_plane],
                                            &z_high[in_plane]};
          if (open[i] > 0.0) {
            const double volume = open[i] * grid_.cell_volume();
            const double k_c = k_[i], eps_c = epsilon_[i];
            const double h_rho = h * rho[i];
            double k_sum = 0.0, eps_sum = 0.0, k_correction = 0.0, eps_correction = 0.0;
            for (std::size_t s = 0; s < 6; ++s) {
              k_coefficient_[s][i] = eps_coefficient_[s][i] = 0.0;
              const FaceTerms& t = *side_terms[s];
              if (!(t.area > 0.0)) continue;
              // The cell is the face's high cell on its low sides (even slots).
              const bool high = (s & 1) == 0;
              const double inflow = std::max(high ? t.flux : -t.flux, 0.0);
              const double conductance = t.area / h_rho;
              k_coefficient_[s][i] = inflow + t.k_gamma * conductance;
              eps_coefficient_[s][i] = inflow + t.eps_gamma * conductance;
              k_sum += k_coefficient_[s][i];
              eps_sum += eps_coefficient_[s][i];
              if (high) {
                k_correction += t.k_correction;
                eps_correction += t.eps_correction;
              } else {
                k_correction -= t.k_correction;
                eps_correction -= t.eps_correction;
              }
            }
            const double nu = mu[i] / rho[i];
            const double inertia = volume / dt;
            double k_production = 0.0, k_rate = 0.0, eps_production = 0.0, eps_rate = 0.0;
            if (wall_y_[i] > 0.0) {
              const double y = wall_y_[i];
              const double u_tau = friction_velocity_[i];
              const bool viscous_sublayer = wall_y_plus(u_tau, y, nu) < wall_law::laminar_y_plus;
              k_production = viscous_sublayer ? 0.0 : log_law_production(rho[i], u_tau, y) / rho[i];
              k_rate = viscous_sublayer ? viscous_sublayer_dissipation_rate(nu, y)
                                        : log_layer_dissipation_rate(k_c, y);
            } else {
              const double s = strain_modulus_[i];
              k_production = model_viscosity_[i] * s * s / rho[i];
              k_rate = eps_c / k_c;
              eps_production = realizable_c1(s * k_c / eps_c) * s * eps_c;
              eps_rate = epsilon_destruction_rate(k_c, eps_c, nu);
            }
            k_rhs_[i] = inertia * k_c + volume * k_production + std::max(k_correction, 0.0);
            k_diagonal_[i] = inertia + k_sum + volume * k_rate + std::max(-k_correction, 0.0) / k_c;
            eps_rhs_[i] = inertia * eps_c + volume * eps_production + std::max(eps_correction, 0.0);
            eps_diagonal_[i] =
                inertia + eps_sum + volume * eps_rate + std::max(-eps_correction, 0.0) / eps_c;
          }
          x_low = x_high;
        }
        std::swap(y_low, y_high);
      }
      std::swap(z_low, z_high);
    }
  }
  // Red-black Gauss-Seidel sweeps in place over the unknown cells (held cells keep their
  // value): each colour reads only the other, so the result does not depend on the threads.
  const auto sweep = [&](const std::array<std::vector<double>, 6>& coefficient,
                         const std::vector<double>& rhs, const std::vector<double>& diagonal,
                         std::vector<double>& phi, bool hold_walls) {
    for (int colour = 0; colour < 2; ++colour) {
#pragma omp parallel for collapse(2) schedule(static) if (threaded)
      for (int kk = m; kk < grid_.nz - m; ++kk)
        for (int jj = m; jj < grid_.ny - m; ++jj)
          for (int ii = m + ((m + jj + kk + colour) & 1); ii < grid_.nx - m; ii += 2) {
            const std::size_t i = grid_.cell(ii, jj, kk);
            if (!(open[i] > 0.0) || (hold_walls && wall_y_[i] > 0.0)) continue;
            // Faces to closed cells have coefficient 0 (their neighbour is inside the box).
            double sum = rhs[i];
            for (std::size_t s = 0; s < 6; ++s)
              sum += coefficient[s][i] *
                     phi[static_cast<std::size_t>(static_cast<std::ptrdiff_t>(i) + offset[s])];
            phi[i] = sum / diagonal[i];
          }
    }
  };
  const int sweeps = options_.implicit_sweeps;
  for (int s = 0; s < sweeps; ++s) sweep(k_coefficient_, k_rhs_, k_diagonal_, k_, false);
    // eps in wall-function cells from the new k, then held.
#pragma omp parallel for collapse(2) schedule(static) if (threaded)
  for (int kk = 0; kk < grid_.nz; ++kk)
    for (int jj = 0; jj < grid_.ny; ++jj)
      for (int ii = 0; ii < grid_.nx; ++ii) {
        const std::size_t i = grid_.cell(ii, jj, kk);
        if (!unknown(ii, jj, kk, i) || !(wall_y_[i] > 0.0)) continue;
        const double y = wall_y_[i];
        const double nu = mu[i] / rho[i];
        const bool viscous_sublayer =
            wall_y_plus(friction_velocity_[i], y, nu) < wall_law::laminar_y_plus;
        const double k_new = floored(k_[i], options_.minimum_k);
        epsilon_[i] = (viscous_sublayer ? viscous_sublayer_dissipation_rate(nu, y)
                                        : log_layer_dissipation_rate(k_new, y)) *
                      k_new;
      }
  for (int s = 0; s < sweeps; ++s) sweep(eps_coefficient_, eps_rhs_, eps_diagonal_, epsilon_, true);
  std::size_t clipped = 0;
#pragma omp parallel for schedule(static) reduction(+ : clipped) if (threaded)
  for (std::ptrdiff_t c = 0; c < static_cast<std::ptrdiff_t>(n_cells); ++c) {
    const auto i = static_cast<std::size_t>(c);
    if (!(open[i] > 0.0)) continue;
    if (!(k_[i] >= options_.minimum_k) || !(epsilon_[i] >= options_.minimum_epsilon)) ++clipped;
    k_[i] = floored(k_[i], options_.minimum_k);
    epsilon_[i] = floored(epsilon_[i], options_.minimum_epsilon);
  }
  clipped_cells_ = clipped;
}

// Stage 5: what the momentum equation sees, the wall-function viscosity in wall cells and the
// model's elsewhere.
void RealizableKEpsilon::compute_eddy_viscosity(const TurbulenceFields& f) {
  const auto& open = f.geometry->open;
  const auto n = static_cast<std::ptrdiff_t>(grid_.cell_count());
  const bool threaded = grid_.cell_count() >= min_cells_for_threads;
#pragma omp parallel for schedule(static) if (threaded)
  for (std::ptrdiff_t c = 0; c < n; ++c) {
    const auto i = static_cast<std::size_t>(c);
    eddy_viscosity_[i] =
        !(open[i] > 0.0) ? 0.0 : (wall_y_[i] > 0.0 ? wall_viscosity_[i] : model_viscosity_[i]);
  }
}

void RealizableKEpsilon::advance(const TurbulenceFields& fields, double dt) {
  check(fields);
  require(finite_positive(dt), "dt must be positive");
  compute_mean_flow(fields);
  compute_model_viscosity(fields);
  compute_wall_functions(fields);
  if (options_.implicit_sweeps > 0)
    implicit_transport_and_sources(fields, dt);
  else
    transport_and_sources(fields, dt);
  compute_model_viscosity(fields);
  compute_eddy_viscosity(fields);
}

void RealizableKEpsilon::advance_again(const TurbulenceFields& fields, double dt) {
  check(fields);
  require(finite_positive(dt), "dt must be positive");
  // The model viscosity of the present k and eps is the one the last advance() ended with.
  if (options_.implicit_sweeps > 0)
    implicit_transport_and_sources(fields, dt);
  else
    transport_and_sources(fields, dt);
  compute_model_viscosity(fields);
  compute_eddy_viscosity(fields);
}

void RealizableKEpsilon::update_eddy_viscosity(const TurbulenceFields& fields) {
  check(fields);
  compute_mean_flow(fields);
  compute_model_viscosity(fields);
  compute_wall_functions(fields);
  compute_eddy_viscosity(fields);
}

double RealizableKEpsilon::max_stable_dt(const TurbulenceFields& f) const {
  check(f);
  const auto& open = f.geometry->open;
  const auto& aperture = f.geometry->aperture;
  const auto& u = *f.velocity;
  const auto& rho = *f.density;
  const auto& mu = *f.viscosity;
  const double h = grid_.h;
  const bool second_order = options_.advection == Advection::van_leer;
  const int m = fluid_grid_margin;
  const bool threaded = grid_.cell_count() >= min_cells_for_threads;
  // sigma_k <= sigma_eps: the k equation has the larger diffusivity.
  static_assert(realizable_ke::sigma_k <= realizable_ke::sigma_epsilon);
  double largest_rate = 0.0;  // 1 / s
#pragma omp parallel for collapse(2) schedule(static) reduction(max : largest_rate) if (threaded)
  for (int kk = m; kk < grid_.nz - m; ++kk)
    for (int jj = m; jj < grid_.ny - m; ++jj)
      for (int ii = m; ii < grid_.nx - m; ++ii) {
        const Index3 c{ii, jj, kk};
        const std::size_t i = cell_at(grid_, c);
        if (!(open[i] > 0.0)) continue;
        const double volume = open[i] * grid_.cell_volume();
        const double gamma = mu[i] + model_viscosity_[i] / realizable_ke::sigma_k;
        double rate = 0.0;
        for (int d = 0; d < 3; ++d)
          for (int side : {-1, 1}) {
            const std::size_t face = face_at(grid_, d, side < 0 ? c : shifted(c, d, 1));
            const double area = aperture[d][face] * grid_.face_area();
            const std::size_t n = cell_at(grid_, shifted(c, d, side));
            if (!(area > 0.0) || !(open[n] > 0.0)) continue;
            const double outflux = side * u[d][face] * area;
            if (second_order || outflux < 0.0) rate += std::abs(outflux) / volume;
            const double gamma_nb = mu[n] + model_viscosity_[n] / realizable_ke::sigma_k;
            rate += harmonic_mean(gamma, gamma_nb) * area / (h * rho[i] * volume);
          }
        largest_rate = std::max(largest_rate, rate);
      }
  return largest_rate > 0.0 ? 1.0 / largest_rate : std::numeric_limits<double>::infinity();
}

void RealizableKEpsilon::set_state(std::vector<double> k, std::vector<double> epsilon) {
  const std::size_t n = grid_.cell_count();
  require(k.size() == n && epsilon.size() == n, "set_state needs one k and one eps per cell");
  for (std::size_t i = 0; i < n; ++i)
    require(finite_positive(k[i]) && finite_positive(epsilon[i]),
            "set_state needs positive, finite k and eps");
  k_ = std::move(k);
  epsilon_ = std::move(epsilon);
}

void RealizableKEpsilon::save(std::ostream& out) const {
  write_value(out, checkpoint_magic);
  write_value(out, checkpoint_version);
  write_value<std::int32_t>(out, grid_.nx);
  write_value<std::int32_t>(out, grid_.ny);
  write_value<std::int32_t>(out, grid_.nz);
  write_vector(out, k_);
  write_vector(out, epsilon_);
  write_vector(out, eddy_viscosity_);
  write_vector(out, model_viscosity_);
  write_vector(out, friction_velocity_);
}

void RealizableKEpsilon::load(std::istream& in) {
  if (read_value<std::uint32_t>(in) != checkpoint_magic)
    throw std::runtime_error("checkpoint: no k-epsilon state here");
  if (read_value<std::uint32_t>(in) != checkpoint_version)
    throw std::runtime_error("checkpoint: k-epsilon state of another version");
  const auto nx = read_value<std::int32_t>(in);
  const auto ny = read_value<std::int32_t>(in);
  const auto nz = read_value<std::int32_t>(in);
  if (nx != grid_.nx || ny != grid_.ny || nz != grid_.nz)
    throw std::runtime_error("checkpoint: k-epsilon state of another grid");
  std::vector<double> k, epsilon, eddy_viscosity, model_viscosity, friction_velocity;
  read_vector(in, k);
  read_vector(in, epsilon);
  read_vector(in, eddy_viscosity);
  read_vector(in, model_viscosity);
  read_vector(in, friction_velocity);
  const std::size_t n = grid_.cell_count();
  if (k.size() != n || epsilon.size() != n || eddy_viscosity.size() != n ||
      model_viscosity.size() != n || friction_velocity.size() != n)
    throw std::runtime_error("checkpoint: k-epsilon arrays of the wrong size");
  k_ = std::move(k);
  epsilon_ = std::move(epsilon);
  eddy_viscosity_ = std::move(eddy_viscosity);
  model_viscosity_ = std::move(model_viscosity);
  friction_velocity_ = std::move(friction_velocity);
}

}  // namespace millsim
