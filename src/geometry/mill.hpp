// The mill as analytic geometry: a cylindrical shell (axis z, centred at the origin), two
// end plates and optional lifter bars, all turning together at omega about +z. Lifters are
// straight prisms along z whose cross-section is a symmetric trapezoid fixed in the mill
// frame; shell and ends are axisymmetric and need no frame change. Contact queries are exact
// for spheres. The fluid solver reuses the same object for its embedded boundary.
#pragma once

#include <array>
#include <cmath>
#include <vector>

#include "core/case.hpp"
#include "core/vec3.hpp"

namespace millsim {

// Which part of the walls a contact touches; lifters are numbered from lifter_first.
enum WallPartKind : int { shell_part = 0, low_end_part = 1, high_end_part = 2, lifter_first = 3 };

// A sphere-wall contact: overlap, normal from the wall into the sphere, the touched point
// on the wall surface, and the wall's velocity and spin there.
// Plain data without initialisers: arrays of hits live on the stack of a hot loop.
struct WallHit {
  int part;
  int facet;  // a liner's facet (MeshContact::facet); not set by the analytic parts
  double overlap;
  Vec3 normal;
  Vec3 point;
  Vec3 wall_velocity;
  Vec3 wall_spin;
};

// An infinite plane wall (tests, chutes). `normal` points into the particles' side.
struct PlaneWall {
  Vec3 point;
  Vec3 normal;
  Vec3 velocity;
};

inline constexpr int max_wall_hits = 6;

class Mill {
 public:
  explicit Mill(const MillSpec& spec);

  double radius() const { return radius_; }
  double length() const { return length_; }
  int lifter_count() const { return static_cast<int>(lifters_.size()); }
  double lifter_height() const { return lifter_height_; }
  // False when a [[mill.liner]] replaces the shell (`replaces = "shell"`): the mesh is then the
  // shell for the balls' contacts and the fluid's parts, and the analytic shell only the outer
  // bound of the mill (the fluid's grid and signed distance, the guard against lost balls),
  // which the mesh lies within (docs/geometry.md, section 4).
  bool shell_touches() const { return shell_touches_; }

  // Rotation state, set by the solver's schedule.
  double angle() const { return angle_; }
  double cos_angle() const { return cos_angle_; }  // std::cos(angle()), once per step
  double sin_angle() const { return sin_angle_; }
  double angular_velocity() const { return angular_velocity_; }
  void set_motion(double angle, double angular_velocity) {
    angle_ = angle;
    angular_velocity_ = angular_velocity;
    cos_angle_ = std::cos(angle);  // once per step, not per frame change
    sin_angle_ = std::sin(angle);
  }

  // Contacts of a sphere (lab frame) with every wall part; returns how many were written.
  int contacts(const Vec3& centre, double radius, WallHit* hits) const;

  // The same a part at a time, for the wall stage's loop over its candidates (inline, so that
  // a hit can stay in registers). Each returns 1 and fills `hit` if the sphere touches the
  // part, 0 otherwise; lifter_contacts writes at most `room` hits and returns how many.
  int shell_contact(const Vec3& c, double r, WallHit& hit) const {
    const double rho2 = c.x * c.x + c.y * c.y, inner = radius_ - r;
    if (!(rho2 > inner * inner) || !shell_touches_) return 0;  // only near the shell
    const double rho = std::sqrt(rho2), overlap = rho + r - radius_;
    if (!(overlap > 0.0)) return 0;
    const double inverse_rho = 1.0 / rho, scale = radius_ * inverse_rho;
    hit.part = shell_part;
    hit.overlap = overlap;
    hit.normal = {-c.x * inverse_rho, -c.y * inverse_rho, 0.0};
    hit.point = {scale * c.x, scale * c.y, c.z};
    hit.wall_spin = {0.0, 0.0, angular_velocity_};
    hit.wall_velocity = cross(hit.wall_spin, hit.point);
    return 1;
  }
  // side 0: the low end at z = -L/2 (normal +z); side 1: the high end at z = +L/2.
  int end_contact(int side, const Vec3& c, double r, WallHit& hit) const {
    const double sign = side == 0 ? -1.0 : 1.0, half = 0.5 * length_;
    const double overlap = r - (half - sign * c.z);
    if (!(overlap > 0.0)) return 0;
    hit.part = side == 0 ? low_end_part : high_end_part;
    hit.overlap = overlap;
    hit.normal = {0.0, 0.0, -sign};
    hit.point = {c.x, c.y, sign * half};
    hit.wall_spin = {0.0, 0.0, angular_velocity_};
    hit.wall_velocity = cross(hit.wall_spin, hit.point);
    return 1;
  }
  int lifter_contacts(const Vec3& centre, double radius, WallHit* hits, int room) const;

  // False when contacts() would find none: the sphere is away from the shell and the end
  // plates and inside the lifter bars' inner radius. A test of a few operations that the
  // wall stage asks first (most of its candidates touch nothing), the same tests as the
  // parts' (lifter_contacts is compiled apart: where a compiler fuses the products
  // differently the two may differ in the last bit of the radius squared, at a bar's inner
  // radius, where no bar is touched).
  bool may_touch(const Vec3& centre, double radius) const {
    const double rho2 = centre.x * centre.x + centre.y * centre.y;
    const double inner = radius_ - radius;
    if (rho2 > inner * inner || radius - (0.5 * length_ - std::abs(centre.z)) > 0.0) return true;
    const double reach = radius_ - lifter_height_ - radius;
    return !lifters_.empty() && (reach <= 0.0 || rho2 > reach * reach);
  }

  // Distance from a point (lab frame) to the nearest wall, positive inside the mill.
  double signed_distance(const Vec3& point) const;
  bool inside(const Vec3& point) const { return signed_distance(point) > 0.0; }
  // The same distance for a point given in the mill frame (independent of the angle).
  double mill_frame_signed_distance(const Vec3& mill_point) const;
  // Cross-section area of all lifter bars (m^2); the mill's free volume is
  // (pi R^2 - lifter_area) L.
  double lifter_area() const;

  // Lifter cross-sections in the mill frame (counter-clockwise vertices, x-y plane).
  using Polygon = std::array<std::array<double, 2>, 4>;
  const std::vector<Polygon>& lifter_polygons() const { return lifters_; }

  Vec3 to_mill_frame(const Vec3& lab) const;
  Vec3 to_lab_frame(const Vec3& mill) const;

 private:
  double radius_, length_, lifter_height_;
  bool shell_touches_ = true;
  double angle_ = 0.0, angular_velocity_ = 0.0;
  double cos_angle_ = 1.0, sin_angle_ = 0.0;
  std::vector<Polygon> lifters_;

  double lifter_distance(const Vec3& mill_point) const;
};

// Signed distance from a 2-D point to a convex counter-clockwise polygon (negative inside)
// and the closest boundary point.
double polygon_distance(const Mill::Polygon& polygon, double px, double py, double& cx, double& cy);

int plane_contact(const PlaneWall& wall, int part, const Vec3& centre, double radius, WallHit& hit);

// Triangulated surface of the mill at its current angle, for VTK output (without the shell
// when a liner replaces it).
struct SurfaceMesh {
  std::vector<Vec3> points;
  std::vector<std::array<int, 3>> triangles;
};
SurfaceMesh mill_surface_mesh(const Mill& mill, int segments = 96);

}  // namespace millsim
