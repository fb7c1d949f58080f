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
//  * Theory, with the analytic plane's tests' tolerances (test_dem_collision.cpp,
//    test_dem_friction.cpp): a ball dropped on the flat liner at a vertex of six facets and
//    inside a facet rebounds after the exact Hertz contact time (Johnson 1985; 0.1 %) with the
//    input restitution (1 %); a ball launched sliding across its facets starts rolling at 5/7
//    of its speed after 2 v0 / (7 mu g) (Routh 1905; 1 % and 2 %) and keeps rolling at that
//    speed (1 %), its contact carried from facet to facet.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <tuple>
#include <vector>

#include "dem/insertion.hpp"
#include "geometry/liner.hpp"
#include "verification_support.hpp"

namespace millsim::verification {
namespace {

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

// A ball on the flat liner (plane y = plane_y) of a mill at rest: the solver, without a
// shell or bar in reach.
DemSolver ball_on_flat_liner(const DemSettings& settings, const Particles& ball, double plane_y,
                             double cell) {
  MillSpec smooth = quick_lifter_mill();
  smooth.lifter_count = 0;
  DemSolver solver(settings, ball, Mill(smooth));
  solver.set_liners(
      {Liner(TriangleMesh(flat_liner(plane_y, cell), "flat"), "flat", default_crease_angle_deg)});
  solver.set_mill_schedule(0.0, 0.0);
  return solver;
}

TEST(DemLiner, BallBouncesOnAFlatLinerWithHertzTimeAndTheRestitution) {
  ThreadCount threads(1);
  const double r = 2.5e-3, plane_y = -0.1, speed = 0.5, cell = 0.004;
  const double m = sphere_mass(r, glass_density);
  const double e_star = effective_youngs_modulus(soft_modulus, poisson, soft_modulus, poisson);
  const double hertz_time = exact_hertz_time(m, r, e_star, speed);
  const double dt = hertz_time / 100.0, gap = 0.2 * speed * hertz_time;
  for (const double e : {1.0, 0.8})
    for (const auto& [where, x, z] : {std::tuple{"vertex of six facets", 0.0, 0.0},
                                      std::tuple{"inside a facet", 0.25 * cell, 0.6 * cell}}) {
      const DemSettings settings =
          make_settings(dt, {0.0, 0.0, 0.0}, soft_modulus, e, 0.0, 0.0, 0.2 * r);
      Particles ball;
      ball.add({x, plane_y + r + gap, z}, r, glass_density);
      ball.velocity[0] = Vec3{0.0, -speed, 0.0};
      DemSolver solver = ball_on_flat_liner(settings, ball, plane_y, cell);
      const long steps = static_cast<long>((gap / speed + 3.0 * hertz_time) / dt) + 10;
      for (long k = 0; k < steps; ++k) solver.step();
      const Particles& q = solver.particles();
      const double separation = q.velocity[0].y, gap_now = q.position[0].y - plane_y - r;
      ASSERT_GT(gap_now, 0.0) << where << ": still in contact after 3 t_c";
      const double duration = solver.time() - gap_now / separation - gap / speed;
      std::printf("[flat liner, %s, e = %.1f] contact %.6g s (Hertz %.6g), restitution %.6f\n",
                  where, e, duration, hertz_time, separation / speed);
      if (e == 1.0) {
        EXPECT_NEAR(duration / hertz_time, 1.0, 1e-3)
            << where << ": the exact Hertz contact time (Johnson 1985); tolerance 0.1 %";
      }
      EXPECT_NEAR(separation / speed / e, 1.0, e == 1.0 ? 1e-3 : 0.01)
          << where << ": the input restitution (Antypov & Elliott 2011)";
      EXPECT_NEAR(q.position[0].x, x, 1e-12) << where << ": a normal impact stays normal";
    }
}

TEST(DemLiner, BallSlidingAcrossLinerFacetsStartsRollingAtFiveSevenths) {
  ThreadCount threads(1);
  const double r = 2.5e-3, plane_y = -0.1, cell = 0.01, v0 = 0.5, mu = 0.3, dt = 5e-6;
  const double m = sphere_mass(r, glass_density);
  const double e_star = effective_youngs_modulus(stiff_modulus, poisson, stiff_modulus, poisson);
  const double rest = std::pow(m * g0 / (4.0 / 3.0 * e_star * std::sqrt(r)), 2.0 / 3.0);
  const double t_roll = 2.0 * v0 / (7.0 * mu * g0);
  const DemSettings settings =
      make_settings(dt, {0.0, -g0, 0.0}, stiff_modulus, 0.5, mu, 0.0, 0.2 * r);
  Particles ball;
  ball.add({-0.02, plane_y + r - rest, 0.003}, r, glass_density);  // across 4 facet rows
  ball.velocity[0] = Vec3{v0, 0.0, 0.0};
  DemSolver solver = ball_on_flat_liner(settings, ball, plane_y, cell);
  const Vec3 n{0.0, 1.0, 0.0};
  double t_cross = -1.0, v_cross = 0.0, last_slip = v0, last_v = v0;
  const long steps = static_cast<long>(std::llround(2.0 * t_roll / dt));
  for (long k = 1; k <= steps; ++k) {
    solver.step();
    const Particles& q = solver.particles();
    const double slip = contact_point_velocity(q.velocity[0], q.angular_velocity[0], r, n).x;
    if (t_cross < 0.0 && last_slip > 0.0 && slip <= 0.0) {
      const double f = last_slip / (last_slip - slip);
      t_cross = solver.time() - (1.0 - f) * dt;
      v_cross = last_v + f * (q.velocity[0].x - last_v);
    }
    last_slip = slip;
    last_v = q.velocity[0].x;
  }
  const Particles& q = solver.particles();
  std::printf(
      "[flat liner, sliding] t_roll %.6f s (theory %.6f), v_roll %.6f, v end %.6f, x end %.4f m\n",
      t_cross, t_roll, v_cross, q.velocity[0].x, q.position[0].x);
  ASSERT_GT(t_cross, 0.0) << "the ball never started rolling";
  EXPECT_GT(q.position[0].x, 0.01) << "the ball crossed the facets' boundaries";
  EXPECT_NEAR(v_cross / (5.0 / 7.0 * v0), 1.0, 0.01)
      << "speed when rolling starts vs 5/7 v0 (Routh 1905); tolerance 1 %";
  EXPECT_NEAR(t_cross / t_roll, 1.0, 0.02) << "time to rolling vs 2 v0 / (7 mu g); tolerance 2 %";
  EXPECT_NEAR(q.velocity[0].x / (5.0 / 7.0 * v0), 1.0, 0.01)
      << "rolling goes on at 5/7 v0 across the facets; tolerance 1 %";
  EXPECT_LT(std::abs(q.position[0].y - (plane_y + r - rest)), 0.1 * rest)
      << "the ball stays at its static overlap: no bump at the facets' edges";
}

}  // namespace
}  // namespace millsim::verification
