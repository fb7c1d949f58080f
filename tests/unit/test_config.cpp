// Case files: every class of input error gives one line naming source, key, value and
// expectation; valid cases give the study's derived values.
#include <gtest/gtest.h>

#include <filesystem>
#include <map>
#include <string>

#include "app/dem_run.hpp"
#include "core/case.hpp"

namespace millsim {
namespace {

const std::string minimal = R"(
model = "dem"
[mill]
diameter = 0.3
length = 0.05
speed = 4.852
[particles]
count = 1000
diameter = 0.005
density = 2200.0
youngs_modulus = 5e7
fill.radius = 0.1
fill.length = 0.04
[contact]
restitution = 0.8
friction_particle = 0.52
friction_wall = 0.306
[time]
end = 1.0
settle = 0.2
)";

// The message of the ConfigError thrown for `overrides`, or "" if none.
std::string error_for(const std::vector<std::string>& overrides,
                      const std::string& text = minimal) {
  try {
    case_from_text(text, "case.toml", overrides);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

void expect_error(const std::vector<std::string>& overrides, const std::string& key,
                  const std::string& fragment) {
  const std::string message = error_for(overrides);
  EXPECT_NE(message.find(key), std::string::npos)
      << "message should name " << key << ": " << message;
  EXPECT_NE(message.find(fragment), std::string::npos)
      << "message should contain '" << fragment << "': " << message;
  EXPECT_EQ(message.find('\n'), std::string::npos) << "one line: " << message;
}

TEST(Config, ValidCaseHasDerivedValues) {
  const Case c = case_from_text(minimal, "case.toml");
  EXPECT_EQ(c.model, "dem");
  EXPECT_DOUBLE_EQ(c.mill.radius, 0.15);
  // 4.852 rad/s is 60 % of sqrt(2 g / D) for D = 0.3 m (the study; cases/README.md).
  EXPECT_NEAR(c.mill.critical_speed_fraction, 0.60, 1e-3);
  EXPECT_DOUBLE_EQ(c.average.start, c.time.settle);  // default window starts at settling
  EXPECT_NEAR(c.time.dem_step, 0.2 * c.time.rayleigh_time, 1e-18);
  EXPECT_DOUBLE_EQ(c.mill.youngs_modulus, c.particles.youngs_modulus);
}

TEST(Config, StudyRayleighTime) {
  // The study (cases/README.md): 5 mm, 2200 kg/m3, E = 3.627e10 Pa, nu = 0.3 give T_R = 3.37e-6 s.
  EXPECT_NEAR(rayleigh_time(0.0025, 2200.0, 3.627e10, 0.3), 3.37e-6, 0.005e-6);
}

TEST(Config, SpeedFromCriticalFraction) {
  std::string text = minimal;
  text.replace(text.find("speed = 4.852"), 13, "critical_speed_fraction = 0.6");
  const Case c = case_from_text(text, "case.toml");
  EXPECT_NEAR(c.mill.angular_velocity, 0.6 * std::sqrt(2 * 9.81 / 0.3), 1e-12);
}

TEST(Config, UnknownKey) {
  std::string text = minimal + "\n[extra]\nfoo = 1\n";
  const std::string m = error_for({}, text);
  EXPECT_NE(m.find("case.toml: extra.foo = 1: unknown key"), std::string::npos) << m;
  expect_error({"particles.colour=3"}, "particles.colour", "unknown key");
}

TEST(Config, WrongType) {
  expect_error({"particles.count=\"many\""}, "particles.count", "expected an integer");
  expect_error({"particles.diameter=abc"}, "particles.diameter", "expected a number");
  expect_error({"output.vtk=1"}, "output.vtk", "true or false");
}

TEST(Config, MissingRequired) {
  std::string text = minimal;
  text.erase(text.find("density = 2200.0"), 16);
  const std::string m = error_for({}, text);
  EXPECT_NE(m.find("particles.density is missing"), std::string::npos) << m;
}

TEST(Config, OutOfRange) {
  expect_error({"particles.diameter=-0.005"}, "particles.diameter = -0.005",
               "expected a number > 0 (m)");
  expect_error({"contact.restitution=0"}, "contact.restitution", "(0, 1]");
  expect_error({"contact.restitution=1.2"}, "contact.restitution = 1.2", "(0, 1]");
  expect_error({"contact.friction_wall=-0.1"}, "contact.friction_wall", ">= 0");
  expect_error({"model=\"lbm\""}, "model", "one of");
}

TEST(Config, OverridesNameTheirOrigin) {
  const std::string m = error_for({"particles.diameter=-1"});
  EXPECT_EQ(m.rfind("--set particles.diameter=-1: ", 0), 0u) << m;
}

TEST(Config, FillRegionOutsideMill) {
  expect_error({"particles.fill.radius=0.2"}, "particles.fill.radius", "inside the mill");
  expect_error({"particles.fill.length=0.06"}, "particles.fill.length", "inside the mill");
}

TEST(Config, TooManyParticles) {
  expect_error({"particles.count=100000"}, "particles.count = 100000", "at most");
}

TEST(Config, StepAboveRayleighTime) {
  expect_error({"time.dem_step=1e-3"}, "time.dem_step = 0.001", "Rayleigh time");
}

TEST(Config, SpeedGivenTwiceOrNever) {
  expect_error({"mill.critical_speed_fraction=0.6"}, "mill.", "exactly one of");
}

TEST(Config, TimesInOrder) {
  expect_error({"time.settle=2"}, "time.settle", "before time.end");
  expect_error({"average.start=1.5"}, "average.start", "before time.end");
}

TEST(Config, Lifters) {
  expect_error({"mill.lifters.count=4"}, "mill.lifters.height", "lifter height");
  expect_error({"mill.lifters.count=4", "mill.lifters.height=0.01", "mill.lifters.width=0.01",
                "mill.lifters.face_angle_deg=40"},
               "mill.lifters.face_angle_deg", "lifter top");
  const Case c = case_from_text(minimal, "case.toml",
                                {"mill.lifters.count=4", "mill.lifters.height=0.01",
                                 "mill.lifters.width=0.02", "mill.lifters.face_angle_deg=20"});
  EXPECT_EQ(c.mill.lifter_count, 4);
  // The balls are inserted clear of the bars.
  expect_error({"mill.lifters.count=4", "mill.lifters.height=0.06", "mill.lifters.width=0.02"},
               "particles.fill.radius", "clear of the lifters");
}

TEST(Config, InvalidToml) {
  const std::string m = error_for({}, "model = \n");
  EXPECT_NE(m.find("case.toml:1: invalid TOML"), std::string::npos) << m;
}

TEST(Config, DescribeListsEveryKey) {
  const std::string d = case_schema().describe();
  for (const auto& k : case_schema().keys()) EXPECT_NE(d.find(k.path), std::string::npos) << k.path;
  EXPECT_NE(d.find("particles.diameter  (number, m)"), std::string::npos) << d;
}

TEST(Config, ResolvedCaseReadsBackIdentically) {
  const Case a = case_from_text(minimal, "case.toml", {"particles.seed=7"});
  const Case b = case_from_text(a.resolved_toml, "resolved.toml");
  EXPECT_EQ(a.resolved_toml, b.resolved_toml);
  EXPECT_EQ(b.particles.seed, 7u);
  EXPECT_DOUBLE_EQ(a.time.dem_step, b.time.dem_step);
}

// Every case shipped in cases/ is valid as `millsim check` validates it (the charge's
// insertion included), is named after its model, and the files of a folder that hold the four
// models differ only in `model` (cases/README.md).
TEST(Config, EveryShippedCaseIsValid) {
  namespace fs = std::filesystem;
  const fs::path root = fs::path(MILLSIM_SOURCE_DIR) / "cases";
  std::map<fs::path, std::map<std::string, std::string>> folders;  // folder -> model -> text
  int checked = 0;
  for (const auto& entry : fs::recursive_directory_iterator(root)) {
    if (entry.path().extension() != ".toml") continue;
    const std::string name = fs::relative(entry.path(), root).string();
    Case c;
    ASSERT_NO_THROW(c = validate_case(entry.path().string(), {})) << name;
    ++checked;
    const std::string stem = entry.path().stem().string();
    // A variant is named <model>_<what>: dem_liner, two_way_lifters.
    std::string named_model;
    for (const std::string model : {"dem", "vof", "one_way", "two_way"})
      if (stem == model || stem.rfind(model + "_", 0) == 0) named_model = model;
    EXPECT_EQ(c.model, named_model) << name;
    // The resolved case without its model line.
    std::string text = c.resolved_toml;
    const auto model_line = text.find("\nmodel = ");
    ASSERT_NE(model_line, std::string::npos) << name;
    text.erase(model_line, text.find('\n', model_line + 1) - model_line);
    if (stem == c.model) folders[entry.path().parent_path()][c.model] = text;
  }
  EXPECT_GE(checked, 10) << "cases/ holds 10 cases: seed/ and quick/ with the four models, "
                            "quick/vof_lifters.toml and quick/vof_liner.toml";
  for (const auto& [folder, models] : folders) {
    ASSERT_EQ(models.size(), 4u) << folder;
    for (const auto& [model, text] : models)
      EXPECT_EQ(text, models.at("dem")) << folder << ": " << model << ".toml differs from "
                                        << "dem.toml in more than `model`";
  }
  const Case seed = load_case((root / "seed" / "dem.toml").string());
  // The study's table 1 (cases/README.md, "The reference study").
  EXPECT_EQ(seed.particles.count, 51920);
  EXPECT_DOUBLE_EQ(seed.mill.radius, 0.15);
  EXPECT_DOUBLE_EQ(seed.mill.length, 0.335);
  EXPECT_NEAR(seed.mill.angular_velocity, 4.852, 5e-4);
  EXPECT_DOUBLE_EQ(seed.particles.diameter, 0.005);
  EXPECT_DOUBLE_EQ(seed.particles.density, 2200.0);
  EXPECT_DOUBLE_EQ(seed.time.dem_step, 1e-6);
  EXPECT_DOUBLE_EQ(seed.contact.restitution, 0.8);
  EXPECT_DOUBLE_EQ(seed.contact.friction_particle, 0.52);
  EXPECT_DOUBLE_EQ(seed.contact.friction_wall, 0.306);
}

}  // namespace
}  // namespace millsim
