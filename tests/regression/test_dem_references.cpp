// Regression: the pure-DEM charge against stored references, so that a change of physics
// (a contact law, a wall, the torque bookkeeping) cannot pass CI unseen.
//
// Reference: tests/data/dem_regression_references.json, written by
// tools/dem_regression_references.py from twelve runs of each configuration with insertion
// seeds 2-13 (one thread each, the solver before the kernel rewrite of issue 12): the mean
// of each figure and its run-to-run standard deviation s. This test runs seed 1, which is
// not among them, and requires every figure within the stored tolerance: the half-width of
// the prediction interval of one more run, t s sqrt(1 + 1/12), with Student's t at a
// two-sided level of 1 % over the figures of the configuration (Bonferroni: an unchanged
// solver fails a configuration with a probability below 1 %; t = 4.92 for 22 figures), or
// the figure's resolution where that is larger (shoulder and toe: 1 degree, the shell
// profile's bins being 2 degrees; the centre of circulation: 0.5 mm). The first version
// stored 4 s from six seeds: a figure then falls outside with a probability of 1.4 %, any of
// the 66 with 60 % if they were independent, and CI's run of the unchanged solver failed one figure
// at -5.7 s (the ball-ball impacts of 1e-5 J in the seed geometry, whose six-seed s was 815 and
// twelve-seed s is 1,430). A faster kernel sums in another order, so its charge follows another
// trajectory: these compare physics, not bits. The figures: power, shoulder, toe, centre of
// circulation, contacts per ball, mill loading, and the impacts per second in each decade of
// the collision-energy spectrum (ball-ball and ball-wall; decades with at least 200 impacts
// per run).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "cli_support.hpp"

namespace {

using namespace millsim::cli_test;

nlohmann::json references() {
  return nlohmann::json::parse(
      slurp(fs::path(source) / "tests/data/dem_regression_references.json"));
}

// Impacts per second by decade of energy, as the generator sums them.
std::map<std::string, double> decades(const fs::path& csv) {
  std::map<std::string, double> out;
  std::istringstream in(slurp(csv));
  std::string line;
  std::getline(in, line);  // header
  while (std::getline(in, line)) {
    double low, high, pp, pw;
    char comma;
    std::istringstream row(line);
    row >> low >> comma >> high >> comma >> pp >> comma >> pw;
    const int d = static_cast<int>(std::floor(std::log10(low) + 1e-9));
    out["impacts_pp_1e" + std::to_string(d) + "_per_s"] += pp;
    out["impacts_pw_1e" + std::to_string(d) + "_per_s"] += pw;
  }
  return out;
}

// Runs `case_file` (default: the configuration's own case) with the configuration's
// overrides, seed 1, on 2 threads; returns the run's summary.json.
// Overrides that start with `dropped` are left out.
nlohmann::json run_configuration(const nlohmann::json& ref, const fs::path& out,
                                 const std::string& case_file = "",
                                 const std::string& dropped = "") {
  std::string args =
      "run " + (case_file.empty() ? source + "/" + ref.at("case").get<std::string>() : case_file) +
      " --out " + out.string() + " --quiet --threads 2 --set particles.seed=1";
  for (const auto& o : ref.at("overrides")) {
    const std::string text = o.get<std::string>();
    if (dropped.empty() || text.rfind(dropped, 0) != 0) args += " --set " + text;
  }
  const Result r = run(args);
  EXPECT_EQ(r.code, 0) << r.output;
  return r.code == 0 ? summary(out) : nlohmann::json::object();
}

// Every figure of `keys` (all of the configuration's when empty) within its stored tolerance.
void expect_within_references(const std::string& name, const std::map<std::string, double>& figures,
                              const std::vector<std::string>& keys = {}) {
  const nlohmann::json ref = references().at(name);
  for (const auto& [key, entry] : ref.at("figures").items()) {
    if (!keys.empty() && std::find(keys.begin(), keys.end(), key) == keys.end()) continue;
    const double mean = entry.at("mean"), tolerance = entry.at("tolerance");
    ASSERT_TRUE(figures.count(key)) << key;
    const double value = figures.at(key);
    std::printf("[%s] %-28s %12.5g  reference %12.5g  tolerance %10.3g  (%+.2f)\n", name.c_str(),
                key.c_str(), value, mean, tolerance, (value - mean) / tolerance);
    EXPECT_NEAR(value, mean, tolerance)
        << name << ": " << key << " = " << value << ", reference " << mean << " +- " << tolerance
        << " (tests/data/dem_regression_references.json)";
  }
}

// The charge figures of a run's summary.
std::map<std::string, double> charge_figures(const nlohmann::json& sum) {
  std::map<std::string, double> figures;
  figures["power_W"] = sum.at("power_W");
  figures["shoulder_angle_deg"] = sum.at("shoulder_angle_deg");
  figures["toe_angle_deg"] = sum.at("toe_angle_deg");
  figures["coc_x_m"] = sum.at("centre_of_circulation_m")[0];
  figures["coc_y_m"] = sum.at("centre_of_circulation_m")[1];
  figures["contacts_per_particle"] = sum.at("contacts_per_particle");
  figures["mill_loading"] = sum.at("mill_loading");
  return figures;
}

void check_against_references(const std::string& name) {
  const nlohmann::json ref = references().at(name);
  Scratch s;
  const nlohmann::json sum = run_configuration(ref, s / "out");
  ASSERT_FALSE(sum.empty());
  std::map<std::string, double> figures = charge_figures(sum);
  figures.merge(decades(s / "out" / "spectra" / "collision_energy.csv"));
  EXPECT_GE(ref.at("figures").size(), 15u) << "the reference file lost its figures";
  expect_within_references(name, figures);
}

TEST(DemReferences, QuickSliceMatchesItsReferences) {
  check_against_references("quick_dem");
}

TEST(DemReferences, SeedMillGeometryMatchesItsReferences) {
  check_against_references("seed_geometry_dem");
}

TEST(DemReferences, LifterMillMatchesItsReferences) {
  check_against_references("lifters_dem");
}

// The configuration's case with a [[mill.liner]] that tools/write_liner_stl.py writes from
// `tool_arguments` (in mm), written into `s`; returns the case file ("" on failure).
std::string case_with_tool_liner(const nlohmann::json& ref, const Scratch& s,
                                 const std::string& tool_arguments, const std::string& part,
                                 const std::string& replaces) {
  const std::string stl = (s / (part + ".stl")).string();
  const std::string command = "/usr/bin/python3 " + source + "/tools/write_liner_stl.py " +
                              tool_arguments + " --units mm " + stl + " > /dev/null";
  EXPECT_EQ(std::system(command.c_str()), 0) << command << " (needs /usr/bin/python3 with numpy)";
  std::string text = slurp(fs::path(source) / ref.at("case").get<std::string>());
  const std::size_t at = text.find("[particles]");
  EXPECT_NE(at, std::string::npos);
  if (at == std::string::npos || !fs::exists(stl)) return "";
  text.insert(at, "[[mill.liner]]\nfile = \"" + stl + "\"\nunits = \"mm\"\npart = \"" + part +
                      "\"\nreplaces = \"" + replaces + "\"\n\n");
  const fs::path case_file = s / ("with_" + part + ".toml");
  std::ofstream(case_file) << text;
  return case_file.string();
}

// Issue 15: the shell as a fine STL cylinder (`replaces = "shell"`, docs/geometry.md section 4)
// against the analytic shell. Reference: the quick slice's stored figures, made with the
// analytic shell (above); the same tolerances. The mesh is tools/write_liner_stl.py's inscribed
// 720-gon (chord sagitta 1.4 um, a tenth of the soft charge's impact overlaps): its facets are
// flat, its vertex lines are creases of 0.5 deg, so the run goes through the mesh contacts'
// patch rule and its history across facets, at every ball on the shell. Measured at seed 1:
// power 3.609 W, shoulder 108.5 deg, toe -35.6 deg (the references: 3.619 +- 0.049,
// 109.1 +- 1.4, -36.3 +- 1.5). It fails on a dodecagon (toe -20.9 deg) and when the analytic
// shell still touches behind the mesh (the shell then takes 0.16 of the 0.37 N m).
TEST(DemReferences, FineStlShellMatchesTheAnalyticShell) {
  const nlohmann::json ref = references().at("quick_dem");
  Scratch s;
  const std::string case_file = case_with_tool_liner(
      ref, s, "shell --radius 0.15 --length 0.05 --around 720", "stl_shell", "shell");
  ASSERT_FALSE(case_file.empty());

  const nlohmann::json sum = run_configuration(ref, s / "out", case_file);
  ASSERT_FALSE(sum.empty());
  expect_within_references("quick_dem", charge_figures(sum),
                           {"power_W", "shoulder_angle_deg", "toe_angle_deg", "coc_x_m", "coc_y_m",
                            "contacts_per_particle", "mill_loading"});
  // The mesh is the shell: the analytic shell takes nothing, and the drive's torque is the
  // mesh's and the end plates'.
  EXPECT_EQ(sum.at("torque_by_part_Nm").at("shell").get<double>(), 0.0);
  const double mesh = sum.at("torque_by_liner_Nm").at("stl_shell");
  const double plates = sum.at("torque_by_part_Nm").at("end_plates");
  EXPECT_NEAR(mesh + plates, sum.at("torque_Nm").get<double>(),
              1e-12 * sum.at("torque_Nm").get<double>());
  EXPECT_EQ(sum.at("lost_particles").get<int>(), 0);
}

// Issue 15: STL lifters against the analytic bars. Reference: the lifter mill's stored figures,
// made with the analytic bars (mill.lifters.*), and their tolerances. The liner is the
// tool's prisms of the same trapezoid (8 bars, 15 x 15 mm, faces at 10 deg, the slice's
// 0.025 m), so the charge meets the same walls through the mesh contacts; the bar torque then
// comes from the liner's part, none from the analytic bars. The same bars agree with the
// analytic ones force by force over 500 steps (DemLiner.*); this run checks the charge over
// the regression window, where a sum in another order already moves the trajectory.
TEST(DemReferences, StlLiftersMatchTheAnalyticBars) {
  const nlohmann::json ref = references().at("lifters_dem");
  Scratch s;
  const std::string case_file = case_with_tool_liner(
      ref, s,
      "lifters --radius 0.15 --length 0.025 --count 8 --height 0.015 --width 0.015 "
      "--face-angle-deg 10",
      "stl_lifters", "none");
  ASSERT_FALSE(case_file.empty());
  const nlohmann::json sum = run_configuration(ref, s / "out", case_file, "mill.lifters.");
  ASSERT_FALSE(sum.empty());
  expect_within_references("lifters_dem", charge_figures(sum),
                           {"power_W", "shoulder_angle_deg", "toe_angle_deg", "coc_x_m", "coc_y_m",
                            "contacts_per_particle", "mill_loading"});
  EXPECT_EQ(sum.at("torque_by_part_Nm").at("lifters").get<double>(), 0.0) << "no analytic bars";
  EXPECT_GT(sum.at("torque_by_liner_Nm").at("stl_lifters").get<double>(), 0.0);
}

}  // namespace
