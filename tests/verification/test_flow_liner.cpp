// The fluid in a mill whose lifters are an STL liner (docs/geometry.md section 8), solved in
// the mill frame. Reference: the rigid rotation u = omega z x r of a full drum, exact, with the
// limit of FlowMillFrame.FullDrumWithLiftersTurnsRigidly (1 % of omega R), whose set-up this
// repeats with the four bars written by tools/write_liner_stl.py and read back as a liner
// (needs /usr/bin/python3 with numpy, scripts/install-deps.sh; without them the test fails).
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>

#include "flow_support.hpp"
#include "geometry/liner.hpp"
#include "geometry/mill.hpp"

namespace millsim::verification {
namespace {

namespace fs = std::filesystem;

// Largest |u_lab - omega z x r| over the open faces of the x and y directions: in the mill
// frame that is the relative velocity itself.
double worst_relative_speed(const FlowSolver& flow) {
  const FluidGrid& g = flow.grid();
  double worst = 0.0;
  for (int d = 0; d < 2; ++d)
    for (std::size_t f = 0; f < g.face_count(d); ++f)
      if (flow.geometry().aperture[d][f] > 0.0)
        worst = std::max(worst, std::abs(flow.velocity()[d][f]));
  return worst;
}

TEST(FlowLiner, FullDrumWithStlLiftersTurnsRigidly) {
  ensure_mpi_initialized();
  const double radius = 0.05, length = 0.02, omega = 2.0, nu = 0.01, bar = 0.2 * radius;
  const fs::path dir =
      fs::temp_directory_path() / ("millsim_flow_liner_" + std::to_string(getpid()));
  fs::create_directories(dir);
  const std::string stl = (dir / "bars.stl").string();
  char arguments[256];
  std::snprintf(arguments, sizeof arguments,
                " lifters %s --radius %g --length %g --count 4 --height %g --width %g "
                "--face-angle-deg 0 --units m > /dev/null",
                stl.c_str(), radius, length, bar, bar);
  const std::string command =
      "/usr/bin/python3 " MILLSIM_SOURCE_DIR "/tools/write_liner_stl.py" + std::string(arguments);
  ASSERT_EQ(std::system(command.c_str()), 0) << command;
  MillSpec spec;
  spec.radius = radius;
  spec.length = length;
  Mill mill(spec);  // smooth: the bars are the liner's
  LinerSpec liner;
  liner.file = stl;
  liner.units = std::string("m");
  liner.part = std::string("bars");
  std::vector<Liner> liners;
  liners.push_back(load_liner(liner, "", {radius, length, 0.0, 0.0}));
  fs::remove_all(dir);
  MillFrameLinerWall wall(mill, liners);

  FlowOptions options;
  options.rotating_frame = true;
  FlowSolver flow(grid_around(wall, radius / 12.0), wall, single_fluid(1000.0, 1000.0 * nu),
                  options);
  // The bars are in the fluid's wall: the open volume is the analytic bars' mill's (the STL
  // reproduces them to its print precision). Without them the smooth drum would spin up
  // viscously, to within 1 % by this time too, so the rigid-rotation check alone would not
  // see a lost liner.
  MillSpec with_bars = spec;
  with_bars.lifter_count = 4;
  with_bars.lifter_height = with_bars.lifter_width = bar;
  const Mill analytic_mill(with_bars);
  const MillFrameWall analytic(analytic_mill);
  const OpenGeometry cut = cut_geometry(flow.grid(), analytic, 8, options.min_open_fraction);
  double analytic_volume = 0.0;
  for (double open : cut.open) analytic_volume += open * std::pow(flow.grid().h, 3);
  EXPECT_NEAR(flow.open_volume() / analytic_volume, 1.0, 1e-9);
  flow.fill_volume(2.0 * flow.open_volume());  // full
  flow.set_frame_rate(omega);
  const double start = worst_relative_speed(flow) / (omega * radius);
  run_until(flow, 0.25);  // several spin-up times (R^2 / (j_1^2 nu) = 0.043 s without bars)
  const double end = worst_relative_speed(flow) / (omega * radius);
  std::printf(
      "[ measured ] mill frame, full drum with 4 STL bars: max |u - omega x r| / (omega R) = "
      "%.3f at the start, %.3e at t = 0.25 s\n",
      start, end);
  EXPECT_GT(start, 0.5) << "the fluid must start at rest in the lab";
  EXPECT_LT(end, 0.01) << "reference: solid-body rotation, limit 1 % of omega R";
}

}  // namespace
}  // namespace millsim::verification
