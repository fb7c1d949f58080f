// The case file's [[mill.liner]] tables (docs/geometry.md, section 4): parsed into the Case's
// LinerSpecs with their defaults and the file resolved against the case file's folder; every
// bad table a one-line error naming the source, the key (with its table index), the value and
// what was expected; the fluid models take them in the mill frame only.
#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "core/case.hpp"

namespace millsim {
namespace {

const std::string vof_case = R"(
model = "vof"
[mill]
diameter = 0.3
length = 0.05
speed = 4.852
[[mill.liner]]
file = "liners/bars.stl"
units = "mm"
part = "bars"
[[mill.liner]]
file = "/abs/wave.stl"
units = "m"
part = "wave"
rotation_deg = 9.0
offset = [0.001, -0.002, 0]
crease_angle_deg = 20
[slurry]
fill_fraction = 0.15
[fluid]
cell_size = 0.01
[time]
end = 1.0
)";

std::string error_of(const std::string& text, const std::vector<std::string>& overrides = {}) {
  try {
    case_from_text(text, "/cases/quick/case.toml", overrides);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

// `text` with `from` replaced by `to` (once; the fragment must be there).
std::string with(const std::string& from, const std::string& to, std::string text = vof_case) {
  const auto at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  if (at != std::string::npos) text.replace(at, from.size(), to);
  return text;
}

void expect_error(const std::string& message, const std::string& key, const std::string& part) {
  EXPECT_NE(message.find(key), std::string::npos) << "should name " << key << ": " << message;
  EXPECT_NE(message.find(part), std::string::npos) << "should say " << part << ": " << message;
  EXPECT_EQ(message.find('\n'), std::string::npos) << "one line: " << message;
}

TEST(CaseLiners, TablesBecomeLinerSpecs) {
  const Case c = case_from_text(vof_case, "/cases/quick/case.toml");
  ASSERT_EQ(c.mill.liners.size(), 2u);
  const LinerSpec& a = c.mill.liners[0];
  EXPECT_EQ(a.file, "/cases/quick/liners/bars.stl") << "relative to the case file's folder";
  EXPECT_EQ(a.units, "mm");
  EXPECT_EQ(a.part, "bars");
  EXPECT_EQ(a.rotation_deg, 0.0);
  EXPECT_EQ(a.offset.x, 0.0);
  EXPECT_EQ(a.crease_angle_deg, default_crease_angle_deg);
  EXPECT_FALSE(a.replaces_shell) << "liners sit on the analytic shell by default";
  const LinerSpec& b = c.mill.liners[1];
  EXPECT_EQ(b.file, "/abs/wave.stl");
  EXPECT_EQ(b.rotation_deg, 9.0);
  EXPECT_EQ(b.offset.x, 0.001);
  EXPECT_EQ(b.offset.y, -0.002);
  EXPECT_EQ(b.crease_angle_deg, 20.0);
  EXPECT_EQ(c.fluid.frame, "mill") << "frame auto is the mill's with liners";

  // The resolved case (DIR/case.toml, what resume reads) holds the absolute file and the
  // defaults, and reads back to the same liners.
  EXPECT_NE(c.resolved_toml.find("/cases/quick/liners/bars.stl"), std::string::npos)
      << c.resolved_toml;
  const Case back = case_from_text(c.resolved_toml, "/elsewhere/out/case.toml");
  ASSERT_EQ(back.mill.liners.size(), 2u);
  EXPECT_EQ(back.mill.liners[0].file, a.file);
  EXPECT_EQ(back.mill.liners[0].crease_angle_deg, a.crease_angle_deg);
  EXPECT_EQ(back.mill.liners[1].offset.y, b.offset.y);
  EXPECT_EQ(back.resolved_toml, c.resolved_toml);
}

TEST(CaseLiners, ACaseWithoutLinersHasNone) {
  const std::string text = vof_case.substr(0, vof_case.find("[[mill.liner]]")) +
                           vof_case.substr(vof_case.find("[slurry]"));
  const Case c = case_from_text(text, "case.toml");
  EXPECT_TRUE(c.mill.liners.empty());
  EXPECT_EQ(c.fluid.frame, "lab");
  EXPECT_EQ(c.resolved_toml.find("liner"), std::string::npos) << c.resolved_toml;
}

TEST(CaseLiners, BadTablesAreOneLineErrors) {
  expect_error(error_of(with("units = \"mm\"", "units = \"cm\"")), "mill.liner[0].units = \"cm\"",
               "expected one of \"m\", \"mm\"");
  expect_error(error_of(with("units = \"mm\"\n", "")), "mill.liner[0].units is missing",
               "expected one of");
  expect_error(error_of(with("part = \"wave\"", "part = \"bars\"")),
               "mill.liner[1].part = \"bars\"", "a part name no other liner has");
  expect_error(error_of(with("part = \"bars\"", "part = \"shell\"")), "mill.liner[0].part",
               "other than the analytic parts'");
  expect_error(error_of(with("part = \"bars\"", "part = \"lifter_3\"")), "mill.liner[0].part",
               "other than the analytic parts'");
  expect_error(error_of(with("offset = [0.001, -0.002, 0]", "offset = [0.001, 0]")),
               "mill.liner[1].offset = [ 0.001, 0 ]", "an array of 3 finite numbers");
  expect_error(error_of(with("crease_angle_deg = 20", "crease_angle_deg = 120")),
               "mill.liner[1].crease_angle_deg = 120", "expected a number in (0, 90]");
  expect_error(error_of(with("file = \"liners/bars.stl\"", "file = 3")), "mill.liner[0].file = 3",
               "expected a string");
  expect_error(error_of(with("part = \"wave\"", "part = \"wave\"\ncolour = \"red\"")),
               "mill.liner[1].colour", "unknown key");
  // A single [mill.liner] table instead of an array of them.
  expect_error(error_of(with("[[mill.liner]]\nfile = \"/abs", "[mill.liner]\nfile = \"/abs",
                             with("[[mill.liner]]\nfile = \"liners/bars.stl\"\nunits = \"mm\"\n"
                                  "part = \"bars\"\n",
                                  ""))),
               ": mill.liner.", "inside [[mill.liner]] tables");
  // The tables are not reachable with --set.
  expect_error(error_of(vof_case, {"mill.liner[0].units=m"}), "--set mill.liner[0].units=m",
               "cannot be changed with --set");
}

// `replaces = "shell"` makes one liner the shell (docs/geometry.md, section 4).
TEST(CaseLiners, OneLinerMayReplaceTheShell) {
  const Case c = case_from_text(with("part = \"wave\"", "part = \"wave\"\nreplaces = \"shell\""),
                                "/cases/quick/case.toml");
  ASSERT_EQ(c.mill.liners.size(), 2u);
  EXPECT_FALSE(c.mill.liners[0].replaces_shell);
  EXPECT_TRUE(c.mill.liners[1].replaces_shell);
  EXPECT_TRUE(case_from_text(c.resolved_toml, "/out/case.toml").mill.liners[1].replaces_shell)
      << "the resolved case (what resume reads) keeps it";
  expect_error(error_of(with("part = \"wave\"", "part = \"wave\"\nreplaces = \"ends\"")),
               "mill.liner[1].replaces = \"ends\"", "expected one of \"none\", \"shell\"");
  const std::string both = with("part = \"bars\"", "part = \"bars\"\nreplaces = \"shell\"",
                                with("part = \"wave\"", "part = \"wave\"\nreplaces = \"shell\""));
  expect_error(error_of(both), "mill.liner[1].replaces = \"shell\"",
               "one liner replaces the shell");
}

// Every model with a fluid takes liners in the mill frame (docs/coupling.md section 9 for the
// coupled ones); the lab frame is refused, since there the liners would move through the grid.
TEST(CaseLiners, FluidModelsTakeLinersInTheMillFrameOnly) {
  const std::string charge =
      "[particles]\ncount = 100\ndiameter = 0.005\ndensity = 2200.0\nyoungs_modulus = 5.0e7\n"
      "fill.radius = 0.1\nfill.length = 0.04\n"
      "[contact]\nrestitution = 0.8\nfriction_particle = 0.52\nfriction_wall = 0.306\n";
  for (const char* model : {"vof", "one_way", "two_way"}) {
    const std::string text =
        with("model = \"vof\"", std::string("model = \"") + model + "\"") + charge;
    EXPECT_EQ(error_of(text), "") << model;
    EXPECT_EQ(case_from_text(text, "/cases/quick/case.toml", {}).fluid.frame, "mill") << model;
    expect_error(error_of(text, {"fluid.frame=lab"}), "fluid.frame = \"lab\"",
                 "mill or auto with [[mill.liner]]");
  }
}

// The DEM sums each liner's torque apart, in max_dem_liners classes: a ninth table is refused
// wherever there are balls, and taken by the pure fluid.
TEST(CaseLiners, ModelsWithBallsTakeAtMostEightLiners) {
  std::string tables;
  for (int k = 0; k <= max_dem_liners; ++k)
    tables += "[[mill.liner]]\nfile = \"l" + std::to_string(k) +
              ".stl\"\nunits = \"m\"\npart = \"p" + std::to_string(k) + "\"\n";
  const std::string charge =
      "[particles]\ncount = 100\ndiameter = 0.005\ndensity = 2200.0\nyoungs_modulus = 5.0e7\n"
      "fill.radius = 0.1\nfill.length = 0.04\n"
      "[contact]\nrestitution = 0.8\nfriction_particle = 0.52\nfriction_wall = 0.306\n";
  const std::string nine = with("[[mill.liner]]", tables + "[[mill.liner]]");
  EXPECT_EQ(error_of(nine), "") << "vof";
  for (const char* model : {"dem", "one_way", "two_way"})
    expect_error(
        error_of(with("model = \"vof\"", std::string("model = \"") + model + "\"", nine) + charge),
        "mill.liner[8].file", "at most 8 [[mill.liner]] tables with balls");
}

TEST(CaseLiners, DescribeListsTheTableKeys) {
  const std::string d = case_schema().describe();
  EXPECT_NE(d.find("mill.liner  (array of tables)"), std::string::npos) << d;
  EXPECT_NE(d.find("mill.liner.units  (string, in each [[mill.liner]] table)"), std::string::npos)
      << d;
  EXPECT_NE(d.find("mill.liner.offset  (array of 3 numbers, m, in each [[mill.liner]] table)"),
            std::string::npos)
      << d;
}

}  // namespace
}  // namespace millsim
