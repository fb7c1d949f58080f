// The mill as analytic geometry: a cylindrical shell (axis z, centred at the origin), two
// end plates and optional lifter bars, all turning together at omega about +z. Lifters are
// straight prisms along z whose cross-section is a symmetric trapezoid fixed in the mill
// frame; shell and ends are axisymmetric and need no frame change. Contact queries are exact
// for spheres. The fluid solver reuses the same object for its embedded boundary.
#pragma once

#include <array>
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

  // Rotation state, set by the solver's schedule.
  double angle() const { return angle_; }
  double angular_velocity() const { return angular_velocity_; }
  void set_motion(double angle, double angular_velocity) {
    angle_ = angle;
    angular_velocity_ = angular_velocity;
  }

  // Contacts of a sphere (lab frame) with every wall part; returns how many were written.
  int contacts(const Vec3& centre, double radius, WallHit* hits) const;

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
  double angle_ = 0.0, angular_velocity_ = 0.0;
  std::vector<Polygon> lifters_;

  double lifter_distance(const Vec3& mill_point) const;
};

// Signed distance from a 2-D point to a convex counter-clockwise polygon (negative inside)
// and the closest boundary point.
double polygon_distance(const Mill::Polygon& polygon, double px, double py, double& cx, double& cy);

int plane_contact(const PlaneWall& wall, int part, const Vec3& centre, double radius, WallHit& hit);

// Triangulated surface of the mill at its current angle, for VTK output.
struct SurfaceMesh {
  std::vector<Vec3> points;
  std::vector<std::array<int, 3>> triangles;
};
SurfaceMesh mill_surface_mesh(const Mill& mill, int segments = 96);

}  // namespace millsim
