// The fluid's torque on each wall part (docs/fluid.md, "The torque on each wall part";
// src/cfd/wall_torque.hpp). References: the Taylor-Couette torque between a turning inner
// cylinder and an outer one at rest, exact for laminar flow; and, in a lifter mill, the
// fluid's angular-momentum balance, which the sum over the parts must match.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>
#include <string>

#include "analysis/fluid_statistics.hpp"
#include "cfd/wall_torque.hpp"
#include "flow_support.hpp"
#include "geometry/mill.hpp"
#include "verification_support.hpp"

namespace millsim::verification {
namespace {

// The two cylinders of a PlanarAnnulus as parts: "inner" and "outer".
class AnnulusParts final : public WallParts {
 public:
  AnnulusParts(double inner, double outer) : r1_(inner), r2_(outer) {}
  int count() const override { return 2; }
  const std::string& name(int part) const override { return names_[part]; }
  double distance(int part, const Vec3& p) const override {
    const double r = std::hypot(p.x, p.y);
    return part == 0 ? r - r1_ : r2_ - r;
  }

 private:
  double r1_, r2_;
  std::string names_[2] = {"inner", "outer"};
};

struct CouetteTorques {
  double inner, outer;  // N m, of the fluid on each cylinder
  double exact;         // N m, of the fluid on the outer cylinder
};

// Steady Couette flow between r1 (turning at omega) and r2 (at rest), one layer of cells of
// length L = h along z. The fluid's torque on the outer cylinder is (Landau & Lifshitz, Fluid
// Mechanics, section 18) T = 4 pi mu L omega r1^2 r2^2 / (r2^2 - r1^2), and -T on the inner.
CouetteTorques couette_torques(int cells_across_gap) {
  const double r1 = 0.025, r2 = 0.05, omega = 2.0, nu = 1e-2, rho = 1000.0;
  const double h = (r2 - r1) / cells_across_gap;
  PlanarAnnulus shape(r1, r2, omega, h);
  FlowSolver flow(grid_around(shape, h), shape, single_fluid(rho, rho * nu), FlowOptions{});
  flow.fill_volume(2.0 * flow.open_volume());
  // Two viscous times gap^2 / nu (the slowest transient has decayed by e^-20).
  run_until(flow, 2.0 * (r2 - r1) * (r2 - r1) / nu);
  const AnnulusParts parts(r1, r2);
  const FluidWallTorque wall_torque(flow, shape, parts);
  const WallTorques t = wall_torque.torque(flow);
  const double length = flow.grid().h;
  const double exact =
      4.0 * std::numbers::pi * rho * nu * length * omega * r1 * r1 * r2 * r2 / (r2 * r2 - r1 * r1);
  return {t.part(0), t.part(1), exact};
}

TEST(FlowWallTorque, TaylorCouetteTorqueOnEachCylinder) {
  ensure_mpi_initialized();
  const CouetteTorques coarse = couette_torques(6), fine = couette_torques(12);
  auto error = [](double measured, double exact) { return measured / exact - 1.0; };
  const double outer_coarse = error(coarse.outer, coarse.exact);
  const double outer_fine = error(fine.outer, fine.exact);
  const double inner_coarse = error(-coarse.inner, coarse.exact);
  const double inner_fine = error(-fine.inner, fine.exact);
  std::printf(
      "[ measured ] Taylor-Couette torque / exact - 1: outer %+.4f (6 cells), %+.4f (12 cells); "
      "inner %+.4f (6 cells), %+.4f (12 cells)\n",
      outer_coarse, outer_fine, inner_coarse, inner_fine);
  // Reference: the analytic torque. The shear is the momentum predictor's viscous flux towards
  // the ghost faces. Measured within 1 % (outer) and 2.4 % (inner) on both grids, without a
  // clean order (the cut cells' staircase changes with the grid); tolerance 4 % on both grids,
  // so that a first-order error as large as the coarse grid's 6-8 % of the first version (the
  // linear profile to the image point) fails.
  for (const double e : {outer_coarse, outer_fine, inner_coarse, inner_fine})
    EXPECT_LT(std::abs(e), 0.04) << "exact " << fine.exact << " N m (12 cells)";
}

// A lifter mill (the quick slice's: R = 0.15 m, L = 0.05 m, 8 bars of 15 mm, h = 5 mm), 15 %
// slurry (1280 kg/m3, 1.2 mPa s) under air, in the mill frame, started at 4.852 rad/s from
// rest. Over a window after the start the sum of the wall parts' torques must equal the
// angular-momentum balance's drive torque; the bars must carry most of it.
TEST(FlowWallTorque, PartsSumToTheAngularMomentumBalanceInALifterMill) {
  ensure_mpi_initialized();
  const MillSpec spec = quick_lifter_mill();
  const double omega = 4.852;
  Mill mill(spec);
  MillFrameWall wall(mill);
  FluidProperties fluid;
  fluid.slurry_density = 1280.0;
  fluid.slurry_viscosity = 1.2e-3;
  FlowOptions options;
  options.rotating_frame = true;
  FlowSolver flow(grid_around(wall, 0.005), wall, fluid, options);
  const double free_volume =
      (std::numbers::pi * spec.radius * spec.radius - mill.lifter_area()) * spec.length;
  flow.fill_volume(0.15 * free_volume);
  flow.set_frame_rate(omega);
  const std::vector<Liner> no_liners;
  const MillParts parts(mill, no_liners, true);
  const FluidWallTorque wall_torque(flow, wall, parts);
  FluidAverager averager(spec.radius, spec.radius / 12.0);
  run_until(flow, 0.1);
  averager.start_torque(flow);
  while (flow.time() < 0.3 * (1.0 - 1e-12)) {
    const double dt = std::min(flow.stable_step(), 0.3 - flow.time());
    flow.step(dt);
    averager.add_torque(flow, dt);
    averager.add_wall_torque(wall_torque.torque(flow).by_part(), dt);
  }
  const double balance = *averager.drive_torque();
  const std::vector<double> mean = averager.mean_wall_torque();
  ASSERT_EQ(mean.size(), 3u);
  const double shell = -mean[MillParts::shell], ends = -mean[MillParts::end_plates],
               bars = -mean[MillParts::lifters];
  const double sum = shell + ends + bars;
  std::printf(
      "[ measured ] lifter mill, 0.1-0.3 s: balance %.5f N m, parts' sum %.5f N m (%+.2f %%): "
      "shell %.5f, end plates %.5f, lifters %.5f\n",
      balance, sum, 100.0 * (sum / balance - 1.0), shell, ends, bars);
  // Reference: the angular-momentum balance. Measured -1.9 % here (h = 5 mm), -5.7 % at 7.5 mm
  // and -0.7 % at 3.75 mm (docs/validation.md section 12c); tolerance 5 %. Without the
  // predictor's advective flux at the ghost sides it was -15 %, with the pressure at the cell
  // centres instead of the wall points -18 %: both fail.
  EXPECT_NEAR(sum, balance, 0.05 * std::abs(balance));
  EXPECT_GT(bars, 0.5 * sum) << "the bars' faces carry most of the drive torque";
}

}  // namespace
}  // namespace millsim::verification
