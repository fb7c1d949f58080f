// The coupled solver against packed and fluidised beds: the pressure drop through a fixed
// random bed (Ergun) and its minimum fluidisation velocity (Ergun at the bed's voidage; Wen &
// Yu for comparison). The bed is a DEM random packing of 5,184 glass balls of 2 mm in water,
// about 11 diameters deep, in a column 20 balls wide (tests/verification/fluidised_bed.hpp);
// the long form, with the whole fluidisation curve, is `coupling_validation fluidisation`
// (docs/validation.md section 19).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <vector>

#include "fluidised_bed.hpp"

namespace millsim {
namespace {

using verification::ergun_drop;
using verification::FluidisedBed;
using verification::FluidisedBedSetup;
using verification::velocity_at;

// References:
// - at rest, the fluid's force on the balls is their buoyancy rho g V (Archimedes): the
//   frictional drop must vanish, to 2 % of the bed's buoyant weight W (the frictionless bed
//   still creeps after 0.45 s: its drag measured +0.7 to +0.8 % of W in three runs);
// - the fixed bed (the settled packing held still) has Ergun's (1952) frictional drop at the
//   bed's mean voidage and height (fluidised_bed.hpp), within 10 % (the tolerance) at
//   U = 1/4, 1/2 and 3/4 of Ergun's U_mf (particle Reynolds numbers 10-31);
// - the minimum fluidisation velocity is where the fixed bed's drop reaches W (Kunii &
//   Levenspiel's construction): the simulated U_mf, from Ergun's form a U + b U^2 fitted to
//   the fixed-bed drops, against Ergun's at the settled bed's voidage, within 15 % (the
//   issue's tolerance); Wen & Yu (1966) is printed;
// - the free bed at 0.8 U_mf is not fluidised: the floor carries part of its weight, so the
//   drop stays below 0.9 W (Ergun's form gives about 0.75 W there);
// - at 1.25 U_mf it is: the drag carries the bed's weight and the floor none, so the drop is
//   W, within 5 % (the fluctuation of the mean over 0.08 s).
// The drag law is Gidaspow's, whose dense branch is Ergun's: the test checks the coupling's
// chain (deposition, the kernel, eps in the fluid, the drag, the force on the DEM) on a random
// packing, not a drag law.
TEST(FluidisedBed, RandomBedFollowsErgunAndFluidisesAtErgunsVelocity) {
  ensure_mpi_initialized();
  FluidisedBedSetup setup;
  FluidisedBed bed(setup);
  const double weight = bed.weight();
  const double at_rest = bed.hold(0.0, 0.45, 0.05).mean;
  const double eps = bed.voidage(), height = bed.bed_height();
  const double u_ergun =
      velocity_at([&](double u) { return ergun_drop(eps, height, u, setup); }, weight, 0.01);
  const double u_wen_yu = verification::wen_yu_velocity(setup);
  std::printf(
      "%zu balls, column %.3f m (D/d = %.0f), bed height %.4f m, voidage %.3f; buoyant "
      "weight %.2f Pa; at rest the frictional drop is %.3f Pa\n",
      bed.size(), setup.width, setup.width / setup.diameter, height, eps, weight, at_rest);
  EXPECT_NEAR(at_rest, 0.0, 0.02 * weight);

  std::vector<double> speeds, drops;
  for (const double share : {0.25, 0.5, 0.75}) {
    const double u = share * u_ergun;
    const double drop = bed.hold(u, 0.01, 0.005, /*fixed=*/true).mean;
    const double ergun = ergun_drop(eps, height, u, setup);
    std::printf("fixed bed, U = %.4f m/s (Re %.1f): drop %.2f Pa, Ergun %.2f Pa, ratio %.4f\n", u,
                setup.fluid_density * u * setup.diameter / setup.viscosity, drop, ergun,
                drop / ergun);
    EXPECT_NEAR(drop, ergun, 0.10 * ergun) << "U = " << u;
    speeds.push_back(u);
    drops.push_back(drop);
  }
  // Ergun's form a U + b U^2 through the fixed-bed points; U_mf where it reaches W.
  const auto [a, b] = verification::fit_ergun_form(speeds, drops);
  const double u_mf = velocity_at([&](double u) { return a * u + b * u * u; }, weight, 0.01);
  std::printf(
      "U_mf %.4f m/s; Ergun at the bed's voidage %.4f m/s (%+.1f %%); Wen-Yu %.4f m/s "
      "(%+.1f %%)\n",
      u_mf, u_ergun, 100.0 * (u_mf / u_ergun - 1.0), u_wen_yu, 100.0 * (u_mf / u_wen_yu - 1.0));
  EXPECT_NEAR(u_mf, u_ergun, 0.15 * u_ergun);

  // The free bed on either side of U_mf.
  const double below = bed.hold(0.8 * u_mf, 0.1, 0.05).mean;
  std::printf("free bed, U = 0.8 U_mf: drop %.2f Pa = %.4f W\n", below, below / weight);
  EXPECT_LT(below, 0.9 * weight);
  const double fluidised = bed.hold(1.25 * u_mf, 0.15, 0.08).mean;
  std::printf("free bed, U = 1.25 U_mf: drop %.2f Pa = %.4f W; bed height %.4f m, voidage %.3f\n",
              fluidised, fluidised / weight, bed.bed_height(), bed.voidage());
  EXPECT_NEAR(fluidised, weight, 0.05 * weight);
}

// A settled bed at rest at the study's fluid step (1e-4 s, five DEM steps of 2e-5 s), with
// the fluid's eps filtered as the seed cases do (coupling.fluid_fraction_time = 5e-4 s,
// docs/coupling.md section 5). References: Archimedes, the mean fluid force on a bed at rest
// is its buoyancy, so the frictional drop's mean is 0 to 2 % of the buoyant weight W (the
// residual creep of the frictionless bed, as above, and the mean of a fluctuating force
// over 1,000 steps; measured +0.5 and +0.7 %); and
// stability, the step-to-step fluctuation stays below W, so the noise never lifts the bed.
// Without the filter both fail: the mean is -7 % of W and the fluctuation 20 W
// (docs/validation.md section 19).
TEST(FluidisedBed, BedAtRestKeepsItsBuoyancyAtTheStudysFluidStep) {
  ensure_mpi_initialized();
  FluidisedBedSetup setup;
  setup.layers = 8;
  setup.coupling_interval = 5;
  setup.deposition_every = 5;
  FluidisedBed bed(setup);
  bed.hold(0.0, 0.3, 0.01);
  const FluidisedBed::Drop at_rest = bed.hold(0.0, 0.1, 0.1);
  const double weight = bed.weight();
  std::printf("fluid step %.1e s: drop %.3f Pa (%.2f %% of W), RMS %.2f Pa (%.3f W)\n",
              setup.coupling_interval * setup.dem_step, at_rest.mean, 100.0 * at_rest.mean / weight,
              at_rest.rms, at_rest.rms / weight);
  EXPECT_NEAR(at_rest.mean, 0.0, 0.02 * weight);
  EXPECT_LT(at_rest.rms, weight);
}

}  // namespace
}  // namespace millsim
