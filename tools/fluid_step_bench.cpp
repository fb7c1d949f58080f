// Times fluid steps from a saved state, for the pressure-path and step measurements of
// docs/performance.md (not a test):
//
//   fluid_step_bench CASE.toml RUN_DIR STEPS [--set key=value ...] [--hypre-reuse-slack N]
//
// Builds the pure-VOF solver of CASE (with the overrides, which must give the same grid as the
// run that wrote RUN_DIR/checkpoint/state.bin), loads the fluid state of that checkpoint (its
// case check is skipped, so that solver options may differ from the run's), takes STEPS steps
// at the solver's own stable step with the mill turning at its speed, and prints per step the
// step, the pressure iterations and the slurry volume change, then the stage times.
#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <string>
#include <vector>

#include "app/fluid_run.hpp"
#include "cfd/flow_solver.hpp"
#include "cfd/k_epsilon.hpp"
#include "core/case.hpp"
#include "core/timers.hpp"
#include "geometry/mill.hpp"

using namespace millsim;

int main(int argc, char** argv) {
  if (argc < 4) {
    std::fprintf(stderr, "usage: fluid_step_bench CASE.toml RUN_DIR STEPS [--set key=value ...]\n");
    return 2;
  }
  std::vector<std::string> overrides;
  int reuse_slack = -1, sweeps = -1;
  for (int a = 4; a + 1 < argc; a += 2) {
    if (std::strcmp(argv[a], "--set") == 0) overrides.emplace_back(argv[a + 1]);
    if (std::strcmp(argv[a], "--hypre-reuse-slack") == 0) reuse_slack = std::atoi(argv[a + 1]);
    if (std::strcmp(argv[a], "--multigrid-sweeps") == 0) sweeps = std::atoi(argv[a + 1]);
  }
  const Case c = load_case(argv[1], overrides);
  const int steps = std::atoi(argv[3]);
  ensure_mpi_initialized();
  Mill mill(c.mill);
  MillWall wall(mill);
  FlowOptions options = flow_options(c);
  options.pressure.reuse_setup_slack = reuse_slack;
  if (sweeps > 0) options.pressure.multigrid_sweeps = sweeps;
  FlowSolver flow(grid_around(wall, c.fluid.cell_size), wall, fluid_properties(c), options);
  const std::string path = std::string(argv[2]) + "/checkpoint/state.bin";
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    std::fprintf(stderr, "fluid_step_bench: cannot read %s\n", path.c_str());
    return 2;
  }
  in.ignore(16);  // the fluid checkpoint's magic and case digest
  flow.load(in);
  const double omega = c.mill.angular_velocity;
  std::printf("state at t = %.6g s, %zu open cells, %d threads\n", flow.time(), flow.open_cells(),
              omp_get_max_threads());
  const double t_start = flow.time();
  mill.set_motion(omega * (t_start - c.time.settle), omega);
  const auto start = std::chrono::steady_clock::now();
  long iterations = 0;
  double worst_volume_error = 0.0;
  const double volume0 = flow.slurry_volume();
  for (int s = 0; s < steps; ++s) {
    const double t = flow.time();
    mill.set_motion(omega * (t - c.time.settle), omega);
    const double dt = flow.stable_step();
    const double before = flow.slurry_volume();
    const FlowStepInfo info = flow.step(dt);
    const double error = std::abs(flow.slurry_volume() - before) / volume0;
    worst_volume_error = std::max(worst_volume_error, error);
    iterations += info.pressure_iterations;
    std::printf(
        "step %d dt %.4e (%s) pressure iterations %d residual %.2e volume change %.2e band %zu "
        "correction %.2e cell volume residual %.2e\n",
        s, dt, flow.step_limit_name(), info.pressure_iterations, info.pressure_residual, error,
        info.band_cells, info.volume_correction / volume0, info.max_volume_residual);
  }
  const double wall_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::printf(
      "steps %d simulated %.6g s wall %.3f s  %.4g cell-steps/s  iterations/step %.2f  "
      "largest volume change/step %.2e  digest-free end time %.9g\n",
      steps, flow.time() - t_start, wall_s, steps * double(flow.open_cells()) / wall_s,
      double(iterations) / steps, worst_volume_error, flow.time());
  // Bit-identity checks: the fluid digest (slurry fraction and velocities) and the k-epsilon
  // state's.
  std::uint64_t turbulence_digest = 1469598103934665603ull;
  if (const RealizableKEpsilon* ke = flow.turbulence()) {
    for (const std::vector<double>* v : {&ke->k(), &ke->epsilon(), &ke->eddy_viscosity()}) {
      const auto* bytes = reinterpret_cast<const unsigned char*>(v->data());
      for (std::size_t b = 0; b < v->size() * sizeof(double); ++b)
        turbulence_digest = (turbulence_digest ^ bytes[b]) * 1099511628211ull;
    }
  }
  std::printf("state digest %s  turbulence digest %016llx\n", fluid_digest(flow).c_str(),
              static_cast<unsigned long long>(turbulence_digest));
  for (const auto& [name, seconds] : flow.timers().entries())
    std::printf("  %-12s %8.3f s  %5.1f %%\n", name.c_str(), seconds, 100.0 * seconds / wall_s);
  return 0;
}
