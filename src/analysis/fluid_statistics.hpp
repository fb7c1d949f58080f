// Time- and axially-averaged fluid statistics on the transverse map of the charge
// (README.md, "Outputs"): slurry fraction and in-plane fluid velocity per map cell, weighted
// by open fluid volume and by step length (the fluid step is adaptive), the slurry centre of
// mass, and the drive torque from the fluid's angular-momentum balance (docs/fluid.md).
#pragma once

#include <iosfwd>
#include <optional>
#include <vector>

#include "cfd/flow_solver.hpp"
#include "core/vec3.hpp"

namespace millsim {

class FluidAverager {
 public:
  FluidAverager(double mill_radius, double cell_size);

  // Adds the current state with weight dt (call once per fluid step inside the window).
  void sample(const FlowSolver& flow, double dt);
  // Torque balance: call at the window start, then after each step with its dt.
  void start_torque(const FlowSolver& flow);
  bool torque_started() const { return torque_started_; }
  // other_torque_z: any further torque on the fluid about z besides gravity and the mill (the
  // particles' reaction in the coupled models, docs/coupling.md section 7), N m.
  void add_torque(const FlowSolver& flow, double dt, double other_torque_z = 0.0);

  int cells_per_side() const { return cells_; }
  double cell_size() const { return cell_size_; }
  double cell_centre(int index) const { return -radius_ + (index + 0.5) * cell_size_; }
  double mill_radius() const { return radius_; }
  double sampled_time() const { return time_; }
  bool has_fluid(int ix, int iy) const;
  double slurry_fraction(int ix, int iy) const;
  Vec3 velocity(int ix, int iy) const;  // z component 0
  Vec3 slurry_centre_of_mass() const;
  // Drive torque on the fluid (N m), time-averaged: dL/dt minus the torque of gravity.
  std::optional<double> drive_torque() const;
  // The fluid's torque on each wall part (WallTorques::by_part), N m:
  // call after each step in the torque window (after add_torque), with its dt.
  void add_wall_torque(const std::vector<double>& by_part, double dt);
  // Its time average per part over the window; empty before the window.
  std::vector<double> mean_wall_torque() const;

  void save(std::ostream& out) const;
  void load(std::istream& in);

 private:
  double radius_, cell_size_;
  int cells_;
  double time_ = 0.0;
  std::vector<double> weight_, slurry_, momentum_x_, momentum_y_;
  Vec3 slurry_moment_;
  double slurry_volume_time_ = 0.0;
  bool torque_started_ = false;
  double torque_time_ = 0.0, start_angular_momentum_ = 0.0, last_angular_momentum_ = 0.0,
         gravity_torque_integral_ = 0.0;
  std::vector<double> wall_torque_integral_;  // N m s per wall part
  double wall_torque_time_ = 0.0;
  struct Column {  // one sample's sums along z of an (i, j) column of fluid cells
    double weight = 0.0, slurry = 0.0, slurry_z = 0.0, momentum_x = 0.0, momentum_y = 0.0;
  };
  std::vector<Column> column_;  // scratch of sample(), not state
};

struct FluidProfilePoint {
  double s;  // m from the shell inwards
  std::optional<double> fluid_vt;
};

// Tangential fluid velocity along the line through the axis and `through` (the charge's or,
// without particles, the slurry's centre of mass), positive where the shell moves at s = 0
// for a mill turning at +omega.
std::vector<FluidProfilePoint> fluid_tangential_profile(const FluidAverager& a,
                                                        const Vec3& through);

// The averaged free surface: in each map column, the highest point where the averaged
// slurry fraction crosses 0.5 going down from the top (linear between cell centres).
std::vector<Vec3> averaged_free_surface(const FluidAverager& a);

}  // namespace millsim
