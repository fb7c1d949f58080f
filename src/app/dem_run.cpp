#include "app/dem_run.hpp"

#include <omp.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>

#include "analysis/charge_statistics.hpp"
#include "app/coupled_run.hpp"
#include "app/fluid_run.hpp"
#include "app/run_support.hpp"
#include "app/time_loop.hpp"
#include "core/binary_io.hpp"
#include "core/case.hpp"
#include "dem/dem_solver.hpp"
#include "dem/insertion.hpp"
#include "io/output_files.hpp"
#include "io/vtk_writer.hpp"
#include "io/wear_output.hpp"

namespace fs = std::filesystem;

namespace millsim {

namespace {

// "MILLCKP4": the format since the fluid's torque by wall part (2026-12-22); "MILLCKP3" (the
// wear sums, 2026-12-22), "MILLCKP2" (the liners' torques, 2026-12-18) and "MILLCKP1" (every
// earlier layout) cannot be read by this version.
constexpr std::uint64_t checkpoint_magic = 0x34504b434c4c494dull;
constexpr std::uint64_t older_checkpoint_magics[] = {0x31504b434c4c494dull, 0x32504b434c4c494dull,
                                                     0x33504b434c4c494dull};

// When things happen, in DEM step counts (exact and identical after a restart).
struct Schedule {
  double dt;
  std::uint64_t settle_step, average_step, end_step, sample_every, frame_every, checkpoint_every;

  explicit Schedule(const Case& c) : dt(c.time.dem_step) {
    auto steps = [&](double t) { return static_cast<std::uint64_t>(std::llround(t / dt)); };
    auto every = [&](double t) { return std::max<std::uint64_t>(1, steps(t)); };
    settle_step = steps(c.time.settle);
    average_step = steps(c.average.start);
    end_step = steps(c.time.end);
    sample_every = every(c.average.interval);
    frame_every = every(c.output.every);
    checkpoint_every = c.output.checkpoint_every > 0.0 ? every(c.output.checkpoint_every) : 0;
    // The coupled models stop and checkpoint only between coupling intervals.
    if (model_is_coupled(c.model)) {
      interval = static_cast<std::uint64_t>(c.time.coupling_interval);
      checkpoint_every = (checkpoint_every + interval - 1) / interval * interval;
    }
  }
  std::uint64_t interval = 1;
  bool between_intervals(std::uint64_t step) const { return step % interval == 0; }
  bool averaging(std::uint64_t step) const { return step > average_step; }
  bool sample(std::uint64_t step) const {
    return step >= average_step && (step - average_step) % sample_every == 0;
  }
  bool frame(std::uint64_t step) const { return step % frame_every == 0; }
  bool checkpoint(std::uint64_t step) const {
    return checkpoint_every > 0 && step % checkpoint_every == 0 && step < end_step;
  }
};

// Digest of the particle state (positions, velocities, spins, ids): equal digests mean a
// bit-identical charge, which is what restart and determinism checks compare.
std::string state_digest(const Particles& p) {
  std::uint64_t h = fnv1a(nullptr, 0);
  for (const Vec3Array* a : {&p.position, &p.velocity, &p.angular_velocity})
    for (const std::vector<double>* c : {&a->x, &a->y, &a->z})
      h = fnv1a(c->data(), c->size() * sizeof(double), h);
  h = fnv1a(p.id.data(), p.id.size() * sizeof(std::int64_t), h);
  return hex_digest(h);
}

// Everything a run holds, so that a checkpoint can write it and a restart read it.
struct RunState {
  Case config;
  fs::path dir;
  Schedule schedule;
  DemSolver solver;
  ChargeAverager averager;
  std::optional<double> mill_loading;
  std::optional<double> settled_bulk_fraction;
  double wall_time_before = 0.0;  // wall seconds of earlier segments (before a restart)
  std::uint64_t steps_this_segment = 0;
  FrameList particle_frames, mill_frames;
  std::unique_ptr<CoupledFluid> fluid;  // the coupled models only
  std::string status = "running";
  std::string error;

  RunState(Case c, fs::path d, DemSolver s)
      : config(std::move(c)),
        dir(std::move(d)),
        schedule(config),
        solver(std::move(s)),
        averager(config.mill.radius, config.mill.length, config.average.cell_size,
                 config.particles.diameter) {}
};

// The case's solver; `liners` are its [[mill.liner]] meshes, as load_liners placed them.
DemSolver make_solver(const Case& c, Particles particles, std::vector<Liner> liners) {
  DemSettings s;
  s.time_step = c.time.dem_step;
  s.gravity = {0.0, -standard_gravity, 0.0};
  s.particle_law = particle_contact_law(c.particles.youngs_modulus, c.particles.poisson_ratio,
                                        c.contact.restitution, c.contact.friction_particle,
                                        c.contact.rolling_friction);
  s.wall_law = wall_contact_law(c.particles.youngs_modulus, c.particles.poisson_ratio,
                                c.mill.youngs_modulus, c.mill.poisson_ratio, c.contact.restitution,
                                c.contact.friction_wall, c.contact.rolling_friction);
  s.skin = c.neighbour.skin * c.particles.diameter;
  s.sort_every = c.neighbour.sort_every;
  s.max_overlap_fraction = c.contact.max_overlap_fraction;
  DemSolver solver(s, std::move(particles), Mill(c.mill));
  solver.set_liners(std::move(liners));
  if (c.wear.enabled) solver.enable_wear(c.wear);
  const TurningSchedule turning = turning_schedule(c);
  solver.set_mill_schedule(turning.start, turning.angular_velocity);
  return solver;
}

void write_checkpoint(const RunState& r, double wall_now) {
  fs::create_directories(r.dir / "checkpoint");
  write_stream_atomic((r.dir / "checkpoint" / "state.bin").string(), [&](std::ostream& out) {
    write_value(out, checkpoint_magic);
    write_value(out, case_hash(r.config));
    r.solver.save(out);
    r.averager.save(out);
    write_value(out, r.mill_loading.has_value());
    write_value(out, r.mill_loading.value_or(0.0));
    write_value(out, r.settled_bulk_fraction.value_or(0.0));
    write_value(out, wall_now);
    write_frames(out, r.particle_frames);
    write_frames(out, r.mill_frames);
    if (r.fluid) r.fluid->save(out);
  });
}

void load_checkpoint(RunState& r) {
  const fs::path path = r.dir / "checkpoint" / "state.bin";
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error(path.string() + ": no checkpoint to resume from");
  const auto magic = read_value<std::uint64_t>(in);
  for (int format = 1; format <= 3; ++format)
    if (magic == older_checkpoint_magics[format - 1])
      throw std::runtime_error(path.string() + ": written by an older millsim (checkpoint format " +
                               std::to_string(format) +
                               "; this version reads format 4): run the case again from the start");
  if (magic != checkpoint_magic)
    throw std::runtime_error(path.string() + ": not a millsim checkpoint");
  if (read_value<std::uint64_t>(in) != case_hash(r.config))
    throw std::runtime_error(path.string() + ": the checkpoint belongs to another case than " +
                             (r.dir / "case.toml").string());
  r.solver.load(in);
  r.averager.load(in);
  const bool has_loading = read_value<bool>(in);
  const double loading = read_value<double>(in);
  const double bulk = read_value<double>(in);
  if (has_loading) {
    r.mill_loading = loading;
    r.settled_bulk_fraction = bulk;
  }
  r.wall_time_before = read_value<double>(in);
  read_frames(in, r.particle_frames);
  read_frames(in, r.mill_frames);
  if (r.fluid) r.fluid->load(in);
  if (!in) throw std::runtime_error(path.string() + ": checkpoint is truncated");
}

void write_summary(const RunState& r, const ChargeSummary& s, double wall_time) {
  const Case& c = r.config;
  const double average_t0 = r.schedule.average_step * r.schedule.dt;
  const std::uint64_t steps = r.solver.step_count();
  const double total_wall = r.wall_time_before + wall_time;
  nlohmann::json j;
  j["status"] = r.status;
  if (!r.error.empty()) j["error"] = r.error;
  j["model"] = c.model;
  j["title"] = c.title;
  j["particles"] = r.solver.particles().size();
  j["fluid_cells"] = nullptr;
  j["simulated_time_s"] = r.solver.time();
  j["average_window_s"] = {average_t0, r.solver.time()};
  j["average_samples"] = r.averager.samples();
  j["wall_time_s"] = total_wall;
  j["threads"] = omp_get_max_threads();
  j["dem_dt_s"] = c.time.dem_step;
  j["rayleigh_time_s"] = c.time.rayleigh_time;
  j["fluid_dt_s"] = nullptr;
  j["dem_steps"] = steps;
  j["fluid_steps"] = nullptr;
  j["particle_steps_per_s"] =
      wall_time > 0
          ? r.steps_this_segment * static_cast<double>(r.solver.particles().size()) / wall_time
          : 0.0;
  j["fluid_cell_steps_per_s"] = nullptr;
  j["mill_diameter_m"] = 2.0 * c.mill.radius;
  j["mill_length_m"] = c.mill.length;
  j["particle_diameter_m"] = c.particles.diameter;
  j["mill_speed_rad_s"] = c.mill.angular_velocity;
  j["critical_speed_fraction"] = c.mill.critical_speed_fraction;
  j["mill_loading"] = optional_json(r.mill_loading);
  j["settled_bulk_solid_fraction"] = optional_json(r.settled_bulk_fraction);
  const bool averaged = r.averager.samples() > 0;
  j["torque_Nm"] = averaged ? nlohmann::json(s.drive_torque) : nlohmann::json(nullptr);
  j["power_W"] = averaged ? nlohmann::json(s.power) : nlohmann::json(nullptr);
  j["torque_by_part_Nm"] = {{"shell", -s.torque_by_part.shell},
                            {"end_plates", -s.torque_by_part.ends},
                            {"lifters", -s.torque_by_part.lifters}};
  // Each liner by its part name (apart: a liner may be called "lifters").
  nlohmann::json liner_torque = nlohmann::json::object(), liner_power = nlohmann::json::object();
  const std::vector<Liner>& liners = r.solver.liners();
  for (std::size_t k = 0; k < liners.size(); ++k) {
    liner_torque[liners[k].part()] = -s.torque_by_part.liners[k];
    liner_power[liners[k].part()] = -s.torque_by_part.liners[k] * c.mill.angular_velocity;
  }
  j["torque_by_liner_Nm"] = liner_torque;
  j["power_by_liner_W"] = liner_power;
  const WearMap& wear = r.solver.wear();
  j["wear"] = wear.enabled() ? wear_summary(wear, std::max(r.solver.time() - average_t0, 0.0))
                             : nlohmann::json(nullptr);
  j["bulk_solid_fraction"] = optional_json(s.bulk_solid_fraction);
  j["shoulder_angle_deg"] = optional_json(s.shoulder_angle_deg);
  j["toe_angle_deg"] = optional_json(s.toe_angle_deg);
  j["centre_of_circulation_m"] =
      s.centre_of_circulation
          ? nlohmann::json({s.centre_of_circulation->x, s.centre_of_circulation->y})
          : nlohmann::json(nullptr);
  j["charge_centre_of_mass_m"] =
      averaged ? nlohmann::json({s.centre_of_mass.x, s.centre_of_mass.y}) : nlohmann::json(nullptr);
  j["slurry_mass_error_rel"] = nullptr;
  j["lost_particles"] = 0;
  j["neighbour_list_builds"] = r.solver.neighbours().builds;
  const double count = std::max<double>(1.0, static_cast<double>(r.solver.particles().size()));
  j["neighbour_pairs_per_particle"] = r.solver.neighbours().pair_count() / count;
  j["contacts_per_particle"] = r.solver.touching_pairs() / count;
  j["state_digest"] = state_digest(r.solver.particles());
  nlohmann::json timing = nlohmann::json::object();
  for (const auto& [name, seconds] : r.solver.timers().entries()) timing[name] = seconds;
  j["timing_s"] = timing;
  j["definitions"] = {
      {"torque_Nm",
       "time-averaged torque the drive supplies: minus the torque of the charge "
       "on the mill (shell, end plates, lifters, liners) about +z"},
      {"torque_by_liner_Nm",
       "the share of torque_Nm of each [[mill.liner]], by its part name (power_by_liner_W: "
       "times mill_speed_rad_s)"},
      {"power_W", "torque_Nm times mill_speed_rad_s"},
      {"angles", "degrees at the mill axis from the downward vertical, positive towards +x"},
      {"mill_loading",
       "particle volume / (settled bulk solid fraction x mill volume), at "
       "time.settle"}};
  if (r.fluid) r.fluid->add_summary(j, wall_time);
  write_text_atomic((r.dir / "summary.json").string(), j.dump(2) + "\n");
}

void write_result_files(const RunState& r, double wall_time) {
  const ChargeSummary s = summarise(r.averager, r.config.mill.angular_velocity);
  const FluidAverager* fluid = r.fluid ? &r.fluid->averager : nullptr;
  write_text_atomic((r.dir / "fields" / "transverse.csv").string(),
                    transverse_csv(&r.averager, fluid));
  write_text_atomic(
      (r.dir / "profiles" / "tangential_velocity.csv").string(),
      fluid ? coupled_tangential_velocity_csv(s, fluid_tangential_profile(*fluid, s.centre_of_mass))
            : tangential_velocity_csv(s));
  if (r.fluid) r.fluid->write_results(r.dir);
  write_text_atomic((r.dir / "profiles" / "shell_solid_fraction.csv").string(),
                    shell_solid_fraction_csv(r.averager));
  const double window = r.solver.time() - r.schedule.average_step * r.schedule.dt;
  write_text_atomic((r.dir / "spectra" / "collision_energy.csv").string(),
                    collision_energy_csv(r.solver.collision_spectrum(), std::max(window, 0.0)));
  if (r.solver.wear().enabled())
    write_wear_files(r.dir, r.solver.wear(), r.solver.liners(), std::max(window, 0.0));
  write_summary(r, s, wall_time);
}

void write_frame(RunState& r) {
  if (!r.config.output.vtk) return;
  const std::uint64_t k = r.particle_frames.size();
  char name[64];
  std::snprintf(name, sizeof name, "particles_%06llu.vtp", static_cast<unsigned long long>(k));
  write_particles_vtp((r.dir / "vtk" / name).string(), r.solver.particles());
  r.particle_frames.emplace_back(r.solver.time(), name);
  std::snprintf(name, sizeof name, "mill_%06llu.vtp", static_cast<unsigned long long>(k));
  write_surface_vtp((r.dir / "vtk" / name).string(),
                    mill_surface_mesh(*r.solver.mill(), r.solver.liners()));
  r.mill_frames.emplace_back(r.solver.time(), name);
  write_pvd((r.dir / "vtk" / "particles.pvd").string(), r.particle_frames);
  write_pvd((r.dir / "vtk" / "mill.pvd").string(), r.mill_frames);
  if (r.fluid) r.fluid->write_frame(r.dir);
}

// What the driver does around each DEM step (analysis and output); the coupled solver calls it
// from inside its interval, the pure-DEM loop around each step.
class StepObserver final : public CoupledSolver::Observer {
 public:
  explicit StepObserver(RunState& r)
      : r_(r),
        stage_analysis_(r.solver.timers().stage("analysis")),
        stage_output_(r.solver.timers().stage("output")) {}

  void before_dem_step(DemSolver& dem) override {
    dem.set_impact_recording(r_.schedule.averaging(dem.step_count() + 1));
  }

  void after_dem_step(DemSolver& dem) override {
    const Schedule& sched = r_.schedule;
    ++r_.steps_this_segment;
    const std::uint64_t step = dem.step_count();
    StageTimers& timers = r_.solver.timers();
    {
      ScopedStage timing(timers, stage_analysis_);
      if (sched.averaging(step)) r_.averager.add_torque(dem.wall_torque(), sched.dt);
      if (sched.sample(step)) r_.averager.sample(dem.particles());
      if (step == std::max<std::uint64_t>(sched.settle_step, 1)) settled_loading(dem.particles());
    }
    {
      ScopedStage timing(timers, stage_output_);
      if (sched.frame(step)) write_frame(r_);
    }
  }

  void after_fluid_step(const CoupledSolver& coupled, double dt) override {
    ScopedStage timing(r_.solver.timers(), stage_analysis_);
    r_.fluid->after_fluid_step(dt, r_.schedule.averaging(coupled.dem().step_count()));
  }

 private:
  // Mill loading from the settled bed: particle volume / (bulk fraction x mill volume).
  void settled_loading(const Particles& particles) {
    const Case& c = r_.config;
    ChargeAverager snapshot(c.mill.radius, c.mill.length, c.average.cell_size,
                            c.particles.diameter);
    snapshot.sample(particles);
    r_.settled_bulk_fraction = bulk_solid_fraction(snapshot);
    if (r_.settled_bulk_fraction) {
      const double d = c.particles.diameter;
      const double particle_volume = particles.size() * M_PI * d * d * d / 6.0;
      const double mill_volume = M_PI * c.mill.radius * c.mill.radius * c.mill.length;
      r_.mill_loading = particle_volume / (*r_.settled_bulk_fraction * mill_volume);
    }
  }

  RunState& r_;
  int stage_analysis_, stage_output_;
};

// The DEM and the coupled models in the shared time loop (app/time_loop.hpp): a step is one DEM
// step, or one coupling interval of the coupled models; what falls due is asked of the
// schedule in DEM step counts.
class DemLoop final : public TimeLoopModel {
 public:
  explicit DemLoop(RunState& r)
      : r_(r), observer_(r), stage_output_(r.solver.timers().stage("output")) {}

  void start_segment() override {
    if (r_.solver.step_count() == 0) write_frame(r_);
  }
  bool finished() const override { return r_.solver.step_count() >= r_.schedule.end_step; }
  double time() const override { return r_.solver.time(); }
  void step() override {
    if (r_.fluid) {
      r_.fluid->solver.step(observer_, r_.schedule.end_step);
    } else {
      observer_.before_dem_step(r_.solver);
      r_.solver.step();
      observer_.after_dem_step(r_.solver);
    }
  }
  bool checkpoint_due() const override { return r_.schedule.checkpoint(r_.solver.step_count()); }
  bool can_stop() const override { return r_.schedule.between_intervals(r_.solver.step_count()); }
  // A requested stop (tests, batch queues) behaves like SIGTERM at the first interval's end
  // from that time on.
  bool stop_time_reached(double stop_at) const override {
    const Schedule& sched = r_.schedule;
    std::uint64_t stop_step = static_cast<std::uint64_t>(std::llround(stop_at / sched.dt));
    stop_step = (stop_step + sched.interval - 1) / sched.interval * sched.interval;
    const std::uint64_t step = r_.solver.step_count();
    return step == stop_step && step < sched.end_step;
  }
  Progress progress(double w) const override {
    const Schedule& sched = r_.schedule;
    const std::uint64_t step = r_.solver.step_count();
    const double rate = r_.steps_this_segment / std::max(w, 1e-9);
    char rates[64];
    std::snprintf(rates, sizeof rates, "%.2f M particle-steps/s",
                  rate * r_.solver.particle_count() / 1e6);
    return {sched.end_step * sched.dt, static_cast<double>(step) / sched.end_step,
            (sched.end_step - step) / std::max(rate, 1e-9), rates};
  }
  bool is_run_failure(const std::exception& e) const override {
    return dynamic_cast<const SimulationError*>(&e) != nullptr;
  }
  void save_checkpoint(double total_wall) override {
    ScopedStage timing(r_.solver.timers(), stage_output_);
    write_checkpoint(r_, total_wall);
  }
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
  RunState& r_;
  StepObserver observer_;
  int stage_output_;
};

int advance(RunState& r, std::optional<double> stop_at, bool quiet) {
  DemLoop loop(r);
  return run_time_loop(loop, stop_at, quiet);
}

void set_threads(int threads) {
  if (threads > 0) omp_set_num_threads(threads);
}

}  // namespace

Case validate_case(const std::string& case_path, const std::vector<std::string>& overrides,
                   Particles* charge, std::vector<Liner>* liners) {
  Case c = load_case(case_path, overrides);
  std::vector<Liner> loaded = load_liners(c, case_path);
  if (liners) *liners = std::move(loaded);
  if (!model_has_particles(c.model)) return c;
  try {
    Particles inserted =
        insert_in_cylinder(c.particles.count, c.particles.diameter, c.particles.density,
                           c.particles.fill_radius, c.particles.fill_length, c.particles.seed);
    if (charge) *charge = std::move(inserted);
  } catch (const InsertionError& e) {
    std::string source = case_path;
    for (const auto& o : overrides) source += " --set " + o;
    throw ConfigError(source + ": particles.count = " + std::to_string(c.particles.count) + ": " +
                      e.what());
  }
  return c;
}

int check_case(const std::string& case_path, const std::vector<std::string>& overrides) {
  try {
    std::vector<Liner> liners;
    const Case c = validate_case(case_path, overrides, nullptr, &liners);
    std::string walls;
    for (const Liner& l : liners)
      walls += ", liner " + l.part() + " of " + std::to_string(l.mesh().facet_count()) + " facets";
    if (!model_has_particles(c.model)) {
      std::printf("%s: ok (model %s, fluid cells of %.4g m, %s, %s frame%s)\n", case_path.c_str(),
                  c.model.c_str(), c.fluid.cell_size, c.fluid.turbulence.c_str(),
                  c.fluid.frame.c_str(), walls.c_str());
      return 0;
    }
    std::printf(
        "%s: ok (model %s, %lld particles, dt %.3g s = %.2f Rayleigh times, %.0f steps%s)\n",
        case_path.c_str(), c.model.c_str(), c.particles.count, c.time.dem_step,
        c.time.dem_step / c.time.rayleigh_time, c.time.end / c.time.dem_step, walls.c_str());
    return 0;
  } catch (const ConfigError& e) {
    std::fprintf(stderr, "millsim: error: %s\n", e.what());
    return 2;
  }
}

int run_case(const RunOptions& o) {
  // Everything is validated, the charge's insertion included, before anything is written or
  // removed: bad input leaves an earlier run in --out untouched, with or without --force.
  Case c;
  Particles particles;
  std::vector<Liner> liners;
  try {
    c = validate_case(o.case_path, o.overrides, &particles, &liners);
  } catch (const ConfigError& e) {
    std::fprintf(stderr, "millsim: error: %s\n", e.what());
    return 2;
  }
  const fs::path dir(o.out_dir);
  std::error_code ec;
  if (fs::exists(dir, ec) && !fs::is_directory(dir, ec)) {
    std::fprintf(stderr, "millsim: error: --out %s exists and is not a directory\n",
                 o.out_dir.c_str());
    return 2;
  }
  if (fs::exists(dir, ec) && !fs::is_empty(dir, ec)) {
    if (!o.force) {
      std::fprintf(stderr,
                   "millsim: error: --out %s is not empty: choose another directory or add "
                   "--force to replace its results\n",
                   o.out_dir.c_str());
      return 2;
    }
    for (const char* entry : result_entries) fs::remove_all(dir / entry, ec);
  }
  // MPI (HYPRE's) first: started after OpenMP's threads exist it made them contend (a
  // parallel loop of the fluid ran 16x slower on 2 threads than on 1).
  if (case_uses_hypre(c)) ensure_mpi_initialized();
  set_threads(o.threads);
  keep_freed_heap_with_fluid(c);
  if (!model_has_particles(c.model)) {
    fs::create_directories(dir);
    return run_fluid_case(c, dir, o);
  }
  for (const char* sub : {"fields", "profiles", "spectra", "vtk", "plots", "checkpoint"})
    fs::create_directories(dir / sub);
  write_text_atomic((dir / "case.toml").string(), c.resolved_toml);
  auto state =
      std::make_unique<RunState>(c, dir, make_solver(c, std::move(particles), std::move(liners)));
  if (model_is_coupled(c.model)) state->fluid = std::make_unique<CoupledFluid>(c, state->solver);
  write_summary(*state, summarise(state->averager, c.mill.angular_velocity), 0.0);
  if (!o.quiet)
    std::fprintf(stderr,
                 "millsim: %s, %zu particles, dt = %.3g s (%.2f T_Rayleigh), %llu steps, %d "
                 "threads\n",
                 o.case_path.c_str(), state->solver.particles().size(), c.time.dem_step,
                 c.time.dem_step / c.time.rayleigh_time,
                 static_cast<unsigned long long>(state->schedule.end_step), omp_get_max_threads());
  return advance(*state, o.stop_at, o.quiet);
}

int resume_case(const std::string& out_dir, int threads, std::optional<double> stop_at,
                bool quiet) {
  const fs::path dir(out_dir);
  Case c;
  std::vector<Liner> liners;
  try {
    c = load_case((dir / "case.toml").string());
    liners = load_liners(c, (dir / "case.toml").string());  // the meshes must still read
  } catch (const ConfigError& e) {
    std::fprintf(stderr, "millsim: error: %s\n", e.what());
    return 2;
  }
  if (case_uses_hypre(c)) ensure_mpi_initialized();
  set_threads(threads);
  keep_freed_heap_with_fluid(c);
  if (!model_has_particles(c.model)) return resume_fluid_case(c, dir, stop_at, quiet);
  // The solver is rebuilt around an empty charge; the checkpoint fills in the state.
  auto state = std::make_unique<RunState>(c, dir, make_solver(c, Particles{}, std::move(liners)));
  if (model_is_coupled(c.model)) state->fluid = std::make_unique<CoupledFluid>(c, state->solver);
  try {
    load_checkpoint(*state);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "millsim: error: %s\n", e.what());
    return 2;
  }
  if (state->solver.step_count() >= state->schedule.end_step) {
    std::fprintf(stderr, "millsim: error: %s is already complete (t = %.6g s)\n", out_dir.c_str(),
                 state->solver.time());
    return 2;
  }
  if (!quiet)
    std::fprintf(stderr, "millsim: resuming %s at t = %.6g s\n", out_dir.c_str(),
                 state->solver.time());
  return advance(*state, stop_at, quiet);
}

}  // namespace millsim
