// Liners placed in the mill (docs/geometry.md, sections 3-5). Reference: the analytic bars of
// `Mill` (src/geometry/mill.cpp). The tool's STL of the same bars, loaded as a liner, must give
// a ball the same lifter contacts (overlap, normal, point, wall velocity) in a turning mill;
// and misplaced liners must be refused with one line naming the file.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>

#include "geometry/liner.hpp"
#include "geometry/stl_reader.hpp"

namespace millsim {
namespace {

namespace fs = std::filesystem;

LinerSpec spec_of(const std::string& file, const std::string& units,
                  const std::string& part = "p") {
  LinerSpec spec;
  spec.file = file;
  spec.units = units;
  spec.part = part;
  return spec;
}

class LinerPlacement : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() /
           ("millsim_liner_" + std::to_string(::getpid()) + "_" + info->name());
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  const fs::path& dir() const { return dir_; }

  static MillSpec lifter_mill() {
    MillSpec spec;
    spec.radius = 0.15;
    spec.length = 0.335;
    spec.lifter_count = 20;
    spec.lifter_height = 0.02;
    spec.lifter_width = 0.03;
    spec.lifter_face_angle_deg = 10.0;
    return spec;
  }
  static LinerBounds bounds() { return {0.15, 0.335, 0.1, 0.25}; }

  // The tool's lifters for lifter_mill(), in mm, rotated in the file by `file_rotation_deg`.
  std::string write_lifters() {
    const std::string out = (dir_ / "lifters.stl").string();
    const std::string command =
        "/usr/bin/python3 " MILLSIM_SOURCE_DIR "/tools/write_liner_stl.py lifters " + out +
        " --radius 0.15 --length 0.335 --count 20 --height 0.02 "
        "--width 0.03 --face-angle-deg 10 --units mm > /dev/null";
    EXPECT_EQ(std::system(command.c_str()), 0) << command;
    return out;
  }

  // An ASCII STL of the given facets, in metres.
  std::string write_stl(const std::string& name, const std::vector<Triangle>& facets) {
    const std::string path = (dir_ / name).string();
    std::ofstream out(path);
    out.precision(17);
    out << "solid t\n";
    for (const Triangle& t : facets) {
      out << "facet normal 0 0 0\nouter loop\n";
      for (const Vec3& v : t) out << "vertex " << v.x << " " << v.y << " " << v.z << "\n";
      out << "endloop\nendfacet\n";
    }
    out << "endsolid t\n";
    return path;
  }

  static std::string error_of(const LinerSpec& spec, const LinerBounds& b) {
    try {
      load_liner(spec, "", b);
    } catch (const MeshError& e) {
      return e.what();
    }
    return "";
  }

 private:
  fs::path dir_;
};

TEST_F(LinerPlacement, StlLiftersGiveTheAnalyticBarsContacts) {
  const LinerSpec spec = spec_of(write_lifters(), "mm", "lifters");
  const Liner liner = load_liner(spec, "", bounds());
  EXPECT_EQ(liner.part(), "lifters");
  const double angle = 0.7, omega = 4.852, r = 0.0025;
  Mill turning(lifter_mill());
  turning.set_motion(angle, omega);

  std::mt19937_64 rng(15);
  std::uniform_real_distribution<double> phi(0.0, 2.0 * M_PI), rho(0.15 - 0.02 - r, 0.15 - r),
      z(-0.1, 0.1);
  int compared = 0;
  for (int q = 0; q < 20000; ++q) {
    const double a = phi(rng), b = rho(rng);
    const Vec3 centre{b * std::cos(a), b * std::sin(a), z(rng)};
    // A centre deeper than the ball's radius inside a bar: the analytic bar still pushes it
    // out, a mesh no longer sees it (docs/geometry.md, section 3). Not compared.
    if (turning.signed_distance(centre) < -0.5 * r) continue;
    WallHit analytic_hits[max_wall_hits], mesh_hits[max_wall_hits];
    const int all = turning.contacts(centre, r, analytic_hits);
    std::vector<WallHit> analytic;
    for (int k = 0; k < all; ++k)
      if (analytic_hits[k].part >= lifter_first) analytic.push_back(analytic_hits[k]);
    const int n = liner.contacts(centre, r, angle, omega, lifter_first, mesh_hits, max_wall_hits);
    ASSERT_EQ(n, static_cast<int>(analytic.size())) << "query " << q;
    for (const WallHit& h : analytic) {
      // The mesh contact at the same place (one per bar).
      const WallHit* match = &mesh_hits[0];
      for (int k = 1; k < n; ++k)
        if (norm(mesh_hits[k].point - h.point) < norm(match->point - h.point))
          match = &mesh_hits[k];
      // 1e-9 m: the tool prints 10 significant digits (of mm).
      EXPECT_NEAR(match->overlap, h.overlap, 1e-9) << "query " << q;
      EXPECT_LT(norm(match->point - h.point), 1e-9) << "query " << q;
      EXPECT_LT(norm(match->normal - h.normal), 1e-6) << "query " << q;
      EXPECT_LT(norm(match->wall_velocity - h.wall_velocity), 1e-8) << "query " << q;
      EXPECT_EQ(match->wall_spin.z, omega);
      ++compared;
    }
  }
  EXPECT_GT(compared, 1000);  // faces, top corners and the inside of the bars were met
}

// The wall stage's facet cache (FacetCache, Liner::contacts) must give the tree's contacts bit
// for bit: a ball wandering in steps of 5-200 um among the tool's 20 bars and over flat meshes,
// so that it stays in the cache's slack for a while and then leaves it: over 2 mm facets it
// travels 8 mm (a stale list would miss the facets it reaches), over 0.4 mm facets more are
// near than the cache holds (its overflow path). Compared: every field of every hit.
TEST_F(LinerPlacement, FacetCacheGivesTheTreesContacts) {
  const double y = -0.1, r = 0.0025;
  const auto flat_mesh = [&](double cell, int half) {
    std::vector<Triangle> facets;
    for (int i = -half; i < half; ++i)
      for (int k = -half; k < half; ++k) {
        const Vec3 a{cell * i, y, cell * k}, b{cell * i, y, cell * (k + 1)},
            c{cell * (i + 1), y, cell * k}, d{cell * (i + 1), y, cell * (k + 1)};
        facets.push_back({a, b, c});
        facets.push_back({c, b, d});
      }
    return Liner(TriangleMesh(facets, "flat"), "flat", default_crease_angle_deg);
  };
  const Liner lifters = load_liner(spec_of(write_lifters(), "mm", "lifters"), "", bounds());
  const Liner coarse = flat_mesh(0.002, 8), fine = flat_mesh(4e-4, 20);
  const double c = std::cos(0.7), s = std::sin(0.7), omega = 4.852;
  std::mt19937_64 rng(21);
  std::uniform_real_distribution<double> unit(-1.0, 1.0), size(5e-6, 2e-4);
  const struct {
    const Liner* liner;
    Vec3 start;  // mill frame
    bool pressed;
    double wander;
  } walks[] = {{&lifters, {0.0, -0.1322, 0.0}, false, 0.002},
               {&coarse, {0.0, y + r, 0.0}, true, 0.008},
               {&fine, {0.0, y + r, 0.0}, true, 0.002}};
  for (const auto& walk : walks) {
    FacetCache cache;
    MeshContactScratch cached_scratch, tree_scratch;
    Vec3 offset;
    int touched = 0, overflowed = 0, refills = 0;
    double last_reach_centre_x = 1e300;
    for (int step = 0; step < 4000; ++step) {
      Vec3 move{unit(rng), walk.pressed ? 0.0 : unit(rng), unit(rng)};
      offset += (size(rng) / norm(move)) * move;
      if (norm(offset) > walk.wander) offset = Vec3{};  // back to the start now and then
      Vec3 at = walk.start + offset;
      if (walk.pressed) at.y = y + r - 1e-5 * (1.5 + 0.5 * unit(rng));    // pressed on the mesh
      const Vec3 centre{c * at.x - s * at.y, s * at.x + c * at.y, at.z};  // lab
      WallHit with[max_wall_hits], without[max_wall_hits];
      const int n = walk.liner->contacts(centre, r, c, s, omega, 3, with, max_wall_hits,
                                         cached_scratch, &cache);
      const int m =
          walk.liner->contacts(centre, r, c, s, omega, 3, without, max_wall_hits, tree_scratch);
      ASSERT_EQ(n, m) << walk.liner->part() << " step " << step;
      for (int k = 0; k < n; ++k) {
        EXPECT_EQ(with[k].facet, without[k].facet);
        EXPECT_EQ(with[k].overlap, without[k].overlap);
        for (int d = 0; d < 3; ++d) {
          EXPECT_EQ(with[k].normal[d], without[k].normal[d]);
          EXPECT_EQ(with[k].point[d], without[k].point[d]);
          EXPECT_EQ(with[k].wall_velocity[d], without[k].wall_velocity[d]);
        }
      }
      touched += n > 0;
      overflowed += cache.count < 0;
      refills += cache.centre.x != last_reach_centre_x;
      last_reach_centre_x = cache.centre.x;
    }
    std::printf("[%s] touched %d of 4000 steps, cache refilled %d times, overflowed %d\n",
                walk.liner->part().c_str(), touched, refills, overflowed);
    EXPECT_GT(touched, 1000) << walk.liner->part() << ": the walk must touch the mesh";
    EXPECT_GT(refills, 10) << walk.liner->part() << ": the walk must leave the slack";
    EXPECT_LT(refills, 2000) << walk.liner->part() << ": and stay in it for a while";
    if (walk.liner == &fine) {
      EXPECT_EQ(overflowed, 4000) << "more facets near than it holds";
    }
    if (walk.liner == &coarse) {
      EXPECT_EQ(overflowed, 0);
    }
  }
}

TEST_F(LinerPlacement, RotationAndOffsetPlaceTheMesh) {
  // One facet at x = 0.1; turned by 90 degrees about +z it lies at y = 0.1, then offset in z.
  const Triangle t{Vec3{0.1, -0.01, 0.0}, Vec3{0.1, 0.01, 0.0}, Vec3{0.1, 0.0, 0.01}};
  LinerSpec spec = spec_of(write_stl("one.stl", {t}), "m", "plate");
  spec.rotation_deg = 90.0;
  spec.offset = {0.0, 0.0, 0.02};
  const Liner liner = load_liner(spec, "", bounds());
  ASSERT_EQ(liner.mesh().vertex_count(), 3);
  EXPECT_NEAR(liner.mesh().vertex(0).x, 0.01, 1e-15);
  EXPECT_NEAR(liner.mesh().vertex(0).y, 0.1, 1e-15);
  EXPECT_NEAR(liner.mesh().vertex(2).z, 0.03, 1e-15);
  // The facet's normal (+x before the turn, by the vertex order) turned to +y.
  EXPECT_NEAR(liner.mesh().facet_normal(0).y, 1.0, 1e-15);
  // A relative file name is taken from the base folder.
  spec.file = "one.stl";
  EXPECT_EQ(load_liner(spec, dir().string(), bounds()).mesh().facet_count(), 1);
}

// The VTK output's mill surface (the DEM's and the fluid's): the analytic mill's triangles, then
// each liner's facets, turned with the mill. Reference: the facet placed above at
// (0.01, 0.1, 0.02) turned by the mill's angle, 90 degrees about +z, lies at (-0.1, 0.01, 0.02).
TEST_F(LinerPlacement, SurfaceMeshDrawsTheLinersTurnedWithTheMill) {
  const Triangle t{Vec3{0.1, -0.01, 0.0}, Vec3{0.1, 0.01, 0.0}, Vec3{0.1, 0.0, 0.01}};
  LinerSpec spec = spec_of(write_stl("one.stl", {t}), "m", "plate");
  spec.rotation_deg = 90.0;
  spec.offset = {0.0, 0.0, 0.02};
  const std::vector<Liner> liners{load_liner(spec, "", bounds())};
  Mill mill(lifter_mill());
  mill.set_motion(0.5 * M_PI, 0.0);
  const SurfaceMesh bare = mill_surface_mesh(mill), walls = mill_surface_mesh(mill, liners);
  ASSERT_EQ(walls.points.size(), bare.points.size() + 3);
  ASSERT_EQ(walls.triangles.size(), bare.triangles.size() + 1);
  const int first = static_cast<int>(bare.points.size());
  EXPECT_EQ(walls.triangles.back()[0], first);
  EXPECT_EQ(walls.triangles.back()[2], first + 2);
  const Vec3& p = walls.points[first];
  EXPECT_NEAR(p.x, -0.1, 1e-15);
  EXPECT_NEAR(p.y, 0.01, 1e-15);
  EXPECT_NEAR(p.z, 0.02, 1e-15);
}

TEST_F(LinerPlacement, MisplacedLinersAreRefused) {
  const Triangle near_shell{Vec3{0.14, -0.01, 0.0}, Vec3{0.14, 0.01, 0.0}, Vec3{0.14, 0.0, 0.01}};
  // Outside the shell by more than 5 % of the radius.
  const Triangle outside{Vec3{0.42, -0.01, 0.0}, Vec3{0.42, 0.01, 0.0}, Vec3{0.42, 0.0, 0.01}};
  const std::string out = write_stl("out.stl", {near_shell, outside});
  EXPECT_EQ(error_of(spec_of(out, "m"), bounds()),
            out + ": facet 2 lies outside the mill (radius 0.42 m > 0.15 m)");
  // Beyond an end plate.
  const Triangle beyond{Vec3{0.14, -0.01, 0.2}, Vec3{0.14, 0.01, 0.2}, Vec3{0.14, 0.0, 0.21}};
  const std::string end = write_stl("end.stl", {beyond});
  EXPECT_EQ(error_of(spec_of(end, "m"), bounds()),
            end + ": facet 1 lies outside the mill (z = 0.2 m beyond the end plate at 0.168 m)");
  // A large facet crossing the fill cylinder (radius 0.1 m, |z| < 0.125 m) with all its
  // vertices outside it: the facet comes within 0.05 m of the axis.
  const Triangle across{Vec3{0.05, -0.14, -0.1}, Vec3{0.05, 0.14, -0.1}, Vec3{0.05, -0.14, 0.1}};
  const std::string fill = write_stl("fill.stl", {across});
  EXPECT_EQ(error_of(spec_of(fill, "m"), bounds()),
            fill +
                ": the liner reaches into the charge fill cylinder (facet 1 at radius 0.05 m "
                "< fill radius 0.1 m)");
  // The same lifters in a mill ten times smaller: the units are wrong, not the placement.
  const std::string lifters = write_lifters();
  EXPECT_EQ(error_of(spec_of(lifters, "mm"), {0.015, 0.0335, 0.0, 0.0}),
            lifters + ": implausible units: the mesh spans 0.335 m in a 0.03 m mill");
  // The reader's errors come through.
  EXPECT_EQ(error_of(spec_of(out, "inch"), bounds()),
            out + ": units = \"inch\" is not one of \"m\", \"mm\"");
}

// `replaces = "shell"` (docs/geometry.md, section 4): the tool's tube loads as the shell, the
// analytic shell then takes no contact and is not drawn; a tube beyond the shell, one open
// between the end plates, one with a missing facet and one facing away from the axis are
// refused with one line naming the file.
TEST_F(LinerPlacement, AShellReplacementMustCloseTheMill) {
  const auto tube = [&](const std::string& name, const std::string& arguments) {
    const std::string out = (dir() / name).string();
    const std::string command = "/usr/bin/python3 " MILLSIM_SOURCE_DIR
                                "/tools/write_liner_stl.py shell " +
                                out + " --units m --around 96 " + arguments + " > /dev/null";
    EXPECT_EQ(std::system(command.c_str()), 0) << command;
    return out;
  };
  LinerSpec shell = spec_of(tube("shell.stl", "--radius 0.15 --length 0.335"), "m", "stl_shell");
  shell.replaces_shell = true;
  const Liner liner = load_liner(shell, "", bounds());
  EXPECT_EQ(liner.mesh().facet_count(), 192);
  EXPECT_EQ(liner.mesh().boundary_edge_count(), 192) << "the two rims, on the end plates";

  MillSpec spec;
  spec.radius = 0.15;
  spec.length = 0.335;
  const Mill analytic(spec);
  spec.liners.push_back(shell);
  const Mill replaced(spec);
  EXPECT_TRUE(analytic.shell_touches());
  EXPECT_FALSE(replaced.shell_touches());
  WallHit hits[max_wall_hits];
  const Vec3 on_shell{0.0, -0.1495, 0.0};  // 0.5 mm into the shell with r = 1 mm
  EXPECT_EQ(analytic.contacts(on_shell, 0.001, hits), 1);
  EXPECT_EQ(replaced.contacts(on_shell, 0.001, hits), 0);
  EXPECT_EQ(liner.contacts(on_shell, 0.001, 0.0, 0.0, 9, hits, max_wall_hits), 1)
      << "the mesh takes the contact";
  EXPECT_NEAR(hits[0].overlap, 0.0005, 0.15 * (1.0 - std::cos(M_PI / 96.0)));
  EXPECT_EQ(
      mill_surface_mesh(analytic).triangles.size() - mill_surface_mesh(replaced).triangles.size(),
      2u * 96u)
      << "the shell's quads are not drawn";
  // Signed distance for the fluid: the analytic shell stays the outer bound, behind the mesh.
  EXPECT_EQ(replaced.mill_frame_signed_distance({0.0, -0.1, 0.0}),
            analytic.mill_frame_signed_distance({0.0, -0.1, 0.0}));

  const auto refused = [&](const std::string& file) {
    LinerSpec bad = shell;
    bad.file = file;
    return error_of(bad, bounds());
  };
  const std::string wide = tube("wide.stl", "--radius 0.152 --length 0.335");
  EXPECT_EQ(refused(wide), wide +
                               ": replaces the shell but facet 1 lies beyond it (radius 0.152 m > "
                               "0.15 m): the mesh must lie within mill.diameter");
  EXPECT_EQ(error_of(spec_of(wide, "m"), bounds()), "")
      << "beside the shell the same tube is within the outside tolerance";
  const std::string short_tube = tube("short.stl", "--radius 0.15 --length 0.3");
  EXPECT_NE(refused(short_tube)
                .find(short_tube + ": replaces the shell but is open between the "
                                   "end plates (a boundary edge at ("),
            std::string::npos)
      << refused(short_tube);

  // The tube's facets from the file, with one left out, and all reversed.
  const StlFile facets = read_stl(shell.file, "m");
  std::vector<Triangle> holed(facets.facets.begin() + 1, facets.facets.end());
  const std::string hole = write_stl("hole.stl", holed);
  EXPECT_NE(refused(hole).find("is open between the end plates"), std::string::npos)
      << refused(hole);
  std::vector<Triangle> reversed = facets.facets;
  for (Triangle& t : reversed) std::swap(t[1], t[2]);
  const std::string outward = write_stl("outward.stl", reversed);
  EXPECT_NE(refused(outward).find(outward + ": replaces the shell but the point ("),
            std::string::npos)
      << refused(outward);
  EXPECT_NE(refused(outward).find("must go all round the axis with its facets facing it"),
            std::string::npos);
}

TEST(AxisDistanceInSlab, ClipsAndProjects) {
  const Triangle vertical{Vec3{0.1, 0.0, -1.0}, Vec3{0.1, 0.0, 1.0}, Vec3{0.1, 0.1, 0.0}};
  EXPECT_NEAR(axis_distance_in_slab(vertical, 0.5), 0.1, 1e-15);  // a segment in projection
  const Triangle above{Vec3{0.0, 0.0, 1.0}, Vec3{0.1, 0.0, 1.0}, Vec3{0.0, 0.1, 2.0}};
  EXPECT_TRUE(std::isinf(axis_distance_in_slab(above, 0.5)));
  const Triangle around_axis{Vec3{-1.0, -1.0, 0.0}, Vec3{1.0, -1.0, 0.0}, Vec3{0.0, 1.0, 0.0}};
  EXPECT_EQ(axis_distance_in_slab(around_axis, 0.5), 0.0);
  // A tilted facet, x = 0.1 - 0.2 z from z = -1 to 1: its part in the slab |z| <= 0.25 comes
  // to x = 0.05, nearer than any of its vertices.
  const Triangle tilted{Vec3{0.3, -0.01, -1.0}, Vec3{0.3, 0.01, -1.0}, Vec3{-0.1, 0.0, 1.0}};
  EXPECT_NEAR(axis_distance_in_slab(tilted, 0.25), 0.05, 1e-12);
}

}  // namespace
}  // namespace millsim
