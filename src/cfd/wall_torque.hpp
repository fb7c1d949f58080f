// The fluid's torque on each part of the mill's walls (issue 15): the pressure on the wall of
// every cut cell, and the viscous and advective momentum fluxes that the momentum predictor
// takes across the sides of its control volumes towards ghost faces (its wall treatment), each
// moment about the mill axis and given to the part whose surface is nearest (docs/fluid.md,
// "The torque on each wall part"). A diagnostic: it reads the solver's state and changes
// nothing. Its sum over the parts approximates the angular-momentum balance's wall torque
// (FluidAverager::drive_torque); docs/validation.md section 12c gives the difference.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "cfd/embedded_wall.hpp"
#include "core/vec3.hpp"
#include "geometry/liner.hpp"
#include "geometry/mill.hpp"

namespace millsim {

class FlowSolver;

// Named parts of a fluid's walls, each with its own signed distance; the wall is their union
// (its distance the least of theirs).
class WallParts {
 public:
  virtual ~WallParts() = default;
  virtual int count() const = 0;
  virtual const std::string& name(int part) const = 0;
  // A part's signed distance (m, positive on the fluid's side) at a point given in the fluid
  // solver's frame.
  virtual double distance(int part, const Vec3& point) const = 0;
  // The part with the least signed distance at a point (the part whose surface the point is
  // on, or nearest to); the first of equals.
  int nearest(const Vec3& point) const;
};

// The mill's wall parts by name, as the DEM reports them: shell, end_plates, lifters (every
// analytic bar), then each [[mill.liner]] by its part name. Distances are taken in the mill
// frame: points of a solver in the lab frame are turned by the mill's present angle.
class MillParts final : public WallParts {
 public:
  static constexpr int shell = 0, end_plates = 1, lifters = 2, first_liner = 3;

  // Keeps references: the mill and the liners must outlive it.
  MillParts(const Mill& mill, const std::vector<Liner>& liners, bool mill_frame);

  int count() const override { return static_cast<int>(names_.size()); }
  const std::string& name(int part) const override {
    return names_[static_cast<std::size_t>(part)];
  }
  double distance(int part, const Vec3& point) const override;

 private:
  const Mill& mill_;
  const std::vector<Liner>& liners_;
  bool mill_frame_;
  std::vector<std::string> names_;
};

// The torque (N m, about +z) of the fluid on each part.
struct WallTorques {
  // The pressure on the cut cells' walls, the viscous stress (shear) and the advective momentum
  // flux the momentum predictor exchanges with the ghost faces; index by WallParts.
  std::vector<double> pressure, shear, advection;
  double part(int p) const {
    const auto i = static_cast<std::size_t>(p);
    return pressure[i] + shear[i] + advection[i];
  }
  std::vector<double> by_part() const;  // part(p) for every part
};

class FluidWallTorque {
 public:
  // The wall patches of the solver's cut cells, attributed to the parts once (the walls are at
  // rest in the solver's frame, or axisymmetric). A cell that two or three parts cross (a bar
  // on the shell, the shell at an end plate) has its patch split into one piece per part:
  // S_c = sum_p c_p N_p by least squares on the parts' own normals N_p, the remainder to the
  // nearest part. The shear and advection come from the sides of the active faces' control
  // volumes towards faces that are not predicted, each given to the part of that face's wall
  // point. `wall` is
  // the solver's wall (its signed distance and normal). Keeps a reference to the parts.
  FluidWallTorque(const FlowSolver& flow, const WallShape& wall, const WallParts& parts);

  // The fluid's torque on each part at the solver's present state.
  WallTorques torque(const FlowSolver& flow) const;

  const WallParts& parts() const { return parts_; }
  std::size_t patch_count() const { return patches_.size(); }
  // The wall area of each part (m^2): the sum of its patches' |S_c|.
  std::vector<double> part_areas() const;

 private:
  struct Patch {  // one part's piece of a cut cell's wall patch
    std::size_t cell = 0;
    Vec3 area;  // its share of S_c, m^2, out of the fluid
    double area_norm = 0.0;
    Vec3 wall_point;  // m: its part's surface point nearest the cell centre
    int part = 0;
  };
  const WallParts& parts_;
  std::vector<Patch> patches_;
  // torque()'s cell arrays, kept from call to call (it runs every step of the window).
  mutable std::vector<double> pressure_, viscosity_;
  // A side of an active face's control volume whose neighbour along `side_axis` (a face of the
  // same direction) is not predicted (a ghost, a wall or a mirror face): the predictor's viscous
  // stress and advective flux there are the wall's on the fluid.
  struct WallSide {
    std::size_t face = 0;  // the active face
    int direction = 0;     // of its velocity component
    int side_axis = 0;
    int sign = 1;  // +1: the neighbour is on the + side
    Vec3 centre;   // the active face's centre (the moment arm of its momentum)
    int part = 0;  // the part of the neighbour's wall point
  };
  std::vector<WallSide> sides_;
  // The closed cells whose viscosity the predictor extends from their open neighbours, in the
  // solver's two layers (FlowSolver::build_extensions): cell, then the cells it averages.
  std::vector<std::vector<std::size_t>> extensions_;
};

}  // namespace millsim
