// The wall the fluid sees: a shape given by its signed distance (positive in the fluid) and
// the velocity of its surface, cut out of the Cartesian grid as open fractions of cells and
// apertures of faces (docs/fluid.md, "Grid and embedded wall"). The mill's shell and end
// plates are one such shape; tests use tanks and annuli.
#pragma once

#include <memory>
#include <vector>

#include "cfd/fluid_grid.hpp"
#include "core/vec3.hpp"
#include "geometry/liner.hpp"
#include "geometry/mill.hpp"

namespace millsim {

class WallShape {
 public:
  virtual ~WallShape() = default;
  // Distance to the nearest wall, positive inside the fluid region.
  virtual double signed_distance(const Vec3& point) const = 0;
  // Velocity of the wall surface nearest to `point` (rigid motion, defined everywhere).
  virtual Vec3 velocity(const Vec3& point) const = 0;
  // Axis-aligned bounds of the fluid region.
  virtual Vec3 lower_corner() const = 0;
  virtual Vec3 upper_corner() const = 0;
  // Rate at which the wall turns about +z (rad/s); 0 for walls at rest.
  virtual double angular_velocity() const { return 0.0; }
  // True where signed_distance changes by at most the distance moved (1-Lipschitz, as a true
  // distance and a minimum of such do): a ball of radius |d| about a point then lies on one
  // side of the wall, and cut_geometry counts whole blocks of its sub-samples at once.
  virtual bool distance_is_lipschitz() const { return false; }
  // True where velocity(p) is exactly {-w p.y, w p.x, 0} with w = angular_velocity(): callers
  // may then evaluate it themselves for many points (the same products, the same bits).
  virtual bool velocity_is_turn_about_z() const { return false; }

  // Unit normal into the fluid, from the gradient of the signed distance.
  Vec3 normal(const Vec3& point, double step) const;
};

// The mill's walls as a fluid boundary: its bounding box, common to the two frames below.
class MillShape : public WallShape {
 public:
  explicit MillShape(const Mill& mill) : mill_(mill) {}
  Vec3 lower_corner() const override {
    return {-mill_.radius(), -mill_.radius(), -0.5 * mill_.length()};
  }
  Vec3 upper_corner() const override {
    return {mill_.radius(), mill_.radius(), 0.5 * mill_.length()};
  }

 protected:
  const Mill& mill_;
};

// The mill's shell and end plates; the wall velocity follows the mill's current motion.
class MillWall final : public MillShape {
 public:
  using MillShape::MillShape;
  double signed_distance(const Vec3& p) const override { return mill_.signed_distance(p); }
  // The minimum of the shell's, the plates' and the bars' distances.
  bool distance_is_lipschitz() const override { return true; }
  Vec3 velocity(const Vec3& p) const override {
    const double w = mill_.angular_velocity();
    return {-w * p.y, w * p.x, 0.0};
  }
  double angular_velocity() const override { return mill_.angular_velocity(); }
  bool velocity_is_turn_about_z() const override { return true; }
};

// The mill's shell, end plates and lifters seen from the mill's own frame, where all of them
// are at rest: the wall of a fluid solved in that frame (FlowOptions::rotating_frame,
// docs/fluid.md "Lifters in the fluid: the mill frame").
class MillFrameWall final : public MillShape {
 public:
  using MillShape::MillShape;
  double signed_distance(const Vec3& p) const override {
    return mill_.mill_frame_signed_distance(p);
  }
  bool distance_is_lipschitz() const override { return true; }
  Vec3 velocity(const Vec3&) const override { return {}; }
};

// The same walls with liners (STL meshes, [[mill.liner]]), which are fixed in the mill frame
// too: the fluid lies outside the steel of every part, so its signed distance is the minimum of
// the analytic mill's and each liner's (docs/geometry.md, section 8). Cut cells and apertures
// then come from the surface the DEM's mesh contacts use. A liner is asked only where it could
// be the nearest wall: a point farther from the liner's bounding box than from the analytic
// walls is skipped, which assumes the liner's steel lies inside that box (a closed body does;
// an open liner closed against the shell does when its rim lies on the shell). Facets seated
// on an end plate (a bar's end caps) are left out, and a point beyond an end plate asks the
// liners at the plate: no fluid reaches the caps, and in the steel they and the bar's end
// would pose as the nearest wall, sending the ghost faces' image points through the end plate
// (FlowSolver::classify_faces). The liners then extend through the plates as the analytic bars
// do; inside the mill the distance's sign, and so every cut, is unchanged.
class MillFrameLinerWall final : public MillShape {
 public:
  MillFrameLinerWall(const Mill& mill, const std::vector<Liner>& liners);
  double signed_distance(const Vec3& p) const override;
  Vec3 velocity(const Vec3&) const override { return {}; }

 private:
  std::vector<TriangleMesh> wetted_;  // each liner without its facets on the end plates
  double on_surface_;                 // m: closer to a facet than this is on it (round-off)
};

// A closed rectangular tank at rest.
class TankWall final : public WallShape {
 public:
  TankWall(const Vec3& lower, const Vec3& upper) : lower_(lower), upper_(upper) {}
  double signed_distance(const Vec3& p) const override;
  Vec3 velocity(const Vec3&) const override { return {}; }
  Vec3 lower_corner() const override { return lower_; }
  Vec3 upper_corner() const override { return upper_; }

 private:
  Vec3 lower_, upper_;
};

// A grid whose cells of edge h cover the shape's bounds, plus the closed margin.
FluidGrid grid_around(const WallShape& shape, double cell_size);

// Open fractions and apertures by sub-sampling (`samples` per cell edge); cells with an open
// fraction below `min_open` are closed with their faces. The margin is always closed.
OpenGeometry cut_geometry(const FluidGrid& grid, const WallShape& shape, int samples = 8,
                          double min_open = 0.1);

// Signed distance of every cell centre (m), for wall functions and diagnostics.
std::vector<double> cell_wall_distance(const FluidGrid& grid, const WallShape& shape);

}  // namespace millsim
