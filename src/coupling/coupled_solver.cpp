#include "coupling/coupled_solver.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "cfd/pressure_solver.hpp"
#include "core/binary_io.hpp"

namespace millsim {

namespace {

// The fluid must be able to take the whole coupling step (in sub-steps if its stability
// demands).
FlowOptions with_step(FlowOptions o, double fluid_step) {
  o.max_step = std::max(o.max_step, fluid_step);
  return o;
}

}  // namespace

void CoupledRecord::save(std::ostream& out) const {
  for (double v : {initial_slurry_volume, max_step_volume_error, clipped_volume_time,
                   clipped_volume_max, momentum_error_max})
    write_value(out, v);
  for (std::uint64_t v : {fluid_steps, pressure_iterations}) write_value(out, v);
  write_value(out, sub_steps_max);
}

void CoupledRecord::load(std::istream& in) {
  initial_slurry_volume = read_value<double>(in);
  max_step_volume_error = read_value<double>(in);
  clipped_volume_time = read_value<double>(in);
  clipped_volume_max = read_value<double>(in);
  momentum_error_max = read_value<double>(in);
  fluid_steps = read_value<std::uint64_t>(in);
  pressure_iterations = read_value<std::uint64_t>(in);
  sub_steps_max = read_value<int>(in);
}

CoupledSolver::CoupledSolver(DemSolver& dem, const MillSpec& mill, const FluidProperties& fluid,
                             const FlowOptions& flow_options, const CoupledSettings& settings,
                             double particle_diameter)
    : dem_(dem),
      settings_(settings),
      mill_(mill),
      wall_(mill_),
      flow_(grid_around(wall_, settings.cell_size), wall_, fluid,
            with_step(flow_options, settings.coupling_interval * dem.time_step())),
      exchange_(flow_, settings.exchange, particle_diameter),
      stage_coupling_(timers_.stage("coupling_and_fluid")) {}

void CoupledSolver::start(double slurry_volume) {
  exchange_.start(dem_.particles());
  flow_.fill_volume(slurry_volume);
  record_.initial_slurry_volume = flow_.slurry_volume();
}

// One coupling interval (docs/coupling.md section 6).
void CoupledSolver::step(Observer& observer, std::uint64_t end_step) {
  // 1. DEM sub-cycle: N DEM steps with the held forces, the particles deposited every
  //    coupling.deposition_every steps for the interval's mean.
  if (!dem_sub_cycle(observer, end_step)) return;
  const double dt = fluid_step();
  {
    ScopedStage timing(timers_, stage_coupling_);
    // The fluid steps from the interval's start, in the mill turned as it was then.
    const double t0 = dem_.time() - dt;
    settings_.turning.turn(mill_, t0);
    flow_.set_time(t0);
    const double volume_before = flow_.slurry_volume();
    // 2. Deposition: the mean deposit gives eps, and with u^n the drag coefficients and the
    //    fluid's implicit momentum source.
    exchange_.exchange_to_fluid(dem_.particles(), dt);
    // 3. The fluid step.
    const FlowStepInfo info = fluid_step_over(dt);
    // 4. Interpolation: u^{n+1} and p^{n+1} at the particles give their forces.
    exchange_.forces_on_particles(dem_.particles());
    // 5. The forces held over the next interval (two-way).
    hold_forces();
    add_to_record(info, dt, volume_before);
  }
  observer.after_fluid_step(*this, dt);
  observer.after_dem_step(dem_);
}

bool CoupledSolver::dem_sub_cycle(Observer& observer, std::uint64_t end_step) {
  const auto every = static_cast<std::uint64_t>(settings_.deposition_every);
  for (;;) {
    observer.before_dem_step(dem_);
    dem_.step();
    const std::uint64_t step = dem_.step_count();
    if (step % every == 0) {
      ScopedStage timing(timers_, stage_coupling_);
      // The interval's last deposit keeps its points' cells for the exchange at its end.
      exchange_.deposit(dem_.particles(), step % interval() == 0);
    }
    // The interval's last DEM step is observed after the fluid step.
    if (step % interval() == 0) return true;
    observer.after_dem_step(dem_);
    if (step >= end_step) return false;
  }
}

FlowStepInfo CoupledSolver::fluid_step_over(double dt) {
  const FlowStepInfo info = exchange_.step_fluid(dt);
  if (!std::isfinite(flow_.slurry_volume()) || !std::isfinite(flow_.max_speed()))
    throw SimulationError("the fluid state is not finite at t = " + std::to_string(flow_.time()) +
                          " s");
  flow_.set_time(dem_.time());
  return info;
}

void CoupledSolver::hold_forces() {
  if (settings_.two_way) dem_.set_fluid_forces(exchange_.forces());
}

void CoupledSolver::add_to_record(const FlowStepInfo& info, double dt, double volume_before) {
  CoupledRecord& r = record_;
  const ExchangeTotals& x = exchange_.last();
  const double volume_after = flow_.slurry_volume();
  ++r.fluid_steps;
  ++r.fluid_steps_this_segment;
  r.pressure_iterations += static_cast<std::uint64_t>(info.pressure_iterations);
  r.sub_steps_max = std::max(r.sub_steps_max, x.sub_steps);
  r.max_step_volume_error = std::max(
      r.max_step_volume_error, std::abs(volume_after - volume_before) / r.initial_slurry_volume);
  r.clipped_volume_time += x.clipped_volume * dt;
  r.clipped_volume_max = std::max(r.clipped_volume_max, x.clipped_volume);
  const double scale = norm(x.drag_on_particles) + norm(x.drag_source_on_fluid);
  if (scale > 0.0)
    r.momentum_error_max =
        std::max(r.momentum_error_max, norm(x.drag_on_particles + x.drag_source_on_fluid) / scale);
}

}  // namespace millsim
