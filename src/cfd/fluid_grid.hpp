// The fluid grid: a uniform Cartesian grid of cubic cells with staggered (MAC) velocities.
// Scalars (pressure, slurry fraction, density) live at cell centres; the velocity component
// along axis d lives at the centres of the faces normal to d. Face (d, i, j, k) is the
// low-side face of cell (i, j, k) along d, so along d face indices run 0..n_d.
//
// The embedded wall (the mill) is described on the same grid by the fraction of each cell
// that is open to fluid and the fraction of each face that is open (its aperture). The
// outermost two layers of cells on every side are always closed (open fraction 0), so a
// stencil may reach two cells away from any cell that is not in those layers.
#pragma once

#include <array>
#include <cstddef>
#include <vector>

#include "core/vec3.hpp"

namespace millsim {

inline constexpr int fluid_grid_margin = 2;

struct FluidGrid {
  int nx = 0, ny = 0, nz = 0;
  double h = 0.0;  // cell edge (m)
  Vec3 origin;     // low corner of cell (0, 0, 0)

  std::array<int, 3> cell_dims() const { return {nx, ny, nz}; }
  std::size_t cell_count() const {
    return static_cast<std::size_t>(nx) * static_cast<std::size_t>(ny) *
           static_cast<std::size_t>(nz);
  }
  std::size_t cell(int i, int j, int k) const {
    return static_cast<std::size_t>(i) +
           static_cast<std::size_t>(nx) *
               (static_cast<std::size_t>(j) + static_cast<std::size_t>(ny) * k);
  }

  std::array<int, 3> face_dims(int d) const {
    return {nx + (d == 0 ? 1 : 0), ny + (d == 1 ? 1 : 0), nz + (d == 2 ? 1 : 0)};
  }
  std::size_t face_count(int d) const {
    const auto n = face_dims(d);
    return static_cast<std::size_t>(n[0]) * static_cast<std::size_t>(n[1]) *
           static_cast<std::size_t>(n[2]);
  }
  std::size_t face(int d, int i, int j, int k) const {
    const auto n = face_dims(d);
    return static_cast<std::size_t>(i) +
           static_cast<std::size_t>(n[0]) *
               (static_cast<std::size_t>(j) + static_cast<std::size_t>(n[1]) * k);
  }

  Vec3 cell_centre(int i, int j, int k) const {
    return {origin.x + (i + 0.5) * h, origin.y + (j + 0.5) * h, origin.z + (k + 0.5) * h};
  }
  // (i, j, k) of the cell with flat index c, and its centre.
  std::array<int, 3> cell_indices(std::size_t c) const {
    const auto x = static_cast<std::size_t>(nx), xy = x * static_cast<std::size_t>(ny);
    return {static_cast<int>(c % x), static_cast<int>((c / x) % static_cast<std::size_t>(ny)),
            static_cast<int>(c / xy)};
  }
  Vec3 cell_centre(std::size_t c) const {
    const auto [i, j, k] = cell_indices(c);
    return cell_centre(i, j, k);
  }
  Vec3 face_centre(int d, int i, int j, int k) const {
    Vec3 c = cell_centre(i, j, k);
    c[d] -= 0.5 * h;
    return c;
  }
  double cell_volume() const { return h * h * h; }
  double face_area() const { return h * h; }
};

// One value per face, for each of the three face orientations.
// Index step between neighbouring cells along d, and between the low and high face of a cell
// along d.
inline std::size_t cell_stride(const FluidGrid& grid, int d) {
  const auto nx = static_cast<std::size_t>(grid.nx);
  return d == 0 ? 1 : (d == 1 ? nx : nx * static_cast<std::size_t>(grid.ny));
}
inline std::size_t face_stride(const FluidGrid& grid, int d) {
  const auto n = grid.face_dims(d);
  return d == 0 ? 1
                : (d == 1 ? static_cast<std::size_t>(n[0])
                          : static_cast<std::size_t>(n[0]) * static_cast<std::size_t>(n[1]));
}

using FaceField = std::array<std::vector<double>, 3>;

// Adds the rigid rotation omega z x x to the x and y face velocities of u.
inline void add_rigid_rotation(const FluidGrid& grid, double omega, FaceField& u) {
  for (int d = 0; d < 2; ++d) {
    const auto n = grid.face_dims(d);
    for (int k = 0; k < n[2]; ++k)
      for (int j = 0; j < n[1]; ++j)
        for (int i = 0; i < n[0]; ++i) {
          const Vec3 x = grid.face_centre(d, i, j, k);
          u[d][grid.face(d, i, j, k)] += d == 0 ? -omega * x.y : omega * x.x;
        }
  }
}

inline FaceField make_face_field(const FluidGrid& grid, double value = 0.0) {
  return {std::vector<double>(grid.face_count(0), value),
          std::vector<double>(grid.face_count(1), value),
          std::vector<double>(grid.face_count(2), value)};
}

// The part of the grid open to fluid. Cells with open == 0 take no part in the flow;
// a face with aperture 0 carries no flux and no pressure coupling.
struct OpenGeometry {
  std::vector<double> open;  // per cell, open volume fraction in [0, 1]
  FaceField aperture;        // per face, open area fraction in [0, 1]
};

}  // namespace millsim
