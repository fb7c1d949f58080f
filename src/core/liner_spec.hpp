// A liner as the case file gives it: one [[mill.liner]] table (docs/geometry.md, section 4).
// Plain data in core so that the Case can carry it; src/geometry/liner.hpp reads and places
// the mesh it names.
#pragma once

#include <string>

#include "core/vec3.hpp"

namespace millsim {

// Facets of one patch meet at less than this angle (docs/geometry.md, section 3).
inline constexpr double default_crease_angle_deg = 15.0;

// The most [[mill.liner]] tables a model with particles takes: the DEM's wall stage sums each
// liner's reaction torque in a fixed block of classes (dem/wall_forces.hpp).
inline constexpr int max_dem_liners = 8;

struct LinerSpec {
  std::string file;           // relative to base_dir unless absolute (the Case's: absolute)
  std::string units;          // "m" | "mm"
  std::string part;           // name in the outputs
  double rotation_deg = 0.0;  // about +z, after scaling
  Vec3 offset;                // m, after the rotation
  double crease_angle_deg = default_crease_angle_deg;
  bool replaces_shell = false;  // `replaces = "shell"`: the mesh is the shell (geometry.md, 4)
};

}  // namespace millsim
