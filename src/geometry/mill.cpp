#include "geometry/mill.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace millsim {

Mill::Mill(const MillSpec& spec)
    : radius_(spec.radius), length_(spec.length), lifter_height_(spec.lifter_height) {
  for (const LinerSpec& liner : spec.liners)
    shell_touches_ = shell_touches_ && !liner.replaces_shell;
  const double slope = std::tan(spec.lifter_face_angle_deg * M_PI / 180.0);
  for (int k = 0; k < spec.lifter_count; ++k) {
    // Lifter centre line at angle phi from the downward vertical: shell point (R sin, -R cos).
    const double phi = 2.0 * M_PI * k / spec.lifter_count;
    const double ox = std::sin(phi), oy = -std::cos(phi);  // outward radial unit
    const double tx = std::cos(phi), ty = std::sin(phi);   // direction of rotation
    auto at = [&](double t, double inward) -> std::array<double, 2> {
      const double rr = radius_ - inward;
      return {rr * ox + t * tx, rr * oy + t * ty};
    };
    const double half_base = 0.5 * spec.lifter_width;
    const double half_top = half_base - spec.lifter_height * slope;
    // The base corners lie just outside the shell (radius sqrt(R^2 + w^2/4)), so the bar
    // meets the shell without a gap. Counter-clockwise in the x-y plane.
    lifters_.push_back({at(-half_base, 0.0), at(half_base, 0.0), at(half_top, spec.lifter_height),
                        at(-half_top, spec.lifter_height)});
    // Orientation check: make the polygon counter-clockwise whatever the angle convention.
    auto& p = lifters_.back();
    double area = 0.0;
    for (int i = 0; i < 4; ++i) {
      const auto& a = p[i];
      const auto& b = p[(i + 1) % 4];
      area += a[0] * b[1] - b[0] * a[1];
    }
    if (area < 0.0) std::reverse(p.begin(), p.end());
  }
}

Vec3 Mill::to_mill_frame(const Vec3& lab) const {
  const double c = cos_angle_, s = sin_angle_;
  return {c * lab.x + s * lab.y, -s * lab.x + c * lab.y, lab.z};
}

Vec3 Mill::to_lab_frame(const Vec3& m) const {
  const double c = cos_angle_, s = sin_angle_;
  return {c * m.x - s * m.y, s * m.x + c * m.y, m.z};
}

double polygon_distance(const Mill::Polygon& poly, double px, double py, double& cx, double& cy) {
  double best = std::numeric_limits<double>::max();
  bool inside = true;
  for (int i = 0; i < 4; ++i) {
    const auto& a = poly[i];
    const auto& b = poly[(i + 1) % 4];
    const double ex = b[0] - a[0], ey = b[1] - a[1];
    const double wx = px - a[0], wy = py - a[1];
    if (ex * wy - ey * wx < 0.0) inside = false;  // right of a CCW edge: outside
    const double t = std::clamp((wx * ex + wy * ey) / (ex * ex + ey * ey), 0.0, 1.0);
    const double qx = a[0] + t * ex, qy = a[1] + t * ey;
    const double d2 = (px - qx) * (px - qx) + (py - qy) * (py - qy);
    if (d2 < best) {
      best = d2;
      cx = qx;
      cy = qy;
    }
  }
  const double d = std::sqrt(best);
  return inside ? -d : d;
}

int Mill::contacts(const Vec3& c, double r, WallHit* hits) const {
  int n = shell_contact(c, r, hits[0]);
  n += end_contact(0, c, r, hits[n]);
  n += end_contact(1, c, r, hits[n]);
  return n + lifter_contacts(c, r, hits + n, max_wall_hits - n);
}

int Mill::lifter_contacts(const Vec3& c, double r, WallHit* hits, int room) const {
  const double rho2 = c.x * c.x + c.y * c.y;
  const double reach = radius_ - lifter_height_ - r;
  if (lifters_.empty() || !(reach <= 0.0 || rho2 > reach * reach)) return 0;
  const Vec3 spin{0.0, 0.0, angular_velocity_};
  const Vec3 m = to_mill_frame(c);
  int n = 0;
  for (size_t k = 0; k < lifters_.size() && n < room; ++k) {
    double qx, qy;
    const double d = polygon_distance(lifters_[k], m.x, m.y, qx, qy);
    if (d >= r) continue;
    WallHit& h = hits[n++];
    h.part = lifter_first + static_cast<int>(k);
    h.overlap = r - d;
    double nx = m.x - qx, ny = m.y - qy;
    const double len = std::sqrt(nx * nx + ny * ny);
    if (len > 0.0) {
      const double inverse_len = 1.0 / len;
      nx *= inverse_len;
      ny *= inverse_len;
    }
    if (d < 0.0) {  // centre inside the bar: push out through the nearest face
      nx = -nx;
      ny = -ny;
    }
    h.normal = to_lab_frame({nx, ny, 0.0});
    h.point = to_lab_frame({qx, qy, c.z});
    h.wall_velocity = cross(spin, h.point);
    h.wall_spin = spin;
  }
  return n;
}

double Mill::signed_distance(const Vec3& p) const {
  const double rho = std::sqrt(p.x * p.x + p.y * p.y);
  const double d = std::min(radius_ - rho, 0.5 * length_ - std::abs(p.z));
  // A bar can be nearer than the shell or ends only within d of its top radius.
  if (!lifters_.empty() && rho > radius_ - lifter_height_ - d)
    return std::min(d, lifter_distance(to_mill_frame(p)));
  return d;
}

double Mill::mill_frame_signed_distance(const Vec3& m) const {
  const double rho = std::sqrt(m.x * m.x + m.y * m.y);
  const double d = std::min(radius_ - rho, 0.5 * length_ - std::abs(m.z));
  if (!lifters_.empty() && rho > radius_ - lifter_height_ - d)
    return std::min(d, lifter_distance(m));
  return d;
}

double Mill::lifter_distance(const Vec3& m) const {
  double d = std::numeric_limits<double>::max();
  for (const auto& poly : lifters_) {
    double qx, qy;
    d = std::min(d, polygon_distance(poly, m.x, m.y, qx, qy));
  }
  return d;
}

double Mill::lifter_area() const {
  double area = 0.0;
  for (const auto& poly : lifters_)
    for (int i = 0; i < 4; ++i) {
      const auto& a = poly[i];
      const auto& b = poly[(i + 1) % 4];
      area += 0.5 * (a[0] * b[1] - b[0] * a[1]);
    }
  return area;
}

int plane_contact(const PlaneWall& wall, int part, const Vec3& centre, double radius,
                  WallHit& hit) {
  const double distance = dot(centre - wall.point, wall.normal);
  if (distance >= radius) return 0;
  hit.part = part;
  hit.overlap = radius - distance;
  hit.normal = wall.normal;
  hit.point = centre - distance * wall.normal;
  hit.wall_velocity = wall.velocity;
  hit.wall_spin = {};
  return 1;
}

SurfaceMesh mill_surface_mesh(const Mill& mill, int segments) {
  SurfaceMesh mesh;
  const double r = mill.radius(), h = 0.5 * mill.length();
  // Shell: a ring of quads split into triangles; ends: fans around their centres.
  for (int s = 0; s < segments; ++s) {
    const double a = 2.0 * M_PI * s / segments;
    mesh.points.push_back(mill.to_lab_frame({r * std::cos(a), r * std::sin(a), -h}));
    mesh.points.push_back(mill.to_lab_frame({r * std::cos(a), r * std::sin(a), h}));
  }
  const int low_centre = static_cast<int>(mesh.points.size());
  mesh.points.push_back({0.0, 0.0, -h});
  mesh.points.push_back({0.0, 0.0, h});
  for (int s = 0; s < segments; ++s) {
    const int a0 = 2 * s, a1 = 2 * s + 1, b0 = 2 * ((s + 1) % segments), b1 = b0 + 1;
    if (mill.shell_touches()) {
      mesh.triangles.push_back({a0, b0, b1});
      mesh.triangles.push_back({a0, b1, a1});
    }
    mesh.triangles.push_back({low_centre, b0, a0});
    mesh.triangles.push_back({low_centre + 1, a1, b1});
  }
  for (const auto& poly : mill.lifter_polygons()) {
    const int base = static_cast<int>(mesh.points.size());
    for (const auto& v : poly) {
      mesh.points.push_back(mill.to_lab_frame({v[0], v[1], -h}));
      mesh.points.push_back(mill.to_lab_frame({v[0], v[1], h}));
    }
    for (int i = 0; i < 4; ++i) {
      const int a0 = base + 2 * i, a1 = a0 + 1, b0 = base + 2 * ((i + 1) % 4), b1 = b0 + 1;
      mesh.triangles.push_back({a0, b0, b1});
      mesh.triangles.push_back({a0, b1, a1});
    }
  }
  return mesh;
}

}  // namespace millsim
