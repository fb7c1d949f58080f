#include "coupling/fluid_coupling.hpp"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <stdexcept>

#include "core/bucket_places.hpp"
#include "core/threaded_copy.hpp"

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
// A particle whose points fall in the same cells as at its last deposit (its point key is
// the same) adds its share to its pending units instead; they reach the cells when the key
// changes, at the interval's last deposit (which keeps the cells) or in take_mean_deposit().
// The sums are the same integers.
void FluidCoupling::deposit(const Particles& particles, const FrameMotion& frame, bool keep_cells) {
  ScopedStage timer(timers_, stage_deposit_);
  const std::size_t n = particles.size();
  const int m = kernel_.sample_count();
  if (keep_cells) point_cells_.resize(n * static_cast<std::size_t>(m));
  std::uint32_t* kept = keep_cells ? point_cells_.data() : nullptr;
  const double per_point = 1.0 / (m * volume_unit_);
  const std::size_t cells_total = flow_.grid().cell_count();
  // One buffer per thread, made before the threads start (a resize inside the parallel region
  // would move the buffers other threads are writing).
  const auto threads = static_cast<std::size_t>(omp_get_max_threads());
  if (volume_units_.size() < threads) volume_units_.resize(threads);
  const bool resized = pending_key_.size() != n;
#pragma omp parallel
  {
    const auto t = static_cast<std::size_t>(omp_get_thread_num());
    std::vector<std::int64_t>& mine = volume_units_[t];
    if (mine.size() != cells_total) mine.assign(cells_total, 0);
    if (resized) {
      // The slots changed (particles came or went): what they held goes to the cells first.
      flush_pending(mine);
#pragma omp single
      {
        pending_key_.assign(n, ParticleGrid::no_key);
        pending_units_.assign(n, 0);
      }
    }
    std::uint64_t* keys = pending_key_.data();
    std::int64_t* units = pending_units_.data();
    double last_radius = -1.0;
    std::int64_t share = 0;
#pragma omp for schedule(static)
    for (std::size_t p = 0; p < n; ++p) {
      const Vec3 centre = frame_position(frame, particles.position[p]);
      const double radius = particles.radius[p];
      if (radius != last_radius) {  // the share of the last radius serves a monodisperse charge
        last_radius = radius;
        share = static_cast<std::int64_t>(std::llround(sphere_volume(radius) * per_point));
      }
      const std::uint64_t key =
          keys[p] != ParticleGrid::no_key && kernel_.key_holds(keys[p], centre, radius)
              ? keys[p]
              : kernel_.point_key(centre, radius);
      std::uint32_t own[29];
      if (key != keys[p] || key == ParticleGrid::no_key) {
        if (keys[p] != ParticleGrid::no_key) {
          kernel_.key_cells(keys[p], own);
          for (int k = 0; k < m; ++k) mine[own[k]] += units[p];
        }
        keys[p] = key;
        units[p] = 0;
      }
      if (key != ParticleGrid::no_key) {
        units[p] += share;
        if (kept == nullptr) continue;
      }
      // Here the cells are needed: a particle off the fast path, or the interval's last
      // deposit, which keeps the cells and adds what is pending.
      std::uint32_t* cells = kept ? kept + p * static_cast<std::size_t>(m) : own;
      if (key != ParticleGrid::no_key) {
        kernel_.key_cells(key, cells);
        const std::int64_t held = units[p];
        for (int k = 0; k < m; ++k) mine[cells[k]] += held;
        keys[p] = ParticleGrid::no_key;
        units[p] = 0;
      } else {
        kernel_.point_cells(centre, radius, cells);
        for (int k = 0; k < m; ++k) mine[cells[k]] += share;
      }
    }
  }
  ++samples_;
  cells_kept_ = keep_cells;
}

void FluidCoupling::flush_pending(std::vector<std::int64_t>& units) {
  const auto n = static_cast<std::ptrdiff_t>(pending_key_.size());
  std::uint32_t cells[29];
  const int m = kernel_.sample_count();
#pragma omp for schedule(static)
  for (std::ptrdiff_t p = 0; p < n; ++p) {
    if (pending_key_[p] == ParticleGrid::no_key) continue;
    kernel_.key_cells(pending_key_[p], cells);
    for (int k = 0; k < m; ++k) units[cells[k]] += pending_units_[p];
    pending_key_[p] = ParticleGrid::no_key;
    pending_units_[p] = 0;
  }
}

std::vector<double>& FluidCoupling::take_mean_deposit() {
  if (samples_ == 0) throw std::logic_error("coupling: no deposit since the last fluid step");
  const auto cells = static_cast<std::ptrdiff_t>(flow_.grid().cell_count());
  std::vector<double>& mean = mean_deposit_;
  mean.resize(static_cast<std::size_t>(cells));
  const double scale = volume_unit_ / samples_;
  const auto threads = static_cast<std::size_t>(omp_get_max_threads());
  if (volume_units_.size() < threads) volume_units_.resize(threads);
  for (std::vector<std::int64_t>& units : volume_units_)
    if (units.size() != mean.size()) units.assign(mean.size(), 0);
#pragma omp parallel
  {
    flush_pending(volume_units_[static_cast<std::size_t>(omp_get_thread_num())]);
    // Integer sums: the same for any order of the threads' buffers.
#pragma omp for schedule(static)
    for (std::ptrdiff_t c = 0; c < cells; ++c) {
      std::int64_t total = 0;
      for (std::vector<std::int64_t>& units : volume_units_) {
        total += units[c];
        units[c] = 0;
      }
      mean[c] = static_cast<double>(total) * scale;
    }
  }
  samples_ = 0;
  return mean;
}

double FluidCoupling::fluid_fraction_of(const std::vector<double>& volume,
                                        std::vector<double>& eps) const {
  std::vector<double> smoothed = volume;
  return fluid_fraction_of_smoothing(smoothed, eps);
}

double FluidCoupling::fluid_fraction_of_smoothing(std::vector<double>& smoothed,
                                                  std::vector<double>& eps) const {
  kernel_.smooth(smoothed);
  const std::vector<double>& open = flow_.geometry().open;
  const double h3 = flow_.grid().cell_volume(), lowest = settings_.min_fluid_fraction;
  eps.resize(smoothed.size());
  const auto cells = static_cast<std::ptrdiff_t>(smoothed.size());
  // The clipped volume summed in blocks of cells, then the blocks in order (the same bits on
  // any thread count).
  const std::ptrdiff_t block = static_cast<std::ptrdiff_t>(total_block),
                       blocks = (cells + block - 1) / block;
  std::vector<double>& partial = clipped_totals_;
  partial.assign(static_cast<std::size_t>(blocks), 0.0);
#pragma omp parallel for schedule(static)
  for (std::ptrdiff_t b = 0; b < blocks; ++b) {
    double clipped = 0.0;
    for (std::ptrdiff_t c = b * block; c < std::min(cells, (b + 1) * block); ++c) {
      eps[c] = open[c] != 0.0 ? 1.0 - smoothed[c] / (open[c] * h3) : 1.0;
      if (open[c] != 0.0 && eps[c] < lowest) {
        clipped += (lowest - eps[c]) * open[c] * h3;
        eps[c] = lowest;
      }
    }
    partial[static_cast<std::size_t>(b)] = clipped;
  }
  double clipped = 0.0;
  for (double part : partial) clipped += part;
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
  std::fill(pending_key_.begin(), pending_key_.end(), ParticleGrid::no_key);
  std::fill(pending_units_.begin(), pending_units_.end(), 0);
  samples_ = 0;
  deposit(particles, frame);
  std::vector<double> eps;
  last_.clipped_volume = fluid_fraction_of_smoothing(take_mean_deposit(), eps);
  keep_solid_fraction(eps);
  flow_.start_fluid_fraction(eps);
}

void FluidCoupling::locate(const Particles& particles, const FrameMotion& frame) {
  const std::size_t n = particles.size(), m = static_cast<std::size_t>(kernel_.sample_count());
  if (!(cells_kept_ && point_cells_.size() == n * m)) {
    point_cells_.resize(n * m);
#pragma omp parallel for schedule(static)
    for (std::size_t p = 0; p < n; ++p)
      kernel_.point_cells(frame_position(frame, particles.position[p]), particles.radius[p],
                          &point_cells_[p * m]);
  }
  cells_kept_ = false;
  // The points by cell (a counting sort, stable: particle-major within each cell). Each thread
  // counts and places the points of one block of particles, the blocks in particle order, so
  // a cell lists the lower block's particles first: the order of a serial sort.
  const std::size_t cells = flow_.grid().cell_count();
  const int team = omp_get_max_threads();
  const auto threads = static_cast<std::size_t>(team);
  fill_.resize(threads * cells);
  cell_points_.resize(cells + 1);
  point_particle_.resize(point_cells_.size());
#pragma omp parallel num_threads(team)
  {
    const auto t = static_cast<std::size_t>(omp_get_thread_num()),
               used = static_cast<std::size_t>(omp_get_num_threads());
    const std::size_t first = n * t / used, last = n * (t + 1) / used;
    std::uint32_t* mine = &fill_[t * cells];
    std::fill(mine, mine + cells, 0u);
    for (std::size_t e = first * m; e < last * m; ++e) ++mine[point_cells_[e]];
#pragma omp barrier
#pragma omp single
    places_from_thread_counts(fill_.data(), cells, used, cell_points_.data());
    for (std::size_t p = first; p < last; ++p)
      for (std::size_t k = 0; k < m; ++k)
        point_particle_[mine[point_cells_[p * m + k]]++] = static_cast<std::uint32_t>(p);
  }
}

// D: each particle's K_p and K_p v_p in equal shares to the cells of its points, gathered per
// cell in the particles' order (the same sums as a scatter over the particles in order).
void FluidCoupling::deposit_drag_located(std::array<std::vector<double>, 4>& field) const {
  const std::size_t m = static_cast<std::size_t>(kernel_.sample_count());
  const double share = 1.0 / static_cast<double>(m);
  const auto cells = static_cast<std::ptrdiff_t>(cell_points_.size()) - 1;
  const double* coefficient = drag_coefficient_.data();
  const Vec3* v = frame_velocity_.data();  // relative to the fluid's frame
#pragma omp parallel for schedule(static)
  for (std::ptrdiff_t c = 0; c < cells; ++c) {
    const std::uint32_t begin = cell_points_[c], end = cell_points_[c + 1];
    if (begin == end) continue;
    double k = field[0][c], kx = field[1][c], ky = field[2][c], kz = field[3][c];
    for (std::uint32_t e = begin; e < end; ++e) {
      const std::uint32_t p = point_particle_[e];
      const double K = coefficient[p];
      k += K * share;
      kx += K * v[p].x * share;
      ky += K * v[p].y * share;
      kz += K * v[p].z * share;
    }
    field[0][c] = k;
    field[1][c] = kx;
    field[2][c] = ky;
    field[3][c] = kz;
  }
}

// D^T: the mean of each field over each particle's points. The particles in blocks, each field
// in turn over a block: the block's point cells stay in cache for the next field, and one
// field at a time is read at random.
template <std::size_t N>
void FluidCoupling::sample_located(const std::array<const std::vector<double>*, N>& fields,
                                   const std::array<std::vector<double>*, N>& at_particles) const {
  constexpr std::size_t block = 256;
  const std::size_t m = static_cast<std::size_t>(kernel_.sample_count());
  const std::size_t n = point_cells_.size() / m;
  std::array<const double*, N> from;
  std::array<double*, N> to;
  for (std::size_t q = 0; q < N; ++q) {
    at_particles[q]->resize(n);
    from[q] = fields[q]->data();
    to[q] = at_particles[q]->data();
  }
  const std::size_t blocks = (n + block - 1) / block;
#pragma omp parallel for schedule(static)
  for (std::size_t b = 0; b < blocks; ++b) {
    const std::size_t first = b * block, last = std::min(n, first + block);
    for (std::size_t q = 0; q < N; ++q) {
      const double* field = from[q];
      std::size_t p = first;
      // Four particles' sums at a time: four chains of additions in flight instead of one
      // (each particle's sum in the same order as alone).
      for (; p + 4 <= last; p += 4) {
        const std::uint32_t* cells = &point_cells_[p * m];
        double s0 = 0.0, s1 = 0.0, s2 = 0.0, s3 = 0.0;
        for (std::size_t k = 0; k < m; ++k) {
          s0 += field[cells[k]];
          s1 += field[cells[m + k]];
          s2 += field[cells[2 * m + k]];
          s3 += field[cells[3 * m + k]];
        }
        to[q][p] = s0 / static_cast<double>(m);
        to[q][p + 1] = s1 / static_cast<double>(m);
        to[q][p + 2] = s2 / static_cast<double>(m);
        to[q][p + 3] = s3 / static_cast<double>(m);
      }
      for (; p < last; ++p) {
        const std::uint32_t* cells = &point_cells_[p * m];
        double sum = 0.0;
        for (std::size_t k = 0; k < m; ++k) sum += field[cells[k]];
        to[q][p] = sum / static_cast<double>(m);
      }
    }
  }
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
  const std::vector<double>& eps_new = eps_new_;
  {
    // 1. The interval's mean deposit gives eps at its end.
    if (samples_ == 0) deposit(particles, frame);
    ScopedStage timer(timers_, stage_deposit_);
    last_.clipped_volume = fluid_fraction_of_smoothing(take_mean_deposit(), eps_new_);
    keep_solid_fraction(eps_new);
    locate(particles, frame);
  }
  // 1b. The fluid's eps follows the particles' eps through a first-order filter (implicit
  //     Euler over dt): it keeps the charge's motion and removes the contact-scale jitter
  //     whose d(eps)/dt would otherwise drive pressure spikes (docs/coupling.md section 5).
  //     The drag keeps the particles' own eps.
  if (settings_.fluid_fraction_time > 0.0 && flow_.porous()) {
    const double follow = dt / (settings_.fluid_fraction_time + dt);
    const std::vector<double>& before = flow_.fluid_fraction();
    eps_fluid_.resize(eps_new.size());
#pragma omp parallel for schedule(static)
    for (std::size_t c = 0; c < eps_fluid_.size(); ++c)
      eps_fluid_[c] = before[c] + follow * (eps_new[c] - before[c]);
  } else {
    copy_threaded(eps_new, eps_fluid_);
  }
  {
    // 2. Drag coefficients from the fluid state u^n at the particles, and the fluid's
    //    implicit source from the same coefficients and kernel (docs/coupling.md section 4).
    ScopedStage timer(timers_, stage_interpolate_);
    copy_threaded(flow_.slurry_fraction(), alpha_smoothed_);
    if (smoothed_velocity_valid_) {
      kernel_.smooth(alpha_smoothed_);
    } else {
      for (int d = 0; d < 3; ++d) kernel_.to_cells(flow_.velocity()[d], d, smoothed_velocity_[d]);
      std::vector<double>* fields[] = {&smoothed_velocity_[0], &smoothed_velocity_[1],
                                       &smoothed_velocity_[2], &alpha_smoothed_};
      kernel_.smooth(fields, 4);
    }
    sample_located<5>({&smoothed_velocity_[0], &smoothed_velocity_[1], &smoothed_velocity_[2],
                       &alpha_smoothed_, &eps_new},
                      {&u_at_[0], &u_at_[1], &u_at_[2], &alpha_at_, &eps_at_});
    // The particles' velocities relative to the fluid's frame (the lab's own in the lab).
    frame_velocity_.resize(n);
#pragma omp parallel for schedule(static)
    for (std::size_t p = 0; p < n; ++p)
      frame_velocity_[p] = frame_velocity(frame, frame_position(frame, particles.position[p]),
                                          particles.velocity[p]);
    drag_coefficient_.resize(n);
#pragma omp parallel for schedule(static)
    for (std::size_t p = 0; p < n; ++p) {
      const double a = std::clamp(alpha_at_[p], 0.0, 1.0);
      DragInput in;
      in.fluid_fraction = std::clamp(eps_at_[p], settings_.min_fluid_fraction, 1.0);
      in.diameter = 2.0 * particles.radius[p];
      in.fluid_density = a * fluid.slurry_density + (1.0 - a) * fluid.air_density;
      in.fluid_viscosity = a * fluid.slurry_viscosity + (1.0 - a) * fluid.air_viscosity;
      in.slip_speed = norm(Vec3{u_at_[0][p], u_at_[1][p], u_at_[2][p]} - frame_velocity_[p]);
      drag_coefficient_[p] = drag_coefficient(settings_.drag, in);
    }
    // K and K v per cell: deposited, smoothed, per unit volume.
    const std::size_t cells = g.cell_count();
    for (std::vector<double>& field : drag_cells_) field.resize(cells);
#pragma omp parallel for schedule(static)
    for (std::size_t c = 0; c < cells; ++c)
      for (std::vector<double>& field : drag_cells_) field[c] = 0.0;
    deposit_drag_located(drag_cells_);
    std::vector<double>* fields[] = {&drag_cells_[0], &drag_cells_[1], &drag_cells_[2],
                                     &drag_cells_[3]};
    kernel_.smooth(fields, 4);
#pragma omp parallel for schedule(static)
    for (std::size_t c = 0; c < cells; ++c)
      for (std::vector<double>& field : drag_cells_) field[c] /= h3;
    for (int d = 0; d < 3; ++d) {
      const std::size_t faces = g.face_count(d);
      beta_[d].resize(faces);
      beta_v_[d].resize(faces);
      double *beta = beta_[d].data(), *beta_v = beta_v_[d].data();
#pragma omp parallel for schedule(static)
      for (std::size_t f = 0; f < faces; ++f) beta[f] = beta_v[f] = 0.0;
    }
    for (int e = 0; e < 3; ++e) kernel_.add_to_faces(drag_cells_[0], e, beta_[e]);
    for (int d = 0; d < 3; ++d) kernel_.add_to_faces(drag_cells_[1 + d], d, beta_v_[d]);
    // Per unit fluid volume (model A divides the momentum equation by eps_f). The source the
    // fluid will feel, sum_f beta_f (v_f - u_f^{n+1}) h^3, needs u^{n+1}: beta and beta v are
    // kept.
    FaceField& coefficient = exchange_coefficient_;
    FaceField& velocity = exchange_velocity_;
    for (int d = 0; d < 3; ++d) {
      coefficient[d].resize(g.face_count(d));
      velocity[d].resize(g.face_count(d));
      const std::size_t stride = cell_stride(g, d);
      const auto nd = g.face_dims(d);
      const std::vector<double>& beta = beta_[d];
      const std::vector<double>& beta_v = beta_v_[d];
#pragma omp parallel for schedule(static)
      for (int k = 0; k < nd[2]; ++k)
        for (int j = 0; j < nd[1]; ++j)
          for (int i = 0; i < nd[0]; ++i) {
            const std::size_t f = g.face(d, i, j, k);
            if (beta[f] == 0.0) {
              coefficient[d][f] = velocity[d][f] = 0.0;
              continue;
            }
            const std::size_t hi = g.cell(i, j, k), lo = hi - stride;
            const double eps_face = 0.5 * (eps_fluid_[hi] + eps_fluid_[lo]);
            coefficient[d][f] = beta[f] / eps_face;
            velocity[d][f] = beta_v[f] / beta[f];
          }
    }
    flow_.swap_momentum_exchange(coefficient, velocity);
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
    copy_threaded(flow_.porous() ? flow_.fluid_fraction() : eps_fluid_, eps_old_);
    const std::vector<double>& eps_old = eps_old_;
    flow_.set_fluid_fraction(eps_fluid_);
    const double stable = flow_.stable_step();
    const int sub = std::max(1, static_cast<int>(std::ceil(dt / stable - 1e-9)));
    std::vector<double> eps_sub(sub > 1 ? eps_fluid_.size() : 0);
    for (int d = 0; d < 3; ++d) mean_velocity_[d].resize(g.face_count(d));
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
        const bool first = s == 1;  // the sum starts from 0 at the first sub-step
#pragma omp parallel for schedule(static)
        for (std::size_t f = 0; f < u.size(); ++f) m[f] = (first ? 0.0 : m[f]) + u[f] / sub;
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
    // Without sub-steps the mean velocity is the fluid's u^{n+1} itself: its smoothed cell
    // values serve the next interval's drag coefficients too.
    const bool keep = last_.sub_steps == 1;
    for (int d = 0; d < 3; ++d)
      kernel_.to_cells(keep ? flow_.velocity()[d] : mean_velocity[d], d, smoothed_velocity_[d]);
    flow_.pressure(pressure_);
    const std::vector<double>& p = pressure_;
    const auto& active = flow_.active_faces();
    for (int d = 0; d < 3; ++d) {
      const std::size_t stride = cell_stride(g, d);
      const auto nd = g.face_dims(d);
      std::vector<double>& gradient = gradient_[d];
      gradient.resize(g.face_count(d));
      // 0 on the faces of the grid's outer layer and on the faces that carry no momentum.
#pragma omp parallel for schedule(static)
      for (int k = 0; k < nd[2]; ++k)
        for (int j = 0; j < nd[1]; ++j)
          for (int i = 0; i < nd[0]; ++i) {
            const std::size_t f = g.face(d, i, j, k);
            const bool inner =
                i > 0 && i < nd[0] - 1 && j > 0 && j < nd[1] - 1 && k > 0 && k < nd[2] - 1;
            if (!inner || !active[d][f]) {
              gradient[f] = 0.0;
              continue;
            }
            const std::size_t hi = g.cell(i, j, k), lo = hi - stride;
            gradient[f] = (p[hi] - p[lo]) / g.h;
          }
      kernel_.to_cells(gradient, d, gradient_cells_[d]);
    }
    std::vector<double>* fields[] = {&smoothed_velocity_[0], &smoothed_velocity_[1],
                                     &smoothed_velocity_[2], &gradient_cells_[0],
                                     &gradient_cells_[1],    &gradient_cells_[2]};
    kernel_.smooth(fields, 6);
    smoothed_velocity_valid_ = keep;
    sample_located<9>({&smoothed_velocity_[0], &smoothed_velocity_[1], &smoothed_velocity_[2],
                       &momentum_share_[0], &momentum_share_[1], &momentum_share_[2],
                       &gradient_cells_[0], &gradient_cells_[1], &gradient_cells_[2]},
                      {&u_at_[0], &u_at_[1], &u_at_[2], &share_at_[0], &share_at_[1], &share_at_[2],
                       &grad_p_at_[0], &grad_p_at_[1], &grad_p_at_[2]});
    const std::array<std::vector<double>, 3>& u = u_at_;
    const std::array<std::vector<double>, 3>& share = share_at_;
    const std::array<std::vector<double>, 3>& grad_p = grad_p_at_;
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
    // The totals in blocks of a fixed size, each block's sum in order and the blocks' in
    // order: the same sums on any thread count. In the fluid's frame; a turn about z keeps the
    // z torques.
    const std::size_t blocks = (n + total_block - 1) / total_block;
    std::vector<PartialTotals>& partial = totals_;
    partial.assign(blocks, PartialTotals{});
#pragma omp parallel for schedule(static)
    for (std::size_t b = 0; b < blocks; ++b) {
      PartialTotals sum;
      for (std::size_t q = b * total_block; q < std::min(n, (b + 1) * total_block); ++q) {
        const Vec3 drag = drags_[q];
        const Vec3 pressure = pressures_[q];
        const Vec3 x = frame_position(frame, particles.position[q]);
        sum.drag += drag;
        sum.pressure += pressure;
        sum.drag_torque_z += cross(x, drag).z;
        sum.pressure_torque_z += cross(x, pressure).z;
      }
      partial[b] = sum;
    }
    for (const PartialTotals& sum : partial) {
      last_.drag_on_particles += sum.drag;
      last_.pressure_on_particles += sum.pressure;
      last_.drag_torque_z += sum.drag_torque_z;
      last_.pressure_torque_z += sum.pressure_torque_z;
    }
    for (int d = 0; d < 3; ++d) {
      const std::size_t faces = beta_[d].size(),
                        face_blocks = (faces + total_block - 1) / total_block;
      std::vector<double>& face_partial = source_totals_;
      face_partial.assign(face_blocks, 0.0);
      const double *beta = beta_[d].data(), *beta_v = beta_v_[d].data(),
                   *u = mean_velocity[d].data();
#pragma omp parallel for schedule(static)
      for (std::size_t b = 0; b < face_blocks; ++b) {
        double source = 0.0;
        for (std::size_t f = b * total_block; f < std::min(faces, (b + 1) * total_block); ++f)
          if (beta[f] != 0.0) source += beta_v[f] - beta[f] * u[f];
        face_partial[b] = source;
      }
      double source = 0.0;
      for (double part : face_partial) source += part;
      last_.drag_source_on_fluid[d] = source * h3;
    }
  }
}

}  // namespace millsim
