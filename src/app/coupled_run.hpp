// The coupled models (model = "one_way" | "two_way") in a run of dem_run.cpp: the coupled
// solver of the case (src/coupling/coupled_solver.hpp, whose step the DEM driver's time loop
// calls once per coupling interval), and the fluid's averages, torque, VTK frames and part of
// the checkpoint and summary (docs/coupling.md sections 6 and 8).
#pragma once

#include <filesystem>
#include <iosfwd>
#include <nlohmann/json.hpp>

#include "analysis/fluid_statistics.hpp"
#include "app/run_support.hpp"
#include "cfd/wall_torque.hpp"
#include "core/case.hpp"
#include "coupling/coupled_solver.hpp"
#include "dem/dem_solver.hpp"

namespace millsim {

struct CoupledFluid {
  Case config;
  CoupledSolver solver;
  MillParts parts;              // shell, end plates, lifters, each liner
  FluidWallTorque wall_torque;  // the fluid's torque on each of them
  FluidAverager averager;
  FrameList fluid_frames;

  // With the charge in `dem` a new run (the fluid fraction from it, then the slurry); with no
  // particles a restart, whose checkpoint fills in the state.
  CoupledFluid(const Case& c, DemSolver& dem);

  // After each fluid step: the fluid's averages and torque in the averaging window.
  void after_fluid_step(double dt, bool averaging);

  void write_frame(const std::filesystem::path& dir);
  void write_results(const std::filesystem::path& dir) const;
  // Adds the fluid's entries to a summary written by the DEM driver.
  void add_summary(nlohmann::json& j, double segment_wall_time) const;
  void save(std::ostream& out) const;
  void load(std::istream& in);
};

}  // namespace millsim
