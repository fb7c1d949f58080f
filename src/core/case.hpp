// The study's case, as typed data: every input key of README.md ("The case file") read from a
// validated CaseFile, with the cross-key checks (fill region inside the mill, time step
// below the Rayleigh time, ...) that a single key's range cannot express.
#pragma once

#include <string>
#include <vector>

#include "core/config.hpp"
#include "core/liner_spec.hpp"

namespace millsim {

struct MillSpec {
  double radius = 0.15;           // m
  double length = 0.335;          // m
  double angular_velocity = 0.0;  // rad/s, +z (counter-clockwise seen from +z)
  double critical_speed_fraction = 0.0;
  int lifter_count = 0;
  double lifter_height = 0.0;          // m, radial, on the lifter centre line
  double lifter_width = 0.0;           // m, at the shell
  double lifter_face_angle_deg = 0.0;  // both faces, from the radial direction
  double youngs_modulus = 0.0;         // Pa
  double poisson_ratio = 0.3;
  // [[mill.liner]] tables, files absolute; read and placed by load_liners (geometry/liner.hpp).
  std::vector<LinerSpec> liners;
};

struct ParticleSpec {
  long long count = 0;
  double diameter = 0.0;        // m
  double density = 0.0;         // kg/m3
  double youngs_modulus = 0.0;  // Pa
  double poisson_ratio = 0.3;
  double fill_radius = 0.0;  // m
  double fill_length = 0.0;  // m
  unsigned long long seed = 1;
};

struct ContactSpec {
  std::string model = "hertz_mindlin";
  double restitution = 0.8;
  double friction_particle = 0.5;
  double friction_wall = 0.3;
  double rolling_friction = 0.0;
  double max_overlap_fraction = 0.1;  // of the particle radius: a guard, not physics
};

struct TimeSpec {
  double end = 0.0;             // s, absolute
  double dem_step = 0.0;        // s
  double settle = 0.0;          // s: the mill starts turning here
  double rayleigh_time = 0.0;   // s, derived
  int coupling_interval = 100;  // DEM steps per fluid step of the coupled models
};

// The CFD-DEM exchange of the coupled models (docs/coupling.md).
struct CouplingSpec {
  std::string drag = "beetstra";
  int sample_points = 29;
  double kernel_width = 2.0;          // particle diameters: kernel sigma = w d / 2
  double min_fluid_fraction = 0.3;    // eps is bounded below here
  int deposition_every = 10;          // DEM steps between deposits of the interval's mean
  double fluid_fraction_time = 5e-4;  // s, filter of the fluid's eps (0 = none)
};

struct AverageSpec {
  double start = 0.0;      // s
  double interval = 1e-3;  // s between samples
  double cell_size = 0.0;  // m, transverse map
};

struct NeighbourSpec {
  double skin = 0.1;   // in particle diameters
  int sort_every = 1;  // rebuilds between spatial re-sorts
};

struct OutputSpec {
  double every = 0.05;  // s between VTK frames
  bool vtk = true;
  bool plots = true;
  double checkpoint_every = 0.25;  // s simulated between checkpoints (0 = only at the end)
  double progress_every = 2.0;     // s wall between progress lines
};

struct SlurrySpec {
  double density = 1280.0;        // kg/m3
  double viscosity = 1.2e-3;      // Pa s
  double surface_tension = 0.07;  // N/m, slurry-air
  double fill_fraction = 0.0;     // of the mill volume
};

struct AirSpec {
  double density = 1.2;       // kg/m3
  double viscosity = 1.8e-5;  // Pa s
};

struct FluidSpec {
  double cell_size = 0.0;              // m (from fluid.cells when that is given)
  long long cells_in_mill = 0;         // requested count, 0 when cell_size was given
  std::string turbulence = "laminar";  // or "realizable_k_epsilon"
  int turbulence_substeps = 4;         // most k-epsilon sub-steps per fluid step (explicit)
  std::string turbulence_transport = "implicit";  // implicit | explicit
  std::string frame = "lab";                      // "lab" or "mill" (resolved from "auto")
  double courant = 0.4;
  double max_step = 1e-2;                     // s
  double pressure_tolerance = 1e-7;           // relative residual
  std::string pressure_solver = "multigrid";  // hypre | multigrid
  double vof_compression = 1.0;               // interface compression coefficient
  double min_open_fraction = 0.3;             // smaller cut cells are closed
};

// Liner wear of the DEM's wall contacts (docs/model.md, "Liner wear").
struct WearSpec {
  bool enabled = false;              // wear.hardness given
  double hardness = 0.0;             // Pa
  double archard_coefficient = 0.0;  // k: V = k W_shear / H
  double impact_coefficient = 0.0;   // k_i: V = k_i E_n / H
  int angle_bins = 72;               // shell and end plates, about the axis
  int axial_bins = 10;               // shell and bars along z; end plates along the radius
  int face_bins = 24;                // along a bar's exposed section
};

// Which parts of the physics a model runs.
inline bool model_has_particles(const std::string& model) {
  return model != "vof";
}
inline bool model_has_fluid(const std::string& model) {
  return model != "dem";
}
inline bool model_is_coupled(const std::string& model) {
  return model == "one_way" || model == "two_way";
}

struct Case {
  std::string model = "dem";
  std::string title;
  MillSpec mill;
  ParticleSpec particles;
  ContactSpec contact;
  TimeSpec time;
  AverageSpec average;
  NeighbourSpec neighbour;
  SlurrySpec slurry;
  AirSpec air;
  FluidSpec fluid;
  CouplingSpec coupling;
  OutputSpec output;
  WearSpec wear;
  std::string resolved_toml;  // the whole input with defaults, for DIR/case.toml
};

// Whether a run solves its pressure with hypre (and so needs MPI, started before OpenMP's
// threads: ensure_mpi_initialized).
inline bool case_uses_hypre(const Case& c) {
  return model_has_fluid(c.model) && c.fluid.pressure_solver == "hypre";
}

// The registry of every key (used by describe, validation and defaults).
const Schema& case_schema();

// Reads and checks a case; throws ConfigError with a one-line message.
Case load_case(const std::string& path, const std::vector<std::string>& overrides = {});
Case case_from_text(const std::string& text, const std::string& source,
                    const std::vector<std::string>& overrides = {});

constexpr double standard_gravity = 9.81;  // m/s2, gravity along -y

// omega_c = sqrt(2 g / D), the study's definition (cases/README.md, "The reference study").
double critical_angular_velocity(double mill_diameter);

// Rayleigh time T_R = pi R sqrt(rho / G) / (0.1631 nu + 0.8766), G = E / (2 (1 + nu)).
double rayleigh_time(double radius, double density, double youngs_modulus, double poisson_ratio);

}  // namespace millsim
