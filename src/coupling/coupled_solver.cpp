#include "coupling/coupled_solver.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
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

// The fluid's walls: the turning shell and ends in the lab; in the mill frame the shell, ends
// and lifters at rest, with the DEM's liners when it has any.
std::unique_ptr<WallShape> fluid_wall(const Mill& mill, const DemSolver& dem, bool mill_frame) {
  if (!mill_frame) {
    if (mill.lifter_count() > 0 || !dem.liners().empty())
      throw std::invalid_argument(
          "coupled solver: lifters and liners need the fluid in the mill frame");
    return std::make_unique<MillWall>(mill);
  }
  if (dem.liners().empty()) return std::make_unique<MillFrameWall>(mill);
  return std::make_unique<MillFrameLinerWall>(mill, dem.liners());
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
      wall_(fluid_wall(mill_, dem, settings.mill_frame)),
      flow_(grid_around(*wall_, settings.cell_size), *wall_, fluid,
            with_step(flow_options, settings.coupling_interval * dem.time_step())),
      exchange_(flow_, settings.exchange, particle_diameter),
      stage_coupling_(timers_.stage("coupling_and_fluid")) {
  if (settings.mill_frame != flow_options.rotating_frame)
    throw std::invalid_argument("coupled solver: the fluid's frame and the settings disagree");
}

FrameMotion CoupledSolver::frame() const {
  if (!settings_.mill_frame || !dem_.mill()) return {};
  return FrameMotion::turned(dem_.mill()->angle(), dem_.mill()->angular_velocity());
}

void CoupledSolver::start(double slurry_volume) {
  exchange_.start(dem_.particles(), frame());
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
    turn_frame(settings_.turning.turn(mill_, t0));
    flow_.set_time(t0);
    const double volume_before = flow_.slurry_volume();
    // 2. Deposition: the mean deposit gives eps, and with u^n the drag coefficients and the
    //    fluid's implicit momentum source; in the mill frame, of the particles turned into it
    //    at the interval's end.
    const FrameMotion at_end = frame();
    exchange_.exchange_to_fluid(dem_.particles(), dt, at_end);
    // 3. The fluid step.
    const FlowStepInfo info = fluid_step_over(dt);
    // 4. Interpolation: u^{n+1} and p^{n+1} at the particles give their forces (in the lab).
    exchange_.forces_on_particles(dem_.particles(), at_end);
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
      exchange_.deposit(dem_.particles(), frame(), step % interval() == 0);
    }
    // The interval's last DEM step is observed after the fluid step.
    if (step % interval() == 0) return true;
    observer.after_dem_step(dem_);
    if (step >= end_step) return false;
  }
}

// In the mill frame the fluid's frame turns at the mill's rate from the fluid step's start
// (docs/coupling.md section 9). A change of rate (the start) jumps the relative velocity and
// projects it once: without the momentum exchange, which an impulse leaves no time to act, and
// the next exchange's kept smoothed velocity is recomputed.
void CoupledSolver::turn_frame(double omega) {
  if (!settings_.mill_frame || omega == flow_.frame_rate()) return;
  flow_.clear_momentum_exchange();
  flow_.set_frame_rate(omega);
  exchange_.forget_smoothed_velocity();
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
