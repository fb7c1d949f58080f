#include "dem/dem_solver.hpp"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>

#include "core/binary_io.hpp"

namespace millsim {

int CollisionSpectrum::bin(double energy) {
  if (!(energy >= lowest_energy)) return -1;  // a resting contact re-forming, not an impact
  const int b = static_cast<int>(std::floor(std::log10(energy / lowest_energy) * bins_per_decade));
  return std::min(b, bin_count - 1);
}

double CollisionSpectrum::bin_low(int b) {
  return lowest_energy * std::pow(10.0, static_cast<double>(b) / bins_per_decade);
}

ContactLaw particle_contact_law(double youngs_modulus, double poisson_ratio, double restitution,
                                double friction, double rolling_friction) {
  return make_contact_law(youngs_modulus, poisson_ratio, youngs_modulus, poisson_ratio, restitution,
                          friction, rolling_friction);
}

ContactLaw wall_contact_law(double particle_youngs, double particle_poisson, double wall_youngs,
                            double wall_poisson, double restitution, double friction,
                            double rolling_friction) {
  return make_contact_law(particle_youngs, particle_poisson, wall_youngs, wall_poisson, restitution,
                          friction, rolling_friction);
}

DemSolver::DemSolver(const DemSettings &settings, Particles particles, std::optional<Mill> mill,
                     std::vector<PlaneWall> planes)
    : settings_(settings),
      particles_(std::move(particles)),
      mill_(std::move(mill)),
      planes_(std::move(planes)) {
  if (!(settings_.skin > 0.0)) throw std::invalid_argument("DemSolver: skin must be > 0");
  neighbours_.skin = settings_.skin;
  check_uniform_material();
  stage_neighbours_ = timers_.stage("dem.neighbours");
  stage_pairs_ = timers_.stage("dem.pair_forces");
  stage_walls_ = timers_.stage("dem.wall_forces");
  stage_integrate_ = timers_.stage("dem.integrate");
}

void DemSolver::check_uniform_material() {
  const Particles &p = particles_;
  uniform_material_ = p.size() > 0;
  for (std::size_t i = 0; i < p.size() && uniform_material_; ++i)
    uniform_material_ = p.radius[i] == p.radius[0] && p.mass[i] == p.mass[0];
}

void DemSolver::set_mill_schedule(double start_time, double angular_velocity) {
  mill_start_ = start_time;
  mill_speed_ = angular_velocity;
  set_mill_motion();
}

void DemSolver::set_liners(std::vector<Liner> liners) {
  if (!liners.empty() && !mill_)
    throw std::invalid_argument("DemSolver: liners need a mill (they turn with it)");
  if (liners.size() > static_cast<std::size_t>(max_dem_liners))
    throw std::invalid_argument("DemSolver: at most " + std::to_string(max_dem_liners) + " liners");
  finish_kick();  // the forces are recomputed with the liners
  liners_ = MillLiners(std::move(liners));
  forces_ready_ = false;
}

void DemSolver::enable_wear(const WearSpec &spec) {
  if (!mill_) throw std::invalid_argument("DemSolver: wear needs a mill");
  wear_ = WearMap(spec, *mill_, liners_.meshes);
}

void DemSolver::set_fluid_forces(const std::vector<Vec3> &forces) {
  Vec3Array &f = particles_.fluid_force;
  f.resize(forces.size());
  for (std::size_t i = 0; i < forces.size(); ++i) f[i] = forces[i];
}

// The mill angle follows from the time alone, so a resumed run turns it identically.
void DemSolver::set_mill_motion() {
  if (!mill_) return;
  const bool turning = time_ >= mill_start_;
  mill_->set_motion(turning ? mill_speed_ * (time_ - mill_start_) : 0.0,
                    turning ? mill_speed_ : 0.0);
}

void DemSolver::step() {
  if (!forces_ready_) {
    refresh_neighbours(neighbours_.needs_rebuild(particles_));
    reset_forces();
    contact_forces();
  }
  // Stage 1: the last step's deferred half kick and its guards, this step's half kick and drift
  // (velocity Verlet); the forces start again from gravity and the fluid's force. Note whether
  // anything moved more than half the skin since the neighbour list was built.
  bool moved_far;
  {
    ScopedStage timing(timers_, stage_integrate_);
    moved_far = kick_drift_and_reset_forces();
  }
  ++steps_;
  time_ =
      static_cast<double>(steps_) * settings_.time_step;  // no drift: schedules compare step counts

  // Stage 2: turn the mill to its angle at the new time.
  set_mill_motion();

  // Stage 3: neighbours and wall candidates, if anything moved more than half the skin.
  refresh_neighbours(moved_far);

  // Stage 4: contact forces at the new positions (velocities at the half step).
  contact_forces();

  // Stage 5: the second half kick, deferred into the next step's first stage (or applied when
  // the state is read); the guards run with it.
  kick_pending_ = true;
}

namespace {

// The arrays of the two half kicks, as separate pointers the vectoriser can keep in registers.
struct MotionView {
  double *x, *y, *z, *vx, *vy, *vz, *wx, *wy, *wz, *fx, *fy, *fz, *tx, *ty, *tz;
  const double *radius, *mass, *inverse_mass, *inverse_inertia;
  const double *x0, *y0, *z0;     // positions at the last list build
  const double *ffx, *ffy, *ffz;  // the fluid's force (Fluid only)
};

MotionView motion_view(Particles &p, const NeighbourList &nl) {
  const bool fluid = p.fluid_force.size() == p.size();
  return {p.position.x.data(),
          p.position.y.data(),
          p.position.z.data(),
          p.velocity.x.data(),
          p.velocity.y.data(),
          p.velocity.z.data(),
          p.angular_velocity.x.data(),
          p.angular_velocity.y.data(),
          p.angular_velocity.z.data(),
          p.force.x.data(),
          p.force.y.data(),
          p.force.z.data(),
          p.torque.x.data(),
          p.torque.y.data(),
          p.torque.z.data(),
          p.radius.data(),
          p.mass.data(),
          p.inverse_mass.data(),
          p.inverse_inertia.data(),
          nl.reference_position.x.data(),
          nl.reference_position.y.data(),
          nl.reference_position.z.data(),
          fluid ? p.fluid_force.x.data() : nullptr,
          fluid ? p.fluid_force.y.data() : nullptr,
          fluid ? p.fluid_force.z.data() : nullptr};
}

// The outcome bits of a pass over the particles.
constexpr int moved_far_bit = 1;  // moved more than half the skin since the list was built
constexpr int bad_bit = 2;        // non-finite, or outside the shell or the end plates

// Where a particle must stay: within the shell and the end plates, each plus a radius.
struct Bounds {
  double shell, half_length;
};

Bounds mill_bounds(const std::optional<Mill> &mill) {
  return mill ? Bounds{mill->radius(), 0.5 * mill->length()} : Bounds{1e300, 1e300};
}

// Ball i's half kick (v += a f, w += b t) and its guard: bad_bit if the ball is non-finite or
// outside the shell or the end plates by more than its radius r. Inlined into the loops' simd
// bodies below.
inline int half_kick_and_guard(const MotionView &m, std::size_t i, double a, double b, double r,
                               Bounds bounds) {
  m.vx[i] += a * m.fx[i];
  m.vy[i] += a * m.fy[i];
  m.vz[i] += a * m.fz[i];
  m.wx[i] += b * m.tx[i];
  m.wy[i] += b * m.ty[i];
  m.wz[i] += b * m.tz[i];
  // One test for all nine components: a NaN or an infinity anywhere makes the sum non-finite.
  const double x = m.x[i], y = m.y[i], z = m.z[i];
  const double sum = x + y + z + m.vx[i] + m.vy[i] + m.vz[i] + m.wx[i] + m.wy[i] + m.wz[i];
  const double reach = bounds.shell + r;
  const bool inside = x * x + y * y < reach * reach && std::abs(z) < bounds.half_length + r;
  return (sum - sum != 0.0 || !inside) ? bad_bit : 0;
}

// Kick (a half, or the last step's deferred half and this step's half), drift, forces back to
// gravity (and the fluid's force). With Pending, the last step's second half kick is applied
// first and the guards see the state at that step's end, as kick_check_range would have; the
// two half kicks are added one after the other, so the result is the same bit for bit.
template <bool Fluid, bool Uniform, bool Pending>
int kick_drift_range(const MotionView &m, std::size_t begin, std::size_t end, double dt,
                     double half_skin2, Vec3 g, Bounds bounds) {
  double *__restrict x = m.x, *__restrict y = m.y, *__restrict z = m.z;
  double *__restrict vx = m.vx, *__restrict vy = m.vy, *__restrict vz = m.vz;
  double *__restrict wx = m.wx, *__restrict wy = m.wy, *__restrict wz = m.wz;
  double *__restrict fx = m.fx, *__restrict fy = m.fy, *__restrict fz = m.fz;
  double *__restrict tx = m.tx, *__restrict ty = m.ty, *__restrict tz = m.tz;
  const double *__restrict radius = m.radius, *__restrict mass = m.mass,
                           *__restrict inverse_mass = m.inverse_mass,
                           *__restrict inverse_inertia = m.inverse_inertia;
  const double *__restrict x0 = m.x0, *__restrict y0 = m.y0, *__restrict z0 = m.z0;
  const double *__restrict ffx = m.ffx, *__restrict ffy = m.ffy, *__restrict ffz = m.ffz;
  const double half_dt = 0.5 * dt, gx = g.x, gy = g.y, gz = g.z;
  // One material: mass and inertia are those of slot 0 (no arrays to stream).
  const double mass0 = Uniform ? mass[0] : 0.0, a0 = Uniform ? half_dt * inverse_mass[0] : 0.0,
               b0 = Uniform ? half_dt * inverse_inertia[0] : 0.0, r0 = Uniform ? radius[0] : 0.0;
  int outcome = 0;
#pragma omp simd reduction(| : outcome)
  for (std::size_t i = begin; i < end; ++i) {
    const double a = Uniform ? a0 : half_dt * inverse_mass[i];
    const double b = Uniform ? b0 : half_dt * inverse_inertia[i];
    const double mi = Uniform ? mass0 : mass[i];
    if constexpr (Pending)
      outcome |= half_kick_and_guard(m, i, a, b, Uniform ? r0 : radius[i], bounds);
    vx[i] += a * fx[i];
    vy[i] += a * fy[i];
    vz[i] += a * fz[i];
    wx[i] += b * tx[i];
    wy[i] += b * ty[i];
    wz[i] += b * tz[i];
    x[i] += dt * vx[i];
    y[i] += dt * vy[i];
    z[i] += dt * vz[i];
    const double dx = x[i] - x0[i], dy = y[i] - y0[i], dz = z[i] - z0[i];
    outcome |= dx * dx + dy * dy + dz * dz > half_skin2 ? moved_far_bit : 0;
    fx[i] = mi * gx + (Fluid ? ffx[i] : 0.0);
    fy[i] = mi * gy + (Fluid ? ffy[i] : 0.0);
    fz[i] = mi * gz + (Fluid ? ffz[i] : 0.0);
    tx[i] = 0.0;
    ty[i] = 0.0;
    tz[i] = 0.0;
  }
  return outcome;
}

// Second half kick, and the guards: returns 1 if a particle is non-finite or outside the
// shell or the end plates by more than its radius.
template <bool Uniform>
int kick_check_range(const MotionView &m, std::size_t begin, std::size_t end, double dt,
                     Bounds bounds) {
  const double half_dt = 0.5 * dt;
  const double a0 = Uniform ? half_dt * m.inverse_mass[0] : 0.0,
               b0 = Uniform ? half_dt * m.inverse_inertia[0] : 0.0,
               r0 = Uniform ? m.radius[0] : 0.0;
  int bad = 0;
#pragma omp simd reduction(| : bad)
  for (std::size_t i = begin; i < end; ++i) {
    const double a = Uniform ? a0 : half_dt * m.inverse_mass[i];
    const double b = Uniform ? b0 : half_dt * m.inverse_inertia[i];
    bad |= half_kick_and_guard(m, i, a, b, Uniform ? r0 : m.radius[i], bounds);
  }
  return bad;
}

}  // namespace

std::pair<std::size_t, std::size_t> DemSolver::owned_range(std::size_t n) const {
  const int t = omp_get_thread_num(), threads = omp_get_num_threads();
  if (pairs_.threads() == threads && pairs_.owned(threads - 1).second == n) return pairs_.owned(t);
  const std::size_t share = static_cast<std::size_t>(t), team = static_cast<std::size_t>(threads);
  return {n * share / team, n * (share + 1) / team};
}

bool DemSolver::kick_drift_and_reset_forces() {
  Particles &p = particles_;
  const MotionView m = motion_view(p, neighbours_);
  const double dt = settings_.time_step;
  const double half_skin2 = 0.25 * settings_.skin * settings_.skin;
  const Vec3 g = settings_.gravity;
  const Bounds box = mill_bounds(mill_);
  const std::size_t n = p.size();
  // The eight forms of the pass: with the fluid's force or not, one material or several, with
  // the last step's half kick pending or not.
  using Pass = int (*)(const MotionView &, std::size_t, std::size_t, double, double, Vec3, Bounds);
  static constexpr Pass passes[8] = {
      kick_drift_range<false, false, false>, kick_drift_range<false, false, true>,
      kick_drift_range<false, true, false>,  kick_drift_range<false, true, true>,
      kick_drift_range<true, false, false>,  kick_drift_range<true, false, true>,
      kick_drift_range<true, true, false>,   kick_drift_range<true, true, true>};
  const Pass pass =
      passes[(m.ffx != nullptr ? 4 : 0) + (uniform_material_ ? 2 : 0) + (kick_pending_ ? 1 : 0)];
  int outcome = 0;
#pragma omp parallel reduction(| : outcome)
  {
    const auto [begin, end] = owned_range(n);
    outcome = pass(m, begin, end, dt, half_skin2, g, box);
  }
  kick_pending_ = false;
  if (outcome & bad_bit) report_bad_particle();
  return (outcome & moved_far_bit) != 0;
}

void DemSolver::reset_forces() {
  Particles &p = particles_;
  const std::size_t n = p.size();
  const bool fluid = p.fluid_force.size() == n;
  for (std::size_t i = 0; i < n; ++i) {
    Vec3 f = p.mass[i] * settings_.gravity;
    if (fluid) f += p.fluid_force[i];
    p.force[i] = f;
    p.torque[i] = Vec3{};
  }
}

void DemSolver::refresh_neighbours(bool rebuild) {
  ScopedStage timing(timers_, stage_neighbours_);
  const int threads = omp_get_max_threads();
  if (rebuild) {
    const bool sort = settings_.sort_every > 0 &&
                      neighbours_.builds % static_cast<std::uint64_t>(settings_.sort_every) == 0;
    if (sort)
      neighbours_.sort_and_build(particles_);
    else
      neighbours_.build(particles_);
    walls_.rebuild(particles_, mill(), liners_, planes_, 0.5 * settings_.skin);
  }
  if (rebuild || pairs_.threads() != threads || wall_stage_.threads() != threads) {
    pairs_.partition(neighbours_, threads);
    if (wall_stage_.threads() != threads) wall_stage_.prepare(threads);
    std::vector<std::size_t> first_ball(threads);
    for (int t = 0; t < threads; ++t) first_ball[t] = pairs_.owned(t).first;
    wall_stage_.assign_blocks(walls_, first_ball);
  }
}

void DemSolver::fold_thread_spectra() {
  for (const auto &s : thread_spectrum_) spectrum_.add(s);
  thread_spectrum_.clear();
}

void DemSolver::contact_forces() {
  const int threads = omp_get_max_threads();
  if (static_cast<int>(thread_spectrum_.size()) != threads) {
    fold_thread_spectra();
    thread_spectrum_.assign(threads, CollisionSpectrum{});
  }
  if (pairs_.threads() != threads || wall_stage_.threads() != threads) refresh_neighbours(false);
  {
    ScopedStage timing(timers_, stage_pairs_);
    pair_forces();
  }
  {
    ScopedStage timing(timers_, stage_walls_);
    wall_forces();
  }
  forces_ready_ = true;
}

void DemSolver::pair_forces() {
  Particles &p = particles_;
  const PairOutcome worst =
      pairs_.run(settings_.particle_law, settings_.time_step, uniform_material_, p, neighbours_,
                 record_impacts_, thread_spectrum_);
  if (worst.worst_overlap <= settings_.max_overlap_fraction) return;
  const std::size_t i = neighbours_.row[worst.worst_entry],
                    j = static_cast<std::size_t>(neighbours_.partner[worst.worst_entry]);
  char msg[400];
  std::snprintf(msg, sizeof msg,
                "particles %lld and %lld overlap by %.3g of the radius (limit %.3g) at t = %.6g s "
                "near (%.4g, %.4g, %.4g) m: the time step is too large or the particles too soft",
                static_cast<long long>(p.id[i]), static_cast<long long>(p.id[j]),
                worst.worst_overlap, settings_.max_overlap_fraction, time_, p.position.x[i],
                p.position.y[i], p.position.z[i]);
  throw SimulationError(msg);
}

void DemSolver::wall_forces() {
  const WallOutcome out = wall_stage_.run(
      settings_.wall_law, settings_.time_step, uniform_material_, particles_, walls_, mill(),
      liners_, planes_, record_impacts_, thread_spectrum_, wear_.enabled() ? &wear_ : nullptr);
  wall_torque_.shell = out.torque[torque_shell];
  wall_torque_.ends = out.torque[torque_ends];
  wall_torque_.lifters = out.torque[torque_lifters];
  for (int k = 0; k < max_dem_liners; ++k)
    wall_torque_.liners[k] = out.torque[torque_liner_first + k];
  wall_force_ = out.force;
  const double worst_overlap = out.worst_overlap;
  if (worst_overlap > settings_.max_overlap_fraction) {
    char msg[300];
    std::snprintf(
        msg, sizeof msg,
        "a particle overlaps a wall by %.3g of its radius (limit %.3g) at t = %.6g s: the "
        "time step is too large or the particles too soft",
        worst_overlap, settings_.max_overlap_fraction, time_);
    throw SimulationError(msg);
  }
}

// The deferred second half kick, and the guards on the state it completes.
void DemSolver::finish_kick() const {
  if (!kick_pending_) return;
  // The kick completes the state the caller reads (see the declaration): the solver's own
  // arrays, never a const object's.
  DemSolver &self = const_cast<DemSolver &>(*this);
  self.kick_and_check();
}

void DemSolver::kick_and_check() {
  Particles &p = particles_;
  const std::size_t n = p.size();
  const Bounds box = mill_bounds(mill_);
  const MotionView m = motion_view(p, neighbours_);
  int bad = 0;
#pragma omp parallel reduction(| : bad)
  {
    const auto [begin, end] = owned_range(n);
    bad = uniform_material_ ? kick_check_range<true>(m, begin, end, settings_.time_step, box)
                            : kick_check_range<false>(m, begin, end, settings_.time_step, box);
  }
  kick_pending_ = false;
  if (bad != 0) report_bad_particle();
}

// Guards: outside the shell or the end plates by more than a radius means lost through a wall
// (a centre entering a lifter bar or a liner's steel is caught earlier by the overlap guard, on
// its way in: a mesh sees a centre only up to a radius deep, Liner::contacts). Rare: find the
// first bad particle for the message.
void DemSolver::report_bad_particle() const {
  const Particles &p = particles_;
  const Bounds box = mill_bounds(mill_);
  for (std::size_t i = 0; i < p.size(); ++i) {
    const Vec3 xi = p.position[i];
    const double ri = p.radius[i];
    const bool finite =
        is_finite(xi) && is_finite(p.velocity[i]) && is_finite(p.angular_velocity[i]);
    const bool inside = xi.x * xi.x + xi.y * xi.y < (box.shell + ri) * (box.shell + ri) &&
                        std::abs(xi.z) < box.half_length + ri;
    if (finite && inside) continue;
    char msg[300];
    std::snprintf(msg, sizeof msg, "particle %lld %s at t = %.6g s at (%.4g, %.4g, %.4g) m",
                  static_cast<long long>(p.id[i]),
                  finite ? "left the mill through a wall" : "has a non-finite position or velocity",
                  time_, xi.x, xi.y, xi.z);
    throw SimulationError(msg);
  }
  throw SimulationError(
      "a particle left the mill or became non-finite at t = " + std::to_string(time_) + " s");
}

CollisionSpectrum DemSolver::collision_spectrum() const {
  CollisionSpectrum s = spectrum_;
  for (const auto &t : thread_spectrum_) s.add(t);
  return s;
}

namespace {
constexpr std::uint64_t dem_magic = 0x324d454448494d4dull;  // "MMIHDEM2"

void write_array(std::ostream &out, const Vec3Array &a) {
  write_vector(out, a.x);
  write_vector(out, a.y);
  write_vector(out, a.z);
}
void read_array(std::istream &in, Vec3Array &a) {
  read_vector(in, a.x);
  read_vector(in, a.y);
  read_vector(in, a.z);
}

// Single-precision values as the checkpoint's doubles (its layout is write_vector<double>'s),
// converted a block at a time rather than through a double copy of the whole array.
void write_widened(std::ostream &out, const std::vector<float> &v) {
  write_value<std::uint64_t>(out, v.size());
  double block[1024];
  for (std::size_t at = 0; at < v.size(); at += 1024) {
    const std::size_t n = std::min<std::size_t>(1024, v.size() - at);
    for (std::size_t k = 0; k < n; ++k) block[k] = v[at + k];
    out.write(reinterpret_cast<const char *>(block), static_cast<std::streamsize>(n * 8));
  }
}
void read_narrowed(std::istream &in, std::vector<float> &v) {
  const auto n = read_value<std::uint64_t>(in);
  if (n > (1ull << 36)) throw std::runtime_error("checkpoint is corrupt (array too large)");
  v.resize(n);
  double block[1024];
  for (std::size_t at = 0; at < n; at += 1024) {
    const std::size_t m = std::min<std::size_t>(1024, n - at);
    in.read(reinterpret_cast<char *>(block), static_cast<std::streamsize>(m * 8));
    if (!in) throw std::runtime_error("checkpoint is truncated");
    for (std::size_t k = 0; k < m; ++k) v[at + k] = static_cast<float>(block[k]);
  }
}
}  // namespace

void DemSolver::save(std::ostream &out) const {
  finish_kick();
  write_value(out, dem_magic);
  write_value(out, time_);
  write_value(out, steps_);
  write_value(out, forces_ready_);
  write_value(out, record_impacts_);
  const Particles &p = particles_;
  write_array(out, p.position);
  write_array(out, p.velocity);
  write_array(out, p.angular_velocity);
  write_array(out, p.force);
  write_array(out, p.torque);
  write_vector(out, p.radius);
  write_vector(out, p.mass);
  write_vector(out, p.inverse_mass);
  write_vector(out, p.inverse_inertia);
  write_vector(out, p.id);
  write_array(out, p.fluid_force);
  const NeighbourList &nl = neighbours_;
  write_vector(out, nl.offset);
  write_vector(out, nl.row);
  write_vector(out, nl.partner);
  write_widened(out, nl.history.x);
  write_widened(out, nl.history.y);
  write_widened(out, nl.history.z);
  write_vector(out, nl.touching);
  write_array(out, nl.reference_position);
  write_vector(out, nl.built_id);
  write_value(out, nl.builds);
  write_vector(out, walls_.ball);
  write_vector(out, walls_.ball_id);
  write_vector(out, walls_.part);
  write_vector(out, walls_.history);
  const CollisionSpectrum s = collision_spectrum();
  write_vector(out, s.counts[0]);
  write_vector(out, s.counts[1]);
  write_value(out, wall_torque_);
  write_value(out, wall_force_);
  wear_.save(out);
}

void DemSolver::load(std::istream &in) {
  if (read_value<std::uint64_t>(in) != dem_magic)
    throw std::runtime_error("not a millsim DEM checkpoint of this version");
  time_ = read_value<double>(in);
  steps_ = read_value<std::uint64_t>(in);
  forces_ready_ = read_value<bool>(in);
  record_impacts_ = read_value<bool>(in);
  Particles &p = particles_;
  read_array(in, p.position);
  read_array(in, p.velocity);
  read_array(in, p.angular_velocity);
  read_array(in, p.force);
  read_array(in, p.torque);
  read_vector(in, p.radius);
  read_vector(in, p.mass);
  read_vector(in, p.inverse_mass);
  read_vector(in, p.inverse_inertia);
  read_vector(in, p.id);
  read_array(in, p.fluid_force);
  NeighbourList &nl = neighbours_;
  read_vector(in, nl.offset);
  read_vector(in, nl.row);
  read_vector(in, nl.partner);
  read_narrowed(in, nl.history.x);
  read_narrowed(in, nl.history.y);
  read_narrowed(in, nl.history.z);
  read_vector(in, nl.touching);
  read_array(in, nl.reference_position);
  read_vector(in, nl.built_id);
  nl.builds = read_value<std::uint64_t>(in);
  read_vector(in, walls_.ball);
  read_vector(in, walls_.ball_id);
  read_vector(in, walls_.part);
  read_vector(in, walls_.history);
  read_vector(in, spectrum_.counts[0]);
  read_vector(in, spectrum_.counts[1]);
  wall_torque_ = read_value<WallTorque>(in);
  wall_force_ = read_value<Vec3>(in);
  wear_.load(in);
  thread_spectrum_.clear();
  pairs_ = PairStage{};
  kick_pending_ = false;
  check_uniform_material();
  set_mill_motion();
}

}  // namespace millsim
