// The pieces of the fluid's torque by wall part (src/cfd/wall_torque.hpp): the stress kernels
// against hand-computed values, the parts named as the DEM names them, and the cut cells' wall
// patches adding up to the mill's surface.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>
#include <string>
#include <vector>

#include "cfd/flow_solver.hpp"
#include "cfd/wall_torque.hpp"
#include "cfd/wall_torque_kernels.hpp"
#include "geometry/liner.hpp"
#include "geometry/mill.hpp"

namespace millsim {
namespace {

TEST(WallTorqueKernels, HandComputedValues) {
  // (x F_y - y F_x) = 0.1 * 2 - 0.3 * (-1) = 0.5 N m
  EXPECT_DOUBLE_EQ(torque_z({0.1, 0.3, 7.0}, {-1.0, 2.0, 5.0}), 0.5);
}

MillSpec quick_bars() {
  MillSpec m;
  m.radius = 0.15;
  m.length = 0.05;
  m.lifter_count = 8;
  m.lifter_height = 0.015;
  m.lifter_width = 0.015;
  m.lifter_face_angle_deg = 10.0;
  return m;
}

// The centroid of a bar's cross-section (inside its steel), at mid-length.
Vec3 inside_bar(const Mill& mill, int bar) {
  const Mill::Polygon& poly = mill.lifter_polygons()[static_cast<std::size_t>(bar)];
  Vec3 c;
  for (const auto& v : poly) c += Vec3{0.25 * v[0], 0.25 * v[1], 0.0};
  return c;
}

TEST(WallParts, NamedAsTheDemNamesThem) {
  const Mill mill(quick_bars());
  const std::vector<Liner> none;
  const MillParts parts(mill, none, true);
  ASSERT_EQ(parts.count(), 3);
  EXPECT_EQ(parts.name(MillParts::shell), "shell");
  EXPECT_EQ(parts.name(MillParts::end_plates), "end_plates");
  EXPECT_EQ(parts.name(MillParts::lifters), "lifters");
  const double r = 0.15, half = 0.025;
  // Between bars 0 and 1 (the bars sit at multiples of 45 degrees), just inside the shell.
  const double between = std::numbers::pi / 8.0;
  EXPECT_EQ(parts.nearest({(r - 1e-4) * std::cos(between), (r - 1e-4) * std::sin(between), 0.0}),
            MillParts::shell);
  EXPECT_EQ(parts.nearest({0.0, 0.0, half - 1e-4}), MillParts::end_plates);
  EXPECT_EQ(parts.nearest({0.0, 0.0, -half + 1e-4}), MillParts::end_plates);
  EXPECT_EQ(parts.nearest(inside_bar(mill, 3)), MillParts::lifters);

  // The same bars as an STL liner in a smooth mill: the liner's part name.
  MillSpec smooth = quick_bars();
  smooth.lifter_count = 0;
  const Mill plain(smooth);
  LinerSpec spec;
  spec.file = std::string(MILLSIM_SOURCE_DIR) + "/cases/quick/liners/lifters8.stl";
  spec.units = "mm";
  spec.part = "stl_bars";
  std::vector<Liner> liners;
  liners.push_back(load_liner(spec, "", {r, 2.0 * half, 0.0, 0.0}));
  const MillParts meshed(plain, liners, true);
  ASSERT_EQ(meshed.count(), 4);
  EXPECT_EQ(meshed.name(MillParts::first_liner), "stl_bars");
  EXPECT_EQ(meshed.nearest(inside_bar(mill, 3)), MillParts::first_liner);
  EXPECT_EQ(meshed.nearest({(r - 1e-4) * std::cos(between), (r - 1e-4) * std::sin(between), 0.0}),
            MillParts::shell);
}

// A smooth mill cut at R/h = 10: the wall patches of the shell add up to its area 2 pi R L and
// those of the end plates to 2 pi R^2. The patches' |S_c| is the area of the open region's
// boundary, a staircase where small cells are closed; its area vector sums to zero per part
// piece by symmetry. Tolerance 5 % (measured in the failure message).
TEST(WallParts, PatchesAddUpToTheMillSurface) {
  ensure_mpi_initialized();
  MillSpec spec;
  spec.radius = 0.05;
  spec.length = 0.05;
  const Mill mill(spec);
  const MillWall wall(mill);
  FlowSolver flow(grid_around(wall, 0.005), wall, FluidProperties{}, FlowOptions{});
  const std::vector<Liner> none;
  const MillParts parts(mill, none, false);
  const FluidWallTorque torque(flow, wall, parts);
  const std::vector<double> areas = torque.part_areas();
  const double shell = 2.0 * std::numbers::pi * spec.radius * spec.length;
  const double ends = 2.0 * std::numbers::pi * spec.radius * spec.radius;
  std::printf("[ measured ] patch areas / exact: shell %.4f, end plates %.4f\n",
              areas[MillParts::shell] / shell, areas[MillParts::end_plates] / ends);
  EXPECT_NEAR(areas[MillParts::shell] / shell, 1.0, 0.05) << areas[MillParts::shell] << " m2";
  EXPECT_NEAR(areas[MillParts::end_plates] / ends, 1.0, 0.05)
      << areas[MillParts::end_plates] << " m2";
  EXPECT_EQ(areas[MillParts::lifters], 0.0);
}

}  // namespace
}  // namespace millsim
