// Pointwise formulas of the momentum step (docs/fluid.md, step 5). No state, no loops.
#pragma once

#include <algorithm>
#include <cmath>
#include <numbers>

namespace millsim {

// A property of the slurry-air mixture, linear in the slurry fraction: for the density, the
// mass per volume of a cell that holds the fraction alpha of slurry.
inline double mixture_value(double slurry_fraction, double slurry_value, double air_value) {
  return slurry_fraction * slurry_value + (1.0 - slurry_fraction) * air_value;
}

// Van Leer's limiter psi(r) = (r + |r|) / (1 + |r|) (van Leer 1974, J. Comput. Phys. 14:361):
// second order where the field is smooth, first-order upwind at extrema, so the face value
// stays between its two neighbours.
inline double van_leer_limiter(double r) {
  return (r + std::abs(r)) / (1.0 + std::abs(r));
}

// The value at the face between nodes b and c transported by `velocity` (> 0 from b to c);
// a lies beyond b and d beyond c. Limited second-order upwind.
// Written without the ratio r: for r > 0, psi(r) jump / 2 = back jump / (back + jump) with
// back = upwind - far upwind, one division instead of two.
inline double upwind_limited_value(double velocity, double a, double b, double c, double d) {
  const auto limited = [](double far_upwind, double upwind, double downwind) {
    const double jump = downwind - upwind, back = upwind - far_upwind;
    const double product = back * jump;
    return product > 0.0 ? upwind + product / (back + jump) : upwind;
  };
  return velocity >= 0.0 ? limited(a, b, c) : limited(d, c, b);
}

// Viscosity at a cell edge from its four cells: the harmonic mean, so that a light phase
// next to a heavy one (air over slurry, whose eddy viscosity can be 1000 times the air's) is
// not given the heavy phase's viscosity; the explicit step's viscous limit then holds for the
// light phase's faces (docs/fluid.md).
inline double edge_viscosity(double a, double b, double c, double d) {
  if (a <= 0.0 || b <= 0.0 || c <= 0.0 || d <= 0.0) return 0.0;
  return 4.0 / (1.0 / a + 1.0 / b + 1.0 / c + 1.0 / d);
}

// The same with the four reciprocals 1 / a ... 1 / d given (computed once per cell instead of
// once per edge): the same value, bit for bit.
inline double edge_viscosity(double a, double b, double c, double d, double inverse_a,
                             double inverse_b, double inverse_c, double inverse_d) {
  if (a <= 0.0 || b <= 0.0 || c <= 0.0 || d <= 0.0) return 0.0;
  return 4.0 / (inverse_a + inverse_b + inverse_c + inverse_d);
}

// The force per unit volume at a face from gravity and surface tension in the balanced-force
// form with p = p_rgh + rho g.x (Francois et al. 2006, J. Comput. Phys. 213:141):
//   -(g.x_f) (rho_hi - rho_lo)/h + sigma kappa_f (alpha_hi - alpha_lo)/h.
inline double balanced_face_force(double gravity_dot_x, double density_hi, double density_lo,
                                  double surface_tension, double curvature, double alpha_hi,
                                  double alpha_lo, double h) {
  return (-gravity_dot_x * (density_hi - density_lo) +
          surface_tension * curvature * (alpha_hi - alpha_lo)) /
         h;
}

// Curvature at a face from its two cells, weighted towards the cell nearer the interface
// (weight alpha (1 - alpha)); the plain mean where neither cell holds the interface.
inline double face_curvature(double kappa_hi, double alpha_hi, double kappa_lo, double alpha_lo) {
  const double w_hi = std::clamp(alpha_hi * (1.0 - alpha_hi), 0.0, 0.25);
  const double w_lo = std::clamp(alpha_lo * (1.0 - alpha_lo), 0.0, 0.25);
  if (w_hi + w_lo < 1e-12) return 0.5 * (kappa_hi + kappa_lo);
  return (w_hi * kappa_hi + w_lo * kappa_lo) / (w_hi + w_lo);
}

// Capillary time-step limit dt <= sqrt((rho_1 + rho_2) h^3 / (4 pi sigma))
// (Brackbill, Kothe & Zemach 1992, J. Comput. Phys. 100:335, eq. 61).
inline double capillary_time_step(double density_1, double density_2, double surface_tension,
                                  double h) {
  return std::sqrt((density_1 + density_2) * h * h * h /
                   (4.0 * std::numbers::pi * surface_tension));
}

}  // namespace millsim
