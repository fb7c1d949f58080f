#include "app/fluid_run.hpp"

#include <omp.h>

#include <array>
#include <cmath>
#include <fstream>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>

#include "analysis/fluid_statistics.hpp"
#include "app/run_support.hpp"
#include "app/time_loop.hpp"
#include "cfd/flow_solver.hpp"
#include "cfd/wall_torque.hpp"
#include "core/binary_io.hpp"
#include "io/output_files.hpp"
#include "io/vtk_writer.hpp"

namespace fs = std::filesystem;

namespace millsim {

FlowOptions flow_options(const Case& c) {
  FlowOptions o;
  o.courant = c.fluid.courant;
  o.max_step = c.fluid.max_step;
  o.turbulence = c.fluid.turbulence == "realizable_k_epsilon";
  o.turbulence_substeps = c.fluid.turbulence_substeps;
  // Three red-black sweeps: mean k within 5e-5 of the converged implicit solution on the
  // turbulent spin-up of FlowTurbulence (docs/fluid.md).
  o.turbulence_implicit_sweeps = c.fluid.turbulence_transport == "implicit" ? 3 : 0;
  o.pressure.tolerance = c.fluid.pressure_tolerance;
  o.pressure.method = c.fluid.pressure_solver == "multigrid" ? PressureSolver::Method::multigrid
                                                             : PressureSolver::Method::hypre;
  o.vof.compression = c.fluid.vof_compression;
  o.min_open_fraction = c.fluid.min_open_fraction;
  o.rotating_frame = c.fluid.frame == "mill";
  return o;
}

FluidProperties fluid_properties(const Case& c) {
  FluidProperties f;
  f.slurry_density = c.slurry.density;
  f.slurry_viscosity = c.slurry.viscosity;
  f.surface_tension = c.slurry.surface_tension;
  f.air_density = c.air.density;
  f.air_viscosity = c.air.viscosity;
  f.gravity = {0.0, -standard_gravity, 0.0};
  return f;
}

double mill_volume(const Case& c) {
  const double bars = c.mill.lifter_count > 0 ? Mill(c.mill).lifter_area() : 0.0;
  return (M_PI * c.mill.radius * c.mill.radius - bars) * c.mill.length;
}

void write_fluid_image(const std::string& path, const FlowSolver& f,
                       const std::vector<double>* solid_fraction) {
  const FluidGrid& g = f.grid();
  const std::size_t n = g.cell_count();
  std::vector<double> velocity(3 * n, 0.0);
  const FrameTurn turn = f.to_lab();
  for (std::size_t c = 0; c < n; ++c) {
    if (f.geometry().open[c] == 0.0) continue;
    const Vec3 v = turn.velocity(g.cell_centre(c), f.cell_velocity(c));
    for (int d = 0; d < 3; ++d) velocity[3 * c + d] = v[d];
  }
  std::vector<double> alpha = f.slurry_fraction();
  for (std::size_t c = 0; c < n; ++c)
    if (f.geometry().open[c] == 0.0) alpha[c] = 0.0;
  const std::vector<double> pressure = f.pressure();
  std::vector<ImageArray> arrays{{"slurry_fraction", 1, &alpha},
                                 {"velocity", 3, &velocity},
                                 {"pressure", 1, &pressure},
                                 {"open_fraction", 1, &f.geometry().open}};
  if (solid_fraction) arrays.push_back({"solid_fraction", 1, solid_fraction});
  if (f.rotating_frame())
    write_turned_grid_vts(path, g.cell_dims(), g.origin, g.h, f.frame_angle(), arrays);
  else
    write_image_vti(path, g.cell_dims(), g.origin, g.h, arrays);
}

// Digest of the fluid state (slurry fraction and velocities): equal digests mean a
// bit-identical fluid.
std::string fluid_digest(const FlowSolver& flow) {
  const auto& a = flow.slurry_fraction();
  std::uint64_t h = fnv1a(a.data(), a.size() * sizeof(double));
  for (int d = 0; d < 3; ++d)
    h = fnv1a(flow.velocity()[d].data(), flow.velocity()[d].size() * sizeof(double), h);
  return hex_digest(h);
}

void add_fluid_part_torque(nlohmann::json& j, const MillParts& parts,
                           const std::vector<double>& mean_wall_torque, double angular_velocity) {
  const bool averaged = static_cast<int>(mean_wall_torque.size()) == parts.count();
  nlohmann::json torque = nlohmann::json::object(), power = nlohmann::json::object();
  nlohmann::json liner_torque = nlohmann::json::object(), liner_power = nlohmann::json::object();
  double sum = 0.0;
  for (int p = 0; p < parts.count(); ++p) {
    // The drive's torque for the part is minus the fluid's torque on it.
    const double drive = averaged ? -mean_wall_torque[static_cast<std::size_t>(p)] : 0.0;
    sum += drive;
    const nlohmann::json t = averaged ? nlohmann::json(drive) : nlohmann::json(nullptr);
    const nlohmann::json w =
        averaged ? nlohmann::json(drive * angular_velocity) : nlohmann::json(nullptr);
    // Each liner by its part name, apart from the analytic parts (a liner may be "lifters").
    nlohmann::json& into_torque = p < MillParts::first_liner ? torque : liner_torque;
    nlohmann::json& into_power = p < MillParts::first_liner ? power : liner_power;
    into_torque[parts.name(p)] = t;
    into_power[parts.name(p)] = w;
  }
  j["torque_fluid_by_part_Nm"] = torque;
  j["power_fluid_by_part_W"] = power;
  j["torque_fluid_by_liner_Nm"] = liner_torque;
  j["power_fluid_by_liner_W"] = liner_power;
  j["torque_fluid_parts_sum_Nm"] = averaged ? nlohmann::json(sum) : nlohmann::json(nullptr);
  nlohmann::json& d = j["definitions"];
  d["torque_fluid_by_part_Nm"] =
      "time-averaged torque the drive supplies against the fluid at each analytic wall part "
      "(shell, end_plates, lifters): minus the fluid's torque about +z on the part, from the "
      "pressure on its cut cells' walls and the viscous and advective momentum the solver's "
      "wall treatment exchanges there (docs/fluid.md, \"The torque on each wall part\")";
  d["torque_fluid_by_liner_Nm"] = "the same for each [[mill.liner]], by its part name";
  d["power_fluid_by_part_W"] = "torque_fluid_by_part_Nm times mill_speed_rad_s";
  d["power_fluid_by_liner_W"] = "torque_fluid_by_liner_Nm times mill_speed_rad_s";
  d["torque_fluid_parts_sum_Nm"] =
      "sum of torque_fluid_by_part_Nm and torque_fluid_by_liner_Nm: the wall integral's drive "
      "torque on the fluid, to compare with the angular-momentum balance's (the fluid's share "
      "of torque_Nm; docs/validation.md gives the measured difference)";
}

namespace {

// "MILLFLU3": the format since the torque by wall part (2026-12-22); "MILLFLU2" before it.
constexpr std::uint64_t fluid_checkpoint_magic = 0x33554c464c4c494dull;  // "MILLFLU3"

// What set the fluid step, counted per step for the summary's fluid_step_limits: the solver's
// limits (FlowSolver::stable_step, in StepLimit's order), then the next output or phase time.
constexpr std::size_t event_limit = step_limit_names.size();

// The fluid's walls: in the lab frame the turning shell and ends; in the mill frame the shell,
// ends and lifters at rest, with the liners when the case has any (the case refuses liners in
// the lab frame).
std::unique_ptr<WallShape> make_wall(const Case& c, const Mill& mill,
                                     const std::vector<Liner>& liners) {
  if (c.fluid.frame != "mill") return std::make_unique<MillWall>(mill);
  if (liners.empty()) return std::make_unique<MillFrameWall>(mill);
  return std::make_unique<MillFrameLinerWall>(mill, liners);
}

// Everything a fluid run holds, so that a checkpoint can write it and a restart read it.
struct FluidRunState {
  Case config;
  fs::path dir;
  Mill mill;
  TurningSchedule turning;
  std::vector<Liner> liners;        // [[mill.liner]], fixed in the mill frame
  std::unique_ptr<WallShape> wall;  // at rest in the mill frame, turning in the lab
  FlowSolver flow;
  MillParts parts;              // shell, end plates, lifters, each liner
  FluidWallTorque wall_torque;  // the fluid's torque on each of them
  FluidAverager averager;
  double initial_slurry_volume = 0.0;
  double max_step_volume_error = 0.0;  // relative, largest single-step change
  std::uint64_t steps = 0, steps_this_segment = 0, pressure_iterations = 0;
  double dt_min = 0.0, dt_max = 0.0, wall_time_before = 0.0;
  std::array<std::uint64_t, step_limit_names.size() + 1> limit_steps{};  // the last: event
  FrameList fluid_frames, mill_frames;
  std::string status = "running", error;

  FluidRunState(const Case& c, fs::path d)
      : config(c),
        dir(std::move(d)),
        mill(c.mill),
        turning(turning_schedule(c)),
        liners(load_liners(c)),
        wall(make_wall(c, mill, liners)),
        flow(grid_around(*wall, c.fluid.cell_size), *wall, fluid_properties(c), flow_options(c)),
        parts(mill, liners, c.fluid.frame == "mill"),
        wall_torque(flow, *wall, parts),
        averager(c.mill.radius, c.average.cell_size) {}
};

void write_checkpoint(const FluidRunState& r, double wall_now) {
  fs::create_directories(r.dir / "checkpoint");
  write_stream_atomic((r.dir / "checkpoint" / "state.bin").string(), [&](std::ostream& out) {
    write_value(out, fluid_checkpoint_magic);
    write_value(out, case_hash(r.config));
    r.flow.save(out);
    r.averager.save(out);
    for (double v :
         {r.initial_slurry_volume, r.max_step_volume_error, r.dt_min, r.dt_max, wall_now})
      write_value(out, v);
    for (std::uint64_t v : {r.steps, r.pressure_iterations}) write_value(out, v);
    for (std::uint64_t v : r.limit_steps) write_value(out, v);
    write_frames(out, r.fluid_frames);
    write_frames(out, r.mill_frames);
  });
}

void load_checkpoint(FluidRunState& r) {
  const fs::path path = r.dir / "checkpoint" / "state.bin";
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error(path.string() + ": no checkpoint to resume from");
  if (read_value<std::uint64_t>(in) != fluid_checkpoint_magic)
    throw std::runtime_error(path.string() + ": not a millsim fluid checkpoint");
  if (read_value<std::uint64_t>(in) != case_hash(r.config))
    throw std::runtime_error(path.string() + ": the checkpoint belongs to another case than " +
                             (r.dir / "case.toml").string());
  r.flow.load(in);
  r.averager.load(in);
  r.initial_slurry_volume = read_value<double>(in);
  r.max_step_volume_error = read_value<double>(in);
  r.dt_min = read_value<double>(in);
  r.dt_max = read_value<double>(in);
  r.wall_time_before = read_value<double>(in);
  r.steps = read_value<std::uint64_t>(in);
  r.pressure_iterations = read_value<std::uint64_t>(in);
  for (std::uint64_t& v : r.limit_steps) v = read_value<std::uint64_t>(in);
  read_frames(in, r.fluid_frames);
  read_frames(in, r.mill_frames);
  if (!in) throw std::runtime_error(path.string() + ": checkpoint is truncated");
}

// The volume the fluid may fill: the analytic mill's less the steel of closed liners; null
// (nullopt) with an open liner, whose steel the mesh alone does not bound.
std::optional<double> fluid_mill_volume(const FluidRunState& r) {
  double volume = mill_volume(r.config);
  for (const Liner& l : r.liners) {
    if (l.mesh().boundary_edge_count() > 0) return std::nullopt;
    volume -= enclosed_volume(l.mesh());
  }
  return volume;
}

void write_summary(const FluidRunState& r, double wall_time) {
  const Case& c = r.config;
  const FlowSolver& f = r.flow;
  const double total_wall = r.wall_time_before + wall_time;
  const double volume_error =
      r.initial_slurry_volume > 0.0
          ? std::abs(f.slurry_volume() - r.initial_slurry_volume) / r.initial_slurry_volume
          : 0.0;
  const std::optional<double> torque = r.averager.drive_torque();
  const bool averaged = r.averager.sampled_time() > 0.0;
  const Vec3 com = r.averager.slurry_centre_of_mass();
  nlohmann::json j;
  j["status"] = r.status;
  if (!r.error.empty()) j["error"] = r.error;
  j["model"] = c.model;
  j["title"] = c.title;
  j["particles"] = nullptr;
  j["fluid_cells"] = f.open_cells();
  j["fluid_grid"] = {f.grid().nx, f.grid().ny, f.grid().nz};
  j["fluid_cell_size_m"] = f.grid().h;
  j["fluid_open_volume_m3"] = f.open_volume();
  const std::optional<double> volume = fluid_mill_volume(r);
  j["geometry_volume_error_rel"] =
      volume ? nlohmann::json((f.open_volume() - *volume) / *volume) : nlohmann::json(nullptr);
  j["simulated_time_s"] = f.time();
  j["average_window_s"] = {c.average.start, f.time()};
  j["wall_time_s"] = total_wall;
  j["threads"] = omp_get_max_threads();
  j["dem_dt_s"] = nullptr;
  j["fluid_dt_s"] = r.steps > 0 ? nlohmann::json(f.time() / static_cast<double>(r.steps))
                                : nlohmann::json(nullptr);
  j["fluid_dt_range_s"] = {r.dt_min, r.dt_max};
  j["fluid_step_limits"] = nlohmann::json::object();
  for (std::size_t k = 0; k < r.limit_steps.size(); ++k)
    if (r.limit_steps[k] > 0)
      j["fluid_step_limits"][k == event_limit ? "event" : step_limit_names[k]] = r.limit_steps[k];
  j["dem_steps"] = nullptr;
  j["fluid_steps"] = r.steps;
  j["particle_steps_per_s"] = nullptr;
  j["fluid_cell_steps_per_s"] =
      wall_time > 0 ? r.steps_this_segment * static_cast<double>(f.open_cells()) / wall_time : 0.0;
  j["pressure_iterations_per_step"] =
      r.steps > 0 ? static_cast<double>(r.pressure_iterations) / r.steps : 0.0;
  j["mill_diameter_m"] = 2.0 * c.mill.radius;
  j["mill_length_m"] = c.mill.length;
  j["mill_speed_rad_s"] = c.mill.angular_velocity;
  j["critical_speed_fraction"] = c.mill.critical_speed_fraction;
  j["mill_loading"] = nullptr;
  j["slurry_fill_fraction"] = c.slurry.fill_fraction;
  j["turbulence"] = c.fluid.turbulence;
  j["fluid_frame"] = c.fluid.frame;
  j["lifters"] = c.mill.lifter_count;
  j["liners"] = nlohmann::json::array();
  for (const Liner& l : r.liners) {
    const bool closed = l.mesh().boundary_edge_count() == 0;
    j["liners"].push_back({{"part", l.part()},
                           {"facets", l.mesh().facet_count()},
                           {"steel_volume_m3", closed ? nlohmann::json(enclosed_volume(l.mesh()))
                                                      : nlohmann::json(nullptr)}});
  }
  j["torque_Nm"] = optional_json(torque);
  j["power_W"] =
      torque ? nlohmann::json(*torque * c.mill.angular_velocity) : nlohmann::json(nullptr);
  j["shoulder_angle_deg"] = nullptr;
  j["toe_angle_deg"] = nullptr;
  j["centre_of_circulation_m"] = nullptr;
  j["charge_centre_of_mass_m"] = nullptr;
  j["slurry_centre_of_mass_m"] =
      averaged ? nlohmann::json({com.x, com.y}) : nlohmann::json(nullptr);
  j["slurry_mass_error_rel"] = volume_error;
  j["slurry_mass_error_rel_max_step"] = r.max_step_volume_error;
  j["lost_particles"] = nullptr;
  j["state_digest"] = fluid_digest(f);
  nlohmann::json timing = nlohmann::json::object();
  for (const auto& [name, seconds] : f.timers().entries()) timing[name] = seconds;
  j["timing_s"] = timing;
  j["definitions"] = {
      {"torque_Nm",
       "time-averaged torque the drive supplies to the fluid about +z, from the fluid's "
       "angular-momentum balance (docs/fluid.md)"},
      {"power_W", "torque_Nm times mill_speed_rad_s"},
      {"slurry_mass_error_rel", "|V_slurry(t) - V_slurry(0)| / V_slurry(0)"},
      {"fluid_cells", "open cells (cells with part of their volume inside the mill)"},
      {"geometry_volume_error_rel",
       "(open volume of the cut cells - mill volume) / mill volume; the mill volume less the "
       "lifters' and closed liners' steel; null with an open liner"},
      {"liners",
       "[[mill.liner]] meshes in the fluid's walls: part, facets, and the steel volume of a "
       "closed mesh (null for an open one)"},
      {"fluid_frame",
       "frame the fluid was solved in: lab, or mill (turning with the mill; every output is "
       "turned back to the lab, docs/fluid.md)"},
      {"fluid_step_limits",
       "steps per limit that set the step: courant (face velocity), vof_cell_courant, viscous "
       "and turbulence (explicit diffusion), capillary, max_step, event (an output or phase "
       "time)"}};
  add_fluid_part_torque(j, r.parts, r.averager.mean_wall_torque(), c.mill.angular_velocity);
  write_text_atomic((r.dir / "summary.json").string(), j.dump(2) + "\n");
}

void write_result_files(const FluidRunState& r, double wall_time) {
  const Vec3 through = r.averager.slurry_centre_of_mass();
  write_text_atomic((r.dir / "fields" / "transverse.csv").string(),
                    transverse_csv(nullptr, &r.averager));
  write_text_atomic((r.dir / "profiles" / "tangential_velocity.csv").string(),
                    fluid_tangential_velocity_csv(fluid_tangential_profile(r.averager, through)));
  write_text_atomic((r.dir / "profiles" / "free_surface.csv").string(),
                    free_surface_csv(averaged_free_surface(r.averager)));
  write_summary(r, wall_time);
}

void write_frame(FluidRunState& r) {
  if (!r.config.output.vtk) return;
  r.turning.turn(r.mill, r.flow.time());  // the bars drawn where the fluid frame has them
  const FlowSolver& f = r.flow;
  const std::uint64_t k = r.fluid_frames.size();
  char name[64];
  std::snprintf(name, sizeof name, f.rotating_frame() ? "fluid_%06llu.vts" : "fluid_%06llu.vti",
                static_cast<unsigned long long>(k));
  write_fluid_image((r.dir / "vtk" / name).string(), f, nullptr);
  r.fluid_frames.emplace_back(f.time(), name);
  std::snprintf(name, sizeof name, "mill_%06llu.vtp", static_cast<unsigned long long>(k));
  // The liners drawn where the mill's turn has them.
  write_surface_vtp((r.dir / "vtk" / name).string(), mill_surface_mesh(r.mill, r.liners));
  r.mill_frames.emplace_back(f.time(), name);
  write_pvd((r.dir / "vtk" / "fluid.pvd").string(), r.fluid_frames);
  write_pvd((r.dir / "vtk" / "mill.pvd").string(), r.mill_frames);
}

// The next time at which something must happen exactly (a step ends there).
double next_event(const Case& c, double t) {
  const double eps = 1e-12 * std::max(1.0, c.time.end);
  double next = c.time.end;
  for (double event : {c.time.settle, c.average.start})
    if (event > t + eps) next = std::min(next, event);
  for (double every : {c.output.every, c.output.checkpoint_every}) {
    if (every <= 0.0) continue;
    const double k = std::floor((t + eps) / every) + 1.0;
    next = std::min(next, k * every);
  }
  return next;
}

bool reached(double t, double event, double end) {
  return event > 0.0 && std::abs(t - event) <= 1e-12 * std::max(1.0, end);
}

bool on_multiple(double t, double every, double end) {
  if (every <= 0.0) return false;
  const double k = std::round(t / every);
  return k > 0.0 && reached(t, k * every, end);
}

// The pure-VOF model in the shared time loop (app/time_loop.hpp): a step is one adaptive fluid
// step, cut short to end on the next output or phase time.
class FluidLoop final : public TimeLoopModel {
 public:
  explicit FluidLoop(FluidRunState& r) : r_(r) {}

  void start_segment() override {
    if (r_.steps > 0) return;
    r_.initial_slurry_volume = r_.flow.slurry_volume();
    if (r_.config.average.start <= 0.0) r_.averager.start_torque(r_.flow);
    write_frame(r_);
  }
  bool finished() const override { return !(r_.flow.time() < end() * (1.0 - 1e-12)); }
  double time() const override { return r_.flow.time(); }
  void step() override {
    const Case& c = r_.config;
    FlowSolver& f = r_.flow;
    const double t0 = f.time();
    const double omega = r_.turning.turn(r_.mill, t0);
    if (f.rotating_frame()) f.set_frame_rate(omega);
    const double stable = f.stable_step(), to_event = next_event(c, t0) - t0;
    const double dt = std::min(stable, to_event);
    ++r_.limit_steps[to_event < stable ? event_limit : static_cast<std::size_t>(f.step_limit())];
    if (!(dt > 0.0) || !std::isfinite(dt))
      throw std::runtime_error("the fluid step collapsed (dt = " + std::to_string(dt) +
                               " s at t = " + std::to_string(t0) + " s)");
    // Only the step changes the slurry fraction: the volume after the last step is this one's
    // volume before (the same sum of the same values).
    const double volume_before = slurry_volume_ ? *slurry_volume_ : f.slurry_volume();
    const FlowStepInfo info = f.step(dt);
    const double volume_after = f.slurry_volume();
    slurry_volume_ = volume_after;
    if (!std::isfinite(volume_after) || !std::isfinite(f.max_speed()))
      throw std::runtime_error("the fluid state is not finite at t = " + std::to_string(f.time()) +
                               " s");
    r_.max_step_volume_error =
        std::max(r_.max_step_volume_error,
                 std::abs(volume_after - volume_before) / r_.initial_slurry_volume);
    ++r_.steps;
    ++r_.steps_this_segment;
    r_.pressure_iterations += info.pressure_iterations;
    r_.dt_min = r_.steps == 1 ? dt : std::min(r_.dt_min, dt);
    r_.dt_max = std::max(r_.dt_max, dt);
    last_dt_ = dt;
    const double t = f.time();
    if (t0 >= c.average.start * (1.0 - 1e-12)) {
      r_.averager.sample(f, dt);
      r_.averager.add_torque(f, dt);
      r_.averager.add_wall_torque(r_.wall_torque.torque(f).by_part(), dt);
    }
    if (reached(t, c.average.start, end())) r_.averager.start_torque(f);
    if (on_multiple(t, c.output.every, end())) write_frame(r_);
  }
  bool checkpoint_due() const override {
    const double t = r_.flow.time();
    return on_multiple(t, r_.config.output.checkpoint_every, end()) && t < end() * (1.0 - 1e-12);
  }
  bool can_stop() const override { return true; }
  bool stop_time_reached(double stop_at) const override {
    const double t = r_.flow.time();
    return t >= stop_at * (1.0 - 1e-12) && t < end() * (1.0 - 1e-12);
  }
  Progress progress(double w) const override {
    const FlowSolver& f = r_.flow;
    const double t = f.time();
    const double rate = (t - 0.0) > 0.0 ? r_.steps_this_segment / std::max(w, 1e-9) : 0.0;
    const double eta = (end() - t) / std::max(last_dt_, 1e-12) / std::max(rate, 1e-9);
    char rates[96];
    std::snprintf(rates, sizeof rates, "dt %.2e s (%s)  %.2f M cell-steps/s", last_dt_,
                  f.step_limit_name(), rate * f.open_cells() / 1e6);
    return {end(), t / end(), eta, rates};
  }
  bool is_run_failure(const std::exception& e) const override {
    return dynamic_cast<const std::runtime_error*>(&e) != nullptr;
  }
  void save_checkpoint(double total_wall) override { write_checkpoint(r_, total_wall); }
  void write_results(const std::string& status, const std::string& error,
                     double segment_wall) override {
    r_.status = status;
    r_.error = error;
    write_result_files(r_, segment_wall);
  }
  double wall_time_before() const override { return r_.wall_time_before; }
  fs::path dir() const override { return r_.dir; }
  double progress_every() const override { return r_.config.output.progress_every; }
  bool plots() const override { return r_.config.output.plots; }

 private:
  double end() const { return r_.config.time.end; }

  FluidRunState& r_;
  double last_dt_ = 0.0;                 // of the last step, for the progress line
  std::optional<double> slurry_volume_;  // after the last step of this segment
};

int advance(FluidRunState& r, std::optional<double> stop_at, bool quiet) {
  FluidLoop loop(r);
  return run_time_loop(loop, stop_at, quiet);
}

}  // namespace

int run_fluid_case(const Case& c, const fs::path& dir, const RunOptions& o) {
  if (case_uses_hypre(c)) ensure_mpi_initialized();
  for (const char* sub : {"fields", "profiles", "vtk", "plots", "checkpoint"})
    fs::create_directories(dir / sub);
  write_text_atomic((dir / "case.toml").string(), c.resolved_toml);
  auto state = std::make_unique<FluidRunState>(c, dir);
  // With an open liner the cut cells' open volume stands for the mill volume.
  const double target =
      c.slurry.fill_fraction * fluid_mill_volume(*state).value_or(state->flow.open_volume());
  const double level = state->flow.fill_volume(target);
  write_summary(*state, 0.0);
  if (!o.quiet)
    std::fprintf(stderr,
                 "millsim: %s, %zu fluid cells of %.3g mm (%d x %d x %d grid), slurry %.4g m3 "
                 "with its surface at y = %.4g m, %s, %d threads\n",
                 o.case_path.c_str(), state->flow.open_cells(), 1e3 * state->flow.grid().h,
                 state->flow.grid().nx, state->flow.grid().ny, state->flow.grid().nz,
                 state->flow.slurry_volume(), level, c.fluid.turbulence.c_str(),
                 omp_get_max_threads());
  return advance(*state, o.stop_at, o.quiet);
}

int resume_fluid_case(const Case& c, const fs::path& dir, std::optional<double> stop_at,
                      bool quiet) {
  if (case_uses_hypre(c)) ensure_mpi_initialized();
  auto state = std::make_unique<FluidRunState>(c, dir);
  try {
    load_checkpoint(*state);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "millsim: error: %s\n", e.what());
    return 2;
  }
  if (state->flow.time() >= c.time.end * (1.0 - 1e-12)) {
    std::fprintf(stderr, "millsim: error: %s is already complete (t = %.6g s)\n",
                 dir.string().c_str(), state->flow.time());
    return 2;
  }
  if (!quiet)
    std::fprintf(stderr, "millsim: resuming %s at t = %.6g s\n", dir.string().c_str(),
                 state->flow.time());
  return advance(*state, stop_at, quiet);
}

}  // namespace millsim
