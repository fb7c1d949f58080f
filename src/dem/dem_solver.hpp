// The discrete-element solver of the charge: velocity-Verlet integration of soft spheres
// under gravity, Hertz-Mindlin contacts between spheres and with the walls (the rotating
// mill and optional planes), a Verlet neighbour list, and the guards that stop a run that
// has gone wrong. One step reads as the algorithm: half kick and drift, turn the mill,
// refresh neighbours, pair and wall contact forces, half kick and guards.
//
// Each stage is a loop over a narrow view of the particle arrays (structure of arrays): the
// pair stage over the neighbour-list entries of each thread's block of slots, the wall stage
// over the balls within reach of a wall (dem/wall_forces.hpp). No stage keeps full-length
// per-thread arrays: pair forces on a partner in another thread's block are deferred and added
// after the loop in a fixed order (dem/pair_forces.hpp).
#pragma once

#include <array>
#include <cstdint>
#include <iosfwd>
#include <optional>
#include <stdexcept>
#include <utility>
#include <vector>

#include "core/timers.hpp"
#include "core/vec3.hpp"
#include "dem/contact_kernels.hpp"
#include "dem/neighbour_list.hpp"
#include "dem/pair_forces.hpp"
#include "dem/particles.hpp"
#include "dem/wall_contacts.hpp"
#include "dem/wall_forces.hpp"
#include "geometry/mill.hpp"

namespace millsim {

// A run that cannot go on (NaN, particle lost, overlap too large); the message is one line.
class SimulationError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct DemSettings {
  double time_step = 1e-6;            // s
  Vec3 gravity{0.0, -9.81, 0.0};      // m/s2
  ContactLaw particle_law;            // ball-ball
  ContactLaw wall_law;                // ball-wall
  double skin = 0.0;                  // m
  int sort_every = 1;                 // neighbour rebuilds between re-sorts; 0 = never
  double max_overlap_fraction = 0.1;  // guard, of the smaller radius
};

// Torque about +z that the charge exerts on the mill during the last step (N m): the
// analytic parts by class, each liner apart (in the order of DemSolver::set_liners).
struct WallTorque {
  double shell = 0.0, ends = 0.0, lifters = 0.0;
  std::array<double, max_dem_liners> liners{};
  double total() const {
    double sum = shell + ends + lifters;
    for (const double liner : liners) sum += liner;
    return sum;
  }
};

class DemSolver {
 public:
  DemSolver(const DemSettings& settings, Particles particles, std::optional<Mill> mill,
            std::vector<PlaneWall> planes = {});

  // The mill turns at `angular_velocity` from `start_time` on (angle 0 before).
  void set_mill_schedule(double start_time, double angular_velocity);
  // STL liners in the mill frame, turning with the mill: wall parts after the bars, each
  // with its own torque (WallTorque::liners). Needs a mill; at most max_dem_liners. Before
  // the first step or load().
  void set_liners(std::vector<Liner> liners);
  const std::vector<Liner>& liners() const { return liners_.meshes; }

  // One velocity-Verlet step. Its second half kick is deferred into the next step's pass over
  // the particles (one pass over the state fewer per step) and applied before anything reads
  // the state: particles(), mutable_particles(), save(). Applied late or early, the kick adds
  // the same terms in the same order, so the trajectory is bit-identical either way.
  void step();

  double time() const { return time_; }
  std::uint64_t step_count() const { return steps_; }
  double time_step() const { return settings_.time_step; }
  // The state at the step's end (velocities included): applies a deferred half kick first.
  const Particles& particles() const {
    finish_kick();
    return particles_;
  }
  std::size_t particle_count() const { return particles_.size(); }
  // For tests and set-up: change the state; forces are recomputed before the next step.
  Particles& mutable_particles() {
    finish_kick();
    forces_ready_ = false;
    return particles_;
  }
  // The fluid's force on each particle (by slot), applied from the next force evaluation on
  // until replaced; an empty vector removes it (docs/coupling.md section 6).
  void set_fluid_forces(const std::vector<Vec3>& forces);
  const Mill* mill() const { return mill_ ? &*mill_ : nullptr; }
  const NeighbourList& neighbours() const { return neighbours_; }
  const WallContacts& wall_contacts() const { return walls_; }
  const WallTorque& wall_torque() const { return wall_torque_; }
  Vec3 wall_force() const { return wall_force_; }  // force of the charge on all walls, N

  void set_impact_recording(bool on) { record_impacts_ = on; }
  // Liner wear (dem/wear.hpp): while impacts are recorded, the wall contacts' friction work and
  // impact energy are summed per cell of the mill's surfaces. Needs a mill; after set_liners.
  void enable_wear(const WearSpec& spec);
  const WearMap& wear() const { return wear_; }
  CollisionSpectrum collision_spectrum() const;  // counts since recording started
  std::size_t touching_pairs() const { return neighbours_.touching_count(); }

  StageTimers& timers() { return timers_; }
  const StageTimers& timers() const { return timers_; }

  void save(std::ostream& out) const;
  void load(std::istream& in);

 private:
  // The stages of a step, in the order they run.
  bool kick_drift_and_reset_forces();  // true if a particle moved more than half the skin
  void set_mill_motion();
  void refresh_neighbours(bool rebuild);
  void reset_forces();
  void contact_forces();
  void pair_forces();
  void wall_forces();
  void kick_and_check();
  // Inside a parallel region: the calling thread's balls, those its block of the pair stage
  // owns when the stage is partitioned for this team (the same balls in every stage, so
  // their data stays in one core's cache), else an even share of the n.
  std::pair<std::size_t, std::size_t> owned_range(std::size_t n) const;
  // The deferred second half kick, if one is due. Logically const: the observable state is the
  // synchronised one, and the kick's result does not depend on when it is applied.
  void finish_kick() const;
  [[noreturn]] void report_bad_particle() const;

  void fold_thread_spectra();
  void check_uniform_material();

  DemSettings settings_;
  Particles particles_;
  std::optional<Mill> mill_;
  std::vector<PlaneWall> planes_;
  MillLiners liners_;
  NeighbourList neighbours_;
  WallContacts walls_;
  PairStage pairs_;
  WallStage wall_stage_;

  double time_ = 0.0;
  std::uint64_t steps_ = 0;
  double mill_start_ = 0.0, mill_speed_ = 0.0;
  bool forces_ready_ = false;
  mutable bool kick_pending_ = false;  // velocities lag the forces by a half kick
  bool record_impacts_ = false;
  bool uniform_material_ = false;  // one radius and one mass: pair constants are fixed

  WallTorque wall_torque_;
  Vec3 wall_force_;
  std::vector<CollisionSpectrum> thread_spectrum_;
  CollisionSpectrum spectrum_;
  WearMap wear_;

  StageTimers timers_;
  int stage_neighbours_, stage_pairs_, stage_walls_, stage_integrate_;
};

// Contact laws of the case's materials.
ContactLaw particle_contact_law(double youngs_modulus, double poisson_ratio, double restitution,
                                double friction, double rolling_friction);
ContactLaw wall_contact_law(double particle_youngs, double particle_poisson, double wall_youngs,
                            double wall_poisson, double restitution, double friction,
                            double rolling_friction);

}  // namespace millsim
