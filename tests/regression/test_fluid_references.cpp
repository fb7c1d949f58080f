// Regression references of the fluid and the coupled models: shortened quick cases against the
// stored means of tests/data/fluid_regression_references.json, written by
// tools/fluid_regression_references.py (which says how each was made).
//
// Tolerance, per figure, from the spread of runs that differ only in what the physics does not
// depend on (or the figure's resolution, if larger):
// - for pure VOF, 4 sample standard deviations over cell sizes of 0.88 to 1.12 times the one
//   run here in steps of 0.03 (the grid spread: the mill's cut cells and the interface fall
//   differently on each grid, which moves the drive torque by about 7 % (one sigma) on this
//   coarse slice; a scheme of the same order may move a figure by about that much);
// - for the coupled models, insertion seeds 2-13 (the run-to-run spread; seed 1 is run here):
//   the half-width of the prediction interval of one more run, t s sqrt(1 + 1/12), Student's t
//   at a two-sided 1 % over the configuration's figures (as tests/regression/
//   test_dem_references.cpp). The first version took 4 s of seeds 2-7: the unchanged solver
//   then failed, the one-way surface at x = 0 of seed 1 lying 5.5 s off after a change of
//   the charge's summation order only (the same code on 1 thread instead of 2 lay 4.8 s off).
// The figures: the drive torque (and the fluid's share of it when coupled), the slurry's centre
// of mass, the averaged free surface's height at five x, the two-way charge's shoulder, toe and
// loading. A reference changes only with a reason in the commit message.
//
// Each fails on a deliberate physics change (tools/fluid_regression_references.py --set):
// mill.speed 4.852 -> 3.5 rad/s moves both VOF torques by -1.5 tolerances; in the one-way
// model mill.speed 4.0 moves the slurry's centre of mass by -5.5 in x, and a slurry fill of
// 0.17 instead of 0.15 by -3.1 in x and the surface at x = 0 by +1.6; a slurry density of 1400
// instead of 1280 kg/m3 moves the two-way torque by -1.1. Not caught with the tolerances of
// twelve seeds: coupling.drag = di_felice (the one-way surface at x = 0 moves by +0.65, 2.3 mm
// on seed 1, within the run-to-run spread of this 0.2 s window). (The laminar
// torque of this grid does not see the slurry viscosity: doubling it changes the torque by
// 0.1 %, since the 1 mm Stokes layer is far below the 7.5 mm cells.)
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "cli_support.hpp"

namespace fs = std::filesystem;

namespace {

using namespace millsim::cli_test;

const nlohmann::json& references() {
  static const nlohmann::json refs = nlohmann::json::parse(
      slurp(fs::path(source) / "tests/data/fluid_regression_references.json"));
  return refs;
}

// y of the averaged free surface at x, linear between the map's columns (NaN if it does not
// reach x).
double surface_height(const fs::path& csv, double x) {
  std::istringstream in(slurp(csv));
  std::string line;
  std::getline(in, line);
  std::vector<std::pair<double, double>> points;
  while (std::getline(in, line)) {
    const auto comma = line.find(',');
    points.emplace_back(std::stod(line.substr(0, comma)), std::stod(line.substr(comma + 1)));
  }
  for (std::size_t k = 0; k + 1 < points.size(); ++k) {
    const auto [x0, y0] = points[k];
    const auto [x1, y1] = points[k + 1];
    if (x0 <= x && x <= x1) return y0 + (y1 - y0) * (x - x0) / (x1 - x0);
  }
  return std::nan("");
}

// The figure of this run that the reference file names `key`.
double figure(const nlohmann::json& s, const fs::path& out, const std::string& key) {
  if (key == "slurry_com_x_m") return s["slurry_centre_of_mass_m"][0];
  if (key == "slurry_com_y_m") return s["slurry_centre_of_mass_m"][1];
  const std::string surface = "surface_y_at_";
  if (key.rfind(surface, 0) == 0)
    return surface_height(out / "profiles/free_surface.csv",
                          std::stod(key.substr(surface.size(), key.size() - surface.size() - 2)));
  return s[key].is_number() ? s[key].get<double>() : std::nan("");
}

void check_against_references(const std::string& name) {
  const nlohmann::json& ref = references().at(name);
  std::string args =
      "run " + source + "/" + ref["case"].get<std::string>() + " --quiet --threads 2 --force";
  for (const auto& o : ref["overrides"]) args += " --set " + o.get<std::string>();
  if (ref["spread"] == "grid") {
    std::ostringstream h;
    h << ref["cell_size"].get<double>();
    args += " --set fluid.cell_size=" + h.str();
  } else {
    args += " --set particles.seed=" + std::to_string(ref["seed"].get<int>());
  }
  Scratch s;
  const fs::path out = s / "out";
  const Result r = run(args + " --out " + out.string());
  ASSERT_EQ(r.code, 0) << r.output;
  const nlohmann::json sm = summary(out);
  for (const auto& [key, entry] : ref["figures"].items()) {
    const double value = figure(sm, out, key);
    const double mean = entry["mean"], tolerance = entry["tolerance"];
    EXPECT_NEAR(value, mean, tolerance)
        << name << ": " << key << " = " << value << ", reference " << mean << " +- " << tolerance
        << " (" << (value - mean) / tolerance << " tolerances; " << ref["spread"].get<std::string>()
        << " spread, tools/fluid_regression_references.py)";
  }
}

TEST(FluidReferences, QuickVofLaminar) {
  check_against_references("quick_vof");
}

TEST(FluidReferences, QuickVofRealizableKEpsilon) {
  check_against_references("quick_vof_k_epsilon");
}

TEST(FluidReferences, QuickOneWay) {
  check_against_references("quick_one_way");
}

TEST(FluidReferences, QuickTwoWay) {
  check_against_references("quick_two_way");
}

}  // namespace
