// Pointwise formulas of the fluid's torque on the walls (docs/fluid.md, "The torque on each wall
// part"): the moment about the mill axis.
#pragma once

#include "core/vec3.hpp"

namespace millsim {

// Moment about +z (N m) of a force acting at a point.
inline double torque_z(const Vec3& point, const Vec3& force) {
  return point.x * force.y - point.y * force.x;
}

}  // namespace millsim
