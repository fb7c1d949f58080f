#include "geometry/liner.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <sstream>

#include "geometry/stl_reader.hpp"

namespace millsim {
namespace {

std::string metres(double value) {
  std::ostringstream s;
  s.precision(3);
  s << value;
  return s.str();
}

// Sutherland-Hodgman against one plane: keeps the part with sign * z <= limit.
std::vector<Vec3> clip_z(const std::vector<Vec3>& polygon, double sign, double limit) {
  std::vector<Vec3> out;
  const std::size_t n = polygon.size();
  for (std::size_t i = 0; i < n; ++i) {
    const Vec3& a = polygon[i];
    const Vec3& b = polygon[(i + 1) % n];
    const double da = sign * a.z - limit, db = sign * b.z - limit;
    if (da <= 0.0) out.push_back(a);
    if ((da < 0.0 && db > 0.0) || (da > 0.0 && db < 0.0))
      out.push_back(a + (da / (da - db)) * (b - a));
  }
  return out;
}

}  // namespace

double axis_distance_in_slab(const Triangle& t, double half_length) {
  std::vector<Vec3> polygon(t.begin(), t.end());
  polygon = clip_z(clip_z(polygon, 1.0, half_length), -1.0, half_length);
  if (polygon.empty()) return std::numeric_limits<double>::infinity();
  // In the x-y plane: zero if the (convex, non-degenerate) projection holds the axis, else
  // the distance from the origin to the nearest edge.
  const std::size_t n = polygon.size();
  double area = 0.0, best = std::numeric_limits<double>::infinity();
  bool all_left = true, all_right = true;
  for (std::size_t i = 0; i < n; ++i) {
    const Vec3& a = polygon[i];
    const Vec3& b = polygon[(i + 1) % n];
    area += a.x * b.y - b.x * a.y;
    const double side = a.x * (b.y - a.y) - a.y * (b.x - a.x);  // (b - a) x (0 - a)
    if (side < 0.0) all_left = false;
    if (side > 0.0) all_right = false;
    const double ex = b.x - a.x, ey = b.y - a.y, length2 = ex * ex + ey * ey;
    const double s = length2 > 0.0 ? std::clamp(-(a.x * ex + a.y * ey) / length2, 0.0, 1.0) : 0.0;
    best = std::min(best, std::hypot(a.x + s * ex, a.y + s * ey));
  }
  if (area != 0.0 && (all_left || all_right)) return 0.0;
  return best;
}

void check_liner_placement(const std::vector<Triangle>& facets,
                           const std::vector<int>& facet_numbers, const std::string& source,
                           const LinerBounds& bounds) {
  const auto number = [&](std::size_t f) {
    return std::to_string(facet_numbers.empty() ? static_cast<int>(f) + 1 : facet_numbers[f]);
  };
  const double radius = bounds.mill_radius, half = 0.5 * bounds.mill_length;

  Vec3 lo = facets.front()[0], hi = lo;
  for (const Triangle& t : facets)
    for (const Vec3& v : t)
      for (int d = 0; d < 3; ++d) {
        lo[d] = std::min(lo[d], v[d]);
        hi[d] = std::max(hi[d], v[d]);
      }
  const double span = std::max({hi.x - lo.x, hi.y - lo.y, hi.z - lo.z});
  const double diagonal = std::hypot(2.0 * radius, bounds.mill_length);
  if (span > 2.0 * diagonal)
    throw MeshError(source + ": implausible units: the mesh spans " + metres(span) + " m in a " +
                    metres(2.0 * radius) + " m mill");

  const double tolerance = liner_outside_tolerance * radius;
  for (std::size_t f = 0; f < facets.size(); ++f)
    for (const Vec3& v : facets[f]) {
      const double rho = std::hypot(v.x, v.y);
      if (rho > radius + tolerance)
        throw MeshError(source + ": facet " + number(f) + " lies outside the mill (radius " +
                        metres(rho) + " m > " + metres(radius) + " m)");
      if (std::abs(v.z) > half + tolerance)
        throw MeshError(source + ": facet " + number(f) +
                        " lies outside the mill (z = " + metres(v.z) +
                        " m beyond the end plate at " + metres(v.z > 0 ? half : -half) + " m)");
    }

  if (bounds.fill_radius > 0.0 && bounds.fill_length > 0.0)
    for (std::size_t f = 0; f < facets.size(); ++f) {
      const double reach = axis_distance_in_slab(facets[f], 0.5 * bounds.fill_length);
      if (reach < bounds.fill_radius)
        throw MeshError(source + ": the liner reaches into the charge fill cylinder (facet " +
                        number(f) + " at radius " + metres(reach) + " m < fill radius " +
                        metres(bounds.fill_radius) + " m)");
    }
}

void check_shell_replacement(const TriangleMesh& mesh, const std::string& source,
                             const LinerBounds& bounds) {
  const double radius = bounds.mill_radius, half = 0.5 * bounds.mill_length;
  const auto point = [](const Vec3& p) {
    std::ostringstream text;  // not "(" + std::string: GCC 12 warns falsely (-Wrestrict)
    text.precision(3);
    text << "(" << p.x << ", " << p.y << ", " << p.z << ") m";
    return text.str();
  };
  // Within the shell: the analytic shell stays the mill's outer bound (Mill::shell_touches).
  const double outer = radius * (1.0 + replacing_shell_tolerance);
  for (int f = 0; f < mesh.facet_count(); ++f)
    for (const int v : mesh.facet(f)) {
      const double rho = std::hypot(mesh.vertex(v).x, mesh.vertex(v).y);
      if (rho > outer)
        throw MeshError(source + ": replaces the shell but facet " + std::to_string(f + 1) +
                        " lies beyond it (radius " + metres(rho) + " m > " + metres(radius) +
                        " m): the mesh must lie within mill.diameter");
    }
  // Closed between the end plates: its only boundary edges are its rims, each edge on or beyond
  // one plate (an edge from plate to plate, as an axial facet's side, is not a rim).
  const double on_plate = half - replacing_shell_tolerance * radius;
  for (int e = 0; e < mesh.edge_count(); ++e) {
    const auto& facets = mesh.edge_facets(e);
    if (facets[0] >= 0 && facets[1] >= 0) continue;
    const Vec3& a = mesh.vertex(mesh.edge_vertices(e)[0]);
    const Vec3& b = mesh.vertex(mesh.edge_vertices(e)[1]);
    const bool rim = (a.z >= on_plate && b.z >= on_plate) || (a.z <= -on_plate && b.z <= -on_plate);
    if (!rim)
      throw MeshError(source + ": replaces the shell but is open between the end plates (a " +
                      "boundary edge at " + point(0.5 * (a + b)) +
                      "): balls and slurry would leave through it");
  }
  // All round the axis and facing it: just beyond the shell is behind the mesh.
  constexpr int around = 72, along = 5;
  for (int j = 0; j < along; ++j)
    for (int i = 0; i < around; ++i) {
      const double phi = 2.0 * M_PI * i / around, z = half * (2.0 * (j + 0.5) / along - 1.0);
      const Vec3 p{1.001 * radius * std::sin(phi), -1.001 * radius * std::cos(phi), z};
      if (!(mesh.signed_distance(p) < 0.0))
        throw MeshError(source + ": replaces the shell but the point " + point(p) +
                        " beyond the shell lies on its charge side: the mesh must go all round "
                        "the axis with its facets facing it");
    }
}

Liner load_liner(const LinerSpec& spec, const std::string& base_dir, const LinerBounds& bounds) {
  const std::filesystem::path file(spec.file);
  const std::string path =
      file.is_absolute() ? spec.file : (std::filesystem::path(base_dir) / file).string();
  StlFile stl = read_stl(path, spec.units);
  // Place: turn about +z, then offset.
  const double c = std::cos(spec.rotation_deg * M_PI / 180.0);
  const double s = std::sin(spec.rotation_deg * M_PI / 180.0);
  for (Triangle& t : stl.facets)
    for (Vec3& v : t) v = Vec3{c * v.x - s * v.y, s * v.x + c * v.y, v.z} + spec.offset;
  check_liner_placement(stl.facets, stl.facet_numbers, path, bounds);
  TriangleMesh mesh(stl, path);
  if (spec.replaces_shell) check_shell_replacement(mesh, path, bounds);
  return Liner(std::move(mesh), spec.part, spec.crease_angle_deg);
}

std::vector<Liner> load_liners(const Case& c, const std::string& case_source) {
  LinerBounds bounds;
  bounds.mill_radius = c.mill.radius;
  bounds.mill_length = c.mill.length;
  if (model_has_particles(c.model)) {
    bounds.fill_radius = c.particles.fill_radius;
    bounds.fill_length = c.particles.fill_length;
  }
  std::vector<Liner> liners;
  liners.reserve(c.mill.liners.size());
  for (std::size_t i = 0; i < c.mill.liners.size(); ++i) {
    try {
      liners.push_back(load_liner(c.mill.liners[i], "", bounds));
    } catch (const MeshError& e) {
      if (case_source.empty()) throw;
      throw MeshError(case_source + ": mill.liner[" + std::to_string(i) + "].file: " + e.what());
    }
  }
  return liners;
}

double enclosed_volume(const TriangleMesh& mesh) {
  // V = (1/6) sum over facets of a . (b x c), about a point inside the mesh's box to keep the
  // round-off small.
  const Vec3 centre = 0.5 * (mesh.lower_corner() + mesh.upper_corner());
  double six_volume = 0.0;
  for (int f = 0; f < mesh.facet_count(); ++f) {
    const auto& v = mesh.facet(f);
    six_volume += dot(mesh.vertex(v[0]) - centre,
                      cross(mesh.vertex(v[1]) - centre, mesh.vertex(v[2]) - centre));
  }
  return six_volume / 6.0;
}

void Liner::touching_facets(const Vec3& p, double radius, FacetCache& cache,
                            std::vector<MeshPoint>& out) const {
  out.clear();
  // Held while the ball is within reach - radius of the cache's centre, less 1 % of the slack
  // for the round-off of the distances.
  const double slack = facet_cache_slack * radius;
  if (cache.reach >= 0.0 && norm(p - cache.centre) + radius <= cache.reach - 0.01 * slack) {
    if (cache.count < 0) {
      mesh_.facets_within(p, radius, out);
      return;
    }
    for (int k = 0; k < cache.count; ++k) {
      const MeshPoint m = mesh_.facet_closest(cache.facet[k], p);
      if (m.distance < radius) out.push_back(m);
    }
    return;
  }
  cache.centre = p;
  cache.reach = radius + slack;
  mesh_.facets_within(p, cache.reach, out);
  const bool fits = out.size() <= static_cast<std::size_t>(FacetCache::capacity);
  cache.count = fits ? static_cast<int>(out.size()) : -1;
  for (int k = 0; fits && k < cache.count; ++k) cache.facet[k] = out[k].facet;
  out.erase(std::remove_if(out.begin(), out.end(),
                           [radius](const MeshPoint& m) { return !(m.distance < radius); }),
            out.end());
}

int Liner::contacts(const Vec3& centre, double radius, double cos_angle, double sin_angle,
                    double omega, int part, WallHit* hits, int max_hits,
                    MeshContactScratch& scratch, FacetCache* cache) const {
  const double c = cos_angle, s = sin_angle;
  const Vec3 mill_centre{c * centre.x + s * centre.y, -s * centre.x + c * centre.y, centre.z};
  const auto to_lab = [c, s](const Vec3& m) {
    return Vec3{c * m.x - s * m.y, s * m.x + c * m.y, m.z};
  };
  std::vector<MeshContact>& found = scratch.found;
  found.clear();
  if (cache) {
    touching_facets(mill_centre, radius, *cache, scratch.touching);
    select_mesh_contacts(mesh_, scratch.touching, mill_centre, radius, crease_cos_, found, scratch);
  } else {
    mesh_contacts(mesh_, mill_centre, radius, crease_cos_, found, scratch);
  }
  if (static_cast<int>(found.size()) > max_hits)
    std::partial_sort(found.begin(), found.begin() + max_hits, found.end(),
                      [](const MeshContact& a, const MeshContact& b) {
                        return a.overlap > b.overlap ||
                               (a.overlap == b.overlap && a.facet < b.facet);
                      });
  const int n = std::min(static_cast<int>(found.size()), max_hits);
  const Vec3 spin{0.0, 0.0, omega};
  for (int k = 0; k < n; ++k) {
    WallHit& h = hits[k];
    h.part = part;
    h.facet = found[k].facet;
    h.overlap = found[k].overlap;
    h.normal = to_lab(found[k].normal);
    h.point = to_lab(found[k].point);
    h.wall_velocity = cross(spin, h.point);
    h.wall_spin = spin;
  }
  return n;
}

SurfaceMesh mill_surface_mesh(const Mill& mill, const std::vector<Liner>& liners) {
  SurfaceMesh walls = mill_surface_mesh(mill);
  for (const Liner& l : liners) {
    const int first = static_cast<int>(walls.points.size());
    for (int v = 0; v < l.mesh().vertex_count(); ++v)
      walls.points.push_back(mill.to_lab_frame(l.mesh().vertex(v)));
    for (int f = 0; f < l.mesh().facet_count(); ++f) {
      const auto& t = l.mesh().facet(f);
      walls.triangles.push_back({first + t[0], first + t[1], first + t[2]});
    }
  }
  return walls;
}

}  // namespace millsim
