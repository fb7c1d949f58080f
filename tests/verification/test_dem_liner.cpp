// Verification 15: STL liners in the DEM's wall stage (docs/model.md, "DEM wall stage").
//
// References
//  * The analytic bars. A liner that is the mesh of the analytic bars (each trapezoid of
//    Mill::lifter_polygons extruded between the end plates, 12 facets a bar, the vertices
//    the same doubles as the polygons' corners) must give the same contacts as the bars:
//    the same short run of a small charge thrown at the bars of a turning mill, once with
//    mill.lifters and once with the liner, gives the same force on every ball, the same
//    reaction force and the same bar torque at every step. The two differ only in how the
//    distance and the normal are computed (polygon edge vs facet), a few ulps of a contact's
//    overlap (1e-5 m): relative force differences of about 1e-12 that the charge's
//    collisions then amplify. Tolerance 1e-8 of the step's largest force, and of the bar
//    torque, over 500 steps; the measured worst is printed.
//  * The plane. A ball pressed onto a flat liner (a triangulated square) at a vertex of six
//    facets, on an edge, on a diagonal and inside a facet gets the force and torque of the
//    analytic plane through the liner (plane_contact): relative 1e-9 (the distance of the
//    mesh and of the plane differ by round-off, 1e-17 m, on overlaps of 1e-5 m).
//    MeshContacts.BallOnAFlatMeshFeelsThePlane checks the contact geometry alone; this checks
//    it through the wall stage (candidates, slots, the law, the book-keeping).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include "dem/insertion.hpp"
#include "geometry/liner.hpp"
#include "verification_support.hpp"

namespace millsim::verification {
namespace {

MillSpec quick_lifter_mill() {
  MillSpec s;
  s.radius = 0.15;
  s.length = 0.05;
  s.lifter_count = 8;
  s.lifter_height = 0.015;
  s.lifter_width = 0.015;
  s.lifter_face_angle_deg = 10.0;
  return s;
}

// The closed mesh of the analytic bars: for each counter-clockwise polygon, two triangles per
// side (outward normal: the edge turned clockwise) and two per end cap.
std::vector<Triangle> bar_facets(const Mill& mill) {
  const double half = 0.5 * mill.length();
  std::vector<Triangle> facets;
  for (const Mill::Polygon& poly : mill.lifter_polygons()) {
    const auto at = [&](int k, double z) { return Vec3{poly[k % 4][0], poly[k % 4][1], z}; };
    for (int k = 0; k < 4; ++k) {
      facets.push_back({at(k, -half), at(k + 1, -half), at(k + 1, half)});
      facets.push_back({at(k, -half), at(k + 1, half), at(k, half)});
    }
    facets.push_back({at(0, -half), at(2, -half), at(1, -half)});
    facets.push_back({at(0, -half), at(3, -half), at(2, -half)});
    facets.push_back({at(0, half), at(1, half), at(2, half)});
    facets.push_back({at(0, half), at(2, half), at(3, half)});
  }
  return facets;
}

TEST(DemLiner, StlBarsGiveTheAnalyticBarsForces) {
  ThreadCount threads(2);
  const MillSpec spec = quick_lifter_mill();
  const Mill analytic(spec);
  MillSpec smooth = spec;
  smooth.lifter_count = 0;
  const double d = 0.005, r = 0.5 * d, omega = 10.0;

  // A loose ring of balls among the bars, none touching a wall, thrown in random directions.
  const Particles inserted = insert_in_cylinder(900, d, glass_density, 0.147, 0.045, 3);
  Particles charge;
  for (std::size_t i = 0; i < inserted.size(); ++i) {
    const Vec3 x = inserted.position[i];
    WallHit hits[max_wall_hits];
    if (std::hypot(x.x, x.y) > 0.125 && analytic.contacts(x, r, hits) == 0)
      charge.add(x, r, glass_density);
  }
  std::mt19937_64 rng(15);
  std::uniform_real_distribution<double> speed(-0.5, 0.5);
  for (std::size_t i = 0; i < charge.size(); ++i)
    charge.velocity[i] = Vec3{speed(rng), speed(rng), speed(rng)};
  ASSERT_GT(charge.size(), 100u);

  const DemSettings settings =
      make_settings(1e-5, {0.0, -g0, 0.0}, soft_modulus, 0.8, 0.3, 0.0, 0.3 * d);
  DemSolver bars(settings, charge, Mill(spec));
  DemSolver liner(settings, charge, Mill(smooth));
  liner.set_liners(
      {Liner(TriangleMesh(bar_facets(analytic), "bars"), "bars", default_crease_angle_deg)});
  bars.set_mill_schedule(0.0, omega);
  liner.set_mill_schedule(0.0, omega);

  double worst_force = 0.0, worst_torque = 0.0;
  int steps_on_bars = 0;
  for (int step = 0; step < 500; ++step) {
    bars.step();
    liner.step();
    const Particles &a = bars.particles(), &b = liner.particles();
    const std::vector<std::size_t> slot_a = slots_by_id(a), slot_b = slots_by_id(b);
    double largest = 0.0, difference = 0.0;
    for (std::size_t id = 0; id < a.size(); ++id) {
      const Vec3 fa = a.force[slot_a[id]], fb = b.force[slot_b[id]];
      largest = std::max(largest, norm(fa));
      difference = std::max(difference, norm(fa - fb));
    }
    worst_force = std::max(worst_force, difference / largest);
    const double bar_torque = bars.wall_torque().lifters;
    EXPECT_EQ(liner.wall_torque().lifters, 0.0);
    if (bar_torque != 0.0) {
      ++steps_on_bars;
      worst_torque = std::max(worst_torque, std::abs(liner.wall_torque().liners[0] - bar_torque) /
                                                std::abs(bar_torque));
    }
    ASSERT_LT(difference, 1e-8 * largest) << "step " << step << ": reference the analytic bars";
    EXPECT_NEAR(liner.wall_torque().total(), bars.wall_torque().total(),
                1e-8 * std::max(std::abs(bar_torque), std::abs(bars.wall_torque().total())))
        << "step " << step;
    EXPECT_LE(norm(liner.wall_force() - bars.wall_force()), 1e-8 * norm(bars.wall_force()))
        << "step " << step;
  }
  std::printf(
      "[ measured ] %zu balls, %d of 500 steps touch a bar; worst force difference %.3g "
      "of the step's largest force, bar torque %.3g relative\n",
      charge.size(), steps_on_bars, worst_force, worst_torque);
  EXPECT_GT(steps_on_bars, 250) << "the run must exercise the bars";
  EXPECT_LT(worst_torque, 1e-8) << "reference: the analytic bars' torque";
}

TEST(DemLiner, BallOnALinerEdgeOrVertexFeelsThePlane) {
  ThreadCount threads(1);
  const double d = 0.005, r = 0.5 * d, plane_y = -0.1, cell = 0.004, overlap = 1e-5;
  MillSpec smooth = quick_lifter_mill();
  smooth.lifter_count = 0;
  const DemSettings settings =
      make_settings(1e-6, {0.0, -g0, 0.0}, soft_modulus, 0.8, 0.3, 0.0, 0.3 * d);
  const struct {
    const char* where;
    double x, z;
  } places[] = {{"vertex of six facets", 0.0, 0.0},
                {"edge", 0.5 * cell, 0.0},
                {"diagonal", 0.5 * cell, 0.5 * cell},
                {"facet", 0.25 * cell, 0.6 * cell}};
  for (const auto& place : places) {
    Particles ball;
    ball.add({place.x, plane_y + r - overlap, place.z}, r, glass_density);
    ball.velocity[0] = Vec3{0.05, -0.1, 0.02};
    ball.angular_velocity[0] = Vec3{1.0, 2.0, 3.0};
    DemSolver on_liner(settings, ball, Mill(smooth));
    on_liner.set_liners(
        {Liner(TriangleMesh(flat_liner(plane_y, cell), "flat"), "flat", default_crease_angle_deg)});
    on_liner.set_mill_schedule(0.0, 0.0);
    DemSolver on_plane(settings, ball, std::nullopt,
                       {PlaneWall{{0.0, plane_y, 0.0}, {0.0, 1.0, 0.0}, {}}});
    for (int step = 0; step < 3; ++step) {
      on_liner.step();
      on_plane.step();
    }
    const Vec3 f = on_plane.particles().force[0], t = on_plane.particles().torque[0];
    ASSERT_GT(f.y, 0.0) << place.where << ": the ball must be pressed on the wall";
    EXPECT_LE(norm(on_liner.particles().force[0] - f), 1e-9 * norm(f))
        << place.where << ": reference the plane's force " << f.x << " " << f.y << " " << f.z;
    EXPECT_LE(norm(on_liner.particles().torque[0] - t), 1e-9 * norm(t))
        << place.where << ": reference the plane's torque";
    EXPECT_NE(on_liner.wall_torque().liners[0], 0.0) << place.where;
  }
}

}  // namespace
}  // namespace millsim::verification
