#include "core/case.hpp"

#include <cmath>
#include <numbers>
#include <sstream>

namespace millsim {

double critical_angular_velocity(double mill_diameter) {
  return std::sqrt(2.0 * standard_gravity / mill_diameter);
}

double rayleigh_time(double radius, double density, double youngs_modulus, double poisson_ratio) {
  const double shear_modulus = youngs_modulus / (2.0 * (1.0 + poisson_ratio));
  return std::numbers::pi * radius * std::sqrt(density / shear_modulus) /
         (0.1631 * poisson_ratio + 0.8766);
}

namespace {

Schema build_schema() {
  Schema s;
  s.add_string("model",
               "which of the study's models to run: dem (the charge), vof (slurry and air), "
               "one_way or two_way (both, coupled; README)",
               "dem", {"dem", "vof", "one_way", "two_way"});
  s.add_string("title", "free text shown in the summary", "");

  s.add_real("mill.diameter", "m", "inner diameter of the shell", std::nullopt, positive());
  s.add_real("mill.length", "m", "inner length between the end plates", std::nullopt, positive());
  s.add_real("mill.speed", "rad/s",
             "angular velocity about +z (counter-clockwise seen from +z); give this or "
             "mill.critical_speed_fraction",
             std::nullopt, non_negative());
  s.add_real("mill.critical_speed_fraction", "",
             "speed as a fraction of omega_c = sqrt(2 g / D); give this or mill.speed",
             std::nullopt, between(0.0, 10.0));
  s.add_integer("mill.lifters.count", "number of lifter bars, evenly spaced", 0, between(0, 200));
  s.add_real("mill.lifters.height", "m", "radial height of a lifter bar", 0.0, non_negative());
  s.add_real("mill.lifters.width", "m", "width of a lifter bar at the shell", 0.0, non_negative());
  s.add_real("mill.lifters.face_angle_deg", "deg",
             "angle of both lifter faces from the radial direction (0 = rectangular bar)", 0.0,
             between(0.0, 80.0, true, false));
  s.add_real("mill.youngs_modulus", "Pa",
             "Young's modulus of the shell, ends and lifters "
             "(default: the particles')",
             std::nullopt, positive());
  s.add_real("mill.poisson_ratio", "", "Poisson ratio of the mill walls", 0.3,
             between(-1.0, 0.5, false, true));
  s.add_table_array("mill.liner",
                    "liners from STL triangle meshes, one [[mill.liner]] table per file, fixed in "
                    "the mill frame (they turn with the mill) beside the analytic shell, ends and "
                    "lifters (docs/geometry.md), in every model (the fluid sees them in the mill "
                    "frame: docs/fluid.md, docs/coupling.md section 9)");
  s.add_file("mill.liner.file",
             "STL file (ASCII or binary), relative to the case file's folder; facet normals "
             "(vertex order) point out of the steel");
  s.add_string("mill.liner.units", "unit of the STL coordinates (STL carries none)", std::nullopt,
               {"m", "mm"});
  s.add_string("mill.liner.part",
               "the liner's name in the outputs (unique; not shell, low_end, high_end or "
               "lifter_<k>)",
               std::nullopt);
  s.add_real("mill.liner.rotation_deg", "deg", "turn about +z, applied after the unit scaling", 0.0,
             between(-360.0, 360.0));
  s.add_vector("mill.liner.offset", "m", "shift applied after the rotation",
               std::array<double, 3>{0.0, 0.0, 0.0});
  s.add_real("mill.liner.crease_angle_deg", "deg",
             "facets meeting at less than this angle form one contact patch (docs/geometry.md, "
             "section 3)",
             default_crease_angle_deg, between(0.0, 90.0, false, true));
  s.add_string(
      "mill.liner.replaces",
      "\"shell\": the mesh is the mill's shell, which then takes no contacts (it stays the "
      "outer bound: the mesh lies within mill.diameter and closes the mill between the end "
      "plates); \"none\": the liner sits on the analytic shell",
      std::string("none"), {"none", "shell"});

  s.add_integer("particles.count", "number of grinding balls", std::nullopt, between(1, 5e8));
  s.add_real("particles.diameter", "m", "ball diameter", std::nullopt, positive());
  s.add_real("particles.density", "kg/m3", "ball material density", std::nullopt, positive());
  s.add_real("particles.youngs_modulus", "Pa", "ball Young's modulus", std::nullopt, positive());
  s.add_real("particles.poisson_ratio", "", "ball Poisson ratio", 0.3,
             between(-1.0, 0.5, false, true));
  s.add_real("particles.fill.radius", "m",
             "radius of the cylinder (axis z, centred at the origin) the balls are inserted in",
             std::nullopt, positive());
  s.add_real("particles.fill.length", "m", "length of the fill cylinder", std::nullopt, positive());
  s.add_integer("particles.seed", "random seed of the insertion", 1, between(0, 9e18));

  s.add_string("contact.model", "contact model", "hertz_mindlin", {"hertz_mindlin"});
  s.add_real("contact.restitution", "", "normal coefficient of restitution", std::nullopt,
             between(0.0, 1.0, false, true));
  s.add_real("contact.friction_particle", "", "static friction coefficient ball-ball", std::nullopt,
             non_negative());
  s.add_real("contact.friction_wall", "", "static friction coefficient ball-wall", std::nullopt,
             non_negative());
  s.add_real("contact.rolling_friction", "",
             "rolling resistance coefficient (constant directional torque)", 0.0, non_negative());
  s.add_real("contact.max_overlap_fraction", "",
             "guard: stop when an overlap exceeds this fraction of the radius", 0.1,
             between(0.0, 0.5, false, true));

  s.add_real("wear.hardness", "Pa",
             "hardness H of the liner steel; giving it turns on the wear accounting of the DEM "
             "(docs/model.md, \"Liner wear\"; liner steels: about 2e9-7e9 Pa, a Brinell number "
             "times 9.81e6)",
             std::nullopt, positive());
  s.add_real("wear.archard_coefficient", "",
             "k of Archard's sliding wear V = k W_shear / H, W_shear the friction work at the "
             "wall contacts",
             0.0, between(0.0, 1.0));
  s.add_real("wear.impact_coefficient", "",
             "k_i of the impact wear V = k_i E_n / H, E_n the normal impact energy 0.5 m* v_n^2 "
             "of each new wall contact",
             0.0, between(0.0, 1.0));
  s.add_integer("wear.angle_bins",
                "bins around the axis of the shell's and end plates' wear (mill frame)", 72,
                between(1, 3600));
  s.add_integer("wear.axial_bins",
                "bins along the axis of the shell's and lifter bars' wear (radial bins of the "
                "end plates')",
                10, between(1, 1000));
  s.add_integer("wear.face_bins",
                "bins along a lifter bar's exposed section (leading face, top, trailing face)", 24,
                between(1, 1000));

  s.add_real("time.end", "s", "end of the run (absolute time)", std::nullopt, positive());
  s.add_real("time.dem_step", "s", "DEM time step; give this or time.dem_step_rayleigh_fraction",
             std::nullopt, positive());
  s.add_real("time.dem_step_rayleigh_fraction", "",
             "DEM time step as a fraction of the Rayleigh time (used when time.dem_step is "
             "not given)",
             0.2, between(0.0, 1.0, false, true));
  s.add_real("time.settle", "s",
             "the mill starts turning at this time (the coupled models with the fluid in the "
             "mill frame: at the first fluid step's start from it, docs/coupling.md section 9)",
             0.0, non_negative());
  s.add_integer("time.coupling_interval",
                "DEM steps per fluid step of the coupled models (the fluid step is this times "
                "time.dem_step)",
                100, between(1, 1e6));

  s.add_real("average.start", "s",
             "start of the time-averaging window [start, time.end] "
             "(default: time.settle)",
             std::nullopt, non_negative());
  s.add_real("average.interval", "s", "time between samples of the averages", 1e-3, positive());
  s.add_real("average.cell_size", "m",
             "cell size of the transverse map (default: the particle diameter)", std::nullopt,
             positive());

  s.add_real("neighbour.skin", "", "Verlet skin, in particle diameters", 0.1,
             between(0.0, 2.0, false, true));
  s.add_integer("neighbour.sort_every",
                "neighbour-list rebuilds between spatial re-sorts (1 = at every build, which "
                "halves the cells the build visits; 0 = never)",
                1, between(0, 1e9));

  s.add_real("slurry.density", "kg/m3", "slurry density", 1280.0, positive());
  s.add_real("slurry.viscosity", "Pa s", "slurry dynamic viscosity", 1.2e-3, positive());
  s.add_real("slurry.surface_tension", "N/m", "slurry-air surface tension (0 = none)", 0.07,
             non_negative());
  s.add_real("slurry.fill_fraction", "",
             "slurry volume as a fraction of the mill volume, at rest with a flat surface "
             "(required by the fluid models)",
             std::nullopt, between(0.0, 1.0, false, true));
  s.add_real("air.density", "kg/m3", "air density", 1.2, positive());
  s.add_real("air.viscosity", "Pa s", "air dynamic viscosity", 1.8e-5, positive());
  s.add_integer("fluid.cells",
                "fluid cells inside the mill (sets the cubic cell size); give this or "
                "fluid.cell_size",
                std::nullopt, between(64, 5e8));
  s.add_real("fluid.cell_size", "m", "edge of the cubic fluid cells; give this or fluid.cells",
             std::nullopt, positive());
  s.add_string("fluid.turbulence", "turbulence model", "laminar",
               {"laminar", "realizable_k_epsilon"});
  s.add_string("fluid.turbulence_transport",
               "k-epsilon transport: implicit (3 red-black Gauss-Seidel sweeps of the implicit "
               "upwind and diffusion system: no step limit) or explicit (bounded within its "
               "own stable step, sub-stepped by fluid.turbulence_substeps; docs/fluid.md)",
               "implicit", {"implicit", "explicit"});
  s.add_integer("fluid.turbulence_substeps",
                "most sub-steps of the explicit k-epsilon transport per fluid step (1 = the "
                "fluid step keeps within its stable step; 4 lets the Courant limit set the "
                "step in the seed mill, 13-19 % faster, docs/performance.md)",
                4, between(1, 50));
  s.add_string("fluid.frame",
               "frame the fluid is solved in: lab, or mill (turning with the mill, where the "
               "lifters are at rest; docs/fluid.md, docs/coupling.md section 9); auto = mill with "
               "lifters or liners, else lab",
               "auto", {"auto", "lab", "mill"});
  s.add_real("fluid.courant", "", "Courant limit of the adaptive fluid step", 0.4,
             between(0.0, 1.0, false, true));
  s.add_real("fluid.max_step", "s", "largest fluid step", 1e-2, positive());
  s.add_real("fluid.pressure_tolerance", "",
             "relative residual of the pressure solve (1e-7 keeps each cell's continuity "
             "residual below about 1e-6 of its volume per step; docs/fluid.md)",
             1e-7, between(0.0, 1e-3, false, true));
  s.add_string("fluid.pressure_solver",
               "pressure solver: hypre (PCG + PFMG, serial in Debian's build) or multigrid "
               "(CG + millsim's geometric multigrid, OpenMP; docs/performance.md)",
               "multigrid", {"hypre", "multigrid"});
  s.add_real("fluid.min_open_fraction", "",
             "cut cells with less of their volume inside the mill are closed (they would "
             "limit the step)",
             0.3, between(0.0, 0.9));
  s.add_real("fluid.vof_compression", "",
             "interface compression coefficient of the VOF scheme (0 = none)", 1.0,
             between(0.0, 4.0));

  s.add_string("coupling.drag", "drag law of the coupled models", "beetstra",
               {"beetstra", "di_felice", "gidaspow"});
  s.add_integer("coupling.sample_points",
                "points per particle that deposit its volume on the fluid grid (29 or 1)", 29,
                between(1, 29));
  s.add_real("coupling.kernel_width", "",
             "smoothing kernel width in particle diameters (the kernel's standard deviation "
             "is half of it)",
             2.0, between(0.0, 20.0));
  s.add_real("coupling.min_fluid_fraction", "",
             "lower bound of the fluid fraction; the solid volume clipped is reported", 0.3,
             between(0.05, 0.9));
  s.add_real("coupling.fluid_fraction_time", "s",
             "time constant of the filter through which the fluid's eps follows the particles' "
             "(0 = none)",
             5e-4, between(0.0, 1.0));
  s.add_integer("coupling.deposition_every",
                "DEM steps between the particle deposits averaged over a coupling interval", 10,
                between(1, 1e6));

  s.add_real("output.every", "s", "simulated time between VTK frames", 0.05, positive());
  s.add_boolean("output.vtk", "write VTK files for ParaView", true);
  s.add_boolean("output.plots", "make PNG plots at the end (needs /usr/bin/python3 matplotlib)",
                true);
  s.add_real("output.checkpoint_every", "s",
             "simulated time between checkpoints (0 = only at the end and on a signal)", 0.25,
             non_negative());
  s.add_real("output.progress_every", "s", "wall-clock seconds between progress lines", 2.0,
             positive());
  return s;
}

// The fluid sections; checked only for the models that have a fluid.
FluidSpec fluid_spec(const CaseFile& f, Case& c) {
  FluidSpec fl;
  c.slurry.density = f.real("slurry.density");
  c.slurry.viscosity = f.real("slurry.viscosity");
  c.slurry.surface_tension = f.real("slurry.surface_tension");
  c.air.density = f.real("air.density");
  c.air.viscosity = f.real("air.viscosity");
  fl.turbulence = f.string("fluid.turbulence");
  fl.turbulence_substeps = static_cast<int>(f.integer("fluid.turbulence_substeps"));
  fl.turbulence_transport = f.string("fluid.turbulence_transport");
  const std::string frame = f.string("fluid.frame");
  const bool walls_turn_in_the_fluid = c.mill.lifter_count > 0 || !c.mill.liners.empty();
  fl.frame = frame == "auto"
                 ? (walls_turn_in_the_fluid && model_has_fluid(c.model) ? "mill" : "lab")
                 : frame;
  fl.courant = f.real("fluid.courant");
  fl.max_step = f.real("fluid.max_step");
  fl.pressure_tolerance = f.real("fluid.pressure_tolerance");
  fl.pressure_solver = f.string("fluid.pressure_solver");
  fl.vof_compression = f.real("fluid.vof_compression");
  fl.min_open_fraction = f.real("fluid.min_open_fraction");
  if (!model_has_fluid(c.model)) return fl;
  c.slurry.fill_fraction = f.real("slurry.fill_fraction");
  if (c.slurry.density <= c.air.density)
    f.fail("slurry.density", "a slurry denser than the air (air.density)");
  const bool has_cells = f.has("fluid.cells"), has_size = f.has("fluid.cell_size");
  if (has_cells == has_size)
    f.fail(has_cells ? "fluid.cell_size" : "fluid.cells",
           "exactly one of fluid.cells and fluid.cell_size");
  const double mill_volume = M_PI * c.mill.radius * c.mill.radius * c.mill.length;
  if (has_cells) {
    fl.cells_in_mill = f.integer("fluid.cells");
    fl.cell_size = std::cbrt(mill_volume / static_cast<double>(fl.cells_in_mill));
  } else {
    fl.cell_size = f.real("fluid.cell_size");
  }
  // The embedded wall needs a few cells across the mill; refuse grids coarser than R/4.
  if (fl.cell_size > 0.25 * c.mill.radius || fl.cell_size > 0.25 * c.mill.length) {
    std::ostringstream os;
    os << "cells at most a quarter of the mill radius and length (<= "
       << 0.25 * std::min(c.mill.radius, c.mill.length) << " m)";
    f.fail(has_cells ? "fluid.cells" : "fluid.cell_size", os.str());
  }
  if (!c.mill.liners.empty() && fl.frame == "lab")
    f.fail("fluid.frame",
           "mill or auto with [[mill.liner]] (liners are solved at rest in the mill frame, "
           "docs/geometry.md)");
  if (c.mill.lifter_count > 0 && fl.frame == "lab")
    f.fail("fluid.frame",
           "mill or auto with lifters (lifters in the fluid are solved in the mill frame, "
           "docs/fluid.md)");
  return fl;
}

bool is_analytic_part_name(const std::string& name) {
  if (name == "shell" || name == "low_end" || name == "high_end") return true;
  const std::string lifter = "lifter_";
  return name.size() > lifter.size() && name.rfind(lifter, 0) == 0 &&
         name.find_first_not_of("0123456789", lifter.size()) == std::string::npos;
}

// The [[mill.liner]] tables. Their meshes are read by load_liners (geometry), which `check`
// and `run` call before anything is written.
void read_liners(const CaseFile& f, Case& c) {
  const int count = f.table_count("mill.liner");
  for (int i = 0; i < count; ++i) {
    const std::string key = "mill.liner[" + std::to_string(i) + "].";
    LinerSpec l;
    l.file = f.file_path(key + "file");
    l.units = f.string(key + "units");
    l.part = f.string(key + "part");
    l.rotation_deg = f.real(key + "rotation_deg");
    const auto offset = f.vector3(key + "offset");
    l.offset = {offset[0], offset[1], offset[2]};
    l.crease_angle_deg = f.real(key + "crease_angle_deg");
    l.replaces_shell = f.string(key + "replaces") == "shell";
    if (l.part.empty()) f.fail(key + "part", "a non-empty name");
    if (is_analytic_part_name(l.part))
      f.fail(key + "part",
             "a name other than the analytic parts' (shell, low_end, high_end, "
             "lifter_<k>)");
    for (const LinerSpec& other : c.mill.liners)
      if (other.part == l.part) f.fail(key + "part", "a part name no other liner has");
    for (const LinerSpec& other : c.mill.liners)
      if (other.replaces_shell && l.replaces_shell)
        f.fail(key + "replaces", "\"none\": one liner replaces the shell, as one closed tube");
    c.mill.liners.push_back(l);
  }

  if (count > max_dem_liners && model_has_particles(c.model))
    f.fail("mill.liner[" + std::to_string(max_dem_liners) + "].file",
           "at most " + std::to_string(max_dem_liners) +
               " [[mill.liner]] tables with balls (the DEM sums each liner's torque apart)");
}

// The [wear] keys: on when wear.hardness is given, which then needs a coefficient above zero
// (a resolved case without wear carries the coefficients' defaults, zero).
void read_wear(const CaseFile& f, Case& c) {
  WearSpec& w = c.wear;
  w.archard_coefficient = f.real("wear.archard_coefficient");
  w.impact_coefficient = f.real("wear.impact_coefficient");
  w.angle_bins = static_cast<int>(f.integer("wear.angle_bins"));
  w.axial_bins = static_cast<int>(f.integer("wear.axial_bins"));
  w.face_bins = static_cast<int>(f.integer("wear.face_bins"));
  w.enabled = f.has("wear.hardness");
  if (!w.enabled) {
    if (w.archard_coefficient > 0.0)
      f.fail("wear.hardness", "a hardness (Pa) with wear.archard_coefficient");
    if (w.impact_coefficient > 0.0)
      f.fail("wear.hardness", "a hardness (Pa) with wear.impact_coefficient");
    return;
  }
  w.hardness = f.real("wear.hardness");
  if (!(w.hardness >= 1e7 && w.hardness <= 1e11))
    f.fail("wear.hardness",
           "a hardness in Pa in [1e7, 1e11] (liner steels: about 2e9-7e9 Pa; a Brinell number "
           "times 9.81e6)");
  if (!model_has_particles(c.model))
    f.fail("wear.hardness", "no [wear] with model = \"vof\" (wear is the DEM's wall contacts)");
  if (w.archard_coefficient == 0.0 && w.impact_coefficient == 0.0)
    f.fail("wear.archard_coefficient",
           "a coefficient above 0 here or in wear.impact_coefficient (wear.hardness is given)");
}

Case build_case(const CaseFile& f) {
  Case c;
  c.model = f.string("model");

  c.title = f.string("title");

  MillSpec& m = c.mill;
  m.radius = 0.5 * f.real("mill.diameter");
  m.length = f.real("mill.length");
  const double omega_c = critical_angular_velocity(2.0 * m.radius);
  const bool has_speed = f.has("mill.speed"), has_fraction = f.has("mill.critical_speed_fraction");
  if (has_speed == has_fraction)
    f.fail(has_speed ? "mill.critical_speed_fraction" : "mill.speed",
           "exactly one of mill.speed and mill.critical_speed_fraction");
  m.angular_velocity =
      has_speed ? f.real("mill.speed") : f.real("mill.critical_speed_fraction") * omega_c;
  m.critical_speed_fraction = m.angular_velocity / omega_c;

  m.poisson_ratio = f.real("mill.poisson_ratio");
  m.lifter_count = static_cast<int>(f.integer("mill.lifters.count"));
  m.lifter_height = f.real("mill.lifters.height");
  m.lifter_width = f.real("mill.lifters.width");
  m.lifter_face_angle_deg = f.real("mill.lifters.face_angle_deg");
  if (m.lifter_count > 0) {
    std::ostringstream os;
    if (m.lifter_height <= 0.0 || m.lifter_height > 0.5 * m.radius) {
      os << "a lifter height in (0, " << 0.5 * m.radius << "] m (half the mill radius)";
      f.fail("mill.lifters.height", os.str());
    }
    if (m.lifter_width <= 0.0 || m.lifter_width * m.lifter_count >= 2.0 * M_PI * m.radius)
      f.fail("mill.lifters.width", "a width > 0 m with all lifters fitting around the shell");
    const double top =
        m.lifter_width - 2.0 * m.lifter_height * std::tan(m.lifter_face_angle_deg * M_PI / 180.0);
    if (top <= 0.0)
      f.fail(
          "mill.lifters.face_angle_deg",
          "an angle that leaves the lifter top wider than zero (width - 2 height tan(angle) > 0)");
  }

  read_liners(f, c);

  ParticleSpec& p = c.particles;
  double r = 0.0;
  if (model_has_particles(c.model)) {
    p.count = f.integer("particles.count");
    p.diameter = f.real("particles.diameter");
    p.density = f.real("particles.density");
    p.youngs_modulus = f.real("particles.youngs_modulus");
    p.poisson_ratio = f.real("particles.poisson_ratio");
    p.fill_radius = f.real("particles.fill.radius");
    p.fill_length = f.real("particles.fill.length");
    p.seed = static_cast<unsigned long long>(f.integer("particles.seed"));
    r = 0.5 * p.diameter;

    m.youngs_modulus =
        f.has("mill.youngs_modulus") ? f.real("mill.youngs_modulus") : p.youngs_modulus;
    if (p.diameter >= m.radius) f.fail("particles.diameter", "a diameter below the mill radius");
    if (p.fill_radius + 1e-12 > m.radius) {
      std::ostringstream os;
      os << "a fill radius inside the mill (<= " << m.radius << " m)";
      f.fail("particles.fill.radius", os.str());
    }
    if (m.lifter_count > 0 && p.fill_radius > m.radius - m.lifter_height) {
      std::ostringstream os;
      os << "a fill radius clear of the lifters (<= " << m.radius - m.lifter_height
         << " m = mill radius - lifter height)";
      f.fail("particles.fill.radius", os.str());
    }
    if (p.fill_length > m.length) {
      std::ostringstream os;
      os << "a fill length inside the mill (<= mill.length = " << m.length << " m)";
      f.fail("particles.fill.length", os.str());
    }
    if (p.fill_radius < p.diameter || p.fill_length < p.diameter)
      f.fail(p.fill_radius < p.diameter ? "particles.fill.radius" : "particles.fill.length",
             "a fill region at least one particle diameter across");
    // Random sequential insertion jams near a solid fraction of 0.38; refuse above 0.35.
    const double particle_volume = M_PI * p.diameter * p.diameter * p.diameter / 6.0;
    const double fill_volume = M_PI * p.fill_radius * p.fill_radius * p.fill_length;
    const double fill_fraction = p.count * particle_volume / fill_volume;
    if (fill_fraction > 0.35) {
      std::ostringstream os;
      os << "at most " << static_cast<long long>(0.35 * fill_volume / particle_volume)
         << " particles: the fill cylinder holds a random loose insertion up to a solid fraction "
            "of 0.35, this count needs "
         << fill_fraction;
      f.fail("particles.count", os.str());
    }
  }
  TimeSpec& t = c.time;
  t.end = f.real("time.end");
  t.settle = f.real("time.settle");
  if (model_has_particles(c.model)) {
    ContactSpec& k = c.contact;
    k.model = f.string("contact.model");
    k.restitution = f.real("contact.restitution");
    k.friction_particle = f.real("contact.friction_particle");
    k.friction_wall = f.real("contact.friction_wall");
    k.rolling_friction = f.real("contact.rolling_friction");
    k.max_overlap_fraction = f.real("contact.max_overlap_fraction");

    t.rayleigh_time = rayleigh_time(r, p.density, p.youngs_modulus, p.poisson_ratio);
    t.dem_step = f.has("time.dem_step")
                     ? f.real("time.dem_step")
                     : f.real("time.dem_step_rayleigh_fraction") * t.rayleigh_time;
    if (t.dem_step > t.rayleigh_time) {
      std::ostringstream os;
      os << "a step at most the Rayleigh time " << t.rayleigh_time << " s (0.1-0.3 of it is usual)";
      f.fail("time.dem_step", os.str());
    }
  }
  if (t.settle >= t.end) f.fail("time.settle", "a settling time before time.end");
  if (t.dem_step > 0.0 && t.end / t.dem_step > 4e9) f.fail("time.end", "fewer than 4e9 DEM steps");

  AverageSpec& a = c.average;
  a.start = f.has("average.start") ? f.real("average.start") : t.settle;
  if (a.start >= t.end) f.fail("average.start", "a start before time.end");
  a.interval = f.real("average.interval");
  c.fluid = fluid_spec(f, c);
  t.coupling_interval = static_cast<int>(f.integer("time.coupling_interval"));
  CouplingSpec& cp = c.coupling;
  cp.drag = f.string("coupling.drag");
  cp.sample_points = static_cast<int>(f.integer("coupling.sample_points"));
  if (cp.sample_points != 29 && cp.sample_points != 1)
    f.fail("coupling.sample_points",
           "29 (the layout of docs/coupling.md section 1) or 1 (the centre)");
  cp.kernel_width = f.real("coupling.kernel_width");
  cp.min_fluid_fraction = f.real("coupling.min_fluid_fraction");
  cp.deposition_every = static_cast<int>(f.integer("coupling.deposition_every"));
  cp.fluid_fraction_time = f.real("coupling.fluid_fraction_time");
  if (model_is_coupled(c.model) && t.coupling_interval % cp.deposition_every != 0)
    f.fail("coupling.deposition_every", "a divisor of time.coupling_interval");
  a.cell_size = f.has("average.cell_size")     ? f.real("average.cell_size")
                : model_has_particles(c.model) ? p.diameter
                                               : c.fluid.cell_size;
  if (a.cell_size > 0.25 * m.radius) f.fail("average.cell_size", "a cell size below R/4");

  read_wear(f, c);

  c.neighbour.skin = f.real("neighbour.skin");
  c.neighbour.sort_every = static_cast<int>(f.integer("neighbour.sort_every"));

  OutputSpec& o = c.output;
  o.every = f.real("output.every");
  o.vtk = f.boolean("output.vtk");
  o.plots = f.boolean("output.plots");
  o.checkpoint_every = f.real("output.checkpoint_every");
  o.progress_every = f.real("output.progress_every");

  c.resolved_toml = f.resolved_toml();
  return c;
}

}  // namespace

const Schema& case_schema() {
  static const Schema schema = build_schema();
  return schema;
}

Case load_case(const std::string& path, const std::vector<std::string>& overrides) {
  return build_case(CaseFile::load(case_schema(), path, overrides));
}

Case case_from_text(const std::string& text, const std::string& source,
                    const std::vector<std::string>& overrides) {
  return build_case(CaseFile::parse(case_schema(), text, source, overrides));
}

}  // namespace millsim
