// The command line with [[mill.liner]] (docs/geometry.md, sections 4, 5 and 8): `check` reads
// the quick liner case and its mesh; the pure-VOF model runs it in the mill frame, where the
// STL bars stand for vof_lifters.toml's analytic bars (the same open volume to 1e-9 and the
// same drive power to 1e-6: the two walls' distances agree to 4e-11 m and their normals to
// 2e-8, FluidLiner.StlBarsCutLikeTheAnalyticBars; measured 4e-11). The grid is 11 mm, not the
// 10 mm of the other short runs: at 10 mm the tops of the bars at 0, 90, 180 and 270 degrees lie
// exactly on grid faces, and whether such a face is fluid is decided by round-off in the
// analytic bars (the liner's wall puts it on the wall), which moved the power by 17 %. A stop
// and resume changes no bit, and a changed STL refuses to resume; every bad liner is refused
// with one line and nothing written.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "cli_support.hpp"

namespace fs = std::filesystem;

namespace {

using namespace millsim::cli_test;

const std::string short_run =
    " --quiet --threads 2 --set fluid.cell_size=0.011 --set time.settle=0.05 "
    "--set time.end=0.3 --set average.start=0.15 --set output.every=0.1 "
    "--set output.checkpoint_every=0.1 --set output.plots=false";

void write_file(const fs::path& p, const std::string& text) {
  fs::create_directories(p.parent_path());
  std::ofstream(p) << text;
}

// The quick liner case and its mesh copied into `folder` (so that a test may change them).
fs::path copy_liner_case(const fs::path& folder) {
  fs::create_directories(folder / "liners");
  fs::copy_file(source + "/cases/quick/vof_liner.toml", folder / "vof_liner.toml");
  fs::copy_file(source + "/cases/quick/liners/lifters8.stl", folder / "liners" / "lifters8.stl");
  return folder / "vof_liner.toml";
}

TEST(CliLiner, CheckReadsTheQuickLinerCase) {
  const Result r = run("check " + source + "/cases/quick/vof_liner.toml");
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("ok (model vof"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("mill frame, liner lifters of 96 facets"), std::string::npos) << r.output;
}

TEST(CliLiner, StlBarsRunLikeTheAnalyticBarsResumeAndRefuseAChangedMesh) {
  Scratch s;
  const fs::path case_file = copy_liner_case(s / "case");
  const fs::path a = s / "a", b = s / "b", bars = s / "bars";
  const Result r = run("run " + case_file.string() + short_run + " --out " + a.string());
  ASSERT_EQ(r.code, 0) << r.output;
  const auto sa = summary(a);
  EXPECT_EQ(sa["status"], "complete");
  EXPECT_EQ(sa["fluid_frame"], "mill");
  EXPECT_EQ(sa["lifters"], 0);
  ASSERT_EQ(sa["liners"].size(), 1u);
  EXPECT_EQ(sa["liners"][0]["part"], "lifters");
  EXPECT_EQ(sa["liners"][0]["facets"], 96);
  EXPECT_LT(static_cast<double>(sa["slurry_mass_error_rel_max_step"]), 1e-10);
  EXPECT_NE(slurp(a / "case.toml").find((s / "case" / "liners" / "lifters8.stl").string()),
            std::string::npos)
      << "the resolved case names the mesh by its absolute path";
  // The mill's VTK surface carries the liner's facets.
  EXPECT_NE(slurp(a / "vtk" / "mill_000000.vtp").find("<Piece"), std::string::npos);

  const Result analytic = run("run " + source + "/cases/quick/vof_lifters.toml" + short_run +
                              " --out " + bars.string());
  ASSERT_EQ(analytic.code, 0) << analytic.output;
  const auto sl = summary(bars);
  const double volume_a = sa["fluid_open_volume_m3"], volume_l = sl["fluid_open_volume_m3"];
  EXPECT_NEAR(volume_a / volume_l, 1.0, 1e-9) << "the same cut cells as the analytic bars";
  EXPECT_EQ(sa["fluid_cells"], sl["fluid_cells"]);
  EXPECT_NEAR(static_cast<double>(sa["geometry_volume_error_rel"]),
              static_cast<double>(sl["geometry_volume_error_rel"]), 1e-6);
  const double power_a = sa["power_W"], power_l = sl["power_W"];
  std::printf("[ measured ] power with STL bars %.6g W, with the analytic bars %.6g W\n", power_a,
              power_l);
  EXPECT_NEAR(power_a / power_l, 1.0, 1e-6) << "reference: the analytic bars' run";

  const Result stopped =
      run("run " + case_file.string() + short_run + " --out " + b.string() + " --stop-at 0.2");
  ASSERT_EQ(stopped.code, 0) << stopped.output;
  // A changed mesh (here only its name line) is another case: resume refuses it.
  const fs::path stl = s / "case" / "liners" / "lifters8.stl";
  const std::string original = slurp(stl);
  write_file(stl, "solid changed" + original.substr(original.find('\n')));
  const Result refused = run("resume " + b.string() + " --threads 2 --quiet");
  EXPECT_EQ(refused.code, 2) << refused.output;
  EXPECT_NE(refused.output.find("belongs to another case"), std::string::npos) << refused.output;
  write_file(stl, original);
  const Result resumed = run("resume " + b.string() + " --threads 2 --quiet");
  ASSERT_EQ(resumed.code, 0) << resumed.output;
  const auto sb = summary(b);
  EXPECT_EQ(sa["state_digest"], sb["state_digest"]) << "resumed run differs from uninterrupted";
  EXPECT_EQ(sa["power_W"], sb["power_W"]);
}

// One Float64 cell array of a VTK PolyData file written by vtk_writer (raw appended data).
std::vector<double> vtp_cell_array(const std::string& vtp, const std::string& name) {
  const std::size_t tag = vtp.find("Name=\"" + name + "\"");
  if (tag == std::string::npos) return {};
  const std::size_t at = vtp.find("offset=\"", tag) + 8;
  const std::size_t offset = std::stoull(vtp.substr(at, vtp.find('"', at) - at));
  const std::size_t blob = vtp.find("<AppendedData encoding=\"raw\">\n_") + 31 + offset;
  std::uint64_t bytes = 0;
  std::memcpy(&bytes, vtp.data() + blob, sizeof bytes);
  std::vector<double> values(bytes / sizeof(double));
  std::memcpy(values.data(), vtp.data() + blob + sizeof bytes, bytes);
  return values;
}

// The per-part sums of a column of wear/cells.csv, in the file's order.
std::map<std::string, double> part_sums(const std::string& csv, int column) {
  std::map<std::string, double> sums;
  std::istringstream in(csv);
  std::string line;
  std::getline(in, line);  // header
  while (std::getline(in, line)) {
    std::istringstream fields(line);
    std::string part, field;
    std::getline(fields, part, ',');
    for (int k = 1; k <= column; ++k) std::getline(fields, field, ',');
    sums[part] += std::stod(field);
  }
  return sums;
}

// The wear outputs of a run of the quick liner case (its [wear] table): the summary's part
// figures equal the sums of wear/cells.csv (relative 1e-12: the same sums, printed to 17
// digits) and, for the liner, of its facets' cell data in wear/lifters.vtp; the liner's depth
// rates and face profile are there.
void expect_consistent_wear(const fs::path& dir) {
  const auto w = summary(dir)["wear"];
  ASSERT_TRUE(w.is_object()) << "summary.json has no wear";
  const std::string csv = slurp(dir / "wear" / "cells.csv");
  const auto shear = part_sums(csv, 9), impact = part_sums(csv, 10);
  for (const char* part : {"shell", "low_end", "high_end", "lifters"}) {
    ASSERT_TRUE(w["by_part"].contains(part)) << part;
    const double s = w["by_part"][part]["shear_work_rate_W"];
    const double e = w["by_part"][part]["impact_energy_rate_W"];
    EXPECT_NEAR(shear.at(part), s, 1e-12 * s) << part << ": reference the cells' sum";
    EXPECT_NEAR(impact.at(part), e, 1e-12 * e) << part << ": reference the cells' sum";
  }
  const std::string vtp = slurp(dir / "wear" / "lifters.vtp");
  const std::vector<double> facets = vtp_cell_array(vtp, "shear_work_rate_W");
  ASSERT_EQ(facets.size(), 96u) << "one value per facet of lifters8.stl";
  double facet_sum = 0.0;
  for (const double f : facets) facet_sum += f;
  const double liner = w["by_part"]["lifters"]["shear_work_rate_W"];
  EXPECT_NEAR(facet_sum, liner, 1e-12 * liner) << "reference: the summary's liner figure";
  EXPECT_EQ(vtp_cell_array(vtp, "wear_depth_rate_mm_per_1000h").size(), 96u);
  std::printf(
      "[ measured ] friction work %.4g W on the shell, %.4g W on the lifters; impact "
      "%.4g W on the lifters; lifters wear %.4g mm per 1000 h (mean)\n",
      static_cast<double>(w["by_part"]["shell"]["shear_work_rate_W"]), liner,
      static_cast<double>(w["by_part"]["lifters"]["impact_energy_rate_W"]),
      static_cast<double>(w["by_part"]["lifters"]["mean_wear_depth_mm_per_1000h"]));
  EXPECT_GT(liner, 0.0);
  EXPECT_GT(static_cast<double>(w["by_part"]["lifters"]["max_wear_depth_mm_per_1000h"]), 0.0);
  const std::string profile = slurp(dir / "profiles" / "lifter_wear_profile.csv");
  EXPECT_NE(profile.find("lifters,leading,"), std::string::npos) << profile;
}

// The pure DEM with the quick liner case's bars (cases/quick/dem_liner.toml), shortened: 500
// balls, 0.1 s settling and 0.1 s turning. `check` names the liner; the run reports the
// liner's torque by its part name, and the drive torque is the sum of every part's (relative
// 1e-12: the same sum in another order); a stop and resume changes no bit, the wear outputs
// included; the same run without the case's [wear] table gives the same charge (the wear
// accounting changes no force); a checkpoint of the format before the wear sums is refused.
TEST(CliLiner, DemRunsTheQuickLinerCaseAndResumes) {
  const std::string case_file = source + "/cases/quick/dem_liner.toml";
  const Result checked = run("check " + case_file);
  ASSERT_EQ(checked.code, 0) << checked.output;
  EXPECT_NE(checked.output.find("ok (model dem"), std::string::npos) << checked.output;
  EXPECT_NE(checked.output.find("liner lifters of 96 facets"), std::string::npos) << checked.output;
  const std::string dem_run =
      " --quiet --threads 2 --set particles.count=500 --set time.settle=0.1 --set time.end=0.2 "
      "--set average.start=0.12 --set output.every=0.1 --set output.checkpoint_every=0.05 "
      "--set output.vtk=false --set output.plots=false";
  Scratch s;
  const fs::path a = s / "a", b = s / "b";
  const Result r = run("run " + case_file + dem_run + " --out " + a.string());
  ASSERT_EQ(r.code, 0) << r.output;
  const auto sa = summary(a);
  EXPECT_EQ(sa["status"], "complete");
  ASSERT_TRUE(sa["torque_by_liner_Nm"].contains("lifters")) << sa.dump(2);
  const double liner_torque = sa["torque_by_liner_Nm"]["lifters"];
  const double parts = static_cast<double>(sa["torque_by_part_Nm"]["shell"]) +
                       static_cast<double>(sa["torque_by_part_Nm"]["end_plates"]) +
                       static_cast<double>(sa["torque_by_part_Nm"]["lifters"]) + liner_torque;
  const double drive = sa["torque_Nm"];
  std::printf("[ measured ] drive torque %.6g N m, of which the STL liner %.6g N m\n", drive,
              liner_torque);
  EXPECT_NE(liner_torque, 0.0) << "the balls must have met the bars";
  EXPECT_EQ(sa["torque_by_part_Nm"]["lifters"], 0.0) << "no analytic bars in this case";
  EXPECT_NEAR(parts, drive, 1e-12 * std::abs(drive)) << "reference: the sum of the parts";
  EXPECT_NEAR(static_cast<double>(sa["power_by_liner_W"]["lifters"]),
              liner_torque * static_cast<double>(sa["mill_speed_rad_s"]), 1e-12 * std::abs(drive));

  const Result stopped =
      run("run " + case_file + dem_run + " --out " + b.string() + " --stop-at 0.15");
  ASSERT_EQ(stopped.code, 0) << stopped.output;
  const Result resumed = run("resume " + b.string() + " --threads 2 --quiet");
  ASSERT_EQ(resumed.code, 0) << resumed.output;
  const auto sb = summary(b);
  EXPECT_EQ(sa["state_digest"], sb["state_digest"]) << "resumed run differs from uninterrupted";
  EXPECT_EQ(sa["torque_by_liner_Nm"], sb["torque_by_liner_Nm"]);

  expect_consistent_wear(a);
  EXPECT_EQ(sa["wear"], sb["wear"]) << "resumed wear differs from uninterrupted";
  for (const char* file :
       {"wear/cells.csv", "wear/lifters.vtp", "profiles/lifter_wear_profile.csv"})
    EXPECT_EQ(slurp(a / file), slurp(b / file)) << file << ": resumed differs from uninterrupted";

  // The case without its [wear] table (and the mesh named by its absolute path).
  std::string text = slurp(case_file);
  const std::size_t wear = text.find("\n[wear]");
  ASSERT_NE(wear, std::string::npos) << "cases/quick/dem_liner.toml has no [wear]";
  text.erase(wear, text.find("\n[", wear + 1) - wear);
  const std::string mesh = "\"liners/lifters8.stl\"";
  text.replace(text.find(mesh), mesh.size(), "\"" + source + "/cases/quick/liners/lifters8.stl\"");
  const fs::path c = s / "c", unworn = s / "unworn.toml";
  std::ofstream(unworn) << text;
  const Result plain = run("run " + unworn.string() + dem_run + " --out " + c.string());
  ASSERT_EQ(plain.code, 0) << plain.output;
  const auto sc = summary(c);
  EXPECT_TRUE(sc["wear"].is_null());
  EXPECT_FALSE(fs::exists(c / "wear"));
  EXPECT_EQ(sa["state_digest"], sc["state_digest"]) << "the wear accounting changed the charge";

  // A checkpoint of format 2 (before the wear sums) is refused with one line.
  const fs::path state = b / "checkpoint" / "state.bin";
  std::string bytes = slurp(state);
  bytes.replace(0, 8, "MILLCKP2");
  std::ofstream(state, std::ios::binary) << bytes;
  const Result old = run("resume " + b.string() + " --quiet");
  EXPECT_EQ(old.code, 2) << old.output;
  EXPECT_NE(old.output.find("checkpoint format 2; this version reads format 4"), std::string::npos)
      << old.output;
  EXPECT_EQ(std::count(old.output.begin(), old.output.end(), '\n'), 1) << old.output;
}

// One bad input: the case file's text (with the liner table), the meshes to write next to it,
// and what the one-line message must contain.
struct BadLiner {
  std::string name, table, stl, fragment, extra_args;
};

// `replaces = "shell"` in the fluid (docs/geometry.md, sections 4 and 8): the quick VOF mill
// with tools/write_liner_stl.py's inscribed 720-gon as its shell, against the analytic shell
// in the same (mill) frame. Reference: the analytic shell's run. The polygon lies within
// 1.4 um of the shell, which moves only sub-samples that close to it (the 5 mm cells'
// are 0.6 mm apart) and the ghost faces' normals near its vertex lines, so the open volume must be
// the same and the power and the shell's torque within 1 % (measured: 0.4 % and 1e-4 at 0.6 s); the
// fluid's torque on the shell moves to the mesh, none is left on the analytic shell.
TEST(CliLiner, FluidTakesAMeshThatReplacesTheShell) {
  Scratch s;
  ASSERT_EQ(std::system(("/usr/bin/python3 " + source + "/tools/write_liner_stl.py shell " +
                         (s / "shell720.stl").string() +
                         " --radius 0.15 --length 0.05 --around 720 --units mm > /dev/null")
                            .c_str()),
            0);
  std::string text = slurp(fs::path(source) / "cases/quick/vof.toml");
  text.insert(text.find("[slurry]"),
              "[[mill.liner]]\nfile = \"shell720.stl\"\nunits = \"mm\"\n"
              "part = \"stl_shell\"\nreplaces = \"shell\"\n\n");
  write_file(s / "vof_shell.toml", text);
  const std::string window =
      " --quiet --threads 2 --set time.end=0.6 --set average.start=0.4 --set output.vtk=false "
      "--set output.plots=false --out ";
  const Result mesh =
      run("run " + (s / "vof_shell.toml").string() + window + (s / "mesh").string());
  ASSERT_EQ(mesh.code, 0) << mesh.output;
  const Result analytic = run("run " + source + "/cases/quick/vof.toml --set fluid.frame=mill" +
                              window + (s / "analytic").string());
  ASSERT_EQ(analytic.code, 0) << analytic.output;
  const nlohmann::json m = summary(s / "mesh"), a = summary(s / "analytic");
  EXPECT_EQ(m.at("fluid_frame"), "mill");
  EXPECT_EQ(m.at("fluid_open_volume_m3").get<double>(), a.at("fluid_open_volume_m3").get<double>());
  const double power = a.at("power_W");
  EXPECT_NEAR(m.at("power_W").get<double>(), power, 0.01 * power);
  const double shell = a.at("torque_fluid_by_part_Nm").at("shell");
  EXPECT_GT(shell, 0.0);
  EXPECT_NEAR(m.at("torque_fluid_by_liner_Nm").at("stl_shell").get<double>(), shell, 0.01 * shell);
  EXPECT_EQ(m.at("torque_fluid_by_part_Nm").at("shell").get<double>(), 0.0);
  EXPECT_LT(std::abs(m.at("slurry_mass_error_rel").get<double>()), 1e-10);
}

TEST(CliLiner, BadLinersAreOneLineAndWriteNothing) {
  Scratch s;
  const std::string base = slurp(source + "/cases/quick/vof_liner.toml");
  const std::string table =
      "[[mill.liner]]\nfile = \"liners/lifters8.stl\"  # relative to this file's folder\n"
      "units = \"mm\"\npart = \"lifters\"\n";
  ASSERT_NE(base.find(table), std::string::npos) << "cases/quick/vof_liner.toml changed";
  const std::string good_stl = slurp(source + "/cases/quick/liners/lifters8.stl");
  const std::string nan_stl =
      "solid bad\nfacet normal 0 0 1\nouter loop\nvertex 0 -0.14 0\nvertex nan -0.14 0\n"
      "vertex 0 -0.13 0.01\nendloop\nendfacet\nendsolid bad\n";
  const std::string outside_stl =
      "solid far\nfacet normal 0 0 1\nouter loop\nvertex 0 -0.14 0\nvertex 0.01 -0.4 0\n"
      "vertex 0 -0.13 0.01\nendloop\nendfacet\nendsolid far\n";
  const auto liner = [](const std::string& file, const std::string& units) {
    return "[[mill.liner]]\nfile = \"" + file + "\"\nunits = \"" + units + "\"\npart = \"x\"\n";
  };
  const std::vector<BadLiner> cases = {
      {"missing", liner("liners/none.stl", "mm"), "", "none.stl: cannot open", ""},
      {"empty", liner("liners/l.stl", "mm"), "solid e\nendsolid e\n", "l.stl: empty", ""},
      {"nan", liner("liners/l.stl", "m"), nan_stl, "non-finite coordinate", ""},
      {"outside", liner("liners/l.stl", "m"), outside_stl, "lies outside the mill", ""},
      {"units", liner("liners/l.stl", "m"), good_stl, "implausible units", ""},
      {"unit name", liner("liners/l.stl", "cm"), good_stl,
       "mill.liner[0].units = \"cm\": expected one of \"m\", \"mm\"", ""},
      {"lab", table, good_stl, "fluid.frame = \"lab\": expected mill or auto with [[mill.liner]]",
       "--set fluid.frame=lab"},
      {"set", table, good_stl, "cannot be changed with --set", "--set mill.liner[0].units=m"},
  };
  int k = 0;
  for (const BadLiner& bad : cases) {
    const fs::path folder = s / ("case" + std::to_string(k++));
    std::string text = base;
    text.replace(text.find(table), table.size(), bad.table);
    write_file(folder / "case.toml", text);
    if (!bad.stl.empty()) write_file(folder / "liners" / "l.stl", bad.stl);
    if (bad.table == table) write_file(folder / "liners" / "lifters8.stl", bad.stl);
    const fs::path out = folder / "never";
    for (const std::string command : {"run", "check"}) {
      const Result r = run(command + " " + (folder / "case.toml").string() + " " + bad.extra_args +
                           (command == "run" ? " --out " + out.string() : ""));
      EXPECT_EQ(r.code, 2) << bad.name << ": " << r.output;
      EXPECT_EQ(std::count(r.output.begin(), r.output.end(), '\n'), 1) << bad.name << r.output;
      EXPECT_NE(r.output.find(bad.fragment), std::string::npos) << bad.name << ": " << r.output;
      const std::string source_named =
          bad.extra_args.empty() ? (folder / "case.toml").string() : "--set";
      EXPECT_NE(r.output.find(source_named), std::string::npos) << bad.name << ": " << r.output;
      EXPECT_FALSE(fs::exists(out)) << bad.name;
    }
  }
}

}  // namespace
