#include "coupling/fluid_coupling.hpp"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <stdexcept>

namespace millsim {

namespace {

double sphere_volume(double radius) {
  return 4.0 / 3.0 * M_PI * radius * radius * radius;
}

}  // namespace

FluidCoupling::FluidCoupling(FlowSolver& flow, const CouplingSettings& settings,
                             double particle_diameter)
    : flow_(flow),
      settings_(settings),
      diameter_(particle_diameter),
      kernel_(flow.grid(), flow.geometry(), flow.active_faces(), particle_diameter,
              settings.kernel) {
  if (!(settings.min_fluid_fraction > 0.0 && settings.min_fluid_fraction < 1.0))
    throw std::invalid_argument("coupling: the smallest fluid fraction must lie in (0, 1)");
  volume_unit_ = sphere_volume(0.5 * particle_diameter) /
                 (settings.kernel.sample_points * std::ldexp(1.0, 30));
  // Share of each cell's momentum exchange that reaches momentum faces (1 inside, 0 where
  // both faces of a direction are walls), smoothed by the kernel: sampled at a particle it is
  // the share omega of its kernel over fluid that carries momentum (docs/coupling.md sec. 4).
  for (int d = 0; d < 3; ++d) {
    momentum_share_[d] = kernel_.to_cells(std::vector<double>(flow.grid().face_count(d), 1.0), d);
    kernel_.smooth(momentum_share_[d]);
  }
  stage_deposit_ = timers_.stage("deposition");
  stage_interpolate_ = timers_.stage("interpolation");
  stage_fluid_ = timers_.stage("fluid");
}

// The interval's samples are summed in integers of volume_unit_ (a 2^30th of a 29th of the
// nominal particle's volume), each thread into its own array: integer sums do not depend on
// the order of the additions, so the result is the same bit for bit for any thread count.
// (Atomic adds to one array cost 3.2 ms per deposit of the quick case's 8,307 balls.)
void FluidCoupling::deposit(const Particles& particles, const FrameMotion& frame) {
  ScopedStage timer(timers_, stage_deposit_);
  const std::size_t n = particles.size();
  const int m = kernel_.sample_count();
  const double per_point = 1.0 / (m * volume_unit_);
  const std::size_t cells_total = flow_.grid().cell_count();
  // One buffer per thread, made before the threads start (a resize inside the parallel region
  // would move the buffers other threads are writing).
  const auto threads = static_cast<std::size_t>(omp_get_max_threads());
  if (volume_units_.size() < threads) volume_units_.resize(threads);
#pragma omp parallel
  {
    const auto t = static_cast<std::size_t>(omp_get_thread_num());
    std::vector<std::int64_t>& mine = volume_units_[t];
    if (mine.size() != cells_total) mine.assign(cells_total, 0);
#pragma omp for schedule(static)
    for (std::size_t p = 0; p < n; ++p) {
      std::size_t cells[29];
      kernel_.point_cells(frame_position(frame, particles.position[p]), particles.radius[p], cells);
      const auto share =
          static_cast<std::int64_t>(std::llround(sphere_volume(particles.radius[p]) * per_point));
      for (int k = 0; k < m; ++k) mine[cells[k]] += share;
    }
  }
  ++samples_;
}

std::vector<double> FluidCoupling::take_mean_deposit() {
  if (samples_ == 0) throw std::logic_error("coupling: no deposit since the last fluid step");
  const auto cells = static_cast<std::ptrdiff_t>(flow_.grid().cell_count());
  std::vector<double> mean(static_cast<std::size_t>(cells));
  const double scale = volume_unit_ / samples_;
  // Integer sums: the same for any order of the threads' buffers.
#pragma omp parallel for schedule(static)
  for (std::ptrdiff_t c = 0; c < cells; ++c) {
    std::int64_t total = 0;
    for (std::vector<std::int64_t>& units : volume_units_) {
      if (units.size() != mean.size()) continue;
      total += units[c];
      units[c] = 0;
    }
    mean[c] = static_cast<double>(total) * scale;
  }
  samples_ = 0;
  return mean;
}

double FluidCoupling::fluid_fraction_of(const std::vector<double>& volume,
                                        std::vector<double>& eps) const {
  std::vector<double> smoothed = volume;
  kernel_.smooth(smoothed);
  const std::vector<double>& open = flow_.geometry().open;
  const double h3 = flow_.grid().cell_volume(), lowest = settings_.min_fluid_fraction;
  eps.assign(smoothed.size(), 1.0);
  const auto cells = static_cast<std::ptrdiff_t>(smoothed.size());
#pragma omp parallel for schedule(static)
  for (std::ptrdiff_t c = 0; c < cells; ++c)
    if (open[c] != 0.0) eps[c] = 1.0 - smoothed[c] / (open[c] * h3);
  // The clipped volume summed in cell order (the same bits on any thread count).
  double clipped = 0.0;
  for (std::ptrdiff_t c = 0; c < cells; ++c)
    if (open[c] != 0.0 && eps[c] < lowest) {
      clipped += (lowest - eps[c]) * open[c] * h3;
      eps[c] = lowest;
    }
  return clipped;
}

void FluidCoupling::keep_solid_fraction(const std::vector<double>& eps) {
  solid_fraction_.resize(eps.size());
  const auto cells = static_cast<std::ptrdiff_t>(eps.size());
#pragma omp parallel for schedule(static)
  for (std::ptrdiff_t c = 0; c < cells; ++c) solid_fraction_[c] = 1.0 - eps[c];
}

void FluidCoupling::start(const Particles& particles, const FrameMotion& frame) {
  for (std::vector<std::int64_t>& units : volume_units_) std::fill(units.begin(), units.end(), 0);
  samples_ = 0;
  deposit(particles, frame);
  std::vector<double> eps;
  last_.clipped_volume = fluid_fraction_of(take_mean_deposit(), eps);
  keep_solid_fraction(eps);
  flow_.start_fluid_fraction(eps);
}

void FluidCoupling::locate(const Particles& particles, const FrameMotion& frame) {
  const std::size_t n = particles.size(), m = static_cast<std::size_t>(kernel_.sample_count());
  point_cells_.resize(n * m);
#pragma omp parallel for schedule(static)
  for (std::size_t p = 0; p < n; ++p)
    kernel_.point_cells(frame_position(frame, particles.position[p]), particles.radius[p],
                        &point_cells_[p * m]);
  // The points by cell (a counting sort, stable: particle-major within each cell).
  const std::size_t cells = flow_.grid().cell_count();
  cell_points_.assign(cells + 1, 0);
  for (std::size_t c : point_cells_) ++cell_points_[c + 1];
  for (std::size_t c = 0; c < cells; ++c) cell_points_[c + 1] += cell_points_[c];
  point_particle_.resize(point_cells_.size());
  fill_.assign(cell_points_.begin(), cell_points_.end() - 1);
  for (std::size_t e = 0; e < point_cells_.size(); ++e)
    point_particle_[fill_[point_cells_[e]]++] = static_cast<std::uint32_t>(e / m);
}

// D: each particle's value in equal shares to the cells of its points, gathered per cell in
// the particles' order (the same sums as a scatter over the particles in order).
void FluidCoupling::deposit_located(const std::vector<double>& per_particle,
                                    std::vector<double>& field) const {
  const std::size_t m = static_cast<std::size_t>(kernel_.sample_count());
  const double share = 1.0 / static_cast<double>(m);
  const auto cells = static_cast<std::ptrdiff_t>(cell_points_.size()) - 1;
#pragma omp parallel for schedule(static)
  for (std::ptrdiff_t c = 0; c < cells; ++c) {
    const std::uint32_t begin = cell_points_[c], end = cell_points_[c + 1];
    if (begin == end) continue;
    double sum = field[c];
    for (std::uint32_t e = begin; e < end; ++e) sum += per_particle[point_particle_[e]] * share;
    field[c] = sum;
  }
}

// D^T: the mean of a field over each particle's points.
std::vector<double> FluidCoupling::sample_located(const std::vector<double>& field) const {
  const std::size_t m = static_cast<std::size_t>(kernel_.sample_count());
  const std::size_t n = point_cells_.size() / m;
  std::vector<double> out(n);
#pragma omp parallel for schedule(static)
  for (std::size_t p = 0; p < n; ++p) {
    double sum = 0.0;
    for (std::size_t k = 0; k < m; ++k) sum += field[point_cells_[p * m + k]];
    out[p] = sum / static_cast<double>(m);
  }
  return out;
}

std::vector<double> FluidCoupling::cell_field_at_particles(std::vector<double> cells) const {
  kernel_.smooth(cells);
  return sample_located(cells);
}

std::vector<double> FluidCoupling::face_component_at_particles(const std::vector<double>& faces,
                                                               int d) const {
  return cell_field_at_particles(kernel_.to_cells(faces, d));
}

FlowStepInfo FluidCoupling::advance(const Particles& particles, double dt,
                                    const FrameMotion& frame) {
  exchange_to_fluid(particles, dt, frame);
  const FlowStepInfo info = step_fluid(dt);
  forces_on_particles(particles, frame);
  return info;
}

void FluidCoupling::exchange_to_fluid(const Particles& particles, double dt,
                                      const FrameMotion& frame) {
  const std::size_t n = particles.size();
  const FluidGrid& g = flow_.grid();
  const double h3 = g.cell_volume();
  const FluidProperties& fluid = flow_.fluid();
  last_ = ExchangeTotals{};
  std::vector<double> eps_new;
  {
    // 1. The interval's mean deposit gives eps at its end.
    if (samples_ == 0) deposit(particles, frame);
    ScopedStage timer(timers_, stage_deposit_);
    last_.clipped_volume = fluid_fraction_of(take_mean_deposit(), eps_new);
    keep_solid_fraction(eps_new);
    locate(particles, frame);
  }
  // 1b. The fluid's eps follows the particles' eps through a first-order filter (implicit
  //     Euler over dt): it keeps the charge's motion and removes the contact-scale jitter
  //     whose d(eps)/dt would otherwise drive pressure spikes (docs/coupling.md section 5).
  //     The drag keeps the particles' own eps.
  eps_fluid_ = eps_new;
  if (settings_.fluid_fraction_time > 0.0 && flow_.porous()) {
    const double follow = dt / (settings_.fluid_fraction_time + dt);
    const std::vector<double>& before = flow_.fluid_fraction();
#pragma omp parallel for schedule(static)
    for (std::size_t c = 0; c < eps_fluid_.size(); ++c)
      eps_fluid_[c] = before[c] + follow * (eps_new[c] - before[c]);
  }
  {
    // 2. Drag coefficients from the fluid state u^n at the particles, and the fluid's
    //    implicit source from the same coefficients and kernel (docs/coupling.md section 4).
    ScopedStage timer(timers_, stage_interpolate_);
    std::array<std::vector<double>, 3> u;
    for (int d = 0; d < 3; ++d)
      u[d] = smoothed_velocity_valid_ ? sample_located(smoothed_velocity_[d])
                                      : face_component_at_particles(flow_.velocity()[d], d);
    const std::vector<double> alpha = cell_field_at_particles(flow_.slurry_fraction());
    const std::vector<double> eps = sample_located(eps_new);
    // The particles' velocities relative to the fluid's frame (the lab's own in the lab).
    frame_velocity_.resize(n);
#pragma omp parallel for schedule(static)
    for (std::size_t p = 0; p < n; ++p)
      frame_velocity_[p] = frame_velocity(frame, frame_position(frame, particles.position[p]),
                                          particles.velocity[p]);
    drag_coefficient_.resize(n);
#pragma omp parallel for schedule(static)
    for (std::size_t p = 0; p < n; ++p) {
      const double a = std::clamp(alpha[p], 0.0, 1.0);
      DragInput in;
      in.fluid_fraction = std::clamp(eps[p], settings_.min_fluid_fraction, 1.0);
      in.diameter = 2.0 * particles.radius[p];
      in.fluid_density = a * fluid.slurry_density + (1.0 - a) * fluid.air_density;
      in.fluid_viscosity = a * fluid.slurry_viscosity + (1.0 - a) * fluid.air_viscosity;
      in.slip_speed = norm(Vec3{u[0][p], u[1][p], u[2][p]} - frame_velocity_[p]);
      drag_coefficient_[p] = drag_coefficient(settings_.drag, in);
    }
    FaceField beta = make_face_field(g), beta_v = make_face_field(g);
    std::vector<double> cell(g.cell_count());
    std::vector<double> per_particle(n);
    for (int d = -1; d < 3; ++d) {
      std::fill(cell.begin(), cell.end(), 0.0);
      for (std::size_t p = 0; p < n; ++p)
        per_particle[p] = drag_coefficient_[p] * (d < 0 ? 1.0 : frame_velocity_[p][d]);
      deposit_located(per_particle, cell);
      kernel_.smooth(cell);
      for (double& v : cell) v /= h3;
      if (d < 0) {
        for (int e = 0; e < 3; ++e) kernel_.add_to_faces(cell, e, beta[e]);
      } else {
        kernel_.add_to_faces(cell, d, beta_v[d]);
      }
    }
    // Per unit fluid volume (model A divides the momentum equation by eps_f).
    FaceField coefficient = make_face_field(g), velocity = make_face_field(g);
    for (int d = 0; d < 3; ++d) {
      const std::size_t stride = cell_stride(g, d);
      const auto nd = g.face_dims(d);
#pragma omp parallel for schedule(static)
      for (int k = 0; k < nd[2]; ++k)
        for (int j = 0; j < nd[1]; ++j)
          for (int i = 0; i < nd[0]; ++i) {
            const std::size_t f = g.face(d, i, j, k);
            if (beta[d][f] == 0.0) continue;
            const std::size_t hi = g.cell(i, j, k), lo = hi - stride;
            const double eps_face = 0.5 * (eps_fluid_[hi] + eps_fluid_[lo]);
            coefficient[d][f] = beta[d][f] / eps_face;
            velocity[d][f] = beta_v[d][f] / beta[d][f];
          }
    }
    flow_.set_momentum_exchange(coefficient, velocity);
    // The source the fluid will feel, sum_f beta_f (v_f - u_f^{n+1}) h^3, needs u^{n+1}:
    // keep beta and beta v.
    beta_ = std::move(beta);
    beta_v_ = std::move(beta_v);
  }
}

FlowStepInfo FluidCoupling::step_fluid(double dt) {
  const FluidGrid& g = flow_.grid();
  FlowStepInfo info;
  {
    // 3. The fluid step, in equal sub-steps if its stability limit is below dt; eps goes
    //    linearly from the last step's value to the new one.
    ScopedStage timer(timers_, stage_fluid_);
    smoothed_velocity_valid_ = false;
    const std::vector<double> eps_old = flow_.porous() ? flow_.fluid_fraction() : eps_fluid_;
    flow_.set_fluid_fraction(eps_fluid_);
    const double stable = flow_.stable_step();
    const int sub = std::max(1, static_cast<int>(std::ceil(dt / stable - 1e-9)));
    std::vector<double> eps_sub(eps_fluid_.size());
    mean_velocity_ = make_face_field(g);
    for (int s = 1; s <= sub; ++s) {
      if (sub > 1) {
        const double w = static_cast<double>(s) / sub;
#pragma omp parallel for schedule(static)
        for (std::size_t c = 0; c < eps_sub.size(); ++c)
          eps_sub[c] = eps_old[c] + w * (eps_fluid_[c] - eps_old[c]);
        flow_.set_fluid_fraction(eps_sub);
      }
      const FlowStepInfo step = flow_.step(dt / sub);
      // The drag impulse the fluid received is beta (v - u) summed over the sub-steps with u
      // at each one's end: the particles get the same with the mean of those u.
      for (int d = 0; d < 3; ++d) {
        const std::vector<double>& u = flow_.velocity()[d];
        std::vector<double>& m = mean_velocity_[d];
#pragma omp parallel for schedule(static)
        for (std::size_t f = 0; f < u.size(); ++f) m[f] += u[f] / sub;
      }
      info.pressure_iterations += step.pressure_iterations;
      info.pressure_residual = std::max(info.pressure_residual, step.pressure_residual);
      info.max_courant = std::max(info.max_courant, step.max_courant);
      info.clipped_volume += step.clipped_volume;
    }
    info.dt = dt;
    last_.sub_steps = sub;
  }
  return info;
}

void FluidCoupling::forces_on_particles(const Particles& particles, const FrameMotion& frame) {
  const std::size_t n = particles.size();
  const FluidGrid& g = flow_.grid();
  const double h3 = g.cell_volume();
  const FaceField& mean_velocity = mean_velocity_;
  {
    // 4. Forces on the particles from u^{n+1} (the mean over sub-steps) and p^{n+1}, held
    //    over the next interval.
    ScopedStage timer(timers_, stage_interpolate_);
    std::array<std::vector<double>, 3> u, grad_p;
    std::array<std::vector<double>, 3> share;
    // Without sub-steps the mean velocity is the fluid's u^{n+1} itself: its smoothed cell
    // values serve the next interval's drag coefficients too.
    const bool keep = last_.sub_steps == 1;
    for (int d = 0; d < 3; ++d) {
      if (keep) {
        smoothed_velocity_[d] = kernel_.to_cells(flow_.velocity()[d], d);
        kernel_.smooth(smoothed_velocity_[d]);
        u[d] = sample_located(smoothed_velocity_[d]);
      } else {
        u[d] = face_component_at_particles(mean_velocity[d], d);
      }
      share[d] = sample_located(momentum_share_[d]);
    }
    smoothed_velocity_valid_ = keep;
    const std::vector<double> p = flow_.pressure();
    const auto& active = flow_.active_faces();
    for (int d = 0; d < 3; ++d) {
      const std::size_t stride = cell_stride(g, d);
      const auto nd = g.face_dims(d);
      std::vector<double> gradient(g.face_count(d), 0.0);
#pragma omp parallel for schedule(static)
      for (int k = 1; k < nd[2] - 1; ++k)
        for (int j = 1; j < nd[1] - 1; ++j)
          for (int i = 1; i < nd[0] - 1; ++i) {
            const std::size_t f = g.face(d, i, j, k);
            if (!active[d][f]) continue;
            const std::size_t hi = g.cell(i, j, k), lo = hi - stride;
            gradient[f] = (p[hi] - p[lo]) / g.h;
          }
      grad_p[d] = face_component_at_particles(gradient, d);
    }
    forces_.resize(n);
    drags_.resize(n);
    pressures_.resize(n);
#pragma omp parallel for schedule(static)
    for (std::size_t q = 0; q < n; ++q) {
      // u_p already counts only the momentum-carrying part of the kernel; v_p gets the same
      // share, so that the drag on the particles is exactly minus the fluid's source. Both are
      // relative to the fluid's frame; the force goes back to the lab.
      const Vec3 x = frame_position(frame, particles.position[q]);
      const Vec3 v = frame_velocity(frame, x, particles.velocity[q]);
      const Vec3 slip{u[0][q] - share[0][q] * v.x, u[1][q] - share[1][q] * v.y,
                      u[2][q] - share[2][q] * v.z};
      drags_[q] = drag_coefficient_[q] * slip;
      pressures_[q] =
          -sphere_volume(particles.radius[q]) * Vec3{grad_p[0][q], grad_p[1][q], grad_p[2][q]};
      forces_[q] = frame_vector_to_lab(frame, drags_[q] + pressures_[q]);
    }
    // The totals in the particles' order (the same sums on any thread count), in the fluid's
    // frame; a turn about z keeps the z torques.
    for (std::size_t q = 0; q < n; ++q) {
      const Vec3 drag = drags_[q];
      const Vec3 pressure = pressures_[q];
      const Vec3 x = frame_position(frame, particles.position[q]);
      last_.drag_on_particles += drag;
      last_.pressure_on_particles += pressure;
      last_.drag_torque_z += cross(x, drag).z;
      last_.pressure_torque_z += cross(x, pressure).z;
    }
    for (int d = 0; d < 3; ++d) {
      double source = 0.0;
      for (std::size_t f = 0; f < beta_[d].size(); ++f)
        if (beta_[d][f] != 0.0) source += beta_v_[d][f] - beta_[d][f] * mean_velocity[d][f];
      last_.drag_source_on_fluid[d] = source * h3;
    }
  }
}

}  // namespace millsim
