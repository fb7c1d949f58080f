// Long forms of coupling checks whose results are committed under docs/validation/:
//   coupling_validation fluidisation [WIDTH_M] > docs/validation/fluidisation.csv
//     The fluidisation curve of the bed of tests/verification/test_fluidised_bed.cpp in a
//     column WIDTH wide (default 0.06 m, 30 ball diameters): the fixed bed's drop and the
//     free bed's, rising in steps from 0.2 to 2 Ergun U_mf, against Ergun's law at the bed's
//     voidage; U_mf from the fixed bed against Ergun's and Wen & Yu's.
//   coupling_validation pressure_noise > docs/validation/pressure_noise.csv
//     The fluid's force on a settled bed at rest (U = 0) against the fluid step, without and
//     with the fluid-fraction filter (coupling.fluid_fraction_time): its mean must be zero;
//     its step-to-step fluctuation is reported (docs/validation.md section 19, "the pressure
//     force on a dense bed").
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <vector>

#include "../tests/verification/fluidised_bed.hpp"

using namespace millsim;
using namespace millsim::verification;

namespace {

void fluidisation(double width) {
  FluidisedBedSetup setup;
  setup.width = width;
  FluidisedBed bed(setup);
  const double weight = bed.weight();
  const FluidisedBed::Drop at_rest = bed.hold(0.0, 0.45, 0.05);
  const double eps = bed.voidage(), height = bed.bed_height();
  const double u_ergun =
      velocity_at([&](double u) { return ergun_drop(eps, height, u, setup); }, weight, 0.01);
  std::printf(
      "# %zu balls of %.1f mm in a %.3f m column (D/d = %.0f); bed height %.4f m, voidage "
      "%.3f; buoyant weight per area W = %.2f Pa; at rest the drop is %.3f Pa (RMS %.1f Pa); "
      "fluid-fraction filter %.1e s\n",
      bed.size(), 1e3 * setup.diameter, width, width / setup.diameter, height, eps, weight,
      at_rest.mean, at_rest.rms, setup.fluid_fraction_time);
  const std::vector<double> shares{0.2, 0.4, 0.6, 0.8, 0.9, 1.0, 1.1, 1.25, 1.5, 2.0};
  std::vector<double> fixed_speeds, fixed_drops, fixed_all;
  for (const double share : shares) {
    const double u = share * u_ergun;
    fixed_all.push_back(bed.hold(u, 0.01, 0.005, /*fixed=*/true).mean);
    if (share < 0.85) {
      fixed_speeds.push_back(u);
      fixed_drops.push_back(fixed_all.back());
    }
  }
  const auto [a, b] = fit_ergun_form(fixed_speeds, fixed_drops);
  const double u_mf = velocity_at([&](double u) { return a * u + b * u * u; }, weight, 0.01);
  std::printf("U_m_s,ergun_Pa,fixed_bed_Pa,free_bed_Pa,free_bed_rms_Pa,bed_height_m\n");
  for (std::size_t n = 0; n < shares.size(); ++n) {
    const double u = shares[n] * u_ergun;
    const FluidisedBed::Drop free = bed.hold(u, 0.1, 0.05);
    std::printf("%.5f,%.3f,%.3f,%.3f,%.3f,%.5f\n", u, ergun_drop(eps, height, u, setup),
                fixed_all[n], free.mean, free.rms, bed.bed_height());
    std::fflush(stdout);
  }
  const double u_wen_yu = wen_yu_velocity(setup);
  std::printf(
      "# U_mf from the fixed bed %.4f m/s; Ergun at voidage %.3f: %.4f m/s (%+.1f %%); Wen-Yu "
      "%.4f m/s (%+.1f %%)\n",
      u_mf, eps, u_ergun, 100.0 * (u_mf / u_ergun - 1.0), u_wen_yu,
      100.0 * (u_mf / u_wen_yu - 1.0));
}

void pressure_noise() {
  std::printf(
      "coupling_interval,fluid_step_s,fluid_fraction_time_s,mean_drop_Pa,rms_drop_Pa,"
      "rms_fixed_bed_Pa,weight_Pa\n");
  for (const double filter : {0.0, 5e-4})
    for (const int interval : {5, 10, 25, 50}) {
      FluidisedBedSetup setup;
      setup.layers = 8;
      setup.coupling_interval = interval;
      setup.deposition_every = interval % 10 == 0 ? 10 : 5;
      setup.fluid_fraction_time = filter;
      FluidisedBed bed(setup);
      bed.hold(0.0, 0.3, 0.01);
      const FluidisedBed::Drop free = bed.hold(0.0, 0.1, 0.1);
      const FluidisedBed::Drop fixed = bed.hold(0.0, 0.02, 0.01, /*fixed=*/true);
      std::printf("%d,%.1e,%.1e,%.3f,%.3f,%.3g,%.2f\n", interval, interval * setup.dem_step, filter,
                  free.mean, free.rms, fixed.rms, bed.weight());
      std::fflush(stdout);
    }
}

}  // namespace

int main(int argc, char** argv) {
  ensure_mpi_initialized();
  if (argc >= 2 && std::strcmp(argv[1], "fluidisation") == 0) {
    fluidisation(argc >= 3 ? std::atof(argv[2]) : 0.06);
    return 0;
  }
  if (argc >= 2 && std::strcmp(argv[1], "pressure_noise") == 0) {
    pressure_noise();
    return 0;
  }
  std::fprintf(stderr, "usage: coupling_validation fluidisation [WIDTH_M] | pressure_noise\n");
  return 2;
}
