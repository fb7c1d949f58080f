// Verification 1: binary normal impacts (sphere-sphere and sphere-plane), no gravity.
//
// References
//  * Elastic contact duration: the exact solution of the Hertz impact (Johnson 1985, Contact
//    Mechanics, s. 11.4). Energy conservation of F = (4/3) E* sqrt(R*) d^(3/2) gives the
//    largest overlap d_max = (15 m* v^2 / (16 E* sqrt(R*)))^(2/5) and
//    dd/dt = v sqrt(1 - (d/d_max)^(5/2)), so t_c = 2 (d_max / v) integral_0^1
//    (1 - x^(5/2))^(-1/2) dx = 2 (d_max / v) (2/5) B(2/5, 1/2) = 2.868 (m*^2 / (R* E*^2 v))^(1/5),
//    computed here from the Beta function, apart from the library. Tolerance 0.1 %: velocity
//    Verlet at dt = t_c/100 is 6e-5 short, and a stiffness error of 0.25 % moves t_c by 0.1 %.
//  * Restitution of the damped Hertz law F = k d^(3/2) + gamma_n(d) d', gamma_n of
//    docs/model.md (Tsuji, Tanaka & Ishida 1992). Antypov & Elliott (2011, EPL 94:50004, "On
//    an analytical solution for the damped Hertzian spring") showed that with
//    gamma_n = sqrt(5) beta sqrt(m* k) d^(1/4) -- which is exactly 2 sqrt(5/6) beta
//    sqrt(S_n m*) -- the restitution equals the input e, independent of the impact speed,
//    when the contact ends at zero overlap (the total force turns slightly attractive near
//    the end). millsim does not clamp that attraction (contact_kernels.hpp), so the test
//    expects e_real = e_in within 1 %. (An independent RK4 integration of the same ODE
//    gives 0.30000, 0.50000, 0.80000, 0.95000; with the attraction clamped to zero it gives
//    0.397, 0.550, 0.808, 0.9505, which is why millsim does not clamp.)
//  * Damped contact durations: no closed form found in the literature; only e = 1 is
//    tested, the damped durations are reported in docs/validation.md.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "verification_support.hpp"

namespace millsim::verification {
namespace {

struct ImpactResult {
  double restitution = 0.0;  // separation speed / approach speed (normal)
  double duration = 0.0;     // time with geometric overlap > 0, s
  double hertz_time = 0.0;   // exact t_c of the Hertz impact, s
  double time_step = 0.0;
};

// One head-on impact. Start and end of the contact come from the free flights before and
// after it (positions are exactly linear in time there), so they are not rounded to a step.
ImpactResult impact(bool wall, double youngs, double e, double speed, int steps_per_contact) {
  ThreadCount one(1);
  const double r = 2.5e-3, rho = glass_density;
  const double m = sphere_mass(r, rho);
  const double e_star = effective_youngs_modulus(youngs, poisson, youngs, poisson);
  const double m_star = wall ? m : 0.5 * m;
  const double r_star = wall ? r : 0.5 * r;
  ImpactResult out;
  out.hertz_time = exact_hertz_time(m_star, r_star, e_star, speed);
  const double dt = out.hertz_time / steps_per_contact;
  out.time_step = dt;

  const double gap = 0.2 * speed * out.hertz_time;  // reached after 0.2 t_c
  DemSettings s = make_settings(dt, {0.0, 0.0, 0.0}, youngs, e, 0.0, 0.0, 0.2 * r);
  Particles p;
  std::vector<PlaneWall> planes;
  if (wall) {
    p.add({0.0, r + gap, 0.0}, r, rho);
    p.velocity[0] = {0.0, -speed, 0.0};
    planes.push_back({{0.0, 0.0, 0.0}, {0.0, 1.0, 0.0}, {0.0, 0.0, 0.0}});
  } else {
    p.add({-r - 0.5 * gap, 0.0, 0.0}, r, rho);
    p.add({r + 0.5 * gap, 0.0, 0.0}, r, rho);
    p.velocity[0] = {0.5 * speed, 0.0, 0.0};
    p.velocity[1] = {-0.5 * speed, 0.0, 0.0};
  }
  DemSolver solver(s, p, std::nullopt, planes);
  const double contact_start = gap / speed;
  // Run well past the contact, then read the free flight after it.
  const long steps = static_cast<long>((contact_start + 3.0 * out.hertz_time) / dt) + 10;
  for (long k = 0; k < steps; ++k) solver.step();
  const Particles& q = solver.particles();
  double separation_speed, gap_now;
  if (wall) {
    separation_speed = q.velocity[0].y;
    gap_now = q.position[0].y - r;
  } else {
    const auto slot = slots_by_id(q);
    const std::size_t a = slot[0], b = slot[1];
    separation_speed = q.velocity[b].x - q.velocity[a].x;
    gap_now = q.position[b].x - q.position[a].x - 2.0 * r;
  }
  EXPECT_GT(gap_now, 0.0) << "the spheres are still in contact after 3 t_c";
  out.restitution = separation_speed / speed;
  const double contact_end = solver.time() - gap_now / separation_speed;
  out.duration = contact_end - contact_start;
  return out;
}

struct Case {
  const char* name;
  bool wall;
  double youngs;
};
constexpr Case cases[] = {{"sphere-sphere, E = 3.627e10", false, stiff_modulus},
                          {"sphere-sphere, E = 5e7", false, soft_modulus},
                          {"sphere-plane, E = 3.627e10", true, stiff_modulus},
                          {"sphere-plane, E = 5e7", true, soft_modulus}};

// Reference: the exact Hertz contact duration (Johnson 1985, s. 11.4). Tolerance 0.1 %.
TEST(DemCollision, ElasticContactDurationMatchesHertz) {
  for (const Case& c : cases) {
    const ImpactResult r = impact(c.wall, c.youngs, 1.0, 1.0, 100);
    std::printf("[elastic] %s: t_c(exact Hertz) = %.5g s, measured %.5g s (ratio %.5f), e = %.6f\n",
                c.name, r.hertz_time, r.duration, r.duration / r.hertz_time, r.restitution);
    EXPECT_NEAR(r.duration / r.hertz_time, 1.0, 1e-3)
        << c.name << ": contact duration " << r.duration << " s vs the exact Hertz impact "
        << "(Johnson 1985) " << r.hertz_time << " s; tolerance 0.1 %";
    // Elastic: the speed must come back (energy conservation of the Hertz spring), 1e-3.
    EXPECT_NEAR(r.restitution, 1.0, 1e-3)
        << c.name << ": an elastic (e = 1) Hertz impact must return the approach speed";
  }
}

// Reference: Antypov & Elliott 2011: the realised restitution equals the input. Tolerance 1 %.
TEST(DemCollision, RestitutionEqualsInput) {
  for (const Case& c : cases) {
    for (double e : {0.3, 0.5, 0.8, 0.95}) {
      const ImpactResult r = impact(c.wall, c.youngs, e, 1.0, 100);
      const double expected = e;
      std::printf(
          "[damped] %s: e_in = %.2f  e_real(theory = e_in) = %.5f  measured %.5f  "
          "duration %.5g s = %.4f t_c(Hertz)\n",
          c.name, e, expected, r.restitution, r.duration, r.duration / r.hertz_time);
      EXPECT_NEAR(r.restitution / expected, 1.0, 0.01)
          << c.name << ", input e = " << e << ": measured restitution " << r.restitution << " vs "
          << expected
          << " (the input; Antypov & Elliott 2011 for this damping form); tolerance 1 %";
    }
  }
}

// Reference: the restitution of the Tsuji damping form does not depend on the impact speed
// (Tsuji et al. 1992; Antypov & Elliott 2011). Tolerance 1 % over a 30x range of speeds.
TEST(DemCollision, RestitutionIndependentOfImpactSpeed) {
  for (double v : {0.1, 0.3, 1.0, 3.0}) {
    const ImpactResult r = impact(false, stiff_modulus, 0.5, v, 100);
    const double expected = 0.5;
    std::printf("[speed] v = %.2f m/s: e = %.5f (theory %.5f), duration %.5g s\n", v, r.restitution,
                expected, r.duration);
    EXPECT_NEAR(r.restitution / expected, 1.0, 0.01)
        << "impact speed " << v << " m/s: restitution " << r.restitution
        << " should not depend on speed (Tsuji et al. 1992; Antypov & Elliott 2011), expected "
        << expected << "; tolerance 1 %";
    // The elastic duration scales as v^(-1/5) (Hertz); the damped one keeps the same factor.
    const ImpactResult el = impact(false, stiff_modulus, 1.0, v, 100);
    EXPECT_NEAR(el.duration / el.hertz_time, 1.0, 1e-3)
        << "elastic contact duration at " << v
        << " m/s vs the exact Hertz impact (Johnson 1985); tolerance 0.1 %";
  }
}

}  // namespace
}  // namespace millsim::verification
