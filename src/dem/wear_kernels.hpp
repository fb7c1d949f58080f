// Wear volume from the energies a wall surface receives (docs/model.md, "Liner wear").
#pragma once

namespace millsim {

// Archard (1953), J. Appl. Phys. 24:981: sliding wear V = K F_n s / H. Written on the friction
// work W_shear = mu F_n s that the DEM sums (sum over steps of |F_t . v_t| dt), the coefficient
// is k = K / mu: V = k W_shear / H (the form EDEM and Rocky report as "Archard wear").
inline double archard_wear_volume(double k, double shear_work, double hardness) {
  return k * shear_work / hardness;
}

// Impact wear, volume proportional to the normal impact energy: Bitter's deformation wear
// (Bitter 1963, Wear 6:5, W_D = M (v sin a - K)^2 / (2 epsilon)) without a threshold speed,
// with the energy per unit volume removed epsilon written as H / k_i: V = k_i E_n / H, E_n the
// normal kinetic energy 0.5 m* v_n^2 at the first step of a contact. Finnie's (1960, Wear
// 3:87) cutting wear, the tangential part of erosion, vanishes at normal incidence and is
// covered here by the Archard term.
inline double impact_wear_volume(double k_i, double impact_energy, double hardness) {
  return k_i * impact_energy / hardness;
}

inline constexpr double seconds_per_1000_hours = 3.6e6;

// A wear-volume rate (m3/s) over an area (m2) as a depth rate in mm per 1000 h of operation.
inline double depth_mm_per_1000h(double volume_rate, double area) {
  return volume_rate / area * seconds_per_1000_hours * 1e3;
}

}  // namespace millsim
