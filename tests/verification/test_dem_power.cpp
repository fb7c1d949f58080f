// Verification: the drive torque (and so the power draw) against the angular-momentum
// balance of the charge about the mill axis.
//
// Reference: Newton-Euler for the whole charge about the z axis,
//   dL_z/dt = T_walls + T_gravity,  T_gravity = sum_i (x_i F_y - y_i F_x) = -M g x_com,
// so over a window [t0, t1]:  mean(T_walls) = M g mean(x_com) + (L(t1) - L(t0)) / (t1 - t0),
// and the drive torque is minus the torque of the charge on the walls, i.e. T_walls. This
// is the torque-arm picture of mill power (P = M g x_com omega, e.g. Morrell 1993), here an
// exact balance that checks the torque bookkeeping of every wall part (shell, ends, lifters).
// The balance is checked twice: on the solver's wall torques and on the run's own averages
// (ChargeAverager, whose mean gives summary.json's torque_Nm and power_W). Tolerance 0.1 % of
// the drive torque: the discrete velocity-Verlet balance is O(dt^2) and measured 9e-6 here;
// the shell carries 13 % of the torque and the end plates 11 % (the mill is 5 balls long), so
// leaving out any wall part anywhere in the chain fails.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "analysis/charge_statistics.hpp"
#include "dem/insertion.hpp"
#include "verification_support.hpp"

namespace millsim::verification {
namespace {

TEST(DemPower, DriveTorqueBalancesTheChargeWeightMoment) {
  ThreadCount one(1);
  MillSpec mill;
  mill.radius = 0.05;
  mill.length = 0.02;
  mill.youngs_modulus = soft_modulus;
  mill.lifter_count = 6;
  mill.lifter_height = 0.006;
  mill.lifter_width = 0.008;
  const double d = 0.004;
  Particles p = insert_in_cylinder(400, d, glass_density, 0.043, 0.016, 3);
  const double dt = 0.2 * rayleigh_time(0.5 * d, glass_density, soft_modulus, poisson);
  DemSolver solver(make_settings(dt, {0.0, -g0, 0.0}, soft_modulus, 0.8, 0.5, 0.0, 0.3 * d), p,
                   Mill(mill));
  const double omega = 0.6 * std::sqrt(2.0 * g0 / (2.0 * mill.radius));
  solver.set_mill_schedule(0.2, omega);
  // The run's own bookkeeping (summary.json's torque_Nm and power_W) sees the same torques.
  ChargeAverager averager(mill.radius, mill.length, d, d);
  while (solver.time() < 0.6) solver.step();  // settle and start up

  double total_mass = 0.0;
  for (double m : solver.particles().mass) total_mass += m;
  const double t0 = solver.time(), l0 = charge_angular_momentum_z(solver.particles());
  double torque_sum = 0.0, arm_sum = 0.0, shell_sum = 0.0, ends_sum = 0.0;
  std::size_t steps = 0;
  while (solver.time() < 1.6) {
    solver.step();
    torque_sum += -solver.wall_torque().total();  // on the charge from the walls
    shell_sum += -solver.wall_torque().shell;
    ends_sum += -solver.wall_torque().ends;
    averager.add_torque(solver.wall_torque(), dt);
    double mx = 0.0;
    for (std::size_t i = 0; i < solver.particles().size(); ++i)
      mx += solver.particles().mass[i] * solver.particles().position[i].x;
    arm_sum += mx / total_mass;
    ++steps;
  }
  const double window = solver.time() - t0;
  const double drive = torque_sum / steps;
  const double weight_moment = total_mass * g0 * arm_sum / steps;
  const double storage = (charge_angular_momentum_z(solver.particles()) - l0) / window;
  std::printf(
      "[power] drive torque %.6g N m (shell %.3g, end plates %.3g), M g x_com %.6g N m, dL/dt "
      "%.3g N m, relative difference %.2e\n",
      drive, shell_sum / steps, ends_sum / steps, weight_moment, storage,
      (drive - weight_moment - storage) / drive);
  EXPECT_GT(drive, 0.0) << "the drive must do work on a charge lifted on the +x side";
  EXPECT_NEAR(drive, weight_moment + storage, 1e-3 * drive)
      << "drive torque vs the charge's weight moment M g x_com plus dL/dt (angular-momentum "
         "balance about the axis); tolerance 0.1 %";
  averager.sample(solver.particles());
  const ChargeSummary summary = summarise(averager, omega);
  EXPECT_NEAR(summary.drive_torque, weight_moment + storage, 1e-3 * drive)
      << "the summary's torque_Nm vs the same balance; tolerance 0.1 %";
}

}  // namespace
}  // namespace millsim::verification
