// The driver of the pure-VOF model (model = "vof"): the fluid in the turning mill with an
// adaptive step, the averaging window, VTK frames, checkpoints, and the result files of
// README.md ("Outputs"). Exit codes as for the DEM driver (dem_run.hpp).
#pragma once

#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "app/dem_run.hpp"
#include "cfd/flow_solver.hpp"
#include "cfd/wall_torque.hpp"
#include "core/case.hpp"

namespace millsim {

// The fluid solver's settings and the fluids of a case (shared with the coupled driver).
FlowOptions flow_options(const Case& c);
FluidProperties fluid_properties(const Case& c);
double mill_volume(const Case& c);
// Digest of the fluid state (slurry fraction and velocities): equal digests mean a
// bit-identical fluid.
std::string fluid_digest(const FlowSolver& flow);
// One VTK image of the fluid (slurry fraction, velocity, pressure, open fraction, and the
// solid fraction when given).
void write_fluid_image(const std::string& path, const FlowSolver& flow,
                       const std::vector<double>* solid_fraction);
// The summary's torque of the fluid by wall part (docs/fluid.md, "The torque on each wall
// part"): from the time-averaged torque of the fluid on each part (FluidAverager::
// mean_wall_torque, empty before the window: nulls), the torque the drive supplies for it and
// its power, keyed as the DEM's (torque_fluid_by_part_Nm: shell, end_plates, lifters;
// torque_fluid_by_liner_Nm: each liner's part name), with their definitions.
void add_fluid_part_torque(nlohmann::json& j, const MillParts& parts,
                           const std::vector<double>& mean_wall_torque, double angular_velocity);

// `dir` exists and is empty (the caller checked --out and --force).
int run_fluid_case(const Case& c, const std::filesystem::path& dir, const RunOptions& options);
int resume_fluid_case(const Case& c, const std::filesystem::path& dir,
                      std::optional<double> stop_at, bool quiet);

}  // namespace millsim
