// tools/write_liner_stl.py (docs/geometry.md, section 6), read back through read_stl and
// TriangleMesh. Reference for the lifters: the analytic bars of `Mill` with the same
// parameters (src/geometry/mill.cpp), whose exact distance the mesh must reproduce to the
// file's print precision. Reference for the wave liner: its profile r(phi) = R - A (1 - cos(n
// phi)) / 2 at the crests, which are vertices of the mesh. Needs /usr/bin/python3 with numpy
// (scripts/install-deps.sh); without them the tests fail.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <random>
#include <string>

#include "geometry/mill.hpp"
#include "geometry/triangle_mesh.hpp"

namespace millsim {
namespace {

namespace fs = std::filesystem;

class LinerTool : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() /
           ("millsim_liner_" + std::to_string(::getpid()) + "_" + info->name());
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  // Runs the tool; returns the path it wrote.
  std::string write(const std::string& arguments, const std::string& name) {
    const std::string out = (dir_ / name).string();
    const std::string command = "/usr/bin/python3 " MILLSIM_SOURCE_DIR
                                "/tools/write_liner_stl.py " +
                                arguments + " " + out + " > /dev/null";
    EXPECT_EQ(std::system(command.c_str()), 0) << command;
    return out;
  }

 private:
  fs::path dir_;
};

TEST_F(LinerTool, LiftersMatchTheAnalyticBars) {
  MillSpec spec;
  spec.radius = 0.15;
  spec.length = 0.335;
  spec.lifter_count = 20;
  spec.lifter_height = 0.02;
  spec.lifter_width = 0.03;
  spec.lifter_face_angle_deg = 10.0;
  const std::string path = write(
      "lifters --radius 0.15 --length 0.335 --count 20 --height 0.02 --width 0.03 "
      "--face-angle-deg 10 --units mm",
      "lifters.stl");
  const StlFile stl = read_stl(path, "mm");
  const TriangleMesh mesh(stl, path);
  EXPECT_EQ(mesh.facet_count(), 20 * 12);  // 4 sides and 2 caps of 2 facets each
  EXPECT_EQ(mesh.vertex_count(), 20 * 8);
  EXPECT_EQ(mesh.boundary_edge_count(), 0);  // every bar is a closed prism

  const Mill mill(spec);
  std::mt19937_64 rng(20);
  std::uniform_real_distribution<double> angle(0.0, 2.0 * M_PI), radius(0.11, 0.15),
      axial(-0.1, 0.1);  // far enough from the ends that no end cap is nearest
  int in_bars = 0;
  for (int q = 0; q < 3000; ++q) {
    const double rho = radius(rng), phi = angle(rng);
    const Vec3 p{rho * std::sin(phi), -rho * std::cos(phi), axial(rng)};
    const double shell_and_ends = std::min(spec.radius - rho, 0.5 * spec.length - std::abs(p.z));
    const double analytic = mill.mill_frame_signed_distance(p);
    const double meshed = std::min(shell_and_ends, mesh.signed_distance(p));
    EXPECT_NEAR(meshed, analytic, 1e-9) << "rho = " << rho << ", phi = " << phi;
    in_bars += analytic < 0.0;
  }
  EXPECT_GT(in_bars, 100);  // the comparison covered the inside of the bars too
}

TEST_F(LinerTool, WaveLinerIsAnOpenInwardTube) {
  const double radius = 0.15, amplitude = 0.01;
  const int waves = 20, around = 400;
  const std::string path = write(
      "wave --radius 0.15 --length 0.335 --waves 20 --amplitude 0.01 "
      "--around 400 --along 2 --units m",
      "wave.stl");
  const TriangleMesh mesh(read_stl(path, "m"), path);
  EXPECT_EQ(mesh.facet_count(), around * 2 * 2);
  EXPECT_EQ(mesh.boundary_edge_count(), 2 * around);  // the open ends
  for (int k = 0; k < waves; ++k) {
    // Crest k, at n phi = pi (2k + 1): the surface bulges towards the axis there, so a point
    // on the crest's ray on the charge side is nearest to the crest vertex. Beyond the crest
    // the neighbouring facets are nearer than the vertex (by the cosine of their slope).
    const double phi = M_PI * (2 * k + 1) / waves;
    const double crest = radius - amplitude, gap = 0.002;
    const auto at = [phi](double rho) {
      return Vec3{rho * std::sin(phi), -rho * std::cos(phi), 0.03};
    };
    // 1e-9 m: the tool prints 10 significant digits.
    EXPECT_NEAR(mesh.signed_distance(at(crest - gap)), gap, 1e-9) << "crest " << k;
    const double beyond = mesh.signed_distance(at(crest + gap));
    EXPECT_LT(beyond, 0.0) << "crest " << k;
    EXPECT_GT(beyond, -gap) << "crest " << k;
  }
  // Normals towards the axis: the trough at 6 o'clock lies at the shell, the charge above it.
  EXPECT_GT(mesh.signed_distance({0.0, -0.14, 0.0}), 0.0);
  EXPECT_LT(mesh.signed_distance({0.0, -0.16, 0.0}), 0.0);
}

// cases/quick/liners/lifters8.stl is the tool's output for the command in
// cases/quick/vof_liner.toml, byte for byte (the committed mesh cannot drift from the tool).
TEST_F(LinerTool, QuickLinerCaseMeshIsTheToolsOutput) {
  const std::string path = write(
      "lifters --radius 0.15 --length 0.05 --count 8 --height 0.015 --width 0.015 "
      "--face-angle-deg 10 --units mm",
      "lifters8.stl");
  const auto slurp = [](const std::string& p) {
    std::ifstream in(p, std::ios::binary);
    return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  };
  const std::string committed = slurp(MILLSIM_SOURCE_DIR "/cases/quick/liners/lifters8.stl");
  EXPECT_FALSE(committed.empty());
  EXPECT_EQ(slurp(path), committed) << "regenerate with the command in cases/quick/vof_liner.toml";
}

}  // namespace
}  // namespace millsim
