// The wear cells of the analytic parts (dem/wear.hpp), the wear formulas
// (dem/wear_kernels.hpp) and the [wear] keys of the case file.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "core/case.hpp"
#include "dem/wear.hpp"
#include "dem/wear_kernels.hpp"

namespace millsim {
namespace {

MillSpec bar_mill() {
  MillSpec s;
  s.radius = 0.15;
  s.length = 0.05;
  s.lifter_count = 4;
  s.lifter_height = 0.015;
  s.lifter_width = 0.015;
  s.lifter_face_angle_deg = 10.0;
  return s;
}

WearSpec spec() {
  WearSpec w;
  w.enabled = true;
  w.hardness = 5e9;
  w.archard_coefficient = 1e-5;
  w.angle_bins = 36;
  w.axial_bins = 5;
  w.face_bins = 10;
  return w;
}

double part_area(const WearMap& w, const std::string& name) {
  for (const WearPart& p : w.parts())
    if (p.name == name) {
      double a = 0.0;
      for (int c = p.first_cell; c < p.first_cell + p.cells; ++c) a += w.cells()[c].area;
      return a;
    }
  return -1.0;
}

// Reference: the surfaces' areas by hand: shell 2 pi R L, an end plate pi R^2, a bar's exposed
// section (two faces of h / cos(angle) and the top w - 2 h tan(angle)) times L.
TEST(WearMap, CellsTileTheAnalyticSurfaces) {
  const Mill mill(bar_mill());
  const WearMap w(spec(), mill, {});
  const double r = 0.15, l = 0.05, h = 0.015, a = 10.0 * M_PI / 180.0;
  ASSERT_EQ(w.parts().size(), 7u);
  EXPECT_NEAR(part_area(w, "shell"), 2.0 * M_PI * r * l, 1e-12);
  EXPECT_NEAR(part_area(w, "low_end"), M_PI * r * r, 1e-12);
  EXPECT_NEAR(part_area(w, "high_end"), M_PI * r * r, 1e-12);
  const double section = 2.0 * h / std::cos(a) + 0.015 - 2.0 * h * std::tan(a);
  EXPECT_NEAR(part_area(w, "lifter_2"), section * l, 1e-12);
  EXPECT_EQ(w.parts()[3].cells, 10 * 5);
}

// Reference: hand-placed points. The shell at the mill-frame angle -12 degrees and z = 1 mm:
// angle bin 168 / 10 -> 16, axial bin 2.6 -> 2 of 5; an end plate at radius 0.1 m: radial bin
// 3; bar 0 (at the bottom, its leading face on +x): the leading face's base is the first of 10
// section bins, the top 1 mm on the leading side of its middle bin 4 (0.475 of the section),
// the trailing face's base the last.
TEST(WearMap, PointsLandInTheirCells) {
  const Mill mill(bar_mill());
  const WearMap w(spec(), mill, {});
  const double r = 0.15, phi = -12.0 * M_PI / 180.0;
  EXPECT_EQ(w.cell(shell_part, {r * std::sin(phi), -r * std::cos(phi), 0.001}, -1), 2 * 36 + 16);
  EXPECT_EQ(w.cell(high_end_part, {0.1 * std::sin(phi), -0.1 * std::cos(phi), 0.025}, -1),
            w.parts()[2].first_cell + 3 * 36 + 16);
  const WearPart& bar = w.parts()[3];
  const auto& corners = mill.lifter_polygons()[0];  // (-w/2, -R), (w/2, -R), top right, top left
  const double z = -0.024;                          // axial bin 0
  EXPECT_EQ(w.cell(lifter_first, {corners[1][0] - 1e-6, -r + 1e-4, z}, -1), bar.first_cell);
  EXPECT_EQ(w.cell(lifter_first, {0.001, corners[2][1], z}, -1), bar.first_cell + 4);
  EXPECT_EQ(w.cell(lifter_first, {corners[0][0] + 1e-6, -r + 1e-4, z}, -1), bar.first_cell + 9);
  EXPECT_EQ(w.cell(lifter_first + 4, {0.0, 0.0, 0.0}, -1), -1) << "beyond the mill's parts";
  // The cell centre of the leading face's first bin faces the direction of rotation (+x).
  EXPECT_GT(w.cells()[bar.first_cell].normal.x, 0.9);
}

// Reference: the formulas by hand. 1 W of friction work with k = 1e-5 on H = 5e9 Pa is
// 2e-15 m3/s; over 1 m2 that is 2e-15 m/s = 7.2e-6 mm per 1000 h.
TEST(WearKernels, ArchardImpactAndDepthRate) {
  EXPECT_DOUBLE_EQ(archard_wear_volume(1e-5, 1.0, 5e9), 2e-15);
  EXPECT_DOUBLE_EQ(impact_wear_volume(2e-5, 0.5, 5e9), 2e-15);
  EXPECT_DOUBLE_EQ(depth_mm_per_1000h(2e-15, 1.0), 7.2e-6);
}

Case wear_case(const std::string& wear, const std::string& model = "dem") {
  const std::string text = "model = \"" + model +
                           "\"\n[mill]\ndiameter = 0.3\nlength = 0.05\nspeed = 4.852\n"
                           "[particles]\ncount = 100\ndiameter = 0.005\ndensity = 2200.0\n"
                           "youngs_modulus = 5e7\nfill.radius = 0.1\nfill.length = 0.04\n"
                           "[contact]\nrestitution = 0.8\nfriction_particle = 0.5\n"
                           "friction_wall = 0.3\n[slurry]\nfill_fraction = 0.1\n"
                           "[fluid]\ncell_size = 0.01\n[time]\nend = 1.0\n[wear]\n" +
                           wear;
  return case_from_text(text, "w.toml");
}

std::string refusal(const std::string& wear, const std::string& model = "dem") {
  try {
    wear_case(wear, model);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "accepted";
}

TEST(CaseWear, KeysAreReadAndBadOnesRefusedOnOneLine) {
  const Case c = wear_case("hardness = 5e9\narchard_coefficient = 1e-5\nangle_bins = 36\n");
  EXPECT_TRUE(c.wear.enabled);
  EXPECT_EQ(c.wear.hardness, 5e9);
  EXPECT_EQ(c.wear.archard_coefficient, 1e-5);
  EXPECT_EQ(c.wear.impact_coefficient, 0.0);
  EXPECT_EQ(c.wear.angle_bins, 36);
  EXPECT_FALSE(wear_case("").wear.enabled);

  // Each: the wear table, the model, the message's start (source, key, and " = " before the
  // value) and its expectation.
  const struct {
    std::string wear, model, key, expected;
  } bad[] = {
      {"hardness = -5e9\narchard_coefficient = 1e-5\n", "dem", "w.toml: wear.hardness = -",
       ": expected a number > 0"},
      {"hardness = 500\narchard_coefficient = 1e-5\n", "dem", "w.toml: wear.hardness = 500",
       ": expected a hardness in Pa in [1e7, 1e11]"},
      {"hardness = 5e9\narchard_coefficient = 2.0\n", "dem", "w.toml: wear.archard_coefficient = 2",
       ": expected a number in [0, 1]"},
      {"hardness = 5e9\nimpact_coefficient = -1e-5\n", "dem", "w.toml: wear.impact_coefficient = -",
       ": expected a number in [0, 1]"},
      {"archard_coefficient = 1e-5\n", "dem", "w.toml: wear.hardness is missing",
       ": expected a hardness (Pa) with wear.archard_coefficient"},
      {"hardness = 5e9\n", "dem", "w.toml: wear.archard_coefficient = 0",
       ": expected a coefficient above 0 here or in wear.impact_coefficient"},
      {"hardness = 5e9\narchard_coefficient = 1e-5\n", "vof", "w.toml: wear.hardness = 5",
       ": expected no [wear] with model = \"vof\""},
      {"hardness = 5e9\narchard_coefficient = 1e-5\nface_bins = 0\n", "dem",
       "w.toml: wear.face_bins = 0", ": expected an integer in [1, 1000]"},
  };
  for (const auto& b : bad) {
    const std::string message = refusal(b.wear, b.model);
    EXPECT_EQ(message.rfind(b.key, 0), 0u) << b.wear << " -> " << message;
    EXPECT_NE(message.find(b.expected), std::string::npos) << b.wear << " -> " << message;
    EXPECT_EQ(message.find('\n'), std::string::npos) << message;
  }
  const std::string described = case_schema().describe();
  for (const char* key : {"wear.hardness", "wear.archard_coefficient", "wear.impact_coefficient",
                          "wear.angle_bins", "wear.axial_bins", "wear.face_bins"})
    EXPECT_NE(described.find(key), std::string::npos) << key;
}

}  // namespace
}  // namespace millsim
