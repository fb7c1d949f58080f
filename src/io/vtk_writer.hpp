// VTK XML files for ParaView: particles and the mill surface as PolyData (.vtp, raw
// appended binary), and .pvd collections that make them a time series.
#pragma once

#include <array>
#include <string>
#include <utility>
#include <vector>

#include "dem/particles.hpp"
#include "geometry/mill.hpp"

namespace millsim {

void write_particles_vtp(const std::string& path, const Particles& particles);
// Cell arrays of a grid or surface: 1 or 3 components per cell.
struct ImageArray {
  std::string name;
  int components;
  const std::vector<double>* values;  // components x cells, x fastest
};

// A triangulated surface, with optional cell data (one value per triangle and array).
void write_surface_vtp(const std::string& path, const SurfaceMesh& mesh,
                       const std::vector<ImageArray>& cell_arrays = {});
// A uniform grid of cells (VTK ImageData, .vti) with cell arrays.
void write_image_vti(const std::string& path, const std::array<int, 3>& cells, const Vec3& origin,
                     double spacing, const std::vector<ImageArray>& arrays);

// The same cells as a structured grid whose points are the image's corners turned by `angle`
// (rad) about +z: a grid solved in a rotating frame, shown in the lab.
void write_turned_grid_vts(const std::string& path, const std::array<int, 3>& cells,
                           const Vec3& origin, double spacing, double angle,
                           const std::vector<ImageArray>& arrays);

// entries: (time, file name relative to the .pvd)
void write_pvd(const std::string& path, const std::vector<std::pair<double, std::string>>& entries);

}  // namespace millsim
