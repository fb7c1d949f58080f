#include "cfd/embedded_wall.hpp"

#include <algorithm>
#include <cmath>

namespace millsim {

Vec3 WallShape::normal(const Vec3& p, double step) const {
  Vec3 g;
  for (int d = 0; d < 3; ++d) {
    Vec3 a = p, b = p;
    a[d] += step;
    b[d] -= step;
    g[d] = signed_distance(a) - signed_distance(b);
  }
  const double n = norm(g);
  return n > 0.0 ? g / n : Vec3{};
}

MillFrameLinerWall::MillFrameLinerWall(const Mill& mill, const std::vector<Liner>& liners)
    : MillShape(mill), on_surface_(1e-12 * mill.radius()) {
  const double half = 0.5 * mill.length(), tolerance = 1e-9 * mill.radius();
  for (const Liner& liner : liners) {
    const TriangleMesh& mesh = liner.mesh();
    std::vector<Triangle> facets;
    for (int f = 0; f < mesh.facet_count(); ++f) {
      const auto& v = mesh.facet(f);
      const Triangle t{mesh.vertex(v[0]), mesh.vertex(v[1]), mesh.vertex(v[2])};
      bool seated = false;
      for (const double plate : {-half, half}) {
        const bool on_plate = std::abs(t[0].z - plate) <= tolerance &&
                              std::abs(t[1].z - plate) <= tolerance &&
                              std::abs(t[2].z - plate) <= tolerance;
        seated = seated || (on_plate && mesh.facet_normal(f).z * plate > 0.0);
      }
      if (!seated) facets.push_back(t);
    }
    if (!facets.empty()) wetted_.emplace_back(facets, liner.part() + " (wetted facets)");
  }
}

double MillFrameLinerWall::signed_distance(const Vec3& point) const {
  double d = mill_.mill_frame_signed_distance(point);
  // Beyond an end plate a liner is asked at the plate: it reaches through the plate as the
  // analytic bars (infinite prisms) do, so the steel there is as deep as the liner's section.
  const double half = 0.5 * mill_.length();
  const Vec3 p{point.x, point.y, std::clamp(point.z, -half, half)};
  for (const TriangleMesh& mesh : wetted_) {
    const Vec3& lo = mesh.lower_corner();
    const Vec3& hi = mesh.upper_corner();
    double outside2 = 0.0;  // squared distance from p to the liner's box
    for (int a = 0; a < 3; ++a) {
      const double gap = std::max({lo[a] - p[a], p[a] - hi[a], 0.0});
      outside2 += gap * gap;
    }
    if (d <= 0.0 ? outside2 > 0.0 : outside2 >= d * d) continue;
    // A point within round-off of a facet is on the wall, not in the fluid (sd > 0 is fluid):
    // grid faces that lie exactly on a mesh face (bars aligned with the grid) are then ghosts
    // as on the analytic bars, not active by a sign from round-off.
    const double to_mesh = mesh.signed_distance(p);
    d = std::min(d, std::abs(to_mesh) <= on_surface_ ? 0.0 : to_mesh);
  }
  return d;
}

double TankWall::signed_distance(const Vec3& p) const {
  double d = 1e300;
  for (int a = 0; a < 3; ++a) d = std::min({d, p[a] - lower_[a], upper_[a] - p[a]});
  return d;
}

FluidGrid grid_around(const WallShape& shape, double cell_size) {
  FluidGrid g;
  g.h = cell_size;
  const Vec3 lo = shape.lower_corner(), hi = shape.upper_corner();
  std::array<int, 3> n{};
  for (int d = 0; d < 3; ++d) {
    // Round to whole cells, centred on the shape; a 1e-9 slack keeps exact fits exact.
    const int inside = static_cast<int>(std::ceil((hi[d] - lo[d]) / cell_size - 1e-9));
    n[d] = inside + 2 * fluid_grid_margin;
    g.origin[d] = 0.5 * (lo[d] + hi[d]) - 0.5 * n[d] * cell_size;
  }
  g.nx = n[0];
  g.ny = n[1];
  g.nz = n[2];
  return g;
}

namespace {

bool in_margin(const FluidGrid& g, int i, int j, int k) {
  const int m = fluid_grid_margin;
  return i < m || j < m || k < m || i >= g.nx - m || j >= g.ny - m || k >= g.nz - m;
}

// The sub-samples of a cell (axes 3) or a face (axes 2, across the face's normal d) that lie
// in the fluid (signed distance > 0): sample a along each axis sits at (a + 0.5) / n - 1/2 of h
// from the centre. With a Lipschitz distance a block of samples is counted at once when its
// samples' centroid is farther from the wall than its farthest sample (plus a slack far above
// round-off); otherwise it is split in two along its longest axis. The samples evaluated are
// the same points as one by one, so the count is the same.
struct SampleCounter {
  const WallShape& shape;
  Vec3 centre;
  double h;
  int samples, axes, d;
  bool blocks;

  Vec3 point(const std::array<double, 3>& at) const {
    const double inv_samples = 1.0 / samples;
    if (axes == 3)
      return centre + Vec3{(at[0] + 0.5) * inv_samples - 0.5, (at[1] + 0.5) * inv_samples - 0.5,
                           (at[2] + 0.5) * inv_samples - 0.5} *
                          h;
    Vec3 q = centre;
    q[(d + 1) % 3] += ((at[0] + 0.5) * inv_samples - 0.5) * h;
    q[(d + 2) % 3] += ((at[1] + 0.5) * inv_samples - 0.5) * h;
    return q;
  }
  int count(std::array<int, 3> lo, std::array<int, 3> hi) const {
    int n = 1;
    for (int a = 0; a < axes; ++a) n *= hi[a] - lo[a];
    // Blocks of up to 8 samples one by one: testing their centre first costs more than it saves
    // where the wall passes close by.
    if (!blocks || n <= 8) {
      int inside = 0;
      for (int a = lo[0]; a < hi[0]; ++a)
        for (int b = lo[1]; b < hi[1]; ++b)
          for (int e = lo[2]; e < hi[2]; ++e)
            inside += shape.signed_distance(point({1.0 * a, 1.0 * b, 1.0 * e})) > 0.0 ? 1 : 0;
      return inside;
    }
    std::array<double, 3> mid{};
    double radius2 = 0.0;
    for (int a = 0; a < axes; ++a) {
      mid[a] = 0.5 * (lo[a] + hi[a] - 1);
      const double half = 0.5 * (hi[a] - lo[a] - 1) / samples * h;
      radius2 += half * half;
    }
    const double sd = shape.signed_distance(point(mid));
    const double reach = std::sqrt(radius2) + 1e-9 * h;
    if (sd > reach) return n;
    if (sd < -reach) return 0;
    int longest = 0;
    for (int a = 1; a < axes; ++a)
      if (hi[a] - lo[a] > hi[longest] - lo[longest]) longest = a;
    std::array<int, 3> split_hi = hi, split_lo = lo;
    split_hi[longest] = split_lo[longest] = (lo[longest] + hi[longest]) / 2;
    return count(lo, split_hi) + count(split_lo, hi);
  }
};

}  // namespace

OpenGeometry cut_geometry(const FluidGrid& g, const WallShape& shape, int samples,
                          double min_open) {
  OpenGeometry geo;
  geo.open.assign(g.cell_count(), 0.0);
  geo.aperture = make_face_field(g, 0.0);
  const double h = g.h, reach = 0.5 * std::sqrt(3.0) * h;
  const double inv_samples = 1.0 / samples;
  const bool blocks = shape.distance_is_lipschitz();

#pragma omp parallel for schedule(static)
  for (int k = 0; k < g.nz; ++k)
    for (int j = 0; j < g.ny; ++j)
      for (int i = 0; i < g.nx; ++i) {
        if (in_margin(g, i, j, k)) continue;
        const Vec3 c = g.cell_centre(i, j, k);
        const double d = shape.signed_distance(c);
        double open;
        if (d >= reach) {
          open = 1.0;
        } else if (d <= -reach) {
          open = 0.0;
        } else {
          const SampleCounter counter{shape, c, h, samples, 3, 0, blocks};
          const int inside = counter.count({0, 0, 0}, {samples, samples, samples});
          open = inside * inv_samples * inv_samples * inv_samples;
        }
        geo.open[g.cell(i, j, k)] = open >= min_open ? open : 0.0;
      }

  // A face is open where both its cells are; its aperture is the sampled open area.
  for (int d = 0; d < 3; ++d) {
    const auto n = g.face_dims(d);
    const double reach_face = std::sqrt(0.5) * h;
#pragma omp parallel for schedule(static)
    for (int k = 0; k < n[2]; ++k)
      for (int j = 0; j < n[1]; ++j)
        for (int i = 0; i < n[0]; ++i) {
          const std::array<int, 3> hi{i, j, k};
          std::array<int, 3> lo = hi;
          lo[d] -= 1;
          if (lo[d] < 0 || hi[d] >= g.cell_dims()[d]) continue;
          if (geo.open[g.cell(lo[0], lo[1], lo[2])] == 0.0 || geo.open[g.cell(i, j, k)] == 0.0)
            continue;
          const Vec3 c = g.face_centre(d, i, j, k);
          const double sd = shape.signed_distance(c);
          double aperture;
          if (sd >= reach_face) {
            aperture = 1.0;
          } else {
            const SampleCounter counter{shape, c, h, samples, 2, d, blocks};
            const int inside = counter.count({0, 0, 0}, {samples, samples, 1});
            aperture = inside * inv_samples * inv_samples;
          }
          geo.aperture[d][g.face(d, i, j, k)] = aperture;
        }
  }
  return geo;
}

std::vector<double> cell_wall_distance(const FluidGrid& g, const WallShape& shape) {
  std::vector<double> distance(g.cell_count());
#pragma omp parallel for schedule(static)
  for (int k = 0; k < g.nz; ++k)
    for (int j = 0; j < g.ny; ++j)
      for (int i = 0; i < g.nx; ++i)
        distance[g.cell(i, j, k)] = shape.signed_distance(g.cell_centre(i, j, k));
  return distance;
}

}  // namespace millsim
