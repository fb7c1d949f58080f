// The command line's contract for the coupled models (README.md: the coupled models, "Outputs"):
// one-way leaves the charge bit-identical to pure DEM; a short two-way run writes every output with
// no figure null; a stopped and resumed two-way run ends bit-identical to an uninterrupted
// one.
#include <gtest/gtest.h>

#include <cmath>

#include <filesystem>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

#include "cli_support.hpp"

namespace fs = std::filesystem;

namespace {

using namespace millsim::cli_test;

// The quick cases on a coarse fluid grid and a short window: the balls fall into the slurry
// and settle (`settle` s), then the mill turns until `end`.
std::string quick_args(const std::string& model, double settle = 0.05, double end = 0.12) {
  std::ostringstream times;
  times << " --set time.settle=" << settle << " --set time.end=" << end
        << " --set average.start=" << settle + 0.3 * (end - settle)
        << " --set output.every=" << (end - settle) / 2
        << " --set output.checkpoint_every=" << (end - settle) / 2;
  return source + "/cases/quick/" + model + ".toml --quiet --threads 2 " +
         "--set fluid.cell_size=0.01 --set output.plots=false" + times.str();
}

// Runs `args` into `stopped` up to `stop_at`, resumes it on 2 threads, and expects the end of
// `uninterrupted`: equal digests of the charge and the fluid, and equal torque.
void expect_resume_bit_identical(const std::string& args, const fs::path& stopped,
                                 const std::string& stop_at, const nlohmann::json& uninterrupted) {
  const Result a = run("run " + args + " --out " + stopped.string() + " --stop-at " + stop_at);
  ASSERT_EQ(a.code, 0) << a.output;
  EXPECT_EQ(summary(stopped)["status"], "interrupted");
  const Result b = run("resume " + stopped.string() + " --quiet --threads 2");
  ASSERT_EQ(b.code, 0) << b.output;
  const auto sr = summary(stopped);
  EXPECT_EQ(sr["status"], "complete");
  EXPECT_EQ(sr["state_digest"], uninterrupted["state_digest"]);
  EXPECT_EQ(sr["fluid_state_digest"], uninterrupted["fluid_state_digest"]);
  EXPECT_EQ(sr["torque_Nm"], uninterrupted["torque_Nm"]);
  // The fluid's torque by wall part: its window's sums travel in the checkpoint.
  EXPECT_EQ(sr["torque_fluid_by_part_Nm"], uninterrupted["torque_fluid_by_part_Nm"]);
  EXPECT_EQ(sr["torque_fluid_by_liner_Nm"], uninterrupted["torque_fluid_by_liner_Nm"]);
}

// Reference: README.md, "One-way: the balls move the fluid, the fluid does not act on the balls
// (the charge is bit-identical to model = dem)"; compared by the digest of every position,
// velocity and spin.
TEST(CliCoupled, OneWayChargeIsBitIdenticalToPureDem) {
  Scratch s;
  const fs::path dem = s / "dem", one_way = s / "one_way";
  const Result a = run("run " + quick_args("dem") + " --out " + dem.string());
  ASSERT_EQ(a.code, 0) << a.output;
  const Result b = run("run " + quick_args("one_way") + " --out " + one_way.string());
  ASSERT_EQ(b.code, 0) << b.output;
  const auto sa = summary(dem), sb = summary(one_way);
  EXPECT_EQ(sa["state_digest"], sb["state_digest"]);
  EXPECT_EQ(sa["dem_steps"], sb["dem_steps"]);
  EXPECT_EQ(sa["torque_Nm"], sb["torque_charge_Nm"]);
  EXPECT_EQ(sb["model"], "one_way");
  // The fluid did see the particles: they displaced it and dragged it along.
  EXPECT_GT(static_cast<double>(sb["fluid_steps"]), 0.0);
  EXPECT_NE(sb["fluid_state_digest"], nullptr);
}

TEST(CliCoupled, TwoWayWritesEveryOutputAndResumesBitIdentical) {
  Scratch s;
  const fs::path d = s / "two_way", stopped = s / "stopped";
  // Long enough for the bed to settle (mill loading) and to show a shoulder and toe.
  // With the fluid-fraction filter of the seed cases on, so that its state is checked across
  // the resume too.
  const std::string args =
      quick_args("two_way", 0.25, 0.35) + " --set coupling.fluid_fraction_time=5e-4";
  const Result r = run("run " + args + " --out " + d.string());
  ASSERT_EQ(r.code, 0) << r.output;
  for (const char* f :
       {"summary.json", "case.toml", "fields/transverse.csv", "profiles/tangential_velocity.csv",
        "profiles/free_surface.csv", "profiles/shell_solid_fraction.csv",
        "spectra/collision_energy.csv", "vtk/fluid.pvd", "vtk/particles.pvd", "vtk/mill.pvd",
        "vtk/fluid_000000.vti"})
    EXPECT_TRUE(fs::exists(d / f)) << f;
  const auto sm = summary(d);
  EXPECT_EQ(sm["status"], "complete");
  EXPECT_EQ(sm["model"], "two_way");
  for (const char* key : {"particles",
                          "fluid_cells",
                          "simulated_time_s",
                          "average_window_s",
                          "wall_time_s",
                          "threads",
                          "dem_dt_s",
                          "fluid_dt_s",
                          "dem_steps",
                          "fluid_steps",
                          "particle_steps_per_s",
                          "fluid_cell_steps_per_s",
                          "mill_speed_rad_s",
                          "critical_speed_fraction",
                          "mill_loading",
                          "torque_Nm",
                          "power_W",
                          "shoulder_angle_deg",
                          "toe_angle_deg",
                          "centre_of_circulation_m",
                          "charge_centre_of_mass_m",
                          "slurry_mass_error_rel",
                          "lost_particles",
                          "void_fraction_clipped_volume",
                          "torque_fluid_Nm",
                          "torque_charge_Nm"}) {
    ASSERT_TRUE(sm.contains(key)) << key;
    EXPECT_FALSE(sm[key].is_null()) << key << " is null in the two-way model";
  }
  // docs/validation.md sections 16 and 19: slurry conserved below 1e-10 per step; momentum
  // exchange exact to 1e-10.
  EXPECT_LT(static_cast<double>(sm["slurry_mass_error_rel_max_step"]), 1e-10);
  EXPECT_LT(static_cast<double>(sm["momentum_exchange_error_rel_max"]), 1e-10);
  for (const char* stage : {"deposition", "interpolation", "fluid", "dem.pair_forces"})
    EXPECT_TRUE(sm["timing_s"].contains(stage)) << stage;
  // Both halves of the map are filled.
  std::istringstream csv(slurp(d / "fields/transverse.csv"));
  std::string line;
  std::getline(csv, line);
  int with_solid = 0, with_slurry = 0;
  while (std::getline(csv, line)) {
    std::vector<std::string> cells;
    std::stringstream row(line);
    std::string cell;
    while (std::getline(row, cell, ',')) cells.push_back(cell);
    cells.resize(8);
    with_solid += !cells[2].empty() && std::stod(cells[2]) > 0.1;
    with_slurry += !cells[5].empty() && std::stod(cells[5]) > 0.5;
  }
  EXPECT_GT(with_solid, 20);
  EXPECT_GT(with_slurry, 20);

  // Stop between coupling intervals (0.3 s is rounded up to the next one), resume, compare.
  expect_resume_bit_identical(args, stopped, "0.3", sm);
}

TEST(CliCoupled, BadCouplingInputIsRefusedInOneLine) {
  Scratch s;
  for (const std::string& bad :
       {std::string("--set coupling.drag=stokes"), std::string("--set coupling.sample_points=7"),
        std::string("--set coupling.deposition_every=7"),
        std::string("--set coupling.min_fluid_fraction=0"),
        std::string("--set coupling.fluid_fraction_time=-1"),
        // Lifters need the fluid in the mill frame, where they are at rest (docs/coupling.md
        // section 9).
        std::string("--set fluid.frame=lab --set mill.lifters.count=4 "
                    "--set mill.lifters.height=0.01 --set mill.lifters.width=0.01")}) {
    const fs::path out = s / "bad";
    const Result r =
        run("run " + source + "/cases/quick/two_way.toml --out " + out.string() + " " + bad);
    EXPECT_EQ(r.code, 2) << bad << ": " << r.output;
    EXPECT_EQ(std::count(r.output.begin(), r.output.end(), '\n'), 1) << r.output;
    const std::string key = bad.substr(6, bad.find('=') - 6);
    EXPECT_NE(r.output.find(key), std::string::npos) << r.output;
    EXPECT_FALSE(fs::exists(out / "summary.json"));
  }
}

// The quick lifter mills, coarsened and shortened: the fluid in the mill frame, the particles
// turned into it for the exchange (docs/coupling.md section 9). References: the exchange is exact
// (Newton's third law, 1e-10 relative, as the smooth mill), the slurry volume is conserved (1e-10
// per step, docs/validation.md section 16), and a stopped and resumed run ends bit-identical to
// an uninterrupted one (equal state digests of the charge and the fluid, equal torque).
std::string quick_lifter_args(const std::string& model, double end) {
  std::ostringstream times;
  times << " --set time.settle=0.05 --set time.end=" << end << " --set average.start=0.1"
        << " --set output.every=0.05 --set output.checkpoint_every=0.05";
  return source + "/cases/quick/" + model + ".toml --quiet --threads 2 " +
         "--set fluid.cell_size=0.01 --set output.plots=false" + times.str();
}

void expect_exact_exchange(const nlohmann::json& sm) {
  EXPECT_EQ(sm["status"], "complete");
  EXPECT_EQ(sm["fluid_frame"], "mill");
  EXPECT_EQ(sm["lost_particles"], 0);
  EXPECT_LT(static_cast<double>(sm["slurry_mass_error_rel_max_step"]), 1e-10);
  EXPECT_LT(static_cast<double>(sm["momentum_exchange_error_rel_max"]), 1e-10);
  // The mill starts at the first fluid step from time.settle, at most one step later.
  const double start = sm["mill_start_s"], step = sm["fluid_dt_s"];
  EXPECT_GE(start, 0.05);
  EXPECT_LT(start, 0.05 + step * (1.0 + 1e-9));
  for (const char* key : {"torque_Nm", "torque_fluid_Nm", "torque_charge_Nm", "power_W"})
    EXPECT_FALSE(sm[key].is_null()) << key;
  EXPECT_GT(static_cast<double>(sm["torque_Nm"]), 0.0);
}

TEST(CliCoupled, TwoWayLifterMillConservesAndResumesBitIdentical) {
  Scratch s;
  const fs::path d = s / "lifters", stopped = s / "stopped";
  const std::string args = quick_lifter_args("two_way_lifters", 0.2);
  const Result r = run("run " + args + " --out " + d.string());
  ASSERT_EQ(r.code, 0) << r.output;
  const auto sm = summary(d);
  expect_exact_exchange(sm);
  EXPECT_EQ(sm["lifters"], 8);
  EXPECT_TRUE(fs::exists(d / "vtk/fluid_000000.vts"));
  // Stop between coupling intervals after the mill's start, resume, compare.
  expect_resume_bit_identical(args, stopped, "0.12", sm);
}

// In the mill frame the mill starts at the first fluid step from time.settle (docs/coupling.md
// section 9), so a one-way lifter mill's charge is the pure DEM's with time.settle set to that
// mill_start_s. Reference: bit-identical (equal state digests, step counts and charge torque).
TEST(CliCoupled, OneWayLifterMillIsThePureDemStartedAtTheMillStart) {
  Scratch s;
  const fs::path one_way = s / "one_way", dem = s / "dem";
  const std::string args = quick_lifter_args("two_way_lifters", 0.15);
  const Result a = run("run " + args + " --set model=one_way --out " + one_way.string());
  ASSERT_EQ(a.code, 0) << a.output;
  const auto so = summary(one_way);
  const double start = so["mill_start_s"];
  EXPECT_GT(start, 0.05) << "time.settle = 0.05 falls inside a fluid step here";
  std::ostringstream settle;
  settle.precision(17);
  settle << start;
  const Result b = run("run " + args + " --set model=dem --set time.settle=" + settle.str() +
                       " --out " + dem.string());
  ASSERT_EQ(b.code, 0) << b.output;
  const auto sd = summary(dem);
  EXPECT_EQ(sd["state_digest"], so["state_digest"]);
  EXPECT_EQ(sd["dem_steps"], so["dem_steps"]);
  EXPECT_EQ(sd["torque_Nm"], so["torque_charge_Nm"]);
}

// The STL liner of cases/quick/two_way_liner.toml in both models of the coupling: its bars are
// the DEM's mesh walls and the fluid's cut cells (docs/geometry.md section 8).
TEST(CliCoupled, TwoWayAndOneWayRunWithAnStlLiner) {
  Scratch s;
  for (const char* model : {"two_way", "one_way"}) {
    const fs::path d = s / model;
    const Result r = run("run " + quick_lifter_args("two_way_liner", 0.14) +
                         " --set model=" + model + " --out " + d.string());
    ASSERT_EQ(r.code, 0) << r.output;
    const auto sm = summary(d);
    expect_exact_exchange(sm);
    EXPECT_EQ(sm["model"], model);
    EXPECT_TRUE(sm["torque_by_liner_Nm"].contains("lifters")) << sm.dump();
    // The fluid's torque on the same parts, by the same names (docs/fluid.md, "The torque on
    // each wall part"): the liner's bars apart from the analytic parts. (Its sign is not fixed
    // in this short window: the charge can drive the slurry onto the bars.)
    ASSERT_TRUE(sm["torque_fluid_by_liner_Nm"].contains("lifters")) << sm.dump();
    for (const char* part : {"shell", "end_plates", "lifters"})
      EXPECT_TRUE(sm["torque_fluid_by_part_Nm"].contains(part)) << part;
    EXPECT_EQ(sm["torque_fluid_by_part_Nm"]["lifters"], 0.0) << "no analytic bars in this case";
    EXPECT_TRUE(std::isfinite(static_cast<double>(sm["torque_fluid_by_liner_Nm"]["lifters"])));
    // The case's [wear]: the charge's contacts wear the liner in the coupled models as in the
    // DEM (docs/model.md, "Liner wear"), with its outputs.
    ASSERT_TRUE(sm["wear"].is_object()) << sm.dump();
    const auto& bars = sm["wear"]["by_part"]["lifters"];
    EXPECT_GT(static_cast<double>(bars["impact_energy_rate_W"]), 0.0) << sm["wear"].dump();
    EXPECT_GE(static_cast<double>(bars["shear_work_rate_W"]), 0.0);
    EXPECT_TRUE(fs::exists(d / "wear" / "lifters.vtp"));
    EXPECT_TRUE(fs::exists(d / "wear" / "cells.csv"));
  }
}

}  // namespace
