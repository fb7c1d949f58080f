// The coupled models' step (model = "one_way" | "two_way"): one coupling interval of the
// study's algorithm, the DEM sub-cycle with its deposits, the deposition that gives the fluid
// its fluid fraction and momentum source, the fluid step, the interpolation of the new fluid
// state at the particles, and the forces the DEM holds over the next interval
// (docs/coupling.md sections 6 and 8).
//
// The solver owns the fluid side (the fluid's copy of the mill, its embedded wall, the flow
// solver and the exchange) and the record of the exchange; the DEM solver is the driver's,
// shared with the pure-DEM model. Analysis and output watch the step through an Observer and
// never change it.
#pragma once

#include <cstdint>
#include <iosfwd>
#include <limits>
#include <memory>
#include <vector>

#include "cfd/embedded_wall.hpp"
#include "cfd/flow_solver.hpp"
#include "core/timers.hpp"
#include "coupling/fluid_coupling.hpp"
#include "dem/dem_solver.hpp"
#include "geometry/mill.hpp"
#include "geometry/turning_schedule.hpp"

namespace millsim {

struct CoupledSettings {
  int coupling_interval = 100;  // DEM steps per fluid step (time.coupling_interval)
  int deposition_every = 10;    // DEM steps between deposits; divides coupling_interval
  bool two_way = true;          // false: the fluid's forces are not applied to the charge
  double cell_size = 0.005;     // m, the fluid grid's
  // The fluid in the mill's frame (FlowOptions::rotating_frame must say the same): its walls
  // (shell, ends, lifters and the DEM's liners) at rest, the particles turned into it for the
  // exchange (docs/coupling.md section 9).
  bool mill_frame = false;
  TurningSchedule turning;  // the mill's, the same as the DEM's
  CouplingSettings exchange;
};

// What the coupled step adds up over a run (checkpointed with the fluid).
struct CoupledRecord {
  double initial_slurry_volume = 0.0;
  double max_step_volume_error = 0.0;  // relative, largest single-step change
  double clipped_volume_time = 0.0;    // m^3 s
  double clipped_volume_max = 0.0;     // m^3
  double momentum_error_max = 0.0;     // |sum drag on particles + sum source on fluid| / sum |drag|
  std::uint64_t fluid_steps = 0, pressure_iterations = 0;
  int sub_steps_max = 0;
  std::uint64_t fluid_steps_this_segment = 0;  // since the start or restart (not saved)

  void save(std::ostream& out) const;
  void load(std::istream& in);
};

class CoupledSolver {
 public:
  // The driver's analysis and output around the step; the default does nothing.
  class Observer {
   public:
    virtual ~Observer() = default;
    virtual void before_dem_step(DemSolver&) {}
    // After each DEM step of the interval; at its last, after the fluid step.
    virtual void after_dem_step(DemSolver&) {}
    // After the fluid step, with its length.
    virtual void after_fluid_step(const CoupledSolver&, double /*dt*/) {}
  };

  // `dem` is kept by reference and must outlive the solver. With particles in `dem` the fluid
  // fraction starts from them; with none (a restart) the checkpoint fills in the state. In the
  // mill frame the fluid's walls take the DEM's liners (set them on `dem` first).
  CoupledSolver(DemSolver& dem, const MillSpec& mill, const FluidProperties& fluid,
                const FlowOptions& flow_options, const CoupledSettings& settings,
                double particle_diameter);
  CoupledSolver(const CoupledSolver&) = delete;
  CoupledSolver& operator=(const CoupledSolver&) = delete;

  // A new run: the fluid fraction from the particles as inserted, then `slurry_volume` m^3 of
  // slurry that fills the charge's voids and a pool.
  void start(double slurry_volume);

  // One coupling interval from a DEM step count on an interval's end. A run whose last DEM
  // step `end_step` is not on an interval's end stops there, after the sub-cycle alone.
  void step(Observer& observer, std::uint64_t end_step = std::numeric_limits<std::uint64_t>::max());

  std::uint64_t interval() const { return static_cast<std::uint64_t>(settings_.coupling_interval); }
  double fluid_step() const { return settings_.coupling_interval * dem_.time_step(); }
  bool two_way() const { return settings_.two_way; }
  const TurningSchedule& turning() const { return settings_.turning; }
  const DemSolver& dem() const { return dem_; }
  const Mill& fluid_mill() const { return mill_; }
  // The fluid's embedded wall (its signed distance and rigid motion).
  const WallShape& embedded_wall() const { return *wall_; }
  // The fluid's frame as the particles see it now (the lab, or the DEM mill's angle and rate).
  FrameMotion frame() const;
  const FlowSolver& flow() const { return flow_; }
  const FluidCoupling& exchange() const { return exchange_; }
  const CoupledRecord& record() const { return record_; }
  const StageTimers& timers() const { return timers_; }

  // The fluid's state and the record, apart: the run's checkpoint has the driver's fluid
  // averages between them.
  void save_fluid(std::ostream& out) const { flow_.save(out); }
  void load_fluid(std::istream& in) { flow_.load(in); }
  void save_record(std::ostream& out) const { record_.save(out); }
  void load_record(std::istream& in) { record_.load(in); }

 private:
  // The stages of step(), in the order they run.
  bool dem_sub_cycle(Observer& observer, std::uint64_t end_step);  // true: the interval is full
  void turn_frame(double omega);
  FlowStepInfo fluid_step_over(double dt);
  void hold_forces();
  void add_to_record(const FlowStepInfo& info, double dt, double volume_before);

  DemSolver& dem_;
  CoupledSettings settings_;
  Mill mill_;  // the fluid's copy, turned with the DEM's schedule at each fluid step
  std::unique_ptr<WallShape> wall_;  // turning with mill_ in the lab, at rest in the mill frame
  FlowSolver flow_;
  FluidCoupling exchange_;
  CoupledRecord record_;
  StageTimers timers_;
  int stage_coupling_;
};

}  // namespace millsim
