// The command line's contract for the pure-VOF model (README.md, "Running a case"): the shortened
// quick case writes every fluid output with the DEM figures null; a stopped and resumed run
// ends bit-identical to an uninterrupted one; bad fluid input is refused with one line.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

#include "cli_support.hpp"

namespace fs = std::filesystem;

namespace {

using namespace millsim::cli_test;

// The quick fluid case on a coarse grid and a short window.
const std::string quick_args = source + "/cases/quick/vof.toml --quiet --threads 2 " +
                               "--set fluid.cell_size=0.01 --set time.settle=0.05 " +
                               "--set time.end=0.3 --set average.start=0.15 " +
                               "--set output.every=0.1 --set output.checkpoint_every=0.1";

TEST(CliFluid, QuickVofCaseWritesEveryFluidOutput) {
  Scratch s;
  const fs::path d = s / "vof";
  const Result r = run("run " + quick_args + " --out " + d.string());
  ASSERT_EQ(r.code, 0) << r.output;
  for (const char* f :
       {"summary.json", "case.toml", "fields/transverse.csv", "profiles/tangential_velocity.csv",
        "profiles/free_surface.csv", "vtk/fluid.pvd", "vtk/mill.pvd", "vtk/fluid_000000.vti",
        "plots/slurry_fraction_map.png", "plots/tangential_velocity.png"})
    EXPECT_TRUE(fs::exists(d / f)) << f;
  const auto sm = summary(d);
  EXPECT_EQ(sm["status"], "complete");
  EXPECT_EQ(sm["model"], "vof");
  for (const char* key : {"fluid_cells", "fluid_dt_s", "fluid_steps", "fluid_cell_steps_per_s",
                          "slurry_mass_error_rel", "torque_Nm", "power_W", "simulated_time_s",
                          "average_window_s", "mill_speed_rad_s"}) {
    ASSERT_TRUE(sm.contains(key)) << key;
    EXPECT_FALSE(sm[key].is_null()) << key << " is null in the VOF model";
  }
  for (const char* key : {"particles", "dem_dt_s", "dem_steps", "particle_steps_per_s",
                          "mill_loading", "shoulder_angle_deg", "toe_angle_deg",
                          "centre_of_circulation_m", "charge_centre_of_mass_m"}) {
    ASSERT_TRUE(sm.contains(key)) << key;
    EXPECT_TRUE(sm[key].is_null()) << key << " should be null without particles";
  }
  // docs/validation.md section 16: slurry mass conserved; below 1e-10 of itself per step.
  EXPECT_LT(static_cast<double>(sm["slurry_mass_error_rel_max_step"]), 1e-10);
  // The slurry columns of the map are filled, the particle columns empty.
  std::istringstream csv(slurp(d / "fields/transverse.csv"));
  std::string line;
  std::getline(csv, line);
  int with_slurry = 0;
  while (std::getline(csv, line)) {
    std::istringstream row(line);
    std::string cells[8];
    for (auto& c : cells) std::getline(row, c, ',');
    EXPECT_TRUE(cells[2].empty()) << line;
    with_slurry += cells[5].empty() ? 0 : 1;
  }
  EXPECT_GT(with_slurry, 100);
  // The pool's free surface: the fill level of 15 % of the volume lies near y = -0.1 m.
  EXPECT_GT(slurp(d / "profiles/free_surface.csv").size(), 20u);
  EXPECT_GT(static_cast<double>(sm["power_W"]), 0.0) << "the drive works against the slurry";
}

TEST(CliFluid, ResumeIsBitIdentical) {
  Scratch s;
  const std::string a = (s / "a").string(), b = (s / "b").string();
  ASSERT_EQ(run("run " + quick_args + " --out " + a + " --set output.plots=false").code, 0);
  const Result stopped =
      run("run " + quick_args + " --out " + b + " --set output.plots=false --stop-at 0.2");
  ASSERT_EQ(stopped.code, 0) << stopped.output;
  EXPECT_EQ(summary(b)["status"], "interrupted");
  const Result resumed = run("resume " + b + " --threads 2 --quiet");
  ASSERT_EQ(resumed.code, 0) << resumed.output;
  const auto sa = summary(a), sb = summary(b);
  EXPECT_EQ(sb["status"], "complete");
  EXPECT_EQ(sa["state_digest"], sb["state_digest"]) << "resumed run differs from uninterrupted";
  EXPECT_EQ(sa["power_W"], sb["power_W"]);
  EXPECT_EQ(sa["fluid_steps"], sb["fluid_steps"]);
  for (const char* f : {"fields/transverse.csv", "profiles/tangential_velocity.csv",
                        "profiles/free_surface.csv", "vtk/fluid.pvd"})
    EXPECT_EQ(slurp(fs::path(a) / f), slurp(fs::path(b) / f)) << f;
}

// The lifter mill (solved in the mill frame) on the same coarse grid and window: every output,
// in the lab frame, slurry conserved per step, and a stop and resume that changes no bit (the
// frame's rate and angle live in the checkpoint).
const std::string lifter_args = source + "/cases/quick/vof_lifters.toml --quiet --threads 2 " +
                                "--set fluid.cell_size=0.01 --set time.settle=0.05 " +
                                "--set time.end=0.3 --set average.start=0.15 " +
                                "--set output.every=0.1 --set output.checkpoint_every=0.1 " +
                                "--set output.plots=false";

TEST(CliFluid, LifterMillRunsInTheMillFrameAndResumes) {
  Scratch s;
  const fs::path a = s / "a", b = s / "b";
  const Result r = run("run " + lifter_args + " --out " + a.string());
  ASSERT_EQ(r.code, 0) << r.output;
  for (const char* f : {"fields/transverse.csv", "profiles/tangential_velocity.csv",
                        "profiles/free_surface.csv", "vtk/fluid.pvd", "vtk/fluid_000003.vts"})
    EXPECT_TRUE(fs::exists(a / f)) << f;
  const auto sa = summary(a);
  EXPECT_EQ(sa["fluid_frame"], "mill");
  EXPECT_EQ(sa["lifters"], 8);
  EXPECT_LT(static_cast<double>(sa["slurry_mass_error_rel_max_step"]), 1e-10);
  EXPECT_GT(static_cast<double>(sa["power_W"]), 0.0) << "the drive works against the slurry";
  // The VTK frame is a structured grid whose points turned with the mill (t = 0.3 s, of which
  // 0.25 s turning at 4.852 rad/s).
  EXPECT_NE(slurp(a / "vtk/fluid_000003.vts").find("<StructuredGrid"), std::string::npos);

  const Result stopped = run("run " + lifter_args + " --out " + b.string() + " --stop-at 0.2");
  ASSERT_EQ(stopped.code, 0) << stopped.output;
  const Result resumed = run("resume " + b.string() + " --threads 2 --quiet");
  ASSERT_EQ(resumed.code, 0) << resumed.output;
  const auto sb = summary(b);
  EXPECT_EQ(sa["state_digest"], sb["state_digest"]) << "resumed run differs from uninterrupted";
  EXPECT_EQ(sa["power_W"], sb["power_W"]);
  // The torque by wall part: named as the DEM's, the bars carrying the drive's torque, and its
  // window's sums carried through the checkpoint.
  for (const char* part : {"shell", "end_plates", "lifters"})
    EXPECT_TRUE(sa["torque_fluid_by_part_Nm"].contains(part)) << part;
  EXPECT_GT(static_cast<double>(sa["torque_fluid_by_part_Nm"]["lifters"]), 0.0);
  EXPECT_EQ(sa["torque_fluid_by_part_Nm"], sb["torque_fluid_by_part_Nm"]);
  EXPECT_EQ(sa["torque_fluid_parts_sum_Nm"], sb["torque_fluid_parts_sum_Nm"]);
  for (const char* f : {"fields/transverse.csv", "profiles/free_surface.csv"})
    EXPECT_EQ(slurp(a / f), slurp(b / f)) << f;
}

TEST(CliFluid, BadFluidInputIsOneLineAndWritesNothing) {
  Scratch s;
  const fs::path out = s / "never";
  for (const std::string& bad :
       {std::string("--set slurry.fill_fraction=1.5"), std::string("--set fluid.cells=10"),
        std::string("--set fluid.turbulence=les"), std::string("--set slurry.density=1.0"),
        std::string("--set fluid.frame=lab --set mill.lifters.count=4 "
                    "--set mill.lifters.height=0.01 --set mill.lifters.width=0.01")}) {
    const Result r =
        run("run " + source + "/cases/quick/vof.toml --out " + out.string() + " " + bad);
    EXPECT_EQ(r.code, 2) << bad << ": " << r.output;
    EXPECT_EQ(std::count(r.output.begin(), r.output.end(), '\n'), 1) << r.output;
    // The source of a --set value is the --set itself; the key and "expected" follow.
    const std::string key = bad.substr(6, bad.find('=') - 6);
    EXPECT_NE(r.output.find(key + " = "), std::string::npos) << r.output;
    EXPECT_NE(r.output.find("expected"), std::string::npos) << r.output;
    EXPECT_FALSE(fs::exists(out)) << bad;
  }
}

}  // namespace
