// Shared helpers of the DEM verification tests (tests/verification/test_dem_*.cpp).
// Nothing here computes an expected value: the references are closed-form results written
// out in each test. These helpers only set up cases and measure them.
#pragma once

#include <omp.h>

#include <cmath>
#include <cstdint>
#include <optional>
#include <random>
#include <vector>

#include "core/vec3.hpp"
#include "dem/contact_kernels.hpp"
#include "dem/dem_solver.hpp"
#include "dem/insertion.hpp"
#include "dem/particles.hpp"
#include "geometry/mill.hpp"
#include "geometry/triangle_mesh.hpp"

namespace millsim::verification {

inline constexpr double pi = 3.14159265358979323846;
inline constexpr double g0 = 9.81;  // m/s2, the study's gravity

// The two material sets of the study: glass-like (E = 3.627e10 Pa, the Rayleigh time of
// cases/README.md) and the soft set used to allow large steps.
inline constexpr double stiff_modulus = 3.627e10;  // Pa
inline constexpr double soft_modulus = 5e7;        // Pa
inline constexpr double poisson = 0.3;
inline constexpr double glass_density = 2200.0;  // kg/m3

// Runs a block with a fixed OpenMP thread count and restores the previous one, so that the
// verification tests run on one core (the machine is shared) and the thread test can choose.
class ThreadCount {
 public:
  explicit ThreadCount(int n) : previous_(omp_get_max_threads()) { omp_set_num_threads(n); }
  ~ThreadCount() { omp_set_num_threads(previous_); }
  ThreadCount(const ThreadCount&) = delete;
  ThreadCount& operator=(const ThreadCount&) = delete;

 private:
  int previous_;
};

// A flat liner in the plane y = plane_y, facing +y (the charge side): a 6 x 6 grid of squares
// of side `cell` around x = z = 0, each cut along a diagonal, so that the interior vertices
// are shared by six facets.
inline std::vector<Triangle> flat_liner(double plane_y, double cell) {
  std::vector<Triangle> facets;
  const auto p = [&](int i, int k) { return Vec3{cell * i, plane_y, cell * k}; };
  for (int i = -3; i < 3; ++i)
    for (int k = -3; k < 3; ++k) {
      // (z, x) order: (p(i, k+1) - p(i, k)) x (p(i+1, k) - p(i, k)) = +y.
      facets.push_back({p(i, k), p(i, k + 1), p(i + 1, k)});
      facets.push_back({p(i + 1, k), p(i, k + 1), p(i + 1, k + 1)});
    }
  return facets;
}

// The quick slice's lifter mill (cases/quick/vof_lifters.toml): R = 0.15 m, L = 0.05 m, 8 bars
// of 15 x 15 mm with faces at 10 deg.
inline MillSpec quick_lifter_mill() {
  MillSpec s;
  s.radius = 0.15;
  s.length = 0.05;
  s.lifter_count = 8;
  s.lifter_height = 0.015;
  s.lifter_width = 0.015;
  s.lifter_face_angle_deg = 10.0;
  return s;
}

// Settings with the same material for particles and walls.
inline DemSettings make_settings(double dt, Vec3 gravity, double youngs, double restitution,
                                 double friction, double rolling_friction, double skin) {
  DemSettings s;
  s.time_step = dt;
  s.gravity = gravity;
  s.particle_law = particle_contact_law(youngs, poisson, restitution, friction, rolling_friction);
  s.wall_law =
      wall_contact_law(youngs, poisson, youngs, poisson, restitution, friction, rolling_friction);
  s.skin = skin;
  s.max_overlap_fraction = 0.2;
  return s;
}

// Balls inserted in a cylinder, less those that would start cutting a wall (lifter bars).
inline Particles insert_clear_of_walls(const Mill& mill, long long count, double d, double rho,
                                       double fill_radius, double fill_length, std::uint64_t seed) {
  const Particles inserted = insert_in_cylinder(count, d, rho, fill_radius, fill_length, seed);
  Particles p;
  for (std::size_t i = 0; i < inserted.size(); ++i) {
    WallHit hits[max_wall_hits];
    if (mill.contacts(inserted.position[i], 0.5 * d, hits) == 0)
      p.add(inserted.position[i], 0.5 * d, rho);
  }
  return p;
}

inline double sphere_mass(double radius, double density) {
  return density * 4.0 / 3.0 * pi * radius * radius * radius;
}

// The charge's angular momentum about the mill axis z: the balls' orbital m (x v_y - y v_x)
// plus their spins I w_z.
inline double charge_angular_momentum_z(const Particles& p) {
  double l = 0.0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    l += p.mass[i] * (p.position[i].x * p.velocity[i].y - p.position[i].y * p.velocity[i].x);
    l += p.angular_velocity[i].z / p.inverse_inertia[i];
  }
  return l;
}

// Velocity of the contact point of a sphere touching a fixed plane with unit normal n
// (pointing into the sphere's side): v + omega x (-r n).
inline Vec3 contact_point_velocity(const Vec3& v, const Vec3& omega, double r, const Vec3& n) {
  return v + cross(omega, -r * n);
}

// Slot of each particle id (the solver re-sorts particles in space).
inline std::vector<std::size_t> slots_by_id(const Particles& p) {
  std::vector<std::size_t> slot(p.size());
  for (std::size_t k = 0; k < p.size(); ++k) slot[static_cast<std::size_t>(p.id[k])] = k;
  return slot;
}

// Elastic energy stored in a Hertz contact of overlap delta:
// integral of (4/3) E* sqrt(R*) d^(3/2) dd = (8/15) E* sqrt(R*) delta^(5/2).
// The exact duration of an elastic Hertz impact at relative speed v (Johnson 1985, Contact
// Mechanics, s. 11.4; the derivation is in test_dem_collision.cpp's header):
// t_c = 2 (d_max / v) (2/5) B(2/5, 1/2), d_max = (15 m* v^2 / (16 E* sqrt(R*)))^(2/5).
inline double exact_hertz_time(double m_star, double r_star, double e_star, double v) {
  const double integral = 0.4 * std::tgamma(0.4) * std::sqrt(pi) / std::tgamma(0.9);
  const double overlap_max =
      std::pow(15.0 * m_star * v * v / (16.0 * e_star * std::sqrt(r_star)), 0.4);
  return 2.0 * overlap_max / v * integral;
}

inline double hertz_potential(double effective_modulus, double effective_radius, double delta) {
  if (delta <= 0.0) return 0.0;
  return 8.0 / 15.0 * effective_modulus * std::sqrt(effective_radius) * std::pow(delta, 2.5);
}

}  // namespace millsim::verification
