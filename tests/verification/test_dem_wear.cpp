// Verification 16: liner wear accounting (docs/model.md, "Liner wear"): what the wall stage sums
// per wear cell (dem/wear.hpp) against closed-form mechanics of one ball.
//
// References
//  * Sliding: a ball of mass m launched at v0 without spin on a flat liner under its weight
//    (load F = m g, friction mu) slides until its contact point stops, at t_s = 2 v0 / (7 mu g),
//    then rolls. The slip speed falls linearly, v0 - (7/2) mu g t, so the sliding distance is
//    s = v0^2 / (7 mu g) and the friction work F mu s = m v0^2 / 7 (Routh's billiard ball; the
//    kinetic energy lost). The sum of |F_t . v_t| dt over the liner's facets must equal it
//    within 1 % (what it also counts: the tangential spring's loading before the slide and its
//    ringing after, about 1e-3 of it here).
//  * Impact: without gravity a ball at v_n onto the liner brings 0.5 m v_n^2 (the wall has
//    infinite mass: m* = m), counted once at the contact's first step whatever the restitution
//    (the model's impact energy is the incoming normal energy, not the dissipated share
//    (1 - e^2) of it), and no friction work. Relative 1e-9: the step's half-step velocity is
//    the approach velocity exactly (no force before contact).
//  * Binning: a ball thrown at the shell of a mill turned by theta lands in the shell cell of
//    the mill-frame angle phi - theta and its axial bin (hand-computed cell number).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numeric>
#include <vector>

#include "geometry/liner.hpp"
#include "verification_support.hpp"

namespace millsim::verification {
namespace {

constexpr double ball_radius = 2.5e-3, plane_y = -0.1;

MillSpec smooth_slice() {
  MillSpec s;
  s.radius = 0.15;
  s.length = 0.05;
  return s;
}

WearSpec wear_spec() {
  WearSpec w;
  w.enabled = true;
  w.hardness = 5e9;
  w.archard_coefficient = 1e-5;
  return w;
}

// One ball over the flat liner of verification 15 in a mill at rest, wear on from the start.
DemSolver ball_over_liner(const DemSettings& settings, const Vec3& position, const Vec3& velocity) {
  Particles ball;
  ball.add(position, ball_radius, glass_density);
  ball.velocity[0] = velocity;
  DemSolver solver(settings, ball, Mill(smooth_slice()));
  solver.set_liners(
      {Liner(TriangleMesh(flat_liner(plane_y, 0.004), "flat"), "flat", default_crease_angle_deg)});
  solver.set_mill_schedule(0.0, 0.0);
  solver.enable_wear(wear_spec());
  solver.set_impact_recording(true);
  return solver;
}

double sum(const std::vector<double>& v) {
  return std::accumulate(v.begin(), v.end(), 0.0);
}

// The sums of the liner's cells (the flat liner is the last part).
std::pair<double, double> liner_sums(const WearMap& w) {
  const WearPart& p = w.parts().back();
  double shear = 0.0, impact = 0.0;
  for (int c = p.first_cell; c < p.first_cell + p.cells; ++c) {
    shear += w.shear_work()[c];
    impact += w.impact_energy()[c];
  }
  return {shear, impact};
}

TEST(DemWear, SlidingBallAccumulatesTheFrictionWork) {
  ThreadCount threads(1);
  const double mu = 0.3, v0 = 0.2, dt = 1e-6;
  const DemSettings settings =
      make_settings(dt, {0.0, -g0, 0.0}, soft_modulus, 0.8, mu, 0.0, 0.3 * ball_radius);
  const double m = sphere_mass(ball_radius, glass_density);
  const double e_star = settings.wall_law.effective_modulus;
  // The static Hertz overlap of the ball's weight: (4/3) E* sqrt(r) d^1.5 = m g.
  const double overlap =
      std::pow(m * g0 / (4.0 / 3.0 * e_star * std::sqrt(ball_radius)), 2.0 / 3.0);
  DemSolver solver =
      ball_over_liner(settings, {-0.004, plane_y + ball_radius - overlap, 0.001}, {v0, 0.0, 0.0});
  const double slide_time = 2.0 * v0 / (7.0 * mu * g0);
  const long steps = std::lround(2.0 * slide_time / dt);
  for (long k = 0; k < steps; ++k) solver.step();
  const Vec3 v = solver.particles().velocity[0];
  ASSERT_NEAR(v.x, 5.0 / 7.0 * v0, 0.01 * v0) << "the ball must roll at 5/7 v0 by 2 t_s";

  const double distance = v0 * v0 / (7.0 * mu * g0);
  const double expected = m * g0 * mu * distance;  // = m v0^2 / 7
  const auto [shear, impact] = liner_sums(solver.wear());
  std::printf(
      "[ measured ] sliding distance %.4g m under %.4g N: friction work %.6g J, "
      "reference F mu s = %.6g J (%.2e relative); impact energy %.3g J\n",
      distance, m * g0, shear, expected, shear / expected - 1.0, impact);
  EXPECT_NEAR(shear, expected, 0.01 * expected) << "reference: F mu s";
  EXPECT_EQ(sum(solver.wear().shear_work()), shear) << "all of it on the liner's facets";
  EXPECT_LT(impact, 1e-3 * expected) << "a ball placed on the liner makes no impact";
}

TEST(DemWear, ImpactAccumulatesItsNormalEnergyOnce) {
  ThreadCount threads(1);
  const double speed = 1.0, dt = 1e-6;
  for (const double restitution : {0.3, 0.8}) {
    const DemSettings settings =
        make_settings(dt, {0.0, 0.0, 0.0}, soft_modulus, restitution, 0.3, 0.0, 0.3 * ball_radius);
    DemSolver solver = ball_over_liner(settings, {0.001, plane_y + ball_radius + 1e-4, 0.0013},
                                       {0.0, -speed, 0.0});
    // 0.1 ms to the liner, a contact of about 0.1 ms, and away again.
    for (int k = 0; k < 2000; ++k) solver.step();
    ASSERT_GT(solver.particles().velocity[0].y, 0.0) << "the ball must have bounced";
    const double m = sphere_mass(ball_radius, glass_density);
    const double expected = 0.5 * m * speed * speed;
    const auto [shear, impact] = liner_sums(solver.wear());
    std::printf(
        "[ measured ] e = %.1f: impact energy %.12g J, reference 0.5 m v^2 = %.12g J; "
        "friction work %.3g J\n",
        restitution, impact, expected, shear);
    EXPECT_NEAR(impact, expected, 1e-9 * expected) << "reference: 0.5 m v_n^2, once";
    EXPECT_EQ(sum(solver.wear().impact_energy()), impact) << "all of it on the liner's facets";
    EXPECT_LT(shear, 1e-9 * expected) << "a normal impact does no friction work";
  }
}

TEST(DemWear, ShellImpactLandsInTheMillFrameCell) {
  ThreadCount threads(1);
  const double dt = 1e-6, theta = 0.7, phi = 30.0 * pi / 180.0, speed = 0.5, z = 0.001;
  const DemSettings settings =
      make_settings(dt, {0.0, 0.0, 0.0}, soft_modulus, 0.8, 0.3, 0.0, 0.3 * ball_radius);
  const MillSpec spec = smooth_slice();
  const double rho = spec.radius - ball_radius - 5e-5;  // 50 um from the shell
  Particles ball;
  ball.add({rho * std::sin(phi), -rho * std::cos(phi), z}, ball_radius, glass_density);
  ball.velocity[0] = speed * Vec3{std::sin(phi), -std::cos(phi), 0.0};  // radially outwards
  DemSolver solver(settings, ball, Mill(spec));
  solver.set_mill_schedule(-theta, 1.0);  // at theta = 0.7 rad at t = 0, turning at 1 rad/s
  solver.enable_wear(wear_spec());
  solver.set_impact_recording(true);
  for (int k = 0; k < 1000; ++k) solver.step();
  const WearMap& w = solver.wear();
  // 72 bins of 5 degrees from -180, 10 axial bins of 5 mm from -25 mm: the mill-frame angle
  // 30 - 40.1 = -10.1 degrees is bin 33, z = 1 mm bin 5.
  const int expected_cell = 5 * 72 + 33;
  const auto hottest = std::max_element(w.impact_energy().begin(), w.impact_energy().end());
  const double m = sphere_mass(ball_radius, glass_density);
  EXPECT_EQ(hottest - w.impact_energy().begin(), expected_cell);
  EXPECT_NEAR(*hottest, 0.5 * m * speed * speed, 1e-9 * m * speed * speed)
      << "reference: 0.5 m v_n^2 (the shell moves tangentially)";
  EXPECT_EQ(sum(w.impact_energy()), *hottest) << "one cell only";
  EXPECT_GT(w.shear_work()[expected_cell], 0.0) << "the turning shell rubs the ball";
}

}  // namespace
}  // namespace millsim::verification
