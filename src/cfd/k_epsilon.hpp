// The realizable k-epsilon model (Shih, Liou, Shabbir, Yang & Zhu 1995, Computers & Fluids
// 24:227, doi:10.1016/0045-7930(94)00032-T; formulas and constants in turbulence_kernels.hpp)
// for the slurry/air mixture on the staggered FluidGrid: one k and one eps, with the mixture's
// density rho and molecular viscosity mu per cell from the caller,
//   d(rho k)/dt + div(rho k u) = div((mu + mu_t/sigma_k) grad k) + G_k - rho eps,
//   d(rho eps)/dt + div(rho eps u) = div((mu + mu_t/sigma_eps) grad eps) + rho C1 S eps
//                                    - rho C2 eps^2 / (k + sqrt(nu eps)),
//   G_k = mu_t S^2, mu_t = rho C_mu k^2 / eps with the realizable C_mu.
//
// Discretisation (cell-centred k and eps; only open cells take part):
// - The equations are advanced per unit mass, d(k)/dt + u.grad k = (1/rho)[div(...) + G_k] - eps,
//   which is the conservative form above wherever the mixture obeys continuity (the VOF step
//   provides it). Advection is u.grad phi = div(phi u) - phi div(u) with the volume fluxes
//   a_f u_f h^2 of the open faces and face values by first-order upwind or van Leer's limited
//   second-order upwind: bounded, and unaffected by any divergence the cut cells leave.
// - Diffusion is explicit, with face diffusivities the harmonic mean of the two cells' (the
//   1000:1 density jump at the free surface would otherwise let the slurry's mu_t diffuse the
//   air's k at a thousand times its own rate). Closed faces (aperture 0) carry no flux.
// - Velocity gradients at cell centres from the MAC faces: d u_d / d x_d is the difference
//   across the cell; d u_a / d x_b (a != b) the central difference of the neighbours'
//   centre velocities (the mean of their two a-faces), closed faces holding the wall values.
// - Production explicit; destruction implicit, linearised as (k^{n+1} eps^n / k^n) and
//   (C2 eps^{n+1} eps^n / (k^n + sqrt(nu eps^n))), so the source stage maps positive values to
//   positive values for any dt. Transport is explicit: max_stable_dt() is the step that keeps
//   it bounded (Options::implicit_sweeps > 0 makes it semi-implicit and unbounded in dt, see
//   implicit_transport_and_sources). Values are floored at Options::minimum_k and minimum_epsilon
//   after each step, and mu_t is capped at maximum_viscosity_ratio mu. A floor acts
//   (clipped_cells() counts it) where a step beyond max_stable_dt overshoots, or where the model
//   itself laminarises: k -> 0 with eps held at nu (C1 S / C2)^2 by the C1 S eps production is a
//   fixed point of the realizable eps equation, which a step far beyond the source time scales 1/S
//   and k/eps can fall into.
//
// Wall treatment: standard wall functions (Launder & Spalding 1974,
// doi:10.1016/0045-7825(74)90029-2) at the embedded wall, in every open cell whose centre lies
// closer to the wall than Options::wall_function_distance cells (the first cut cells, y+ of
// order 30-100 in the seed mill):
// - y is the cell's wall_distance, but at least half the cell's open thickness (open h / 2,
//   the centroid distance of the fluid part of a cell cut parallel to a face), so a cut cell
//   whose centre lies just outside the fluid still has a positive distance.
// - The velocity relative to the wall is u(x_c) - omega z x x_c, the wall's rigid motion taken
//   at the cell centre: a fluid turning with the mill then has no slip and no wall stress
//   (taking the wall velocity at the wall point would leave a slip omega y). Its tangential part
//   removes the component along the normal grad(wall_distance) / |grad(wall_distance)| (a
//   signed distance, negative inside the wall, gives the best normal).
// - u_tau from that tangential speed by the log law u+ = ln(E y+)/kappa (the linear law
//   u+ = y+ below y+ = 11.225), i.e. from the velocity, not from k (OpenFOAM's nutUWallFunction
//   rather than Fluent's k-based y*): the stress then follows the resolved flow even while k is
//   still at its initial value.
// - In the log layer G_k = rho u_tau^3 / (kappa y) replaces mu_t S^2 in the k equation and
//   eps = C_mu^(3/4) k^(3/2) / (kappa y) (C_mu = 0.09) is imposed after the k update (its
//   equation is not solved there); in the k equation rho eps is taken implicitly as
//   rho (C_mu^(3/4) k^(1/2) / (kappa y)) k. Below y+ = 11.225: G_k = 0, eps = 2 nu k / y^2.
//   The wall carries no diffusive flux of k or eps (zero normal gradient, as Fluent).
// - eddy_viscosity() in those cells is the wall-function viscosity
//   mu_t = rho u_tau^2 y / |u_t| - mu (>= 0), chosen so that the momentum equation's resolved
//   wall stress (mu + mu_t) |u_t| / y equals rho u_tau^2 (OpenFOAM's nutkWallFunction gives the
//   same, nu (y+ kappa / ln(E y+) - 1)). The model's own mu_t of those cells is used for the
//   diffusion of k and eps only. A momentum solver whose wall stress uses another distance d
//   should scale mu + mu_t by d / y.
#pragma once

#include <array>
#include <cstddef>
#include <iosfwd>
#include <vector>

#include "cfd/fluid_grid.hpp"

namespace millsim {

// What the model reads each step (non-owning; all per-cell vectors have grid->cell_count()).
struct TurbulenceFields {
  const FluidGrid* grid = nullptr;
  const OpenGeometry* geometry = nullptr;
  const FaceField* velocity = nullptr;  // m/s at face centres (closed faces hold wall values)
  const std::vector<double>* density = nullptr;    // kg/m3 per cell
  const std::vector<double>* viscosity = nullptr;  // molecular dynamic viscosity, Pa s per cell
  // m, from the cell centre to the nearest wall (> 0 in open cells away from the wall; a signed
  // distance, negative inside the wall, is best).
  const std::vector<double>* wall_distance = nullptr;
  // The mill turns about the z axis through the origin at this rate (rad/s): the wall's velocity
  // is omega z x r.
  double wall_angular_velocity = 0.0;
  // The velocity is relative to a frame turning about +z at this rate (rad/s; 0 in the lab):
  // the realizable C_mu then reads the lab rotation rate, the relative one plus the frame's.
  double frame_angular_velocity = 0.0;
};

class RealizableKEpsilon {
 public:
  enum class Advection { upwind, van_leer };

  struct Options {
    double initial_k = 1e-6;        // m2/s2, in every cell
    double initial_epsilon = 1e-6;  // m2/s3, in every cell
    // Floors after each step (m2/s2, m2/s3): far below any turbulence the mill carries, above
    // the underflow of k^2 and eps^2.
    double minimum_k = 1e-14;
    double minimum_epsilon = 1e-20;
    double maximum_viscosity_ratio = 1e5;  // mu_t <= this times mu (Fluent's default limit)
    double wall_function_distance = 1.5;   // wall-function cells: centre closer than this times h
    Advection advection = Advection::van_leer;  // the study used second-order upwind
    // Transport: 0 = explicit (bounded within max_stable_dt); n > 0 = semi-implicit, n Jacobi
    // sweeps of the implicit upwind-and-diffusion system from the old values, bounded and
    // positive for any dt (docs/fluid.md, "k-epsilon: implicit transport").
    int implicit_sweeps = 0;
  };

  // Throws std::invalid_argument for a non-positive or non-finite option or an empty grid.
  RealizableKEpsilon(const FluidGrid& grid, Options options);

  // One explicit step of length dt (s): transport with the given velocity, sources, wall
  // functions, then the eddy viscosity of the new state. Throws std::invalid_argument for fields
  // that do not match the grid, a missing field or a non-positive dt.
  void advance(const TurbulenceFields& fields, double dt);
  // One more step with the same velocity, density and viscosity as the last advance(): the
  // mean-flow and wall-function stages, which depend on those alone, are kept (sub-steps of
  // one fluid step). Gives the same bits as advance() with those fields.
  void advance_again(const TurbulenceFields& fields, double dt);
  // The eddy viscosity (and friction velocity) of the current k and eps for these fields,
  // without a step: for the first momentum step. advance() ends with it.
  void update_eddy_viscosity(const TurbulenceFields& fields);
  // Largest dt for which the explicit advection and diffusion stay bounded (no new extrema):
  // dt sum_f (Gamma_f a_f h / (rho V) + c |F_f| / V) <= 1 in every open cell, with F_f the
  // inflowing volume fluxes (c = 1, upwind) or all of them (van Leer), V = open h^3, and
  // Gamma_f from the eddy viscosity of the last advance() or update_eddy_viscosity().
  double max_stable_dt(const TurbulenceFields& fields) const;

  // Per cell: mu_t (Pa s; the wall-function viscosity in wall cells, 0 in closed cells).
  const std::vector<double>& eddy_viscosity() const { return eddy_viscosity_; }
  // Per cell: k (m2/s2) and eps (m2/s3). A closed cell keeps the values it last had (the initial
  // ones if it never opened).
  const std::vector<double>& k() const { return k_; }
  const std::vector<double>& epsilon() const { return epsilon_; }
  // Per cell: u_tau (m/s) of the wall functions, 0 outside wall-function cells.
  const std::vector<double>& friction_velocity() const { return friction_velocity_; }
  // Open cells where a floor acted in the last advance().
  std::size_t clipped_cells() const { return clipped_cells_; }
  const Options& options() const { return options_; }

  // Replaces k and eps (one value per cell, all positive and finite); throws
  // std::invalid_argument otherwise. The eddy viscosity follows at the next update.
  void set_state(std::vector<double> k, std::vector<double> epsilon);

  // Binary, for checkpoints: k, eps, mu_t (returned and the model's) and u_tau per cell, so
  // that max_stable_dt() and eddy_viscosity() are those of the saved model.
  void save(std::ostream& out) const;
  // Throws std::runtime_error for a checkpoint of another grid, version or a truncated one.
  void load(std::istream& in);

 private:
  void check(const TurbulenceFields& fields) const;
  void compute_mean_flow(const TurbulenceFields& fields);
  void compute_model_viscosity(const TurbulenceFields& fields);
  void compute_wall_functions(const TurbulenceFields& fields);
  void transport_and_sources(const TurbulenceFields& fields, double dt);
  void implicit_transport_and_sources(const TurbulenceFields& fields, double dt);
  void compute_eddy_viscosity(const TurbulenceFields& fields);

  FluidGrid grid_;
  Options options_;
  std::vector<double> k_, epsilon_;
  std::vector<double> eddy_viscosity_;     // returned: wall-function value in wall cells
  std::vector<double> model_viscosity_;    // realizable mu_t, for the diffusivities
  std::vector<double> friction_velocity_;  // u_tau in wall cells, else 0
  std::vector<double> wall_viscosity_;     // wall-function mu_t in wall cells, else 0
  std::vector<double> wall_y_;             // y of wall-function cells, 0 elsewhere
  std::vector<double> strain_modulus_;     // S = sqrt(2 S_ij S_ij), 1/s
  std::vector<double> a_s_;                // A_s of the realizable C_mu
  std::vector<double> u_star_;             // U*, 1/s
  std::vector<double> k_next_, epsilon_next_;
  std::array<std::vector<double>, 3> centre_velocity_;  // per cell, m/s
  // Semi-implicit transport, per cell: the six neighbour coefficients of k and of eps (order
  // -x, +x, -y, +y, -z, +z), the right-hand sides and the diagonals.
  std::array<std::vector<double>, 6> k_coefficient_, eps_coefficient_;
  std::vector<double> k_rhs_, k_diagonal_, eps_rhs_, eps_diagonal_, gamma_k_, gamma_eps_;
  // The assembly's terms of one face, computed once per face (area 0: the face joins no two
  // open cells): per thread, the z faces below and above a plane and the y faces below and
  // above a row.
  struct FaceTerms {
    double area = 0.0, flux = 0.0, k_gamma = 0.0, eps_gamma = 0.0, k_correction = 0.0,
           eps_correction = 0.0;
  };
  std::vector<FaceTerms> face_terms_;
  std::size_t clipped_cells_ = 0;
};

}  // namespace millsim
