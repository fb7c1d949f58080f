// The exchange between the charge and the fluid over one coupling interval (docs/coupling.md
// sections 3-6): particles are deposited during the interval; at its end their mean gives the
// fluid fraction, the drag coefficients of the particles give the fluid its implicit momentum
// source, the fluid takes one step (or equal sub-steps) and the new fluid state gives the
// force on each particle that the DEM holds over the next interval.
#pragma once

#include <array>
#include <cstdint>
#include <iosfwd>
#include <string>
#include <vector>

#include "cfd/flow_solver.hpp"
#include "core/timers.hpp"
#include "core/vec3.hpp"
#include "coupling/drag.hpp"
#include "coupling/frame_kernels.hpp"
#include "coupling/particle_grid.hpp"
#include "dem/particles.hpp"

namespace millsim {

struct CouplingSettings {
  KernelOptions kernel;
  DragLaw drag = DragLaw::beetstra;
  double min_fluid_fraction = 0.3;  // eps is bounded below here; the clipped volume is counted
  // Time constant (s) of the first-order filter through which the fluid's eps follows the
  // particles' (docs/coupling.md section 5); 0 = none, the fluid takes the interval's mean.
  double fluid_fraction_time = 5e-4;
};

// Sums over the particles of the last fluid step.
struct ExchangeTotals {
  Vec3 drag_on_particles;      // sum_p K_p (u_p - v_p), N
  Vec3 drag_source_on_fluid;   // sum_f beta_f (v_f - u_f^{n+1}) h^3, N
  Vec3 pressure_on_particles;  // sum_p -V_p grad p_p, N
  double drag_torque_z = 0.0;  // sum_p (r_p x f_drag,p)_z, N m
  double pressure_torque_z = 0.0;
  double clipped_volume = 0.0;  // solid volume above 1 - eps_min, m^3
  int sub_steps = 0;
};

class FluidCoupling {
 public:
  FluidCoupling(FlowSolver& flow, const CouplingSettings& settings, double particle_diameter);

  // Every stage takes the fluid's frame as the particles see it at that instant (the lab by
  // default; a lifter mill's fluid turns with the mill: positions and velocities are turned into
  // it and the forces back, docs/coupling.md section 9).

  // One sample of the particles' volume for the interval's mean. With `keep_cells`, the cells of
  // the particles' sample points are kept for the exchange that follows at these positions
  // (the interval's last deposit): exchange_to_fluid() then does not locate them again.
  void deposit(const Particles& particles, const FrameMotion& frame = {}, bool keep_cells = false);
  // The fluid fraction now from the particles alone (no mean), and the same set as the fluid's
  // present state: call before the slurry is filled.
  void start(const Particles& particles, const FrameMotion& frame = {});

  // The end of an interval of length dt, the three stages below in their order: eps from the
  // samples since the last call, the exchange, the fluid step(s) and the forces on the
  // particles (forces()). CoupledSolver::step calls the stages one by one.
  FlowStepInfo advance(const Particles& particles, double dt, const FrameMotion& frame = {});

  // Stage "deposition": the interval's mean deposit gives the particles' eps and the fluid's
  // filtered eps; with the fluid state u^n, the drag coefficients K_p and the fluid's implicit
  // momentum source (docs/coupling.md sections 1, 4 and 5).
  void exchange_to_fluid(const Particles& particles, double dt, const FrameMotion& frame = {});
  // Stage "fluid": one fluid step of dt, or equal sub-steps if its stability limit is below
  // dt, with eps going linearly from the last step's value to the new one.
  FlowStepInfo step_fluid(double dt);
  // Stage "interpolation": u^{n+1} (the mean over the sub-steps) and p^{n+1} at the particles
  // give the force on each particle (forces()) and the exchange's totals (last()).
  void forces_on_particles(const Particles& particles, const FrameMotion& frame = {});
  // The fluid's velocity was changed outside a step (a change of its frame's rate): the kept
  // smoothed velocity no longer holds.
  void forget_smoothed_velocity() { smoothed_velocity_valid_ = false; }

  // Per particle slot, at the positions of the last advance(), in the lab: drag plus pressure
  // force. The totals of last() are in the fluid's frame (their z torques are the lab's).
  const std::vector<Vec3>& forces() const { return forces_; }
  const ExchangeTotals& last() const { return last_; }
  const ParticleGrid& particle_grid() const { return kernel_; }
  const std::vector<double>& solid_fraction() const { return solid_fraction_; }
  int samples() const { return samples_; }
  const StageTimers& timers() const { return timers_; }
  StageTimers& timers() { return timers_; }

  // The fluid fraction of a mean deposit of particle volume (m^3 per cell); returns the clipped
  // volume.
  double fluid_fraction_of(const std::vector<double>& volume, std::vector<double>& eps) const;

 private:
  // fluid_fraction_of, smoothing `volume` in place.
  double fluid_fraction_of_smoothing(std::vector<double>& volume, std::vector<double>& eps) const;
  void keep_solid_fraction(const std::vector<double>& eps);
  // Cells of every particle's sample points, found once per advance() (or kept from the
  // interval's last deposit).
  void locate(const Particles& particles, const FrameMotion& frame);
  // D for the drag: K_p and K_p v_p in equal shares to the cells of each particle's points,
  // gathered per cell in the particles' order, added to the four fields (v_p relative to the
  // fluid's frame, from the last exchange_to_fluid).
  void deposit_drag_located(std::array<std::vector<double>, 4>& field) const;
  // D^T: the mean of each of N cell fields over each particle's points.
  template <std::size_t N>
  void sample_located(const std::array<const std::vector<double>*, N>& fields,
                      const std::array<std::vector<double>*, N>& at_particles) const;

  FlowSolver& flow_;
  CouplingSettings settings_;
  double diameter_;
  ParticleGrid kernel_;
  // The mean of the interval's deposits (in mean_deposit_), and a restart of the sums.
  std::vector<double>& take_mean_deposit();

  // The interval's deposits, in volume_unit_, one array per thread.
  std::vector<std::vector<std::int64_t>> volume_units_;
  // Deposits not yet added to volume_units_: per particle slot, the point cells' key of its
  // last deposits (ParticleGrid::point_key, no_key when none) and the units they hold for each
  // of those cells (a particle moves far less than a cell between deposits).
  std::vector<std::uint64_t> pending_key_;
  std::vector<std::int64_t> pending_units_;
  // Adds the pending deposits to the calling thread's array and clears them.
  void flush_pending(std::vector<std::int64_t>& units);
  double volume_unit_ = 0.0;            // m^3
  std::vector<double> solid_fraction_;  // 1 - eps of the last step, for the VTK frames
  std::vector<Vec3> frame_velocity_;    // v_rel of each particle at the last exchange_to_fluid
  int samples_ = 0;
  std::vector<std::uint32_t> point_cells_;  // particle-major, sample_count() per particle
  bool cells_kept_ = false;                 // point_cells_ are those of the last deposit
  // The same points by cell: the particles of cell c's points are point_particle_[
  // cell_points_[c] .. cell_points_[c + 1]), in the order of point_cells_ (so that a gather
  // adds in the order of a particle-major scatter, with the same bits, on any thread count).
  std::vector<std::uint32_t> cell_points_, point_particle_;
  // The kernel-smoothed cell values of the fluid's face velocities, kept from the end of a
  // fluid step without sub-steps (then the interval's mean velocity is the fluid's own) for
  // the next interval's drag coefficients, which need u^n at the particles' new positions.
  std::array<std::vector<double>, 3> smoothed_velocity_;
  bool smoothed_velocity_valid_ = false;
  std::vector<double> drag_coefficient_;
  std::array<std::vector<double>, 3> momentum_share_;
  FaceField beta_, beta_v_;        // the last exchange per unit volume: beta_f and beta_f v_f
  std::vector<double> eps_fluid_;  // the fluid's eps at the end of the interval (filtered)
  FaceField mean_velocity_;        // u^{n+1}: the mean over the last step's sub-steps
  std::vector<Vec3> forces_;
  std::vector<Vec3> drags_, pressures_;  // the two parts of forces_, for the totals
  // Work arrays of a step, kept so that a step allocates nothing once warm.
  std::vector<std::uint32_t> fill_;  // of locate()
  std::vector<double> mean_deposit_, eps_new_, eps_old_;
  std::vector<double> alpha_smoothed_;
  std::array<std::vector<double>, 4> drag_cells_;  // K and K v_d deposited, smoothed, per m^3
  std::array<std::vector<double>, 3> gradient_, gradient_cells_;
  std::array<std::vector<double>, 3> u_at_, share_at_, grad_p_at_;  // per particle
  std::vector<double> alpha_at_, eps_at_;
  std::vector<double> pressure_;                        // p^{n+1} per cell
  FaceField exchange_coefficient_, exchange_velocity_;  // swapped with the fluid's each step
  // The exchange's totals are summed in blocks of this many particles (or faces), then the
  // blocks in order: the same bits on any thread count.
  static constexpr std::size_t total_block = 4096;
  struct PartialTotals {
    Vec3 drag, pressure;
    double drag_torque_z = 0.0, pressure_torque_z = 0.0;
  };
  std::vector<PartialTotals> totals_;
  std::vector<double> source_totals_;
  mutable std::vector<double> clipped_totals_;  // of fluid_fraction_of
  ExchangeTotals last_;
  StageTimers timers_;
  int stage_deposit_, stage_interpolate_, stage_fluid_;
};

}  // namespace millsim
