// The fluid's cut cells with liners (MillFrameLinerWall, docs/geometry.md section 8): the open
// fractions of cells and the apertures of faces cut from an STL surface, against the same
// quantities cut from the analytic surface the mesh approximates.
//
// References and tolerances:
// - An inscribed n-gon tube (the shell as a faceted STL) lies inside the analytic shell by at
//   most the chord sagitta s = R (1 - cos(pi/n)): the mesh's signed distance at any point is
//   the analytic one less a value in [0, s] (TriangleMesh.CylinderWithinTheChordSagittaOf...).
//   cut_geometry decides each of its sub-samples (8^3 per cut cell, 8^2 per cut face) by the
//   sign of the distance, so only a sample whose analytic distance lies in (0, s] can change
//   side, and only from open to closed. Bound: 0 <= open_analytic - open_mesh <= (such
//   samples) / 512 per cell, and the same over 64 per face (n = 12, 48, 384). At the volume
//   level the samples lost must add up to the area between circle and polygon,
//   R^2 (pi - (n/2) sin(2 pi / n)), times the length, within the lattice's counting error:
//   checked at n = 12, where the sagitta (1.7 mm) spans 3.3 sub-sample spacings and a sample
//   layer holds about 1300 samples of the sliver, to 10 %. Finer shells have slivers thinner
//   than the sub-sample spacing, whose lattice count is dominated by the rows that run along
//   the circle (n = 48: 1.44 times the sliver, measured), so they are held to the bound only.
// - The 8 STL bars of cases/quick/liners/lifters8.stl (tools/write_liner_stl.py) reproduce the
//   analytic bars of cases/quick/vof_lifters.toml to the file's print precision (1e-9 m,
//   LinerTool.LiftersMatchTheAnalyticBars): cell and face fractions equal but for samples
//   within 1e-8 m of a bar, the distance within three cells of the wall (which places the ghost
//   faces' wall points and normals) equal to 1e-8 m and its normal to 2e-3, and the mesh's
//   enclosed steel volume equal to the bars' polygon area times the length to 1e-6.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "cfd/embedded_wall.hpp"
#include "geometry/liner.hpp"
#include "geometry/mill.hpp"
#include "geometry/stl_reader.hpp"

namespace millsim {
namespace {

// An open tube of n facets around (one along), vertices on the circle of radius R, normals
// towards the axis (the charge side): the shell as an STL would give it.
std::vector<Triangle> tube(double radius, double length, int n) {
  std::vector<Triangle> facets;
  const auto at = [&](int i, double z) {
    const double phi = 2.0 * std::numbers::pi * i / n;
    return Vec3{radius * std::sin(phi), -radius * std::cos(phi), z};
  };
  const double lo = -0.5 * length, hi = 0.5 * length;
  for (int i = 0; i < n; ++i) {
    // Counter-clockwise seen from the axis, so that (b - a) x (c - a) points inwards.
    facets.push_back({at(i, lo), at(i, hi), at(i + 1, hi)});
    facets.push_back({at(i, lo), at(i + 1, hi), at(i + 1, lo)});
  }
  return facets;
}

// Samples of cut_geometry (midpoints of an 8^3 lattice in a cell, 8^2 on a face) whose
// signed distance to `shape` lies in (lo, hi].
int samples_within(const WallShape& shape, const Vec3& centre, double h, int face_direction,
                   double lo, double hi) {
  constexpr int samples = 8;
  int count = 0;
  const auto offset = [&](int a) { return ((a + 0.5) / samples - 0.5) * h; };
  for (int a = 0; a < samples; ++a)
    for (int b = 0; b < samples; ++b)
      for (int e = 0; e < (face_direction < 0 ? samples : 1); ++e) {
        Vec3 q = centre;
        if (face_direction < 0) {
          q += Vec3{offset(a), offset(b), offset(e)};
        } else {
          q[(face_direction + 1) % 3] += offset(a);
          q[(face_direction + 2) % 3] += offset(b);
        }
        const double d = shape.signed_distance(q);
        count += d > lo && d <= hi;
      }
  return count;
}

struct Differences {
  double open_volume_lost = 0.0;             // sum of (analytic - mesh) open fraction * h^3
  int cells_changed = 0, faces_changed = 0;  // cells and faces that differ at all
};

// Compares two cuts of one grid cell by cell and face by face against the sample bound:
// mesh fractions lie in [analytic - band/N, analytic + band_up/N] with band the samples of
// the analytic shape within (band_lo, band_hi] (band_up: within (-band_hi, -band_lo]).
Differences compare_cuts(const FluidGrid& g, const WallShape& analytic, const WallShape& meshed,
                         double band_lo, double band_hi, bool two_sided) {
  const OpenGeometry a = cut_geometry(g, analytic, 8, 0.0), m = cut_geometry(g, meshed, 8, 0.0);
  Differences out;
  const double h = g.h;
  for (std::size_t c = 0; c < g.cell_count(); ++c) {
    const double diff = a.open[c] - m.open[c];
    if (diff == 0.0) continue;
    ++out.cells_changed;
    out.open_volume_lost += diff * h * h * h;
    const Vec3 x = g.cell_centre(c);
    const int down = samples_within(analytic, x, h, -1, band_lo, band_hi);
    const int up = two_sided ? samples_within(analytic, x, h, -1, -band_hi, -band_lo) : 0;
    EXPECT_LE(diff, down / 512.0 + 1e-12) << "cell " << c;
    EXPECT_GE(diff, -up / 512.0 - 1e-12) << "cell " << c;
  }
  for (int d = 0; d < 3; ++d) {
    const auto n = g.face_dims(d);
    for (int k = 0; k < n[2]; ++k)
      for (int j = 0; j < n[1]; ++j)
        for (int i = 0; i < n[0]; ++i) {
          const std::size_t f = g.face(d, i, j, k);
          const double diff = a.aperture[d][f] - m.aperture[d][f];
          if (diff == 0.0) continue;
          ++out.faces_changed;
          const Vec3 x = g.face_centre(d, i, j, k);
          const int down = samples_within(analytic, x, h, d, band_lo, band_hi);
          const int up = two_sided ? samples_within(analytic, x, h, d, -band_hi, -band_lo) : 0;
          // A face between a cell that closed and an open one loses its aperture (0 vs the
          // analytic one): only where a neighbour cell lost all its samples, never here since
          // min_open = 0 keeps every cell with a sample inside.
          EXPECT_LE(diff, down / 64.0 + 1e-12) << "direction " << d << " face " << f;
          EXPECT_GE(diff, -up / 64.0 - 1e-12) << "direction " << d << " face " << f;
        }
  }
  return out;
}

Differences shell_against_tube(int n, double* sagitta, double* sliver_volume) {
  const double radius = 0.05, length = 0.02, h = radius / 12.0;
  MillSpec spec;
  spec.radius = radius;
  spec.length = length;
  const Mill mill(spec);
  const MillFrameWall analytic(mill);
  std::vector<Liner> liners;
  liners.emplace_back(TriangleMesh(tube(radius, length, n), "tube"), "shell_mesh",
                      default_crease_angle_deg);
  const MillFrameLinerWall meshed(mill, liners);
  *sagitta = radius * (1.0 - std::cos(std::numbers::pi / n));
  *sliver_volume = radius * radius * length *
                   (std::numbers::pi - 0.5 * n * std::sin(2.0 * std::numbers::pi / n));
  return compare_cuts(grid_around(analytic, h), analytic, meshed, 0.0, *sagitta, false);
}

TEST(FluidLiner, StlShellCutsWithinTheChordSagittaOfTheAnalyticShell) {
  for (int n : {12, 48, 384}) {
    double sagitta = 0.0, sliver = 0.0;
    const Differences d = shell_against_tube(n, &sagitta, &sliver);
    std::printf(
        "[ measured ] %d-facet STL shell: sagitta %.2e m, %d cells and %d faces differ from the "
        "analytic cut, open volume lost %.4e m3 against the sliver's %.4e m3 (ratio %.3f)\n",
        n, sagitta, d.cells_changed, d.faces_changed, d.open_volume_lost, sliver,
        d.open_volume_lost / sliver);
    EXPECT_GE(d.open_volume_lost, 0.0) << "the inscribed tube only closes volume";
    if (n < 384) {
      EXPECT_GT(d.cells_changed, 0) << "the mesh must be seen";
    }
    if (n == 12) {
      EXPECT_NEAR(d.open_volume_lost / sliver, 1.0, 0.1)
          << "reference: the area between circle and polygon times the length";
    }
  }
}

TEST(FluidLiner, StlBarsCutLikeTheAnalyticBars) {
  const double radius = 0.15, length = 0.05, h = 0.01;
  MillSpec bars;  // cases/quick/vof_lifters.toml's mill
  bars.radius = radius;
  bars.length = length;
  bars.lifter_count = 8;
  bars.lifter_height = 0.015;
  bars.lifter_width = 0.015;
  bars.lifter_face_angle_deg = 10.0;
  MillSpec smooth = bars;
  smooth.lifter_count = 0;
  const Mill with_bars(bars), without(smooth);
  const MillFrameWall analytic(with_bars);
  LinerSpec spec;
  spec.file = std::string(MILLSIM_SOURCE_DIR) + "/cases/quick/liners/lifters8.stl";
  spec.units = std::string("mm");
  spec.part = std::string("lifters");
  std::vector<Liner> liners;
  liners.push_back(load_liner(spec, "", {radius, length, 0.0, 0.0}));
  const MillFrameLinerWall meshed(without, liners);

  EXPECT_NEAR(enclosed_volume(liners[0].mesh()) / (with_bars.lifter_area() * length), 1.0, 1e-6)
      << "reference: the bars' polygon area times the length";
  const FluidGrid g = grid_around(analytic, h);
  const Differences d = compare_cuts(g, analytic, meshed, 0.0, 1e-8, true);
  // The ghost faces' wall points and normals (FlowSolver::classify_faces) come from the
  // distance within three cells of the wall, in the fluid and in the steel: the same there.
  double worst_distance = 0.0, worst_normal = 0.0;
  for (int dir = 0; dir < 3; ++dir) {
    const auto n = g.face_dims(dir);
    for (int k = 0; k < n[2]; ++k)
      for (int j = 0; j < n[1]; ++j)
        for (int i = 0; i < n[0]; ++i) {
          const Vec3 x = g.face_centre(dir, i, j, k);
          const double sd = analytic.signed_distance(x);
          if (std::abs(sd) > 3.0 * h) continue;
          worst_distance = std::max(worst_distance, std::abs(meshed.signed_distance(x) - sd));
          worst_normal = std::max(worst_normal,
                                  norm(meshed.normal(x, 1e-3 * h) - analytic.normal(x, 1e-3 * h)));
        }
  }
  std::printf("[ measured ] within 3 cells of the wall: distances %.3e m apart, normals %.3e\n",
              worst_distance, worst_normal);
  // Limits: ten times the print precision; the normal's central difference over 1e-5 m
  // (FlowSolver's step, 1e-3 h) turns 1e-8 m into sqrt(3) 1e-8 / 1e-5 = 2e-3 at most. Without
  // the end caps left out and the liner extended through the plates, normals in the bars at
  // the end plates pointed out of the mill (differences of 1.4).
  EXPECT_LT(worst_distance, 1e-8);
  EXPECT_LT(worst_normal, 2e-3);
  std::printf(
      "[ measured ] STL bars against the analytic bars: %d cells and %d faces differ, open volume "
      "%.3e m3 apart\n",
      d.cells_changed, d.faces_changed, d.open_volume_lost);
}

}  // namespace
}  // namespace millsim
