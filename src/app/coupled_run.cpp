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

CoupledSettings coupled_settings(const Case& c) {
  CoupledSettings s;
  s.coupling_interval = c.time.coupling_interval;
  s.deposition_every = c.coupling.deposition_every;
  s.two_way = c.model == "two_way";
  s.cell_size = c.fluid.cell_size;
  s.mill_frame = c.fluid.frame == "mill";
  s.turning = turning_schedule(c);
  s.exchange = coupling_settings(c);
  return s;
}

// The volume the slurry's fill fraction is a share of: the mill less the lifters' steel and the
// closed liners' (their enclosed volume); with an open liner, whose steel the mesh alone does
// not bound, the fluid's open volume (as the pure-VOF driver does).
double fluid_mill_volume(const Case& c, const DemSolver& dem, const FlowSolver& flow) {
  double volume = mill_volume(c);
  for (const Liner& l : dem.liners()) {
    if (l.mesh().boundary_edge_count() > 0) return flow.open_volume();
    volume -= enclosed_volume(l.mesh());
  }
  return volume;
}

}  // namespace

CoupledFluid::CoupledFluid(const Case& c, DemSolver& dem)
    : config(c),
      solver(dem, c.mill, fluid_properties(c), flow_options(c), coupled_settings(c),
             c.particles.diameter),
      parts(solver.fluid_mill(), dem.liners(), c.fluid.frame == "mill"),
      wall_torque(solver.flow(), solver.embedded_wall(), parts),
      averager(c.mill.radius, c.average.cell_size) {
  if (dem.particles().size() == 0) return;  // a restart: the checkpoint fills in the state
  // The slurry fills the voids of the charge as inserted, then a pool: its volume is
  // slurry.fill_fraction of the mill volume.
  solver.start(c.slurry.fill_fraction * fluid_mill_volume(c, dem, solver.flow()));
}

void CoupledFluid::after_fluid_step(double dt, bool averaging) {
  if (!averaging) return;
  const FlowSolver& flow = solver.flow();
  const ExchangeTotals& x = solver.exchange().last();
  averager.sample(flow, dt);
  // The torque window opens at the first fluid step in the averaging window. The particles'
  // reaction on the fluid is minus what the fluid does to them.
  if (!averager.torque_started())
    averager.start_torque(flow);
  else {
    averager.add_torque(flow, dt, -(x.drag_torque_z + x.pressure_torque_z));
    averager.add_wall_torque(wall_torque.torque(flow).by_part(), dt);
  }
}

void CoupledFluid::write_frame(const std::filesystem::path& dir) {
  if (!config.output.vtk) return;
  char name[64];
  // A fluid in the mill frame is written on its grid turned back to the lab (a structured grid).
  std::snprintf(name, sizeof name,
                solver.flow().rotating_frame() ? "fluid_%06llu.vts" : "fluid_%06llu.vti",
                static_cast<unsigned long long>(fluid_frames.size()));
  write_fluid_image((dir / "vtk" / name).string(), solver.flow(),
                    &solver.exchange().solid_fraction());
  fluid_frames.emplace_back(solver.flow().time(), name);
  write_pvd((dir / "vtk" / "fluid.pvd").string(), fluid_frames);
}

void CoupledFluid::write_results(const std::filesystem::path& dir) const {
  write_text_atomic((dir / "profiles" / "free_surface.csv").string(),
                    free_surface_csv(averaged_free_surface(averager)));
}

void CoupledFluid::add_summary(nlohmann::json& j, double segment_wall_time) const {
  const FlowSolver& f = solver.flow();
  const CoupledRecord& r = solver.record();
  j["fluid_cells"] = f.open_cells();
  j["fluid_grid"] = {f.grid().nx, f.grid().ny, f.grid().nz};
  j["fluid_cell_size_m"] = f.grid().h;
  j["fluid_dt_s"] = solver.fluid_step();
  j["fluid_steps"] = r.fluid_steps;
  j["fluid_sub_steps_max"] = r.sub_steps_max;
  j["coupling_interval_dem_steps"] = config.time.coupling_interval;
  j["fluid_cell_steps_per_s"] =
      segment_wall_time > 0
          ? r.fluid_steps_this_segment * static_cast<double>(f.open_cells()) / segment_wall_time
          : 0.0;
  j["pressure_iterations_per_step"] =
      r.fluid_steps > 0 ? static_cast<double>(r.pressure_iterations) / r.fluid_steps : 0.0;
  j["slurry_fill_fraction"] = config.slurry.fill_fraction;
  j["turbulence"] = config.fluid.turbulence;
  j["drag_law"] = config.coupling.drag;
  j["fluid_frame"] = config.fluid.frame;
  j["lifters"] = config.mill.lifter_count;
  j["mill_start_s"] = solver.turning().start;
  j["slurry_mass_error_rel"] =
      r.initial_slurry_volume > 0.0
          ? std::abs(f.slurry_volume() - r.initial_slurry_volume) / r.initial_slurry_volume
          : 0.0;
  j["slurry_mass_error_rel_max_step"] = r.max_step_volume_error;
  const double particle_volume =
      config.particles.count * M_PI * std::pow(config.particles.diameter, 3) / 6.0;
  j["void_fraction_clipped_volume"] = r.clipped_volume_max;
  j["void_fraction_clipped_share"] =
      particle_volume > 0.0 ? r.clipped_volume_max / particle_volume : 0.0;
  j["void_fraction_clipped_volume_time_m3_s"] = r.clipped_volume_time;
  j["momentum_exchange_error_rel_max"] = r.momentum_error_max;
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
  for (const auto& [name, seconds] : solver.timers().entries()) timing[name] = seconds;
  for (const auto& [name, seconds] : solver.exchange().timers().entries()) timing[name] = seconds;
  for (const auto& [name, seconds] : f.timers().entries()) timing["fluid_" + name] = seconds;
  j["definitions"]["torque_Nm"] =
      "time-averaged torque the drive supplies: minus the charge's torque on the mill plus the "
      "fluid's (from its angular-momentum balance less the particles' torque on it, "
      "docs/coupling.md section 7)";
  j["definitions"]["fluid_frame"] =
      "frame the fluid was solved in: lab, or mill (turning with the mill, the particles turned "
      "into it for the exchange, docs/coupling.md section 9)";
  j["definitions"]["mill_start_s"] =
      "time the mill starts turning: time.settle, or in the mill frame the first fluid step's "
      "start from it";
  j["definitions"]["void_fraction_clipped_volume"] =
      "largest solid volume (m^3) removed in one coupling step by bounding eps below at "
      "coupling.min_fluid_fraction";
  j["definitions"]["momentum_exchange_error_rel_max"] =
      "max over fluid steps of |sum of drag on particles + sum of drag sources on the fluid| / "
      "(|sum drag| + |sum source|)";
  add_fluid_part_torque(j, parts, averager.mean_wall_torque(), config.mill.angular_velocity);
}

// The layout of the checkpoints written before the coupled step moved to src/coupling: the
// fluid, its averages, the coupled record, the frames.
void CoupledFluid::save(std::ostream& out) const {
  solver.save_fluid(out);
  averager.save(out);
  solver.save_record(out);
  write_frames(out, fluid_frames);
}

void CoupledFluid::load(std::istream& in) {
  solver.load_fluid(in);
  averager.load(in);
  solver.load_record(in);
  read_frames(in, fluid_frames);
}

}  // namespace millsim
