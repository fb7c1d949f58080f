#include "app/coupled_run.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>

#include "app/fluid_run.hpp"
#include "core/binary_io.hpp"
#include "io/output_files.hpp"
#include "io/vtk_writer.hpp"

namespace millsim {

namespace {

CouplingSettings coupling_settings(const Case& c) {
  CouplingSettings s;
  s.kernel.sample_points = c.coupling.sample_points;
  s.kernel.kernel_width = c.coupling.kernel_width;
  s.drag = drag_law_from_name(c.coupling.drag);
  s.min_fluid_fraction = c.coupling.min_fluid_fraction;
  s.fluid_fraction_time = c.coupling.fluid_fraction_time;
  return s;
}

double fluid_step(const Case& c) {
  return c.time.coupling_interval * c.time.dem_step;
}

}  // namespace

CoupledFluid::CoupledFluid(const Case& c, const Particles& particles)
    : config(c),
      two_way(c.model == "two_way"),
      mill(c.mill),
      wall(mill),
      flow(grid_around(wall, c.fluid.cell_size), wall, fluid_properties(c),
           [&] {
             FlowOptions o = flow_options(c);
             o.max_step = std::max(o.max_step, fluid_step(c));
             return o;
           }()),
      coupling(flow, coupling_settings(c), c.particles.diameter),
      averager(c.mill.radius, c.average.cell_size) {
  ensure_mpi_initialized();
  if (particles.size() == 0) return;  // a restart: the checkpoint fills in the state
  // The slurry fills the voids of the charge as inserted, then a pool: its volume is
  // slurry.fill_fraction of the mill volume.
  coupling.start(particles);
  flow.fill_volume(c.slurry.fill_fraction * mill_volume(c));
  initial_slurry_volume = flow.slurry_volume();
}

void CoupledFluid::after_dem_step(DemSolver& dem, std::uint64_t step, bool averaging) {
  const std::uint64_t every = static_cast<std::uint64_t>(config.coupling.deposition_every);
  if (step % every == 0) coupling.deposit(dem.particles());
  if (step % interval() != 0) return;
  const double dt = fluid_step(config);
  const double t0 = dem.time() - dt;
  // The mill turns from time.settle on, as the DEM's does.
  const double omega =
      t0 >= config.time.settle * (1.0 - 1e-12) ? config.mill.angular_velocity : 0.0;
  mill.set_motion(omega * std::max(0.0, t0 - config.time.settle), omega);
  flow.set_time(t0);
  const double before = flow.slurry_volume();
  const FlowStepInfo info = coupling.advance(dem.particles(), dt);
  const double after = flow.slurry_volume();
  if (!std::isfinite(after) || !std::isfinite(flow.max_speed()))
    throw SimulationError("the fluid state is not finite at t = " + std::to_string(flow.time()) +
                          " s");
  flow.set_time(dem.time());
  if (two_way) dem.set_fluid_forces(coupling.forces());
  const ExchangeTotals& x = coupling.last();
  ++fluid_steps;
  ++fluid_steps_this_segment;
  pressure_iterations += static_cast<std::uint64_t>(info.pressure_iterations);
  sub_steps_max = std::max(sub_steps_max, x.sub_steps);
  max_step_volume_error =
      std::max(max_step_volume_error, std::abs(after - before) / initial_slurry_volume);
  clipped_volume_time += x.clipped_volume * dt;
  clipped_volume_max = std::max(clipped_volume_max, x.clipped_volume);
  const double scale = norm(x.drag_on_particles) + norm(x.drag_source_on_fluid);
  if (scale > 0.0)
    momentum_error_max =
        std::max(momentum_error_max, norm(x.drag_on_particles + x.drag_source_on_fluid) / scale);
  if (!averaging) return;
  averager.sample(flow, dt);
  // The torque window opens at the first fluid step in the averaging window. The particles'
  // reaction on the fluid is minus what the fluid does to them.
  if (!averager.torque_started())
    averager.start_torque(flow);
  else
    averager.add_torque(flow, dt, -(x.drag_torque_z + x.pressure_torque_z));
}

void CoupledFluid::write_frame(const std::filesystem::path& dir) {
  if (!config.output.vtk) return;
  char name[64];
  std::snprintf(name, sizeof name, "fluid_%06llu.vti",
                static_cast<unsigned long long>(fluid_frames.size()));
  write_fluid_image((dir / "vtk" / name).string(), flow, &coupling.solid_fraction());
  fluid_frames.emplace_back(flow.time(), name);
  write_pvd((dir / "vtk" / "fluid.pvd").string(), fluid_frames);
}

void CoupledFluid::write_results(const std::filesystem::path& dir) const {
  write_text_atomic((dir / "profiles" / "free_surface.csv").string(),
                    free_surface_csv(averaged_free_surface(averager)));
}

void CoupledFluid::add_summary(nlohmann::json& j, double segment_wall_time) const {
  const FlowSolver& f = flow;
  j["fluid_cells"] = f.open_cells();
  j["fluid_grid"] = {f.grid().nx, f.grid().ny, f.grid().nz};
  j["fluid_cell_size_m"] = f.grid().h;
  j["fluid_dt_s"] = fluid_step(config);
  j["fluid_steps"] = fluid_steps;
  j["fluid_sub_steps_max"] = sub_steps_max;
  j["coupling_interval_dem_steps"] = config.time.coupling_interval;
  j["fluid_cell_steps_per_s"] =
      segment_wall_time > 0
          ? fluid_steps_this_segment * static_cast<double>(f.open_cells()) / segment_wall_time
          : 0.0;
  j["pressure_iterations_per_step"] =
      fluid_steps > 0 ? static_cast<double>(pressure_iterations) / fluid_steps : 0.0;
  j["slurry_fill_fraction"] = config.slurry.fill_fraction;
  j["turbulence"] = config.fluid.turbulence;
  j["drag_law"] = config.coupling.drag;
  j["slurry_mass_error_rel"] =
      initial_slurry_volume > 0.0
          ? std::abs(f.slurry_volume() - initial_slurry_volume) / initial_slurry_volume
          : 0.0;
  j["slurry_mass_error_rel_max_step"] = max_step_volume_error;
  const double particle_volume =
      config.particles.count * M_PI * std::pow(config.particles.diameter, 3) / 6.0;
  j["void_fraction_clipped_volume"] = clipped_volume_max;
  j["void_fraction_clipped_share"] =
      particle_volume > 0.0 ? clipped_volume_max / particle_volume : 0.0;
  j["void_fraction_clipped_volume_time_m3_s"] = clipped_volume_time;
  j["momentum_exchange_error_rel_max"] = momentum_error_max;
  j["fluid_state_digest"] = fluid_digest(f);
  const bool averaged = averager.sampled_time() > 0.0;
  const Vec3 com = averager.slurry_centre_of_mass();
  j["slurry_centre_of_mass_m"] =
      averaged ? nlohmann::json({com.x, com.y}) : nlohmann::json(nullptr);
  const std::optional<double> fluid_torque = averager.drive_torque();
  j["torque_fluid_Nm"] = optional_json(fluid_torque);
  // The drive supplies the torque of the charge and of the fluid.
  if (fluid_torque && j["torque_Nm"].is_number()) {
    const double charge = j["torque_Nm"].get<double>();
    j["torque_charge_Nm"] = charge;
    j["torque_Nm"] = charge + *fluid_torque;
    j["power_W"] = (charge + *fluid_torque) * config.mill.angular_velocity;
  }
  nlohmann::json& timing = j["timing_s"];
  for (const auto& [name, seconds] : coupling.timers().entries()) timing[name] = seconds;
  for (const auto& [name, seconds] : f.timers().entries()) timing["fluid_" + name] = seconds;
  j["definitions"]["torque_Nm"] =
      "time-averaged torque the drive supplies: minus the charge's torque on the mill plus the "
      "fluid's (from its angular-momentum balance less the particles' torque on it, "
      "docs/coupling.md section 7)";
  j["definitions"]["void_fraction_clipped_volume"] =
      "largest solid volume (m^3) removed in one coupling step by bounding eps below at "
      "coupling.min_fluid_fraction";
  j["definitions"]["momentum_exchange_error_rel_max"] =
      "max over fluid steps of |sum of drag on particles + sum of drag sources on the fluid| / "
      "(|sum drag| + |sum source|)";
}

void CoupledFluid::save(std::ostream& out) const {
  flow.save(out);
  averager.save(out);
  for (double v : {initial_slurry_volume, max_step_volume_error, clipped_volume_time,
                   clipped_volume_max, momentum_error_max})
    write_value(out, v);
  for (std::uint64_t v : {fluid_steps, pressure_iterations}) write_value(out, v);
  write_value(out, sub_steps_max);
  write_frames(out, fluid_frames);
}

void CoupledFluid::load(std::istream& in) {
  flow.load(in);
  averager.load(in);
  initial_slurry_volume = read_value<double>(in);
  max_step_volume_error = read_value<double>(in);
  clipped_volume_time = read_value<double>(in);
  clipped_volume_max = read_value<double>(in);
  momentum_error_max = read_value<double>(in);
  fluid_steps = read_value<std::uint64_t>(in);
  pressure_iterations = read_value<std::uint64_t>(in);
  sub_steps_max = read_value<int>(in);
  read_frames(in, fluid_frames);
}

}  // namespace millsim
