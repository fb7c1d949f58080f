// Verification: the two-way coupled model in a lifter mill, whose fluid is solved in the mill's
// frame while the particles stay in the lab (docs/coupling.md section 9). The exchange turns
// the particles into the fluid's frame and the forces back; if a turn were missing or had the
// wrong sense, the torque the fluid exerts on the charge (applied by the DEM in the lab) would
// no longer be the one the fluid's balance subtracts (computed in the frame), and the run's
// drive torque would leave the angular-momentum balance of the charge and the fluid together.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "analysis/fluid_statistics.hpp"
#include "coupling/coupled_solver.hpp"
#include "dem/insertion.hpp"
#include "verification_support.hpp"

namespace millsim::verification {
namespace {

// What the test measures over the window, step by step (the driver's own bookkeeping: the
// charge's wall torque every DEM step, the fluid's balance every fluid step, as
// app/coupled_run.cpp does it).
class Window final : public CoupledSolver::Observer {
 public:
  Window(double mill_radius, double cell_size) : fluid(mill_radius, cell_size) {}

  void start(const CoupledSolver& coupled) {
    open = true;
    time = 0.0;
    charge_l0 = charge_angular_momentum_z(coupled.dem().particles());
    fluid_l0 = coupled.flow().angular_momentum_z();
    fluid.start_torque(coupled.flow());
  }
  void after_dem_step(DemSolver& dem) override {
    if (!open) return;
    const Particles& p = dem.particles();
    double m = 0.0, mx = 0.0;
    for (std::size_t i = 0; i < p.size(); ++i) {
      m += p.mass[i];
      mx += p.mass[i] * p.position[i].x;
    }
    wall_torque_sum += -dem.wall_torque().total();  // on the charge from the walls
    weight_moment_sum += m * g0 * (mx / m);
    ++dem_steps;
  }
  void after_fluid_step(const CoupledSolver& coupled, double dt) override {
    // The forces handed to the DEM (lab) against the exchange's totals (fluid frame): the same
    // torque about z at the interval's end, to round-off.
    const Particles& p = coupled.dem().particles();
    const ExchangeTotals& x = coupled.exchange().last();
    double lab = 0.0, scale = 0.0;
    for (std::size_t i = 0; i < p.size(); ++i) {
      const double t = cross(p.position[i], coupled.exchange().forces()[i]).z;
      lab += t;
      scale += std::abs(t);
    }
    if (scale > 0.0)
      torque_turn_error = std::max(torque_turn_error,
                                   std::abs(lab - (x.drag_torque_z + x.pressure_torque_z)) / scale);
    if (!open) return;
    time += dt;
    fluid.add_torque(coupled.flow(), dt, -(x.drag_torque_z + x.pressure_torque_z));
    fluid_gravity_integral += coupled.flow().gravity_torque_z() * dt;
    exchange_torque_integral += (x.drag_torque_z + x.pressure_torque_z) * dt;
  }

  FluidAverager fluid;
  bool open = false;
  double time = 0.0, charge_l0 = 0.0, fluid_l0 = 0.0;
  double wall_torque_sum = 0.0, weight_moment_sum = 0.0, fluid_gravity_integral = 0.0;
  double exchange_torque_integral = 0.0, torque_turn_error = 0.0;
  std::size_t dem_steps = 0;
};

// Reference: Newton-Euler about the mill axis for the charge and the fluid together. The
// exchange between them cancels, so over a window of length T
//   T_drive = (L_charge(t1) - L_charge(t0) + L_fluid(t1) - L_fluid(t0)) / T
//             + M g mean(x_com) - mean(T_gravity,fluid),
// where T_drive is the run's torque_Nm: the walls' torque on the charge (DEM contacts, every DEM
// step) plus the fluid's drive torque (its own balance less the particles' torque on it, every
// fluid step; docs/coupling.md section 7). Tolerance 1 % of T_drive (the issue's). Set-up: the
// 400 balls of 4 mm and 6 lifters of DemPower (docs/validation.md section 10) in a water-like
// slurry on 5 mm cells, two-way, averaged over 0.6 s after start-up; the fluid is about a third
// of the balls' weight moment through their buoyancy, so a missing turn fails by far more.
TEST(CoupledLifters, DriveTorqueBalancesTheAngularMomentumOfChargeAndFluid) {
  ThreadCount two(2);
  MillSpec spec;
  spec.radius = 0.05;
  spec.length = 0.02;
  spec.youngs_modulus = soft_modulus;
  spec.lifter_count = 6;
  spec.lifter_height = 0.006;
  spec.lifter_width = 0.008;
  spec.angular_velocity = 0.6 * std::sqrt(2.0 * g0 / (2.0 * spec.radius));
  const Mill mill(spec);
  const double d = 0.004;
  const double dt = 0.2 * rayleigh_time(0.5 * d, glass_density, soft_modulus, poisson);
  DemSolver dem(make_settings(dt, {0.0, -g0, 0.0}, soft_modulus, 0.8, 0.5, 0.0, 0.3 * d),
                insert_clear_of_walls(mill, 400, d, glass_density, 0.043, 0.016, 3), mill);

  CoupledSettings settings;
  settings.coupling_interval = 100;
  settings.deposition_every = 10;
  settings.two_way = true;
  settings.cell_size = 0.005;
  settings.mill_frame = true;
  settings.exchange.fluid_fraction_time = 0.0;
  // The mill starts on a fluid step's start (docs/coupling.md section 9), after about 0.2 s.
  const double fluid_dt = settings.coupling_interval * dt;
  settings.turning.start =
      static_cast<double>(static_cast<std::uint64_t>(std::ceil(0.2 / fluid_dt)) *
                          static_cast<std::uint64_t>(settings.coupling_interval)) *
      dt;
  settings.turning.angular_velocity = spec.angular_velocity;
  dem.set_mill_schedule(settings.turning.start, settings.turning.angular_velocity);
  FluidProperties fluid;
  fluid.slurry_density = 1000.0;
  fluid.slurry_viscosity = 1e-3;
  FlowOptions options;
  options.rotating_frame = true;
  CoupledSolver coupled(dem, spec, fluid, options, settings, d);
  coupled.start(0.25 * (M_PI * spec.radius * spec.radius - mill.lifter_area()) * spec.length);

  Window window(spec.radius, 0.002);
  while (dem.time() < 0.5) coupled.step(window);
  window.start(coupled);
  const double t0 = dem.time();
  while (dem.time() < 1.1) coupled.step(window);
  const double length = dem.time() - t0;
  ASSERT_NEAR(window.time, length, 1e-9);

  const double charge_drive = window.wall_torque_sum / static_cast<double>(window.dem_steps);
  const double fluid_drive = window.fluid.drive_torque().value();
  const double drive = charge_drive + fluid_drive;
  const double storage = (charge_angular_momentum_z(dem.particles()) - window.charge_l0 +
                          coupled.flow().angular_momentum_z() - window.fluid_l0) /
                         length;
  const double weight_moment = window.weight_moment_sum / static_cast<double>(window.dem_steps);
  const double fluid_gravity = window.fluid_gravity_integral / length;
  const double balance = storage + weight_moment - fluid_gravity;
  std::printf(
      "[coupled lifters] drive torque %.6g N m (charge %.6g, fluid %.6g); balance %.6g N m "
      "(dL/dt %.3g, M g x_com %.6g, fluid gravity %.6g; the particles' torque from the fluid "
      "%.6g); relative difference %.2e; frame turn of the torque %.2e; momentum exchange %.2e; "
      "slurry volume per step %.2e\n",
      drive, charge_drive, fluid_drive, balance, storage, weight_moment, fluid_gravity,
      window.exchange_torque_integral / length, (drive - balance) / drive, window.torque_turn_error,
      coupled.record().momentum_error_max, coupled.record().max_step_volume_error);
  EXPECT_GT(drive, 0.0) << "the drive must do work on a charge lifted on the +x side";
  EXPECT_NEAR(drive, balance, 1e-2 * drive)
      << "torque_Nm (charge walls + fluid balance) vs the angular-momentum balance of charge and "
         "fluid (dL/dt + M g x_com - fluid gravity torque); tolerance 1 %";
  EXPECT_LT(window.torque_turn_error, 1e-12)
      << "the forces handed to the DEM (lab) must carry the exchange's torque (fluid frame)";
  // docs/validation.md section 19, as in the smooth mill: exact exchange, conserved slurry.
  EXPECT_LT(coupled.record().momentum_error_max, 1e-10);
  EXPECT_LT(coupled.record().max_step_volume_error, 1e-10);
}

}  // namespace
}  // namespace millsim::verification
